#!/usr/bin/env python3
"""Collision objects, avoid-object paths, attached objects, workspace walls, path constraints.

    python -m arm_commander_examples.collision [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - add_sphere_to_scene, add_box_to_scene, add_cylinder_to_scene, add_object_to_scene (a mesh
      given as a file:// URL), each with an rgba colour
    - the path around a sphere between two poses on opposite sides of it (checked while moving:
      the end-effector never enters the sphere)
    - list_object_names, get_object_pose(_as_xyzrpy), remove_object, reset_world
    - attach_object_to_end_effector: the object moves with the arm; detach / detach_all
    - set_workspace_walls: a move inside the walls succeeds, one beyond them does not
    - path constraints from moveit_tools: a fixed orientation (free about the vertical: the
      published tolerance 6.28) and a position box from a bbox;
      get/disable/enable/clear_path_constraints
"""
from __future__ import annotations

import math
import sys
import time

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.tools import moveit_tools
from arm_commander_examples.common import (
    CONFIG_DIR,
    ExampleFailed,
    Site,
    distance,
    expect,
    expect_at,
    expect_true,
    logger,
    run_example,
)

S = GeneralCommanderStates


class CollisionExample:
    """Scene objects and the paths around them, walls and path constraints."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def run(self) -> None:
        self.avoid_object()
        self.objects()
        self.attached_object()
        self.workspace_walls()
        self.path_constraints()

    def _move_watching(self, target, obstacle, radius: float, what: str) -> float:
        """Move to ``target`` (xyzrpy) asynchronously; the smallest distance of the end-effector
        from ``obstacle`` seen on the way (sampled every 20 ms)."""
        arm_commander = self.arm_commander
        arm_commander.move_to_pose(target, wait=False)
        closest = math.inf
        deadline = time.monotonic() + 120.0
        while arm_commander.get_commander_state() is S.BUSY and time.monotonic() < deadline:
            closest = min(closest, distance(arm_commander.pose_in_frame_as_xyzrpy(), obstacle))
            time.sleep(0.02)
        expect(arm_commander.get_latest_outcome(), what)
        if closest < radius:
            raise ExampleFailed(f"{what}: the end-effector came {closest:.3f} m from the obstacle's centre "
                                f"(radius {radius} m)")
        logger.info("%s: closest approach %.3f m to the obstacle (radius %.3f m)", what, closest, radius)
        arm_commander.reset_state()
        return closest

    def avoid_object(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        expect(arm_commander.move_to_pose(site.pose(0, -1, 0), wait=True), "to one side of the sphere")
        arm_commander.reset_state()
        radius = float(site.sphere["dimensions"])
        centre = [float(v) for v in site.sphere["position"]]
        arm_commander.add_sphere_to_scene("the_sphere", radius, centre, rgba=[0.8, 0.2, 0.2, 0.5])
        self._move_watching(site.pose(0, 1, 0), centre, radius, "to the other side of the sphere")
        self._move_watching(site.pose(0, 0, 1), centre, radius, "to above the sphere")
        arm_commander.remove_object("the_sphere")

    def objects(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        box = site.box
        arm_commander.add_box_to_scene("the_box", box["dimensions"], box["position"], box["orientation"],
                                       rgba=[0.2, 0.6, 0.2, 1.0])
        arm_commander.add_cylinder_to_scene("the_post", 0.02, 0.2, site.offset(-2, -2, -2), [0, 0, 0],
                                            rgba=[0.5, 0.5, 0.5, 1.0])
        # the published examples gave mesh paths as file:// (or package://) URLs
        arm_commander.add_object_to_scene("the_block", (CONFIG_DIR / "block.obj").as_uri(), [1.0, 1.0, 1.0],
                                          site.offset(-2, 2, -2), [0, 0, 0.5], rgba=[0.9, 0.6, 0.1, 1.0])
        names = set(arm_commander.list_object_names())
        expect_true(names >= {"the_box", "the_post", "the_block"}, f"the objects are listed: {names}")
        pose = arm_commander.get_object_pose("the_box")
        expect_true(distance(pose.as_xyzrpy(), box["position"]) < 1e-6, f"the box is where it was put: {pose}")
        block = arm_commander.get_object_pose_as_xyzrpy("the_block")
        expect_true(abs(block[5] - 0.5) < 1e-6, f"the block's yaw: {block}")
        # a move among the objects
        expect(arm_commander.move_to_pose(site.pose(1, 0, 0), wait=True), "a move among the objects")
        arm_commander.reset_state()
        arm_commander.remove_object("the_post")
        expect_true("the_post" not in arm_commander.list_object_names(), "remove_object")
        arm_commander.reset_world()
        expect_true(not arm_commander.list_object_names(), "reset_world removes every object")

    def attached_object(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        expect(arm_commander.move_to_pose(site.start, wait=True), "to the start")
        arm_commander.reset_state()
        # a small block at the end-effector, attached: it then moves with the arm
        here = arm_commander.pose_in_frame_as_xyzrpy()
        arm_commander.add_box_to_scene("the_tool", [0.03, 0.03, 0.03], here[:3], here[3:])
        expect_true(arm_commander.attach_object_to_end_effector("the_tool"), "attach the tool")
        expect_true(arm_commander.list_attached_object_names() == ["the_tool"], "the tool is attached")
        expect(arm_commander.move_displacement(dz=site.span, wait=True), "move with the tool")
        arm_commander.reset_state()
        tool = arm_commander.get_object_pose_as_xyzrpy("the_tool")
        expect_true(abs(tool[2] - here[2] - site.span) < 0.01, f"the tool went up with the arm: {tool}")
        arm_commander.detach_object_from_end_effector("the_tool")
        expect_true(not arm_commander.list_attached_object_names(), "detached")
        arm_commander.attach_object_to_end_effector("the_tool")
        arm_commander.detach_all_from_end_effector()
        expect_true(not arm_commander.list_attached_object_names(), "detach_all")
        arm_commander.reset_world()

    def workspace_walls(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        arm_commander.set_workspace_walls(*site.workspace, rgba=[0.6, 0.0, 0.6, 0.05])
        expect(arm_commander.move_to_position(*site.offset(1, 1, 0), wait=True), "a move inside the walls")
        arm_commander.reset_state()
        beyond = site.workspace[4] + 0.1   # past max_y
        outcome = arm_commander.move_to_position(y=beyond, wait=True)
        if outcome.state is S.SUCCEEDED:
            raise ExampleFailed(f"a move beyond the walls (y = {beyond}) succeeded: {outcome}")
        logger.info("the move beyond the walls ended %s: %s", outcome.state.name, outcome.message)
        arm_commander.reset_state()
        arm_commander.clear_workspace_walls()

    def path_constraints(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        expect(arm_commander.move_to_pose(site.start, wait=True), "to the start")
        arm_commander.reset_state()
        # keep the orientation, free about z (the published idiom: a tolerance of 6.28 rad)
        keep_level = moveit_tools.create_path_orientation_constraint(
            arm_commander.END_EFFECTOR_LINK, arm_commander.pose_in_frame(), 0.05, 0.05, 6.28)
        arm_commander.add_path_constraints(keep_level)
        expect_true(len(arm_commander.get_path_constraints()) == 1, "the constraint is set")
        expect(arm_commander.move_to_position(*site.offset(1, -1, 0), wait=True), "a move keeping the orientation")
        expect_at(arm_commander, site.offset(1, -1, 0), site.start[3:], "after the constrained move")
        arm_commander.reset_state()
        arm_commander.clear_path_constraints()
        # keep the end-effector in a box
        bbox = site.offset(-2, -2, -1) + site.offset(2, 2, 2)
        arm_commander.add_path_constraints(moveit_tools.create_position_constraint_from_bbox(
            arm_commander.END_EFFECTOR_LINK, arm_commander.WORLD_REFERENCE_LINK, bbox))
        arm_commander.disable_path_constraints()    # kept, not applied
        arm_commander.enable_path_constraints()
        expect_true(len(arm_commander.get_path_constraints()) == 1, "one constraint set")
        expect(arm_commander.move_to_position(*site.offset(0, 0, 0), wait=True), "a move inside the box")
        arm_commander.reset_state()
        arm_commander.clear_path_constraints()
        expect_true(arm_commander.get_path_constraints() == [], "clear_path_constraints")


def main(argv=None) -> int:
    return run_example(CollisionExample, argv)


if __name__ == "__main__":
    sys.exit(main())
