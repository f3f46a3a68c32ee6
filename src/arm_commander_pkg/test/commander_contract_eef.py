"""Contract cases of the named end-effector commands (issue 13): switching through the driver's
I/O, sensors read back, the held object attached while held and left in the world on release,
bad input and a driver refusal switching nothing. Imported by both contract modules next to
commander_contract.py; their core's robot config has the commands of
``end_effector_commands.yaml`` (:func:`robot_config_data`), and their ``robot_controls`` fixture
has ``set_digital_input(pin, state)`` (the cell's sensor: the sim's digital input).

The I/O of a real driver shows a change a little later than its set_io answers (io_states is a
topic), so sensor reads are polled with a bounded wait; no test asserts on durations.
"""
from __future__ import annotations

import os
import time

import numpy as np
import pytest
import yaml

from commander_contract import POS_TOL, P

__all__ = ["released", "test_end_effector_commands_are_listed_with_their_states",
           "test_suction_on_attaches_and_off_leaves_the_object_where_it_is",
           "test_bad_end_effector_input_raises_naming_it_and_switches_nothing",
           "test_a_driver_refusal_is_false_with_the_reason_and_undoes_the_calls_made"]

HERE = os.path.dirname(os.path.abspath(__file__))
COMMANDS_FILE = os.path.join(HERE, "end_effector_commands.yaml")
ROBOT_CONFIG = os.path.join(HERE, os.pardir, os.pardir, os.pardir, "config", "robots", "ur10_camera.yaml")


def robot_config_data() -> dict:
    """ur10_camera.yaml's data with the suite's end_effector_commands (RobotConfig.from_dict
    with ``source=ROBOT_CONFIG`` resolves its URDF)."""
    with open(ROBOT_CONFIG, encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    with open(COMMANDS_FILE, encoding="utf-8") as fh:
        data["end_effector_commands"] = yaml.safe_load(fh)
    return data


def _wait_state(commander, command, state=None, sensors=None, timeout=20.0):
    """The command's state once it is ``state`` and its sensors include ``sensors`` (bounded)."""
    deadline = time.monotonic() + timeout
    while True:
        now = commander.get_end_effector_state(command)
        if (state is None or now.state == state) and all(now.sensors.get(k) == v for k, v in (sensors or {}).items()):
            return now
        assert time.monotonic() < deadline, f"{command} never showed state={state} sensors={sensors}: {now}"
        time.sleep(0.05)


@pytest.fixture
def released(commander, robot_controls):
    """Suction off, gripper open and the sensors off before and after each test."""
    def release():
        assert commander.set_end_effector("suction", "off"), commander.get_end_effector_result()
        assert commander.set_end_effector("gripper", "open"), commander.get_end_effector_result()
        robot_controls.set_digital_input(0, False)
        robot_controls.set_digital_input(1, False)
    release()
    yield commander
    release()


def test_end_effector_commands_are_listed_with_their_states(commander):
    assert commander.list_end_effector_commands() == {"suction": ["on", "off"], "gripper": ["close", "open", "faulty"]}


def test_suction_on_attaches_and_off_leaves_the_object_where_it_is(released, robot_controls):
    gc = released
    state = _wait_state(gc, "suction", "off", {"held": False})
    assert state.attached == ()
    ee = np.array(gc.pose_in_frame_as_xyzrpy())
    name = P + "held_box"
    gc.add_box_to_scene(name, [0.05, 0.05, 0.05], [ee[0], ee[1], ee[2] - 0.03])
    assert gc.set_end_effector("suction", "on", attach_object=name) is True, gc.get_end_effector_result()
    ok, message = gc.get_end_effector_result()
    assert ok and "digital output 0 = 1" in message and name in message
    assert gc.get_end_effector_state("suction").state == "on"
    assert gc.list_attached_object_names() == [name]
    assert gc.get_end_effector_state("suction").attached == (name,)
    robot_controls.set_digital_input(0, True)          # the vacuum sensor: held
    held = _wait_state(gc, "suction", "on", {"held": True})
    assert held.stamp > 0.0
    assert gc.get_end_effector_state("gripper").sensors == {"closed": False}
    # The attached object moves with the arm ...
    assert gc.move_displacement(dz=0.05).state.name == "SUCCEEDED"
    gc.reset_state()
    carried = np.array(gc.get_object_pose_as_xyzrpy(name))
    assert np.allclose(carried[:3], [ee[0], ee[1], ee[2] + 0.02], atol=POS_TOL)
    # ... and "off" (a detaching state) leaves it in the world where it is.
    assert gc.set_end_effector("suction", "off") is True, gc.get_end_effector_result()
    assert gc.list_attached_object_names() == [] and name in gc.list_object_names()
    assert np.allclose(gc.get_object_pose_as_xyzrpy(name), carried, atol=1e-6)
    assert _wait_state(gc, "suction", "off").attached == ()


def test_bad_end_effector_input_raises_naming_it_and_switches_nothing(released):
    gc = released
    name = P + "not_attached"
    gc.add_box_to_scene(name, [0.05, 0.05, 0.05], [0.5, -0.5, 0.9])
    cases = [(("vacuum", "on"), {}, ["vacuum", "suction", "gripper"]),
             (("suction", "maybe"), {}, ["maybe", "on", "off"]),
             (("suction", "on"), {"attach_object": P + "no_such_box"}, [P + "no_such_box", name]),
             (("gripper", "open"), {"attach_object": name}, [name, "open", "detach"]),
             ((None, "on"), {}, ["None"])]
    for args, kwargs, needles in cases:
        with pytest.raises(ValueError) as err:
            gc.set_end_effector(*args, **kwargs)
        for needle in needles:
            assert needle in str(err.value), f"{needle!r} not named in {err.value}"
    with pytest.raises(ValueError, match="vacuum"):
        gc.get_end_effector_state("vacuum")
    assert _wait_state(gc, "suction").state == "off" and _wait_state(gc, "gripper").state == "open"
    assert gc.list_attached_object_names() == []


def test_a_driver_refusal_is_false_with_the_reason_and_undoes_the_calls_made(released):
    gc = released
    assert gc.set_end_effector("gripper", "faulty") is False
    ok, message = gc.get_end_effector_result()
    assert not ok
    # (SetIO answers carry no reason; the in-process driver's says "Cannot execute function 2".)
    for needle in ("gripper faulty", "refused flag 0 = 1", "undone: digital output 1 = 0"):
        assert needle in message, f"{needle!r} not in {message}"
    # Nothing stays half switched: output 1 is back off, the gripper still shows "open".
    assert _wait_state(gc, "gripper").state == "open"
    assert gc.set_end_effector("gripper", "close") is True, gc.get_end_effector_result()
    assert _wait_state(gc, "gripper").state == "close"
