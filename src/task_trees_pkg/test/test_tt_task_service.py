"""The ROS-free half of the task server: goal parsing, factory loading, monitoring with callbacks.

The manager runs a real tree of real (non-commander) behaviours; the commander-backed server is
covered by test_tt_commander_behaviours.py and the rostest.
"""
import itertools
import threading

import pytest

from task_trees.manager.task import TaskStates
from task_trees.manager.task_manager import TaskManager
from task_trees.manager.task_service import (
    INVALID,
    REFUSED,
    FactoryError,
    GoalRejected,
    TaskService,
    build_manager,
    load_factory,
    parse_goal,
    parse_parameters,
)
from task_trees_testing import Work, wait_until

WAIT = 10.0
_names = itertools.count()


def test_parse_parameters_accepts_objects_and_empty_text():
    assert parse_parameters('{"named_pose": "home", "n": [1, null]}') == {"named_pose": "home", "n": [1, None]}
    assert parse_parameters("") == {} and parse_parameters("  ") == {}


@pytest.mark.parametrize("text,fragment", [
    ('{"named_pose": "home"', "malformed parameters_json"),
    ("{'named_pose': 'home'}", "line 1 column 2"),
    ('{"a": 1,}', "near"),
    ("[1, 2]", "must be a JSON object"),
    ('"home"', "got str"),
])
def test_parse_parameters_rejects_malformed_json_naming_the_problem(text, fragment):
    with pytest.raises(GoalRejected) as info:
        parse_parameters(text, "MoveNamedPoseTask")
    message = str(info.value)
    assert fragment in message and "MoveNamedPoseTask" in message and info.value.kind == INVALID


@pytest.mark.parametrize("text,fragment", [
    ("[" * 3000 + "]" * 3000, "nested 3000 levels deep, more than the maximum of 32 levels"),
    ('{"n": ' + "1" * 4301 + "}", "an integer of 4301 digits, more than the maximum of 100 digits"),
    ('{"s": "' + "x" * 70000 + '"}', "bytes of JSON, more than the maximum of 65536 bytes"),
    ('{"x": NaN}', "NaN is not a JSON number"),
])
def test_parse_parameters_bounds_depth_size_and_digits_naming_the_bound(text, fragment):
    # Python itself raises RecursionError / ValueError (int-string limit) on these.
    with pytest.raises(GoalRejected) as info:
        parse_parameters(text, "MoveNamedPoseTask")
    assert fragment in str(info.value) and info.value.kind == INVALID and len(str(info.value)) < 600


def test_parse_goal_bounds_the_task_name_and_cuts_its_echo():
    with pytest.raises(GoalRejected, match="task name of 300 characters, more than the maximum of 256"):
        parse_goal("T" * 300, "{}", ["A"])
    with pytest.raises(GoalRejected) as info:
        parse_goal("U" * 256, "{}", ["A"])
    assert "unknown task" in str(info.value) and len(str(info.value)) < 400


def test_parse_goal_rejects_unknown_and_empty_names_listing_the_known_ones():
    with pytest.raises(GoalRejected, match=r"unknown task 'Fly' \(known tasks: A, B\)"):
        parse_goal("Fly", "{}", ["B", "A"])
    with pytest.raises(GoalRejected, match="empty task name"):
        parse_goal("", "{}", ["A"])
    task = parse_goal("A", '{"x": 1}', ["A"])
    assert task.name == "A" and task.parameters == {"x": 1} and task.get_state() is TaskStates.STANDBY


def test_load_factory_errors_name_the_spec():
    assert load_factory("task_trees.demo.tasks:build_demo_manager").__name__ == "build_demo_manager"
    for spec, fragment in [("no_colon", "expected 'package.module:function'"),
                           ("task_trees.nope:f", "cannot import 'task_trees.nope'"),
                           ("task_trees.demo.tasks:nope", "has no callable 'nope'"),
                           (":f", "expected")]:
        with pytest.raises(FactoryError, match=fragment):
            load_factory(spec)


def make_manager_factory(arm_commander, *, name, ticks=2):
    manager = TaskManager(name, tick_rate_hz=50.0, arm_commander=arm_commander)
    manager.register_task("Short", Work("short_work", ticks=ticks))
    manager.register_task("Endless", Work("endless_work", ticks=None))
    manager.register_task("Checked", Work("checked_work", ticks=0),
                          validator=lambda p: None if p.get("n") == 1 else f"n must be 1, got {p.get('n')!r}")
    return manager


def test_build_manager_checks_the_factory_result():
    with pytest.raises(FactoryError, match="returned str, expected a TaskManager"):
        build_manager("json:dumps", None)
    with pytest.raises(FactoryError, match="called with arm_commander and"):
        build_manager("test_tt_task_service:make_manager_factory", None, {"wrong": 1})
    manager = build_manager("test_tt_task_service:make_manager_factory", None, {"name": f"svc{next(_names)}"})
    assert isinstance(manager, TaskManager)


@pytest.fixture
def service():
    made = []

    def make(**kwargs):
        manager = make_manager_factory(None, name=f"svc{next(_names)}")
        manager.start()
        updates, done = [], []
        finished = threading.Event()

        def on_done(task, status):
            done.append(status)
            finished.set()

        svc = TaskService(manager, on_update=lambda t, s: updates.append(s), on_done=on_done, **kwargs)
        svc.start()
        made.append((svc, manager))
        return svc, updates, done, finished

    yield make
    for svc, manager in made:
        assert svc.shutdown(WAIT)
        assert manager.shutdown(WAIT)


def test_service_reports_progress_and_one_completion(service):
    svc, updates, done, finished = service(monitor_rate_hz=200.0)
    assert svc.known_tasks() == ["Checked", "Endless", "Short"]
    task = svc.submit("Short", "{}")
    assert finished.wait(WAIT)
    assert [s.state for s in done] == ["SUCCEEDED"] and done[0].task_id == task.id and done[0].result == "done"
    states = [s.state for s in updates]
    assert states[-1] == "SUCCEEDED" and ("SUBMITTED" in states or "WORKING" in states)
    assert svc.active_task is None
    second = svc.submit("Short", "")   # the slot is free again
    assert second.wait_for_completion(WAIT)


def test_service_refuses_a_second_goal_while_one_is_active_and_keeps_the_first(service):
    svc, _updates, done, finished = service()
    first = svc.submit("Endless", "{}")
    assert wait_until(lambda: first.get_state() is TaskStates.WORKING)
    with pytest.raises(GoalRejected) as info:
        svc.submit("Short", "{}")
    assert info.value.kind == REFUSED and first.id in str(info.value)
    with pytest.raises(GoalRejected) as bad:   # a bad goal is INVALID even while busy
        svc.submit("Short", "{oops")
    assert bad.value.kind == INVALID
    assert first.get_state() is TaskStates.WORKING
    svc.cancel(first)
    assert finished.wait(WAIT)
    assert done[0].state == "CANCELLED" and first.get_state() is TaskStates.CANCELLED


def test_service_reports_invalid_parameters_from_the_validator(service):
    svc, _updates, done, finished = service()
    svc.submit("Checked", '{"n": 2}')
    assert finished.wait(WAIT)
    assert done[0].state == "INVALID" and "n must be 1, got 2" in done[0].result


def test_a_raising_callback_does_not_stop_the_monitor(service):
    svc, _updates, done, finished = service()
    calls = []

    def bad_update(task, status):
        calls.append(status.state)
        raise RuntimeError("callback fault")

    svc.on_update = bad_update
    svc.submit("Short", "{}")
    assert wait_until(lambda: len(svc.callback_errors) >= 1)
    assert finished.wait(WAIT) and done[0].state == "SUCCEEDED"
    assert "callback fault" in svc.callback_errors[0]
