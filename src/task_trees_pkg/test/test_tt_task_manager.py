"""Task manager lifecycle with a real tree of real (non-commander) behaviours, ticking in its thread."""
import itertools
import threading

import py_trees
import pytest
from py_trees.common import Status

from task_trees.behaviours.flow import ConditionCheck
from task_trees.manager import blackboard_keys as keys
from task_trees.manager.task import Task, TaskStates
from task_trees.manager.task_manager import TaskManager, TaskRefused
from task_trees_testing import Boom, Work, wait_until

WAIT = 10.0
_names = itertools.count()


class MoveNamedPoseTask(Task):
    def __init__(self, named_pose="home"):
        super().__init__(parameters={"named_pose": named_pose})


@pytest.fixture
def make_manager():
    managers = []

    def make(name=None, **kwargs):
        kwargs.setdefault("tick_rate_hz", 50.0)
        manager = TaskManager(name or f"arm{next(_names)}", **kwargs)
        managers.append(manager)
        return manager

    yield make
    for manager in managers:
        assert manager.shutdown(timeout=WAIT), f"{manager.name}: tick thread did not stop"


def states_of(task):
    seen = []
    task.add_listener(lambda t: seen.append(t.get_state()))
    return seen


def test_submit_working_succeeded(make_manager):
    manager = make_manager()
    work = Work("do_it", ticks=3)
    manager.register_task("MoveNamedPoseTask", work)
    manager.start()
    task = MoveNamedPoseTask()
    seen = states_of(task)
    assert manager.submit_task(task) is task
    assert task.wait_for_completion(WAIT)
    assert task.get_state() is TaskStates.SUCCEEDED
    assert seen == [TaskStates.SUBMITTED, TaskStates.WORKING, TaskStates.SUCCEEDED]
    assert task.submit_time is not None and work.activations == 1


def test_subtree_builder_is_called_and_reads_task_parameters(make_manager):
    manager = make_manager()
    targets = []

    def build():
        return Work("use_parameter", lambda: targets.append(manager.current_task.parameters["named_pose"]) is None,
                    ticks=0)

    manager.register_task("MoveNamedPoseTask", build)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask("stow"))
    assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED
    assert targets == ["stow"]


def test_cancel_submitted_task_completes_at_once(make_manager):
    manager = make_manager()
    init_done = threading.Event()
    task_work = Work("task_work", ticks=0)
    manager.set_init_branch(Work("init_move", ticks=None, release=init_done))   # keeps tasks SUBMITTED
    manager.register_task("MoveNamedPoseTask", task_work)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert manager.wait_for_ticks(3, WAIT)
    assert task.get_state() is TaskStates.SUBMITTED
    assert task.cancel() is TaskStates.CANCELLED
    assert task.wait_for_completion(0.0)
    init_done.set()
    second = manager.submit_task(MoveNamedPoseTask())
    assert second.wait_for_completion(WAIT) and second.get_state() is TaskStates.SUCCEEDED
    assert task.get_state() is TaskStates.CANCELLED and task_work.activations == 1


def test_cancel_working_task_stops_its_branch_then_cancels(make_manager):
    manager = make_manager()
    work = Work("endless", ticks=None)
    manager.register_task("MoveNamedPoseTask", work)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: task.get_state() is TaskStates.WORKING and work.activations == 1)
    terminated_before_cancelled = []
    task.add_listener(lambda t: terminated_before_cancelled.append(Status.INVALID in work.terminations))
    assert task.cancel(wait=True, timeout=WAIT) is TaskStates.CANCELLED
    assert terminated_before_cancelled == [True]
    assert "branch was stopped" in task.result
    next_task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: next_task.get_state() is TaskStates.WORKING)
    next_task.cancel(wait=True, timeout=WAIT)


def test_submit_while_working_is_refused(make_manager):
    manager = make_manager()
    manager.register_task("MoveNamedPoseTask", Work("endless", ticks=None))
    manager.start()
    first = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: first.get_state() is TaskStates.WORKING)
    second = MoveNamedPoseTask()
    with pytest.raises(TaskRefused, match=f"task {first.id} is WORKING"):
        manager.submit_task(second)
    assert second.get_state() is TaskStates.STANDBY
    with pytest.raises(TaskRefused, match=f"task {first.id} is WORKING"):
        manager.submit_task(first)
    first.cancel(wait=True, timeout=WAIT)


def test_submit_before_start_and_after_shutdown_is_refused(make_manager):
    manager = make_manager()
    with pytest.raises(TaskRefused, match="call start"):
        manager.submit_task(Task("X"))
    manager.start()
    manager.shutdown(timeout=WAIT)
    with pytest.raises(TaskRefused, match="shut down"):
        manager.submit_task(Task("X"))


def test_unknown_task_is_invalid(make_manager):
    manager = make_manager()
    manager.register_task("MoveNamedPoseTask", Work("w", ticks=0))
    manager.register_task("CalibrateTask", Work("c", ticks=0))
    manager.start()
    task = manager.submit_task(Task("DanceTask"))
    assert task.wait_for_completion(WAIT)
    assert task.get_state() is TaskStates.INVALID
    assert task.result == "unknown task 'DanceTask' (known: CalibrateTask, MoveNamedPoseTask)"


def test_invalid_parameters_are_invalid_before_anything_runs(make_manager):
    manager = make_manager()
    work = Work("move", ticks=0)

    def validate(parameters):
        if parameters.get("named_pose") not in ("home", "stow"):
            return f"named_pose {parameters.get('named_pose')!r} is not one of home, stow"
        return None

    manager.register_task("MoveNamedPoseTask", work, validate)
    manager.start()
    bad = manager.submit_task(MoveNamedPoseTask("moon"))
    assert bad.wait_for_completion(WAIT)
    assert bad.get_state() is TaskStates.INVALID
    assert bad.result == "invalid parameters for MoveNamedPoseTask: named_pose 'moon' is not one of home, stow"
    assert work.activations == 0
    good = manager.submit_task(MoveNamedPoseTask("stow"))
    assert good.wait_for_completion(WAIT) and good.get_state() is TaskStates.SUCCEEDED


def test_validator_that_raises_makes_the_task_invalid(make_manager):
    manager = make_manager()

    def validate(parameters):
        raise KeyError("named_pose")

    manager.register_task("MoveNamedPoseTask", Work("move", ticks=0), validate)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.INVALID
    assert "KeyError" in task.result


def test_exception_in_a_condition_fails_the_task_and_the_tree_keeps_ticking(make_manager):
    manager = make_manager()
    trouble = {"on": True}

    def sensor_ok():
        if trouble["on"]:
            raise RuntimeError("range finder unplugged")
        return True

    manager.register_task("MoveNamedPoseTask", lambda: py_trees.composites.Sequence(
        "seq", memory=True, children=[Work("first", ticks=0), Work("check_and_move", sensor_ok, ticks=0)]))
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT)
    assert task.get_state() is TaskStates.FAILED
    assert task.result == "check_and_move: exception in condition: RuntimeError: range finder unplugged"
    trouble["on"] = False
    again = manager.submit_task(MoveNamedPoseTask())
    assert again.wait_for_completion(WAIT) and again.get_state() is TaskStates.SUCCEEDED


def test_exception_in_a_plain_behaviour_fails_the_task_and_the_tree_keeps_ticking(make_manager):
    manager = make_manager()
    manager.register_task("Explode", Boom("boom"))
    manager.register_task("MoveNamedPoseTask", Work("fine", ticks=0))
    manager.start()
    task = manager.submit_task(Task("Explode"))
    assert task.wait_for_completion(WAIT)
    assert task.get_state() is TaskStates.FAILED
    assert task.result == "exception while ticking: RuntimeError: boom in a plain behaviour"
    assert manager.tick_errors and "boom in a plain behaviour" in manager.tick_errors[-1]
    again = manager.submit_task(MoveNamedPoseTask())
    assert again.wait_for_completion(WAIT) and again.get_state() is TaskStates.SUCCEEDED


def test_failed_behaviour_message_becomes_the_result(make_manager):
    manager = make_manager()
    manager.register_task("MoveNamedPoseTask", ConditionCheck("tank_calibrated", lambda: False))
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.FAILED
    assert task.result.startswith("behaviour 'tank_calibrated' failed")


def test_guard_trip_aborts_the_task_and_latches_until_reset(make_manager):
    estop = {"pressed": False}
    manager = make_manager(estop=lambda: estop["pressed"])
    work = Work("long_move", ticks=None)
    manager.register_task("MoveNamedPoseTask", work)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: task.get_state() is TaskStates.WORKING)
    estop["pressed"] = True
    assert task.wait_for_completion(WAIT)
    assert task.get_state() is TaskStates.GUARD_ABORTED
    assert Status.INVALID in work.terminations
    estop["pressed"] = False
    assert manager.wait_for_ticks(3, WAIT)
    assert manager.guard_tripped                      # latched although the source cleared
    with pytest.raises(TaskRefused, match="global guard tripped"):
        manager.submit_task(MoveNamedPoseTask())
    assert manager.reset_guard()
    assert not manager.guard_tripped
    again = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: again.get_state() is TaskStates.WORKING)
    again.cancel(wait=True, timeout=WAIT)


def test_reset_guard_refused_while_the_source_still_asserts(make_manager):
    manager = make_manager()
    manager.register_task("MoveNamedPoseTask", Work("w", ticks=None))
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: task.get_state() is TaskStates.WORKING)
    manager.set_estop_flag(True)                      # as an e-stop listener node would
    assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.GUARD_ABORTED
    assert "blackboard flag" in task.result
    assert not manager.reset_guard()
    manager.set_estop_flag(False)
    assert manager.reset_guard()


def test_priority_branch_preempts_the_task_trunk(make_manager):
    manager = make_manager()
    low_battery = threading.Event()
    dock_release = threading.Event()
    task_work = Work("task_move", ticks=None)
    dock = Work("dock", ticks=None, release=dock_release)
    manager.add_priority_branch("recharge", py_trees.composites.Sequence("recharge", memory=True, children=[
        ConditionCheck("battery_low", low_battery.is_set), dock]))
    manager.register_task("MoveNamedPoseTask", task_work)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: task.get_state() is TaskStates.WORKING)
    low_battery.set()
    assert task.wait_for_completion(WAIT)
    assert task.get_state() is TaskStates.ABORTED
    assert task.result == "preempted by branch 'recharge'"
    assert Status.INVALID in task_work.terminations
    assert wait_until(lambda: dock.activations == 1)
    low_battery.clear()
    dock_release.set()
    again = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: again.get_state() is TaskStates.WORKING)
    again.cancel(wait=True, timeout=WAIT)


def test_idle_timeout_hook_fires_once_per_idle_period(make_manager):
    manager = make_manager()
    hook = Work("go_to_stow", ticks=0)
    manager.set_idle_timeout(0.2, hook)
    manager.register_task("MoveNamedPoseTask", Work("w", ticks=0))
    manager.start()
    assert wait_until(lambda: hook.activations == 1)
    assert manager.wait_for_ticks(20, WAIT)
    assert hook.activations == 1
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT)
    assert wait_until(lambda: hook.activations == 2)


def test_a_task_preempts_a_running_idle_hook(make_manager):
    manager = make_manager()
    hook = Work("slow_stow", ticks=None)
    manager.set_idle_timeout(0.05, hook)
    manager.register_task("MoveNamedPoseTask", Work("w", ticks=0))
    manager.start()
    assert wait_until(lambda: hook.activations == 1)
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED
    assert Status.INVALID in hook.terminations


def test_two_managers_in_one_process_are_independent(make_manager):
    arm_a, arm_b = make_manager("arm_left"), make_manager("arm_right")
    work_a, work_b = Work("a_move", ticks=None), Work("b_move", ticks=None)
    arm_a.register_task("MoveNamedPoseTask", work_a)
    arm_b.register_task("MoveNamedPoseTask", work_b)
    arm_a.start()
    arm_b.start()
    task_a = arm_a.submit_task(MoveNamedPoseTask("home"))
    assert wait_until(lambda: task_a.get_state() is TaskStates.WORKING)
    assert arm_b.current_task is None
    assert work_b.activations == 0
    task_b = arm_b.submit_task(MoveNamedPoseTask("stow"))   # not refused by arm_a's working task
    assert wait_until(lambda: task_b.get_state() is TaskStates.WORKING)
    bb = py_trees.blackboard.Blackboard
    assert bb.get(keys.absolute("/arm_left", keys.TASK)) is task_a
    assert bb.get(keys.absolute("/arm_right", keys.TASK)) is task_b
    assert task_a.cancel(wait=True, timeout=WAIT) is TaskStates.CANCELLED
    assert arm_b.wait_for_ticks(3, WAIT)
    assert task_b.get_state() is TaskStates.WORKING and Status.INVALID not in work_b.terminations
    assert task_b.cancel(wait=True, timeout=WAIT) is TaskStates.CANCELLED


def test_duplicate_manager_name_is_refused(make_manager):
    first = make_manager("arm_dup")
    first.start()
    second = make_manager("arm_dup")
    with pytest.raises(RuntimeError, match="another task manager named 'arm_dup'"):
        second.start()


def test_bad_manager_name_is_rejected():
    with pytest.raises(ValueError, match="'arm 1' must be an identifier"):
        TaskManager("arm 1")


def test_shutdown_aborts_the_active_task_and_stops_its_branch(make_manager):
    manager = make_manager()
    work = Work("endless", ticks=None)
    manager.register_task("MoveNamedPoseTask", work)
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: task.get_state() is TaskStates.WORKING)
    assert manager.shutdown(timeout=WAIT)
    assert task.get_state() is TaskStates.ABORTED
    assert Status.INVALID in work.terminations
    assert not py_trees.blackboard.Blackboard.exists(keys.absolute(manager.namespace, keys.TASK))


def test_register_after_start_is_an_error(make_manager):
    manager = make_manager()
    manager.start()
    with pytest.raises(RuntimeError, match="must come before start"):
        manager.register_task("Late", Work("late"))


def test_init_branch_runs_once_before_any_task(make_manager):
    manager = make_manager()
    log = []
    init = Work("move_to_initial_pose", ticks=2, log=log)
    manager.set_init_branch(init)
    manager.register_task("MoveNamedPoseTask", Work("task_move", ticks=0, log=log))
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT) and task.get_state() is TaskStates.SUCCEEDED
    assert manager.wait_for_ticks(10, WAIT)
    assert log == ["move_to_initial_pose", "task_move"]
    assert manager.skeleton.init_branch.outcome == Status.SUCCESS


def test_feedback_names_the_running_behaviour(make_manager):
    manager = make_manager()
    manager.register_task("MoveNamedPoseTask", py_trees.composites.Sequence("seq", memory=True, children=[
        Work("first_step", ticks=0), Work("second_step", ticks=None)]))
    manager.start()
    task = manager.submit_task(MoveNamedPoseTask())
    assert wait_until(lambda: task.running_behaviour == "second_step")
    task.cancel(wait=True, timeout=WAIT)
    assert task.get_state() is TaskStates.CANCELLED


def test_a_submitted_task_is_picked_up_at_once_not_at_the_next_period(make_manager):
    """A manager ticking every 1000 s: the task still runs, because submitting wakes the tick thread."""
    manager = make_manager(tick_rate_hz=0.001)
    manager.register_task("MoveNamedPoseTask", Work("at_once", ticks=0))
    manager.start()
    assert wait_until(lambda: manager.tick_count >= 1, WAIT)   # the first tick runs at start
    task = manager.submit_task(MoveNamedPoseTask())
    assert task.wait_for_completion(WAIT), f"the task was not picked up within {WAIT} s: {task.get_state()}"
    assert task.get_state() is TaskStates.SUCCEEDED


def test_wake_ticks_at_once_from_any_thread(make_manager):
    manager = make_manager(tick_rate_hz=0.001)
    manager.start()
    assert wait_until(lambda: manager.tick_count >= 1, WAIT)
    before = manager.tick_count
    threading.Thread(target=manager.wake).start()
    assert wait_until(lambda: manager.tick_count > before, WAIT), "wake() did not tick the tree"
