"""Published task_trees construction lines and hooks on our behaviours, over the REAL in-process
GeneralCommander core (UR10, planning library + PyBullet sim in this process, one core per module).

Scenes here are our own task scene data in the published format (scenes/root/sub-scenes).
"""
from __future__ import annotations

import itertools
import logging
import time

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from arm_commander.api.constraints import OrientationConstraintSpec
from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from task_trees.behaviours.base import ConditionalBehaviour, ConditionalCommanderBehaviour
from task_trees.behaviours.move import (
    DoMoveDisplaceXYZ,
    DoMoveMultiXYZ,
    DoMoveNamedPose,
    DoMoveXYZ,
    DoMoveXYZRPY,
    DoRotate,
    SceneConditionalCommanderBehaviour,
)
from task_trees.behaviours.utility import Print, PrintPose, SimAttachObject, SimDetachObject
from task_trees.scene.published_format import Scene
from task_trees_testing import UR10_START, ur10_core

WAIT = 60.0
POS_TOL = 5e-3
START = UR10_START
STOW = [0.3, -1.4, 1.4, -1.6, -1.5, 0.0]
S = GeneralCommanderStates
_names = itertools.count()


core = pytest.fixture(scope="module", name="core")(ur10_core)


@pytest.fixture
def gc(core):
    commander = GeneralCommander(core, name=f"published{next(_names)}", command_timeout=120.0)
    assert commander.wait_for_ready_to_move(WAIT)
    assert commander.move_to_joint_pose(START, wait=True).state is S.SUCCEEDED
    commander.reset_state()
    yield commander
    commander.abort_move(wait=True, timeout=10.0)
    commander.clear_path_constraints()


@pytest.fixture
def scene(gc):
    """A published-format scene around the arm's start position."""
    x, y, z = gc.pose_in_frame_as_xyzrpy()[:3]
    return Scene(data={"scenes": {
        "root": {"named_poses": {"stow": STOW},
                 "positions": {"low": [None, None, z - 0.10], "back": [x - 0.05, y, z]},
                 "rotations": {"start": gc.pose_in_frame_as_xyzrpy()[3:]},
                 "lift": [None, None, 0.05]},
        "bench": {"rotation": "rotations.start", "positions": {"high": [None, None, z + 0.05]}},
    }})


def run(behaviour: py_trees.behaviour.Behaviour, timeout: float = WAIT) -> Status:
    deadline = time.monotonic() + timeout
    behaviour.tick_once()
    while behaviour.status == Status.RUNNING:
        assert time.monotonic() < deadline, f"{behaviour.name} still RUNNING after {timeout} s"
        time.sleep(0.01)
        behaviour.tick_once()
    return behaviour.status


def xyz(gc) -> np.ndarray:
    return np.array(gc.pose_in_frame_as_xyzrpy()[:3])


def test_a_published_positional_line_with_a_merged_target_scene_z_and_function_xy(gc, scene):
    x0, y0, z0 = xyz(gc)
    calls = []

    def shifted_xy():
        calls.append(1)
        return [x0 + 0.05, y0 - 0.03, None]

    # DoMoveXYZ(name, condition_fn, condition_policy, arm_commander, scene, target_xyz, ...)
    behaviour = DoMoveXYZ("down", True, None, gc, scene, ["positions.low", shifted_xy])
    assert behaviour.cartesian is True and behaviour.the_scene is scene   # the published default
    assert run(behaviour) == Status.SUCCESS, behaviour.failure_message
    assert np.max(np.abs(xyz(gc) - [x0 + 0.05, y0 - 0.03, z0 - 0.10])) < POS_TOL
    assert calls == [1]                                       # resolved at tick time, once per run


def test_published_keywords_policy_and_internal_references(gc, scene):
    x0, y0, z0 = xyz(gc)
    skipped = DoMoveXYZRPY("never", False, condition_policy=ConditionalBehaviour.Policies.FAILURE_IF_FALSE_POLICY,
                           arm_commander=gc, scene=scene, target_xyz="positions.back", target_rpy=[None] * 3)
    assert run(skipped) == Status.FAILURE and np.max(np.abs(xyz(gc) - [x0, y0, z0])) < POS_TOL
    moved = DoMoveXYZRPY("back", True, arm_commander=gc, scene=scene, target_xyz=["bench.positions.high",
                         "positions.back"], target_rpy="bench.rotation", reference_frame=None)
    assert run(moved) == Status.SUCCESS, moved.failure_message
    assert np.max(np.abs(xyz(gc) - [x0 - 0.05, y0, z0 + 0.05])) < POS_TOL
    rotate = DoRotate("keep", True, None, gc, scene, "bench.rotation")
    assert run(rotate) == Status.SUCCESS, rotate.failure_message


def test_named_pose_by_its_published_key_and_displacement_by_dxyz(gc, scene):
    to_stow = DoMoveNamedPose("stow", True, None, gc, scene, "named_poses.stow")
    assert run(to_stow) == Status.SUCCESS, to_stow.failure_message
    assert np.max(np.abs(np.array(gc.current_joint_positions_as_list()) - STOW)) < 1e-2
    before = xyz(gc)
    up = DoMoveDisplaceXYZ("up", True, arm_commander=gc, scene=scene, dxyz="lift")
    assert run(up) == Status.SUCCESS, up.failure_message
    assert np.max(np.abs(xyz(gc) - (before + [0.0, 0.0, 0.05]))) < POS_TOL
    multi = DoMoveMultiXYZ("multi", True, None, gc, scene, [["positions.low", lambda: [before[0], before[1], None]]])
    assert run(multi) == Status.SUCCESS, multi.failure_message
    assert np.max(np.abs(xyz(gc) - [before[0], before[1], scene.position("low")[2]])) < POS_TOL


def test_constraint_fn_applies_to_its_move_and_is_cleared_after(gc, scene):
    made = []

    def keep_level():
        made.append(OrientationConstraintSpec(tolerance=(0.3, 0.3, 3.0)))
        return made[-1]

    behaviour = DoMoveXYZ("level", True, None, gc, scene, "positions.low", None, False, keep_level)
    assert behaviour.cartesian is False
    behaviour.tick_once()
    assert behaviour.status == Status.RUNNING and gc.get_path_constraints() == made
    assert run(behaviour) == Status.SUCCESS, behaviour.failure_message
    assert gc.get_path_constraints() == [] and len(made) == 1


def test_a_published_style_subclass_of_the_scene_base(gc, scene):
    class DoMoveUp(SceneConditionalCommanderBehaviour):
        def __init__(self, name, condition_fn=True, condition_policy=None, arm_commander=None, scene=None,
                     height=None):
            super().__init__(name=name, condition_fn=condition_fn, condition_policy=condition_policy,
                             arm_commander=arm_commander, scene=scene)
            self.height = height

        def update_when_ready(self):
            target = self.compute_physical_target(self.height, self.the_scene.query_config,
                                                  default_target=self.arm_commander.pose_in_frame_as_xyzrpy()[:3])
            self.arm_commander.move_to_position(*target, cartesian=True,
                                                reference_frame=self._bind_reference_frame(self.reference_frame),
                                                wait=False)
            return Status.RUNNING

    x0, y0, _ = xyz(gc)
    behaviour = DoMoveUp("up", True, None, gc, scene, height="bench.positions.high")
    assert run(behaviour) == Status.SUCCESS, behaviour.failure_message
    assert np.max(np.abs(xyz(gc) - [x0, y0, scene.position("bench.positions.high")[2]])) < POS_TOL


def test_attach_and_detach_objects(gc):
    x, y, z = xyz(gc)
    gc.add_box_to_scene("parcel", [0.04, 0.04, 0.04], [x, y, z - 0.05])
    posted = []
    attach = SimAttachObject("grab", True, None, gc, "parcel", lambda: posted.append("attached"))
    assert run(attach) == Status.SUCCESS and gc.list_attached_object_names() == ["parcel"]
    detach = SimDetachObject("drop", True, arm_commander=gc, object_name="parcel", to_remove=True,
                             post_fn=lambda: posted.append("detached"))
    assert run(detach) == Status.SUCCESS and "parcel" not in gc.list_object_names()
    assert posted == ["attached", "detached"]
    missing = SimAttachObject("grab", True, arm_commander=gc, object_name="no_such_thing")
    assert run(missing) == Status.FAILURE and "no_such_thing" in missing.failure_message


def test_print_and_print_pose_are_transparent_and_log(gc, caplog):
    caplog.set_level(logging.INFO, logger="task_trees")
    in_sequence = Print(lambda: "hello from a function")
    py_trees.composites.Sequence("seq", memory=True, children=[in_sequence])
    in_selector = Print("plain text", name="p2")
    selector = py_trees.composites.Selector("sel", memory=True, children=[in_selector])
    assert run(in_sequence) == Status.SUCCESS
    selector.tick_once()
    assert in_selector.status == Status.FAILURE
    assert run(PrintPose(gc)) == Status.SUCCESS
    text = caplog.text
    assert "hello from a function" in text and "plain text" in text and "joints:" in text


# -- construction only (no commander needed beyond the object) -----------------------------------
def test_keyword_conflicts_and_extra_positionals_are_errors(gc):
    with pytest.raises(TypeError, match="'target_xyz' .*and 'position'"):
        DoMoveXYZ("x", arm_commander=gc, target_xyz=[0, 0, 1], position=[0, 0, 1])
    with pytest.raises(TypeError, match="multiple values for 'arm_commander'"):
        DoMoveXYZ("x", True, None, gc, arm_commander=gc, target_xyz=[0, 0, 1])
    with pytest.raises(TypeError, match="at most 9 positional"):
        DoMoveXYZ("x", True, None, gc, None, [0, 0, 1], None, True, None, "extra")
    with pytest.raises(ValueError, match=r"position\[1\]"):
        DoMoveXYZ("x", arm_commander=gc, target_xyz=["positions.low", [1, 2]])


def test_update_if_true_is_honoured_and_misuse_is_loud():
    class Published(ConditionalBehaviour):
        def update_if_true(self):
            return Status.FAILURE

    class Skipped(Published):
        pass

    assert run(Published("p", True)) == Status.FAILURE
    assert run(Skipped("s", False)) == Status.SUCCESS          # condition false: the update_if_true is not run
    with pytest.raises(TypeError, match="update_when_ready"):
        class Commander(ConditionalCommanderBehaviour):        # noqa: F841 - the class statement is the test
            def update_if_true(self):
                return Status.SUCCESS
    with pytest.raises(TypeError, match="define one"):
        class Both(ConditionalBehaviour):                      # noqa: F841
            def update_if_true(self):
                return Status.SUCCESS

            def update_when_satisfied(self):
                return Status.SUCCESS
