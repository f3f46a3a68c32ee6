"""Plans under tight path constraints (the published 'fix rotation' idiom: an orientation
constraint of (0.01, 6.28, 0.01) rad, tight about two axes and free about one): the reason of a
failure names the constraints, and moves around an obstacle succeed with every state of the path
within the tolerance. Real OMPL, Pinocchio and collision checking; no timing assertions (the
planning times are printed)."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.geometry.transforms import make_transform
from arm_commander.planning.constraints import OrientationConstraint, PathConstraints, orientation_deviation
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlannerOptions, PlanStatus, PoseGoal
from arm_commander.planning.scene import PlanningScene
from arm_commander.planning.setup_assistant import RobotConfig, main

Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])
FIX_ROTATION = (0.01, 6.28, 0.01)


@pytest.fixture()
def planner(scene):
    return MotionPlanner(scene, PlannerOptions(seed=11))


def test_a_timeout_under_path_constraints_names_them_and_suggests_wider_tolerances(planner, robot):
    # The shoulder lift turned by a full turn: another connected component of free space, so the
    # search can only run out of time, whatever the constraint handling.
    goal = Q_OVER_TANK.copy()
    goal[1] += 2.0 * np.pi
    R = robot.frame_pose(Q_OVER_TANK)[:3, :3]
    constraints = PathConstraints(orientation=[OrientationConstraint(R, FIX_ROTATION)])
    result = planner.plan(Q_OVER_TANK, JointGoal(goal), constraints, time_limit=0.5, try_direct=False)
    print("reason:", result.reason)
    assert result.status is PlanStatus.TIMEOUT
    assert result.reason.startswith("timeout under path constraints: orientation constraint on "
                                    f"{robot.end_effector_link} (tolerance [0.01, 6.28, 0.01] rad")
    assert "widen the tolerances" in result.reason


def test_a_timeout_without_path_constraints_stays_plain(planner):
    goal = Q_OVER_TANK.copy()
    goal[1] += 2.0 * np.pi
    result = planner.plan(Q_OVER_TANK, JointGoal(goal), time_limit=0.3, try_direct=False)
    assert result.status is PlanStatus.TIMEOUT and result.reason == "timeout"


def _deviation_max(robot, R_ref, path, step=0.002):
    """Largest deviation [rad] about the reference's x and z axes (y free) over the straight
    joint-space interpolation of ``path`` at ``step`` rad."""
    worst = 0.0
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for t in np.linspace(0.0, 1.0, n + 1):
            R = R_ref.T @ robot.frame_pose(a + t * (b - a))[:3, :3]
            # y free: the swing carrying y onto R's y, i.e. the tilt of the y axis, plus the twist
            # about y is allowed; x/z deviation = the angle between y and R y, split on x and z.
            dev = orientation_deviation(R, (False, True, False))
            worst = max(worst, float(np.max(np.abs(dev[[0, 2]]))))
    return worst


def test_fix_rotation_move_around_a_box_keeps_the_constraint(planner, scene, robot):
    T_a = robot.frame_pose(Q_OVER_TANK)
    T_b = T_a.copy()
    T_b[1, 3] += 0.4
    q_b = planner.plan(Q_OVER_TANK, PoseGoal(T_b)).goal_state
    # The box on the straight joint-space path (where the end-effector is half-way there).
    middle = robot.frame_pose(0.5 * (Q_OVER_TANK + q_b))[:3, 3]
    scene.add_box("obstacle", (0.12, 0.12, 0.12), make_transform(middle))
    assert not scene.is_state_valid(0.5 * (Q_OVER_TANK + q_b)).valid
    constraints = PathConstraints(orientation=[OrientationConstraint(T_a[:3, :3], FIX_ROTATION)])
    t0 = time.perf_counter()
    # To that IK solution of the second pose (a pose goal may find another one with a direct path).
    result = planner.plan(Q_OVER_TANK, JointGoal(q_b), constraints, time_limit=30.0)
    print(f"UR10 fix-rotation plan: {result.status} {result.method} {time.perf_counter() - t0:.2f} s, "
          f"{len(result.path)} states, reason {result.reason!r}")
    assert result.success, result.reason
    assert result.method == "projected"
    assert np.allclose(robot.frame_pose(result.path[-1]), T_b, atol=1e-3)
    assert not any(scene.is_state_valid(q).colliding_pairs for q in result.path)
    worst = _deviation_max(robot, T_a[:3, :3], result.path)
    print(f"largest deviation about x/z: {worst:.5f} rad")
    assert worst <= 0.01 + 1e-3


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    """The Panda of pybullet_data, from the robot config the setup assistant writes for it."""
    out = tmp_path_factory.mktemp("robots") / "panda.yaml"
    urdf = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    assert main(["--urdf", str(urdf), "--samples", "1500", "--output", str(out)]) == 0
    return RobotConfig.load(str(out))


def test_the_published_fix_rotation_example_on_the_panda(panda):
    # The published example's moves: from one side of a sphere to the other, orientation fixed
    # within 0.01 rad about x and z of the start's end-effector frame, free about y.
    robot = panda.robot_model()
    scene = PlanningScene(robot, panda.acm())
    planner = MotionPlanner(scene, PlannerOptions(seed=11))
    home = np.array(panda.named_pose("home"))
    first = planner.plan(home, PoseGoal(make_transform((0.4, -0.15, 0.4), tf.rpy_to_matrix([3.14, 0.0, 0.6]))),
                         time_limit=10.0)
    assert first.success, first.reason
    q_a = first.goal_state
    T_a = robot.frame_pose(q_a)
    scene.add_sphere("the_sphere", 0.05, [0.4, 0.0, 0.4])
    constraints = PathConstraints(orientation=[OrientationConstraint(T_a[:3, :3], FIX_ROTATION)])
    for xyz in ((0.4, 0.15, 0.4), (0.4, 0.0, 0.6)):
        T_b = make_transform(xyz, T_a[:3, :3])
        t0 = time.perf_counter()
        result = planner.plan(q_a, PoseGoal(T_b), constraints, time_limit=30.0)
        print(f"Panda fix-rotation plan to {xyz}: {result.status} {result.method} "
              f"{time.perf_counter() - t0:.2f} s, {len(result.path)} states, reason {result.reason!r}")
        assert result.success, result.reason
        assert np.allclose(robot.frame_pose(result.path[-1])[:3, 3], xyz, atol=1e-3)
        assert not any(scene.is_state_valid(q).colliding_pairs for q in result.path)
        worst = _deviation_max(robot, T_a[:3, :3], result.path)
        print(f"largest deviation about x/z: {worst:.5f} rad")
        assert worst <= 0.01 + 1e-3
        q_a = result.path[-1]


def test_the_executed_fix_rotation_moves_keep_the_constraint(panda):
    # The published example through the GeneralCommander on the in-process core (PyBullet):
    # every recorded joint state of the executed moves keeps the constraint (+ tracking margin).
    from arm_commander.api.constraints import OrientationConstraintSpec
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.api.states import GeneralCommanderStates
    from arm_commander.inprocess.core import InProcessCore

    core = InProcessCore(panda.source, cell=None, real_time_factor=5.0, planning_backend="local")
    try:
        gc = GeneralCommander(core, name="panda")
        gc.set_scaling(1.0, 1.0)
        # A generous planning budget: in `make test` this runs beside the ROS tests on two cores,
        # and the tight constraint's search timed out once under that load at the default.
        gc.set_planning_time(30.0)
        assert gc.wait_for_ready_to_move(60.0)
        outcome = gc.move_to_pose([0.4, -0.15, 0.4, 3.14, 0.0, 0.6], wait=True)
        assert outcome.state is GeneralCommanderStates.SUCCEEDED, outcome
        gc.reset_state()
        R_ref = core.forward_kinematics(gc.current_joint_positions_as_list())[:3, :3]
        gc.add_sphere_to_scene("the_sphere", 0.05, [0.4, 0.0, 0.4])
        gc.add_path_constraints(OrientationConstraintSpec(tolerance=FIX_ROTATION))
        for xyz in ((0.4, 0.15, 0.4), (0.4, 0.0, 0.6)):
            with core.record_joint_states() as rec:
                outcome = gc.move_to_pose([*xyz, 3.14, 0.0, 0.6], wait=True)
            assert outcome.state is GeneralCommanderStates.SUCCEEDED, outcome
            gc.reset_state()
            worst = max(float(np.max(np.abs(orientation_deviation(
                R_ref.T @ core.forward_kinematics(list(s.position))[:3, :3], (False, True, False))[[0, 2]])))
                for s in rec.samples())
            print(f"executed move to {xyz}: {len(rec.samples())} samples, largest deviation {worst:.5f} rad")
            assert worst <= 0.01 + 2e-3
    finally:
        core.shutdown()
