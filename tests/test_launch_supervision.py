"""Supervision in the launch files (issue 10, item 5): no node of launch/*.launch is required
(one node's death must not end the whole system), every node we start is respawned by default
with a respawn delay, and the respawn / respawn_driver arguments switch that off.

roslaunch's own loader reads the files (args, includes, evals), as `roslaunch` would; no master
is needed. roslaunch's process monitor reports deaths and restarts in lines that
`arm_commander.ros.session.parse_node_events` reads (the mission runner's node_events).
"""
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
ALL_NODES = {"sim_driver", "robot_state_publisher", "commander", "task_server"}

roslaunch_config = pytest.importorskip("roslaunch.config")


def _nodes(launch: str, *args: str) -> dict:
    saved = sys.argv
    sys.argv = ["roslaunch", *args]     # roslaunch's loader takes name:=value args from argv
    try:
        config = roslaunch_config.load_config_default([str(ROOT / "launch" / launch)], None, verbose=False)
    finally:
        sys.argv = saved
    return {node.name: node for node in config.nodes}


@pytest.mark.parametrize("launch, expected", [
    ("cgras.launch", ALL_NODES), ("pickplace.launch", ALL_NODES | {"perception"}),
    ("arm.launch", ALL_NODES - {"task_server"}),
    ("sim.launch", {"sim_driver", "robot_state_publisher"}), ("commander.launch", {"commander"}),
    ("task_server.launch", {"task_server"}),
    ("cell_multi.launch", {"sim_driver", "workspace_arbiter", "robot_state_publisher", "commander", "task_server"})])
def test_no_node_is_required_and_every_node_respawns_by_default(launch, expected):
    nodes = _nodes(launch)
    assert set(nodes) == expected
    for name, node in nodes.items():
        assert not node.required, f"{launch}: {name} is required: its death would end the launch"
        assert node.respawn, f"{launch}: {name} is not respawned by default"
        assert node.respawn_delay > 0, f"{launch}: {name} respawns without a delay"


def test_respawn_args_switch_it_off():
    assert not any(n.respawn for n in _nodes("cgras.launch", "respawn:=false").values())
    nodes = _nodes("cgras.launch", "respawn_driver:=false", "respawn_delay:=4.5")
    assert not nodes["sim_driver"].respawn
    assert all(nodes[n].respawn and nodes[n].respawn_delay == 4.5 for n in ALL_NODES - {"sim_driver"})


@pytest.mark.parametrize("arm, robot", [("ur10", "ur10_suction"), ("panda", "panda_suction")])
def test_pickplace_arm_selects_its_robot_files(arm, robot):
    saved = sys.argv
    sys.argv = ["roslaunch", f"arm:={arm}"]
    try:
        config = roslaunch_config.load_config_default([str(ROOT / "launch" / "pickplace.launch")], None, verbose=False)
    finally:
        sys.argv = saved
    params = {name: p.value for name, p in config.params.items()}
    assert pathlib.Path(params["/commander/robot_config"]).resolve() == ROOT / "config" / "robots" / f"{robot}.yaml"
    assert params["/robot_description"] == (ROOT / "urdf" / f"{robot}.urdf").read_text()
    joints = params["/sim_driver/joints/names"]
    assert joints[0] == ("panda_joint1" if arm == "panda" else "shoulder_pan_joint"), joints
    assert params["/sim_driver/ros_plugins"] == ["pickplace.ros.conveyor_ros:conveyor_ros",
                                                "pickplace.ros.spawn_control:spawn_control"]
    assert "pickplace.ros.task_factory:build_pickplace_task_manager" == params["/task_server/factory"]


def test_a_required_task_server_is_not_respawned():
    # roslaunch refuses respawn together with required; tests that want the launch to end with the
    # server (task_server.test) get no respawn
    node = _nodes("task_server.launch", "required:=true")["task_server"]
    assert node.required and not node.respawn


def test_roslaunch_node_reports_are_parsed():
    from arm_commander.ros.session import parse_node_events

    text = ("process[commander-3]: started with pid [4242]\n"
            "\x1b[31m[commander-3] process has died [pid 4242, exit code -9, cmd /x/commander_node __name:=commander]."
            "\nlog file: /tmp/commander-3*.log\x1b[0m\n"
            "[commander-3] restarting process\n"
            "\x1b[1m[task_server-4] process has finished cleanly\x1b[0m\n")
    assert parse_node_events(text) == [
        {"process": "commander-3", "event": "died", "pid": 4242, "exit_code": -9},
        {"process": "commander-3", "event": "restarted", "pid": None, "exit_code": None},
        {"process": "task_server-4", "event": "exited", "pid": None, "exit_code": None}]
    assert parse_node_events("[commander-3] killing on exit\nall good\n") == []
