"""Moving custom frames of the frame tree (velocity + stamp, extrapolated to the clock) and the
tracking target checks that need no simulation (speed, reach, staleness)."""
import math
import pathlib

import numpy as np
import pytest

from arm_commander.api.tracking import TrackRequest
from arm_commander.geometry import transforms as tf
from arm_commander.moves.frame_motion import extrapolate
from arm_commander.moves.frames import FrameTree
from arm_commander.moves.move_group import MoveGroup
from arm_commander.moves.track import TrackTarget
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.setup_assistant import RobotConfig

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = ROOT / "config" / "robots" / "ur10_camera.yaml"
Q = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


@pytest.fixture(scope="module")
def group():
    g = MoveGroup.from_robot_config(RobotConfig.load(str(CONFIG)), None, backend="local")
    yield g
    g.close()


class _Clock:
    def __init__(self, t=10.0):
        self.t = t

    def __call__(self):
        return self.t


def test_extrapolate_moves_and_turns_in_the_parent_axes():
    T = tf.xyzrpy_to_matrix([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    out = extrapolate(T, np.array([0.1, 0.0, 0.0, 0.0, 0.0, math.pi / 2]), 1.0)
    assert np.allclose(out[:3, 3], [1.1, 0.0, 0.0])            # the origin moves with v ...
    assert np.allclose(tf.matrix_to_rpy(out[:3, :3]), [0, 0, math.pi / 2])   # ... the axes turn with w
    assert np.allclose(extrapolate(T, np.zeros(6), 5.0), T)


def test_a_moving_custom_frame_follows_the_clock_and_its_updates(group):
    clock = _Clock()
    tree = FrameTree(group.robot, group.scene)
    tree.clock = clock
    tree.add_custom("belt", tf.xyzrpy_to_matrix([0.5, 0, 1, 0, 0, 0]))
    tree.add_custom("obj", tf.xyzrpy_to_matrix([0.1, 0, 0, 0, 0, 0]), "belt", velocity=[0.2, 0, 0, 0, 0, 0], stamp=9.0)
    assert np.allclose(tree.pose("obj", Q)[:3, 3], [0.8, 0, 1])      # 0.5 + 0.1 + 0.2 x (10 - 9)
    assert np.allclose(tree.pose("obj", Q, at=11.0)[:3, 3], [1.0, 0, 1])
    assert tree.moving_ancestor("obj") == "obj" and tree.moving_ancestor("belt") is None
    tree.add_custom("grip", np.eye(4), "obj")
    assert tree.moving_ancestor("grip") == "obj"
    # A new velocity alone: it carries on from where it is now, stamped now.
    tree.update_custom("obj", velocity=[0.0] * 6)
    clock.t = 20.0
    assert np.allclose(tree.pose("obj", Q)[:3, 3], [0.8, 0, 1]) and tree.motion("obj").stamp == 10.0
    with pytest.raises(InvalidInputError, match="velocity"):
        tree.update_custom("obj", velocity=[1, 2, 3])
    with pytest.raises(InvalidInputError, match="stamp"):
        tree.update_custom("obj", np.eye(4), stamp=float("nan"))
    saved = tree.saved("obj")
    tree.update_custom("obj", np.eye(4), velocity=[1, 0, 0, 0, 0, 0])
    tree.restore("obj", saved)
    assert np.allclose(tree.pose("obj", Q)[:3, 3], [0.8, 0, 1])
    tree.remove_custom("grip")
    tree.remove_custom("obj")
    assert tree.moving_ancestor("belt") is None


def test_track_target_checks(group):
    clock = _Clock()
    group.frames.clock = clock
    group.add_custom_frame("t_obj", tf.xyzrpy_to_matrix([0.6, 0.164, 1.0, 0, 0, 0]), None, Q,
                           velocity=[0.1, 0, 0, 0, 0, 0], stamp=10.0)
    try:
        request = TrackRequest.of([0, 0, 0.1, math.pi, 0, -math.pi / 2], "t_obj", stale_after=0.5)
        target = TrackTarget(group, request, "ee_tip")
        assert target.check_frame() is None and target.lost(10.2) is None
        stale = target.lost(10.7)
        assert stale is not None and "stale for 0.70 s" in stale[2]
        T, twist = target.twist(request.pose, Q, 10.0)
        assert np.allclose(twist, [0.1, 0, 0, 0, 0, 0], atol=1e-9)
        assert target.too_fast(twist, Q) is None and target.unreachable(T, Q, 0.0) is None
        fast = target.too_fast(np.array([0.6, 0, 0, 0, 0, 0]), Q)
        assert fast is not None and "faster than the arm can track" in fast[2]
        far = target.unreachable(tf.xyzrpy_to_matrix([1.6, 0.164, 1.1, math.pi, 0, 0]), Q, 0.5)
        assert far is not None and "reachable workspace" in far[2] and "0.5 s ahead" in far[2]
        group.remove_custom_frame("t_obj")
        gone = target.lost(10.0)
        assert gone is not None and "disappeared" in gone[2]
        arm = TrackTarget(group, TrackRequest.of(np.eye(4), "ee_tip"), "ee_tip").check_frame()
        assert arm is not None and "moves with the arm" in arm[2]
    finally:
        if "t_obj" in group.custom_frame_names():
            group.remove_custom_frame("t_obj")
        group.frames.clock = None
