"""Task progress (task_trees.manager.progress, task_trees.behaviours.progress): the validated
value, the task's progress set by a ReportProgress leaf of a real tree on a real TaskManager,
and the TaskService's updates carrying each new progress (progress is news)."""
import itertools
import threading

import py_trees
import pytest

from task_trees.behaviours.progress import ReportProgress
from task_trees.manager.progress import NO_PROGRESS, TaskProgress, report_progress
from task_trees.manager.task import Task, TaskStates
from task_trees.manager.task_manager import TaskManager
from task_trees.manager.task_service import TaskService, task_status
from task_trees_testing import Work

WAIT = 10.0
_names = itertools.count()


def test_progress_is_validated_and_says_itself():
    assert TaskProgress(5, 12, "tile").text == "tile 5/12"
    assert TaskProgress(3, 0, "object").text == "object 3" and TaskProgress(3, 0, "object").fraction is None
    assert TaskProgress(0, 0).text == "" and NO_PROGRESS == TaskProgress()
    assert TaskProgress(2, 4, "tile", "two of four").text == "two of four" and TaskProgress(2, 4).fraction == 0.5
    assert TaskProgress(12, 12, "tile").counted and not TaskProgress(3, 0).counted
    assert TaskProgress(1, 2, "x").as_dict() == {"done": 1, "total": 2, "unit": "x", "text": "x 1/2"}
    assert len(TaskProgress(1, 2, "x", "y" * 500).text) == 200
    for args, fragment in [((13, 12), "done 13 is more than total 12"), ((-1, 3), "done must be a non-negative"),
                           ((1, -2), "total must be a non-negative"), ((1.5, 3), "got 1.5"),
                           ((True, 3), "got True"), ((1, 3, 7), "unit must be a string")]:
        with pytest.raises(ValueError, match=fragment):
            TaskProgress(*args)
    with pytest.raises(AttributeError):
        TaskProgress(1, 2).done = 2   # immutable


def test_a_task_holds_its_progress_and_report_progress_tolerates_no_task():
    task = Task("Counted")
    assert task.progress is NO_PROGRESS
    assert task.set_progress(1, 3, "item") == TaskProgress(1, 3, "item") == task.progress
    assert report_progress(task, 2, 3, "item").text == "item 2/3" and task.progress.done == 2
    assert report_progress(None, 2, 3) is None
    with pytest.raises(ValueError, match="more than total"):
        task.set_progress(4, 3)
    assert task.progress.done == 2                      # a bad report leaves the last good one
    assert task_status(task).progress == TaskProgress(2, 3, "item")


def _counted_manager(items: int, gate: threading.Event) -> TaskManager:
    """A task of `items` units of work, each reporting 'item k/n' when done; the last waits for
    `gate` so that the monitor sees the progress before the end."""
    manager = TaskManager(f"progress{next(_names)}", tick_rate_hz=100.0)
    children = []
    for k in range(1, items + 1):
        children.append(Work(f"work_{k}", ticks=2) if k < items else Work(f"work_{k}", ticks=None, release=gate))
        children.append(ReportProgress(f"report_{k}", done=k, total=lambda: items, unit="item"))
    manager.register_task("Counted", py_trees.composites.Sequence("counted", memory=True, children=children))
    manager.register_task("Broken", ReportProgress("bad_report", done=5, total=3, unit="item"))
    return manager


def test_the_service_publishes_every_progress_of_a_task_in_order():
    gate = threading.Event()
    manager = _counted_manager(4, gate)
    manager.start()
    updates, done = [], threading.Event()
    svc = TaskService(manager, on_update=lambda t, s: updates.append(s), on_done=lambda t, s: done.set(),
                      monitor_rate_hz=1000.0)
    svc.start()
    try:
        task = svc.submit("Counted", "{}")
        # progress 1..3 are reported while the 4th item runs; then release it
        while task.progress.done < 3 and not task.is_complete():
            threading.Event().wait(0.01)
        svc.poll()
        gate.set()
        assert done.wait(WAIT) and task.get_state() is TaskStates.SUCCEEDED
        assert task.progress == TaskProgress(4, 4, "item")
        seen = [s.progress.done for s in updates]
        assert seen == sorted(seen) and seen[-1] == 4, seen
        # each change of progress alone is an update: the 3rd item's report came while the
        # state, message and running behaviour of the 4th item's Work stayed the same
        assert 3 in seen and any(s.progress.text == "item 3/4" for s in updates)
        assert updates[-1].as_dict()["progress"] == {"done": 4, "total": 4, "unit": "item", "text": "item 4/4"}
        broken = svc.submit("Broken", "{}")
        assert broken.wait_for_completion(WAIT) and broken.get_state() is TaskStates.FAILED
        assert "done 5 is more than total 3" in broken.last_error
    finally:
        assert svc.shutdown(WAIT)
        assert manager.shutdown(WAIT)


def test_report_progress_refuses_what_is_not_a_count():
    with pytest.raises(TypeError, match="done must be a whole number or a function"):
        ReportProgress("r", done="3")
    with pytest.raises(TypeError, match="unit must be a string"):
        ReportProgress("r", done=1, unit=3)
    # Outside a manager: no task, only its feedback. (The blackboard is process-wide: a test run
    # before this one in the same worker may have left a task key behind.)
    py_trees.blackboard.Blackboard.clear()
    leaf = ReportProgress("r", done=lambda: 2, total=5, unit="tile")
    leaf.tick_once()
    assert leaf.status == py_trees.common.Status.SUCCESS and leaf.feedback_message == "tile 2/5"
