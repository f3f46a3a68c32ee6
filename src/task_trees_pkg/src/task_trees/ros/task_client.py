"""Command-line client of the Task action: `rosrun task_trees_pkg task_client NAME [JSON]`.

Sends one goal, shows its feedback as a live progress line (task, state, progress such as
"item 5/12", running behaviour, elapsed sim time: one line rewritten in place on a terminal,
plain lines, at most two a second, otherwise; task_trees.views.progress_line), prints the result,
and exits with:

* 0  the task SUCCEEDED;
* 1  the task ended otherwise (FAILED, ABORTED, GUARD_ABORTED, INVALID, CANCELLED);
* 2  the goal was rejected (unknown task, malformed JSON, server busy) or bad arguments;
* 3  no server within --connect-timeout, no result within --timeout (the goal is cancelled), or
     the server lost during the goal (disconnected, or no status heartbeat for --lost-timeout
     wall seconds: "task_client: lost the task server /task_server (...)");
* 130 interrupted by Ctrl-C: the goal is cancelled and the result awaited for --cancel-timeout s.

The JSON is checked locally first, so a typo is reported without a round trip.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from typing import Optional

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from task_trees_pkg.msg import TaskAction, TaskGoal

from arm_commander.ros.action_util import StatusHeartbeat
from task_trees.views.progress_line import ProgressLine, format_progress

EXIT_SUCCEEDED, EXIT_FAILED, EXIT_REJECTED, EXIT_TIMEOUT, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

_STATUS_NAMES = {getattr(GoalStatus, n): n for n in ("PENDING", "ACTIVE", "PREEMPTED", "SUCCEEDED", "ABORTED",
                                                     "REJECTED", "PREEMPTING", "RECALLING", "RECALLED", "LOST")}


def parse_args(argv: list) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="task_client", description="Send one task to a task server and "
                                     "follow it to its end (Ctrl-C cancels it).")
    parser.add_argument("name", help="task name, e.g. MoveNamedPoseTask")
    parser.add_argument("parameters", nargs="?", default="{}", help="parameters as a JSON object (default {})")
    parser.add_argument("--server", default="task", help="action name of the server (default: task)")
    parser.add_argument("--namespace", default="", help="namespace the server name is resolved in (e.g. /arm1)")
    parser.add_argument("--timeout", type=float, default=300.0, help="longest wait for the result [s] (default 300)")
    parser.add_argument("--connect-timeout", type=float, default=15.0, help="longest wait for the server [s]")
    parser.add_argument("--lost-timeout", type=float, default=3.0,
                        help="the server counts as lost after this long without its status heartbeat [wall s]")
    parser.add_argument("--cancel-timeout", type=float, default=10.0,
                        help="after a cancel, longest wait for the result [s] (default 10)")
    parser.add_argument("--quiet", action="store_true", help="print only the result")
    args = parser.parse_args(argv)
    for name in ("timeout", "connect_timeout", "cancel_timeout"):
        if getattr(args, name) <= 0:
            parser.error(f"--{name.replace('_', '-')} must be > 0, got {getattr(args, name)}")
    return args


def check_parameters(text: str) -> Optional[str]:
    """None if `text` is a JSON object, else the problem (the server would reject it too)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        return f"malformed parameters JSON: {exc.msg} at line {exc.lineno} column {exc.colno} in {text!r}"
    if not isinstance(value, dict):
        return f"parameters must be a JSON object ({{...}}), got {type(value).__name__} {text!r}"
    return None


def action_name(server: str, namespace: str) -> str:
    if server.startswith("/") or not namespace:
        return server
    return namespace.rstrip("/") + "/" + server


def main(argv: Optional[list] = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    problem = check_parameters(args.parameters)
    if problem:
        print(f"task_client: {problem}", file=sys.stderr)
        return EXIT_REJECTED
    interrupted = threading.Event()
    rospy.init_node("task_client", anonymous=True, disable_signals=True)
    signal.signal(signal.SIGINT, lambda *_: interrupted.set())
    name = action_name(args.server, args.namespace)
    client = actionlib.SimpleActionClient(name, TaskAction)
    if not client.wait_for_server(rospy.Duration(args.connect_timeout)):
        print(f"task_client: no task server at {rospy.resolve_name(name)} within {args.connect_timeout:g} s",
              file=sys.stderr)
        return EXIT_TIMEOUT

    progress = _Progress(args.name, None if args.quiet else ProgressLine(sys.stdout))
    client.send_goal(TaskGoal(name=args.name, parameters_json=args.parameters), feedback_cb=progress.on_feedback)
    code = _wait(client, args, interrupted, progress)
    rospy.signal_shutdown("task_client done")
    return code


class _Progress:
    """The goal's feedback on a live progress line (nothing with --quiet)."""

    def __init__(self, name: str, line: Optional[ProgressLine]) -> None:
        self.name, self.line = name, line
        self.start = rospy.get_time()
        self.latest = None

    def on_feedback(self, feedback) -> None:
        self.latest = feedback
        self.show()

    def show(self) -> None:
        feedback = self.latest
        if self.line is None or feedback is None:
            return
        parts = dict(task=self.name, state=feedback.state, progress=feedback.progress.text,
                     running=feedback.running_behaviour, extra=feedback.message[:200])
        self.line.show(format_progress(elapsed=rospy.get_time() - self.start, **parts), format_progress(**parts))
        self.line.flush_pending()

    def end(self) -> None:
        if self.line is not None:
            self.line.end()


def _wait(client: actionlib.SimpleActionClient, args: argparse.Namespace, interrupted: threading.Event,
          progress: _Progress) -> int:
    deadline = time.monotonic() + args.timeout
    heartbeat = StatusHeartbeat(client.action_client, rospy.resolve_name(action_name(args.server, args.namespace)),
                                timeout=args.lost_timeout)
    while True:
        # Wall-clock polling: the result must come even if a simulated clock stalls.
        if _done(client):
            progress.end()
            return _report(client)
        lost = heartbeat.problem()
        if lost and not _done(client):
            progress.end()
            print(f"task_client: lost the task server: {lost}; the task's outcome is unknown", file=sys.stderr,
                  flush=True)
            return EXIT_TIMEOUT
        if interrupted.is_set() or time.monotonic() > deadline:
            why = "interrupted" if interrupted.is_set() else f"no result within {args.timeout:g} s"
            progress.end()
            print(f"task_client: {why}; cancelling the goal", file=sys.stderr, flush=True)
            client.cancel_goal()
            cancel_deadline = time.monotonic() + args.cancel_timeout
            while not _done(client) and time.monotonic() < cancel_deadline:
                time.sleep(0.05)
            if _done(client):
                _report(client)
            else:
                print(f"task_client: no result within {args.cancel_timeout:g} s of the cancel", file=sys.stderr)
            return EXIT_INTERRUPTED if interrupted.is_set() else EXIT_TIMEOUT
        progress.show()
        time.sleep(0.05)


def _done(client: actionlib.SimpleActionClient) -> bool:
    return client.simple_state == actionlib.SimpleGoalState.DONE


def _report(client: actionlib.SimpleActionClient) -> int:
    status = client.get_state()
    result = client.get_result()
    text = client.get_goal_status_text()
    state = result.state if result is not None and result.state else _STATUS_NAMES.get(status, str(status))
    detail = result.result if result is not None and result.result else text
    print(f"result: {state}: {detail}", flush=True)
    if status == GoalStatus.SUCCEEDED and state == "SUCCEEDED":
        return EXIT_SUCCEEDED
    if status in (GoalStatus.REJECTED, GoalStatus.RECALLED):
        return EXIT_REJECTED
    return EXIT_FAILED
