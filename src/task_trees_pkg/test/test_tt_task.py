"""Task objects: identity, lifecycle transitions under one lock, cancel in every state, waiting."""
import threading

import pytest

from task_trees.manager.task import COMPLETION_STATES, Task, TaskStates


class CalibrateTask(Task):
    pass


def test_name_defaults_to_the_class_and_parameters_are_copied():
    params = {"named_pose": "home"}
    task = CalibrateTask(parameters=params)
    params["named_pose"] = "stow"
    assert task.name == "CalibrateTask" and task.parameters == {"named_pose": "home"}
    assert task.get_state() is TaskStates.STANDBY and task.submit_time is None
    assert CalibrateTask().id != task.id


def test_bad_construction_is_rejected():
    with pytest.raises(ValueError, match="non-empty string"):
        Task("")
    with pytest.raises(TypeError, match="parameters must be a mapping"):
        Task("X", parameters=[1, 2])


@pytest.mark.parametrize("before", [TaskStates.STANDBY, TaskStates.SUBMITTED])
def test_cancel_before_work_completes_at_once(before):
    task = Task("X")
    if before is TaskStates.SUBMITTED:
        task.mark_submitted()
    assert task.cancel() is TaskStates.CANCELLED
    assert task.wait_for_completion(0.0)
    assert not task.start_working()          # the tree can no longer pick it up


def test_cancel_of_a_working_task_waits_for_the_branch():
    task = Task("X")
    task.mark_submitted()
    assert task.start_working()
    assert task.cancel() is TaskStates.WORKING
    assert task.cancel_requested
    assert task.cancel(wait=True, timeout=0.05) is TaskStates.WORKING   # times out, no hang
    threading.Timer(0.05, lambda: task.complete(TaskStates.CANCELLED, "branch stopped")).start()
    assert task.cancel(wait=True, timeout=10.0) is TaskStates.CANCELLED


def test_first_completion_wins_and_cancel_of_a_complete_task_keeps_it():
    task = Task("X")
    task.mark_submitted()
    task.start_working()
    assert task.complete(TaskStates.SUCCEEDED, "done")
    assert not task.complete(TaskStates.FAILED, "late")
    assert task.cancel() is TaskStates.SUCCEEDED
    assert (task.get_state(), task.result) == (TaskStates.SUCCEEDED, "done")
    with pytest.raises(RuntimeError, match="cannot be submitted: it is SUCCEEDED"):
        task.mark_submitted()


def test_complete_needs_a_completion_state_and_wait_needs_a_valid_timeout():
    task = Task("X")
    with pytest.raises(ValueError, match="WORKING is not a completion state"):
        task.complete(TaskStates.WORKING)
    with pytest.raises(ValueError, match="timeout"):
        task.wait_for_completion(-1.0)
    # issue 11: no timeout blocks until completion, but a task never submitted has nothing to
    # wait for: it returns False (after one poll) instead of hanging.
    assert task.wait_for_completion(None) is False
    assert not task.wait_for_completion(0.01)
    assert {s for s in TaskStates if s.is_complete} == COMPLETION_STATES


def test_concurrent_completions_produce_one_final_state():
    task = Task("X")
    task.mark_submitted()
    task.start_working()
    results = []
    barrier = threading.Barrier(8)

    def race(state):
        barrier.wait(timeout=10.0)
        results.append(task.complete(state, state.name))

    threads = [threading.Thread(target=race, args=(s,)) for s in
               [TaskStates.SUCCEEDED, TaskStates.FAILED, TaskStates.CANCELLED, TaskStates.ABORTED] * 2]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10.0)
    assert results.count(True) == 1
    assert task.result == task.get_state().name
