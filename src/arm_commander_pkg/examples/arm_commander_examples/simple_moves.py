#!/usr/bin/env python3
"""Simple moves: positions (whole and partial), rotations, displacements, poses in every form,
joint poses, blocking and asynchronous commands, polling, abort, reset_state.

    python -m arm_commander_examples.simple_moves [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - GeneralCommander('manipulator' / 'panda_arm'): built from the published MoveIt group name
    - spin() and wait_for_ready_to_move() (with the cores the commander needs no spinning thread)
    - move_to_position with x, y, z or only some of them (the others keep their current values)
    - get_commander_state(), get_error_code() and reset_state() after each command
    - wait=False with a polling loop, and wait_for_busy_end() doing the same
    - abort_move() of an asynchronous move, and abort_move(wait=True) returning at rest
    - rotate_to_orientation, move_and_rotate, move_displacement, cartesian=True
    - move_to_pose with xyzrpy, xyzq, a Pose and a PoseStamped; move_to_joint_pose with a
      list (None = keep) and a dict (the poses from pose_tools.list_to_pose / list_to_pose_stamped;
      the outcome of a pose move carries its target PoseStamped, as the published returned it);
      execute_request with a ready-made MoveRequest
    - planning ahead: while a move executes, trajectory_end() says where it ends; plan_ahead(request,
      start_state) plans the next move from there without moving, and planning_ahead(end) does the
      same for ordinary move commands issued inside it (what the tree's plan-ahead uses); the
      next move then executes the stored plan if it still applies
"""
from __future__ import annotations

import math
import sys
import time

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.poses import Pose, PoseStamped
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.geometry import transforms as tf
from arm_commander.tools import pose_tools
from arm_commander_examples.common import (
    ExampleFailed,
    Site,
    expect,
    expect_at,
    expect_true,
    logger,
    max_joint_error,
    run_example,
)

S = GeneralCommanderStates


class SimpleMovesExample:
    """Position, orientation, pose and joint moves; asynchronous commands, polling and abort."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def run(self) -> None:
        arm_commander = self.arm_commander
        arm_commander.spin(spin_in_thread=True)      # returns at once: the core runs its own threads
        expect_true(arm_commander.wait_for_ready_to_move(), "the commander is ready to move")
        self.position_moves()
        self.asynchronous_moves()
        self.abort_a_move()
        self.rotations_and_displacements()
        self.pose_forms()
        self.joint_moves()
        self.planned_ahead_moves()

    def position_moves(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        x, y, z = site.offset(1, 0, 0)
        arm_commander.move_to_position(x=x, y=y, z=z, wait=True)
        expect(arm_commander.get_latest_outcome(), "move_to_position(x, y, z)")
        expect_at(arm_commander, [x, y, z], site.start[3:], "after move_to_position")
        arm_commander.reset_state()
        # only y given: x and z keep their current values
        y2 = site.offset(0, 1, 0)[1]
        arm_commander.move_to_position(y=y2, wait=True)
        the_state = arm_commander.get_commander_state()
        if the_state is not S.SUCCEEDED:
            raise ExampleFailed(f"move_to_position(y=...): {the_state.name}, error {arm_commander.get_error_code()}")
        expect_at(arm_commander, [x, y2, z], what="after move_to_position(y=...)")
        arm_commander.reset_state()

    def asynchronous_moves(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        target = site.offset(0, 0, 1)
        arm_commander.move_to_position(*target, wait=False)
        deadline = time.monotonic() + 60.0
        while arm_commander.get_commander_state() is S.BUSY and time.monotonic() < deadline:
            time.sleep(0.05)
        expect(arm_commander.get_latest_outcome(), "asynchronous move_to_position (polled)")
        expect_at(arm_commander, target, what="after the polled move")
        arm_commander.reset_state()
        # the polling loop is what wait_for_busy_end() does
        arm_commander.move_to_position(z=site.start[2], wait=False)
        expect_true(arm_commander.wait_for_busy_end(timeout=60.0) is S.SUCCEEDED, "wait_for_busy_end() -> SUCCEEDED")
        arm_commander.reset_state()

    def abort_a_move(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        velocity, acceleration = arm_commander.get_scaling()
        arm_commander.set_scaling(velocity=0.05, acceleration=0.05)   # slow, so that there is time to abort
        start = arm_commander.pose_in_frame_as_xyzrpy()
        outcome = arm_commander.move_to_position(*site.offset(-1, -1, 0), wait=False)
        deadline = time.monotonic() + 30.0
        # abort once the arm has moved 1 cm (planning done, executing)
        while arm_commander.get_commander_state() is S.BUSY and time.monotonic() < deadline \
                and math.dist(arm_commander.pose_in_frame_as_xyzrpy()[:3], start[:3]) < 0.01:
            time.sleep(0.02)
        expect_true(arm_commander.abort_move(wait=True, timeout=20.0), "abort_move(wait=True) ends at rest")
        aborted = arm_commander.get_outcome(outcome.command_id)
        expect(aborted, "the aborted move", S.ABORTED)
        logger.info("aborted move: %s (error code %s)", aborted, arm_commander.get_error_code())
        arm_commander.reset_state()
        arm_commander.set_scaling(velocity=velocity, acceleration=acceleration)
        expect(arm_commander.move_to_position(*site.start[:3], wait=True), "back to the start after the abort")
        arm_commander.reset_state()

    def rotations_and_displacements(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        roll, pitch, yaw = site.start[3:]
        expect(arm_commander.rotate_to_orientation(yaw=yaw + 0.5, wait=True), "rotate_to_orientation(yaw=...)")
        expect_at(arm_commander, site.start[:3], [roll, pitch, yaw + 0.5], "after rotate_to_orientation")
        arm_commander.reset_state()
        x, y, z = site.offset(0, 1, 0)
        expect(arm_commander.move_and_rotate(x, y, z, roll, pitch, yaw, wait=True), "move_and_rotate")
        expect_at(arm_commander, [x, y, z], site.start[3:], "after move_and_rotate")
        arm_commander.reset_state()
        expect(arm_commander.move_displacement(dy=-site.span, wait=True), "move_displacement(dy=...)")
        arm_commander.reset_state()
        expect(arm_commander.move_displacement(dz=site.span / 2, wait=True), "move_displacement(dz=...)")
        arm_commander.reset_state()
        expect(arm_commander.move_displacement(dz=-site.span / 2, wait=True), "move_displacement(dz=-...)")
        expect_at(arm_commander, site.start[:3], what="after the displacements")
        arm_commander.reset_state()
        # a straight line (cartesian path) to the same kind of target
        target = site.offset(1, 1, 0)
        expect(arm_commander.move_to_position(*target, cartesian=True, wait=True), "cartesian move_to_position")
        expect_at(arm_commander, target, what="after the cartesian move")
        arm_commander.reset_state()

    def pose_forms(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        frame = arm_commander.get_world_reference_frame()
        targets = [
            ("xyzrpy", site.pose(0, 0, 0)),
            ("xyzq", site.offset(1, 0, 0) + list(tf.rpy_to_quaternion(site.start[3:]))),
            ("Pose", pose_tools.list_to_pose(site.pose(0, 1, 0))),
            ("PoseStamped", pose_tools.list_to_pose_stamped(site.pose(0, 0, 0, dyaw=0.3), frame)),
        ]
        for form, target in targets:
            outcome = expect(arm_commander.move_to_pose(target, wait=True), f"move_to_pose({form})")
            # the published move_to_pose returned the target PoseStamped: the outcome carries it
            expect_true(outcome.header.frame_id == frame and pose_tools.same_xyz_with_tolerence(
                pose_tools.pose_to_xyzrpy(outcome.pose)[:3], arm_commander.pose_in_frame_as_xyzrpy()[:3]),
                f"move_to_pose({form}): the outcome's target {outcome.target} is where the arm went")
            xyzrpy = target.pose.as_xyzrpy() if isinstance(target, PoseStamped) else (
                target.as_xyzrpy() if isinstance(target, Pose) else None)
            if xyzrpy is None:
                xyzrpy = target if len(target) == 6 else target[:3] + list(tf.quaternion_to_rpy(target[3:]))
            expect_at(arm_commander, xyzrpy[:3], xyzrpy[3:], f"after move_to_pose({form})")
            arm_commander.reset_state()

    def joint_moves(self) -> None:
        arm_commander = self.arm_commander
        joints = arm_commander.current_joint_positions_as_list()
        target = list(joints)
        target[0] += 0.2
        partial = [target[0]] + [None] * (len(joints) - 1)   # None: keep that joint
        expect(arm_commander.move_to_joint_pose(partial, wait=True), "move_to_joint_pose([j0, None, ...])")
        self._expect_joints(target, "after the joint move")
        arm_commander.reset_state()
        names = list(arm_commander.current_joint_positions())
        expect(arm_commander.move_to_joint_pose({names[0]: joints[0]}, wait=True), "move_to_joint_pose({name: value})")
        self._expect_joints(joints, "after the joint move by name")
        arm_commander.reset_state()
        # a ready-made request carries its own settings
        request = MoveRequest.position(*self.site.offset(0, 0, 1), velocity_scaling=arm_commander.get_scaling()[0],
                                       description="a ready-made MoveRequest")
        outcome = expect(arm_commander.execute_request(request, wait=True), "execute_request")
        expect_true(arm_commander.get_outcome(outcome.command_id).description == "a ready-made MoveRequest",
                    "get_outcome() finds the request's outcome record")
        expect_true(arm_commander.get_latest_moveit_feedback().command_id == outcome.command_id,
                    "get_latest_moveit_feedback() is the latest outcome")
        expect_at(arm_commander, self.site.offset(0, 0, 1), what="after execute_request")
        arm_commander.reset_state()

    def planned_ahead_moves(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        (x1, y1, z1), (x2, y2, z2) = site.offset(1, 0, 0), site.offset(1, 1, 0)
        arm_commander.move_to_position(x=x1, y=y1, z=z1, wait=False)
        deadline, end = time.monotonic() + 30.0, None
        while end is None and time.monotonic() < deadline:
            end = arm_commander.trajectory_end()    # None until the move's trajectory executes
            time.sleep(0.01)
        expect_true(end is not None, "trajectory_end() of the executing move")
        # A ready-made request planned from the end state: nothing moves.
        request = MoveRequest.position(x2, y2, z2, velocity_scaling=arm_commander.get_scaling()[0])
        result = arm_commander.plan_ahead(request, start_state=end).wait(30.0)
        expect_true(result is not None and result.state is S.SUCCEEDED and not result.moved,
                    f"plan_ahead(request, start_state) planned without moving: {result}")
        # The commander's view from the end state: a move command inside it is planned, not run.
        with arm_commander.planning_ahead(end) as ahead:
            arm_commander.move_to_position(x=x2, y=y2, z=z2)
        expect_true(len(ahead.handles) == 1 and not ahead.refused, f"planning_ahead: {ahead.refused}")
        expect_true(arm_commander.wait_for_busy_end(30.0) is not S.BUSY, "the first move ends")
        expect(arm_commander.get_latest_outcome(), "the move planned ahead from")
        expect_at(arm_commander, [x1, y1, z1], what="after the first move")
        arm_commander.reset_state()
        # Issued now, from where the first move ended: it runs the plan made ahead (the core
        # re-checks that it applies: same request, same scene, the arm where the plan starts).
        # A command end listener hears it end (a task manager wakes its tree with one).
        ended: list = []
        arm_commander.add_command_end_listener(ended.append)
        outcome = arm_commander.move_to_position(x=x2, y=y2, z=z2, wait=True)
        deadline = time.monotonic() + 5.0     # it is called in the core's thread, right after the end
        while not ended and time.monotonic() < deadline:
            time.sleep(0.01)
        arm_commander.remove_command_end_listener(ended.append)
        expect(outcome, "the move planned ahead")
        expect_true(ended == [outcome.command_id], f"the command end listener heard {ended}")
        expect_at(arm_commander, [x2, y2, z2], what="after the move planned ahead")
        arm_commander.reset_state()

    def _expect_joints(self, want, what: str, tolerance: float = 0.01) -> None:
        got = self.arm_commander.current_joint_positions_as_list()
        if max_joint_error(got, want) > tolerance:
            raise ExampleFailed(f"{what}: joints {got}, expected {want}")


def main(argv=None) -> int:
    return run_example(SimpleMovesExample, argv)


if __name__ == "__main__":
    sys.exit(main())
