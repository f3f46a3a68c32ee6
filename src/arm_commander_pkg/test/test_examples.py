"""The GeneralCommander example programs (src/arm_commander_pkg/examples/arm_commander_examples)
run on the in-process core, on the UR10 and on the Panda: one core per robot, every example's
class run on it as `python -m arm_commander_examples.<name>` would (each checks its own moves
and reports 0 only when they did what they should), and a source check makes sure the examples
call every public method and use every published attribute of GeneralCommander. The ROS core:
src/arm_commander_pkg/test/examples_ros.test. (A script run as a subprocess: test_planning_worker.)
"""
from __future__ import annotations

import ast
import inspect
import time
from pathlib import Path

import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander_examples import common, simple_moves
from arm_commander_examples.run_all import EXAMPLES

EXAMPLES_DIR = Path(common.__file__).resolve().parent
VELOCITY_SCALING = 0.5    # the examples' moves at half speed, the sim at 5x real time
TIMES: dict = {}


@pytest.fixture(scope="module", params=common.ROBOTS)
def robot_commander(request):
    site = common.load_site(request.param)
    args = common.parser("test").parse_args(["--robot", request.param, "--real-time-factor", "5"])
    commander = common.make_commander(args, site)
    yield request.param, commander, site
    commander.abort_move(wait=True)
    commander.core.shutdown()


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_runs_and_checks_its_moves(robot_commander, name):
    robot, commander, site = robot_commander
    t0 = time.monotonic()
    status = common.run_with(EXAMPLES[name], commander, site, VELOCITY_SCALING)
    TIMES[(robot, name)] = time.monotonic() - t0
    print(f"{robot} {name}: {TIMES[(robot, name)]:.1f} s wall")
    assert status == 0, f"example {name} on the {robot} failed (see the log above)"


def test_an_example_fails_naming_a_missing_robot_config():
    # A robot config whose file does not exist: the example says so (the exception ends
    # `python -m` with a non-zero status), nothing runs.
    with pytest.raises(Exception, match="/nonexistent/robot.yaml"):
        simple_moves.main(["--robot", "ur10", "--robot-config", "/nonexistent/robot.yaml"])


def _called_attributes() -> set:
    names = set()
    for path in EXAMPLES_DIR.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                names.add(node.func.attr)
    return names


def _used_attributes() -> set:
    return {node.attr for path in EXAMPLES_DIR.glob("*.py") for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.Attribute)}


def test_the_examples_call_every_public_method_of_the_general_commander():
    public = {n for n, member in inspect.getmembers(GeneralCommander, inspect.isfunction) if not n.startswith("_")}
    missing = sorted(public - _called_attributes())
    assert not missing, f"no example calls GeneralCommander.{', '.join(missing)}: add it to an example"
    assert {"controller_select", "invoke_service"} <= public   # the published methods are public ones


def test_the_examples_use_the_published_attributes():
    published = {n for n, member in inspect.getmembers(GeneralCommander, lambda m: isinstance(m, property))
                 if n.isupper()}
    assert {"WORLD_REFERENCE_LINK", "END_EFFECTOR_LINK"} <= published
    missing = sorted(published - _used_attributes())
    assert not missing, f"no example uses GeneralCommander.{', '.join(missing)}"
