"""Task action goals followed from a program (mission runners, rostests, benchmarks).

`TaskClient` wraps actionlib's ActionClient of the Task action (task_trees_pkg/Task.action,
served by task_trees/ros/task_server.py) with wall-clock bounded waits and the server's status
heartbeat: a dead server ends the wait for a result instead of hanging it. `TaskGoal` is one goal
followed through its own goal handle (transitions, feedback, result, sim and wall durations, the
progress it reported: `progress`, one [sim s since the goal was sent, text] per change).

The command-line client (task_client.py) is the interactive counterpart.
"""
from __future__ import annotations

import json
import threading
import time
from typing import Any, Callable, Optional

__all__ = ["TaskClient", "TaskGoal", "MAX_FEEDBACK"]

MAX_FEEDBACK = 10000   # feedback messages kept per goal (the newest)


class TaskGoal:
    """One Task goal followed through its own goal handle (transitions, feedback, result)."""

    def __init__(self, client: Any, name: str, parameters: Any) -> None:
        import actionlib
        import rospy
        from task_trees_pkg.msg import TaskGoal as TaskGoalMsg
        self._actionlib = actionlib
        self.name = name
        self.parameters_json = parameters if isinstance(parameters, str) else json.dumps(parameters)
        self.feedback: list = []
        self.latest: Any = None       # the latest feedback message
        self.progress: list = []      # [sim s since sent, progress text] at each change of progress
        self._progress_key: Any = None
        self.done = threading.Event()
        self.sim_start, self.wall_start = rospy.get_time(), time.monotonic()
        self.sim_end = self.wall_end = None
        self.lost = ""   # why the goal can get no result any more (its server went away)
        self.handle = client.send_goal(TaskGoalMsg(name=name, parameters_json=self.parameters_json),
                                       transition_cb=self._on_transition, feedback_cb=self._on_feedback)

    def _on_transition(self, handle: Any) -> None:
        import rospy
        if handle.get_comm_state() == self._actionlib.CommState.DONE and not self.done.is_set():
            self.sim_end, self.wall_end = rospy.get_time(), time.monotonic()
            # The final progress comes with the result (its last feedback may come after it and
            # is then dropped by actionlib).
            self._record_progress(getattr(handle.get_result(), "progress", None))
            self.done.set()

    def _on_feedback(self, _handle: Any, feedback: Any) -> None:
        self.feedback.append(feedback)
        del self.feedback[:-MAX_FEEDBACK]
        self.latest = feedback
        self._record_progress(getattr(feedback, "progress", None))

    def _record_progress(self, progress: Any) -> None:
        import rospy
        key = (progress.done, progress.total, progress.text) if progress is not None else None
        if key is not None and key != self._progress_key and (progress.text or progress.total):
            self._progress_key = key
            self.progress.append([round(rospy.get_time() - self.sim_start, 3), progress.text])

    @property
    def final_progress(self) -> Any:
        """The task_trees_pkg/TaskProgress of the result (None before it, or from an older server)."""
        result = self.result
        return getattr(result, "progress", None) if result is not None else None

    def elapsed(self) -> float:
        """Sim s since the goal was sent (until its result, once it came)."""
        import rospy
        return (self.sim_end if self.sim_end is not None else rospy.get_time()) - self.sim_start

    def progress_line(self, label: str = "", extra: str = "") -> tuple:
        """(text, key) of the goal's live progress line (task_trees.views.progress_line): name,
        state, progress, running behaviour, `extra`, elapsed sim s; `key` without the elapsed time."""
        from task_trees.views.progress_line import format_progress
        feedback = self.latest
        if self.done.is_set():
            state = self.state or "DONE"
        else:
            state = "SENT" if feedback is None else feedback.state
        progress = getattr(getattr(feedback, "progress", None), "text", "") if feedback is not None else ""
        running = "" if feedback is None or self.done.is_set() else feedback.running_behaviour
        parts = dict(task=self.name, state=state, progress=progress, running=running, label=label, extra=extra)
        return format_progress(elapsed=self.elapsed(), **parts), format_progress(**parts)

    def wait(self, timeout: float, server_problem: Optional[Callable[[], str]] = None,
             lost_after: float = 3.0, on_poll: Optional[Callable[[], None]] = None) -> bool:
        """Wait at most `timeout` wall s for the result; with `server_problem` (why the action
        server is gone, "" while it is there), stop waiting once the server has been gone for
        `lost_after` s (its node died: the result can never come) and say so in `lost`.
        `on_poll` (e.g. a progress printer) is called every 0.1 s while waiting."""
        deadline = time.monotonic() + timeout
        gone_since: Optional[float] = None
        while not self.done.wait(min(0.1, max(0.0, deadline - time.monotonic()))):
            now = time.monotonic()
            if now >= deadline:
                return False
            problem = server_problem() if server_problem is not None else ""
            gone_since = (gone_since or now) if problem else None
            if gone_since is not None and now - gone_since >= lost_after:
                self.lost = f"no result: {problem} (for {now - gone_since:.1f} s)"
                self.wall_end = now
                return False
            if on_poll is not None:
                on_poll()
        return True

    def cancel(self) -> None:
        self.handle.cancel()

    @property
    def status(self) -> int:
        return self.handle.get_goal_status()

    @property
    def result(self) -> Any:
        return self.handle.get_result()

    @property
    def state(self) -> str:
        """The task's final state (SUCCEEDED, FAILED, INVALID, REFUSED, CANCELLED, ...) or ''."""
        result = self.result
        return result.state if result is not None else ""

    @property
    def text(self) -> str:
        result = self.result
        if result is not None and result.result:
            return result.result
        return self.lost or self.handle.get_goal_status_text()

    def durations(self) -> dict:
        if self.sim_end is None:
            return {"sim_duration": None, "wall_duration": None}
        return {"sim_duration": self.sim_end - self.sim_start, "wall_duration": self.wall_end - self.wall_start}


class TaskClient:
    """actionlib.ActionClient of the Task action with wall-clock bounded waits."""

    def __init__(self, action: str = "task") -> None:
        import actionlib
        from task_trees_pkg.msg import TaskAction

        from arm_commander.ros.action_util import StatusHeartbeat
        self.client = actionlib.ActionClient(action, TaskAction)
        self.action = action
        # the task server's status heartbeat (wall time): a dead server ends our wait for a result
        self.heartbeat = StatusHeartbeat(self.client, action, timeout=3.0)

    def wait_for_server(self, timeout: float) -> bool:
        # actionlib's own wait counts ROS time, which does not advance before /clock: a daemon
        # thread bounded by wall time.
        ready = threading.Event()

        def wait() -> None:
            import rospy
            if self.client.wait_for_server(rospy.Duration(timeout)):
                ready.set()
        threading.Thread(target=wait, daemon=True, name="task_client_wait").start()
        return ready.wait(timeout)

    def send(self, name: str, parameters: Any = None) -> TaskGoal:
        return TaskGoal(self.client, name, {} if parameters is None else parameters)

    def run(self, name: str, parameters: Any = None, timeout: float = 600.0,
            on_poll: Optional[Callable[[TaskGoal], None]] = None) -> TaskGoal:
        """Send a goal and wait for its end (cancelled if no result within `timeout`; given up,
        with the reason in `goal.lost`, once the task server has gone away). `on_poll(goal)` is
        called every 0.1 s while waiting (e.g. to show `goal.progress_line()`)."""
        goal = self.send(name, parameters)
        poll = (lambda: on_poll(goal)) if on_poll is not None else None
        if not goal.wait(timeout, self.heartbeat.problem, on_poll=poll) and not goal.lost:
            goal.cancel()
            goal.wait(30.0, self.heartbeat.problem)
        return goal
