"""The actionlib task server (report sections 2.6, 5.7, A.2): Task goals -> tasks of a TaskManager.

A thin adapter over `task_trees.manager.task_service.TaskService`:

* goal callback: `TaskService.submit(goal.name, goal.parameters_json)`; accepted goals are
  tracked by their goal id. A malformed goal (empty or unknown task name, malformed JSON, JSON
  that is not an object) is rejected with result state INVALID; a goal refused by the manager
  (another task active, guard tripped) is rejected with result state REFUSED. The reason is in
  the result text and the status text. Nothing moves for a rejected goal.
* cancel callback: `task.cancel()` (non-blocking); the task's branch is stopped on the next tick,
  which aborts the running command; the goal ends PREEMPTED with result state CANCELLED once
  the arm has stopped (commander not BUSY, every joint below 1e-3 rad/s; bounded by
  `stop_timeout`).
* the monitor thread of TaskService publishes feedback (state, message, running behaviour,
  progress: task_trees_pkg/TaskProgress; the last one, before the result, with the final state)
  and the task status topic (task_trees_pkg/TaskStatus, latched: task id, name, state, result,
  message, running behaviour, goal id, progress, stamp in the header) whenever any of them
  changes, and ends the goal: SUCCEEDED -> succeeded; CANCELLED -> canceled; FAILED, ABORTED,
  GUARD_ABORTED, INVALID -> aborted.

No callback blocks: the goal and cancel callbacks only take a short lock.
"""
from __future__ import annotations

import threading
from typing import Any

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import Bool
from std_srvs.srv import Trigger, TriggerResponse
from task_trees_pkg.msg import TaskAction, TaskFeedback, TaskResult
from task_trees_pkg.msg import TaskStatus as TaskStatusMsg

from arm_commander.ros.action_util import wall_status_heartbeat
from arm_commander.validation.bounded_json import MAX_JSON_BYTES
from arm_commander.validation.checks import short_repr, short_text
from arm_commander.validation.ros.callbacks import guarded_cancel, guarded_goal, guarded_service
from task_trees.manager.task import Task, TaskStates
from task_trees.manager.task_manager import TaskManager
from task_trees.manager.task_service import INVALID, MAX_TASK_NAME, GoalRejected, TaskService, TaskStatus
from task_trees.ros.status_msg import progress_message, status_message


class RosTaskServer:
    """Serves the Task action for a started TaskManager (see the module docstring)."""

    def __init__(self, manager: TaskManager, *, action_name: str = "task", status_topic: str = "task_status",
                 monitor_rate_hz: float = 20.0, stop_timeout: float = 5.0, estop_topic: str = "",
                 reset_guard_service: str = "~reset_guard") -> None:
        self.manager = manager
        self._lock = threading.Lock()
        self._handles: dict[str, Any] = {}       # task id -> goal handle
        self._tasks: dict[str, Task] = {}        # goal id -> task
        self.service = TaskService(manager, on_update=self._on_update, on_done=self._on_done,
                                   monitor_rate_hz=monitor_rate_hz, stop_timeout=stop_timeout,
                                   clock=lambda: rospy.get_time())
        self._status_pub = rospy.Publisher(status_topic, TaskStatusMsg, queue_size=20, latch=True)
        self._server = actionlib.ActionServer(action_name, TaskAction, self._on_goal, self._on_cancel,
                                              auto_start=False)
        self._estop_topic = rospy.resolve_name(estop_topic) if estop_topic else ""
        self._estop_sub = rospy.Subscriber(estop_topic, Bool, self._on_estop, queue_size=5) if estop_topic else None
        self._reset_srv = rospy.Service(reset_guard_service, Trigger, self._on_reset_guard)
        self.action_name = rospy.resolve_name(action_name)

    def start(self) -> None:
        self.service.start()
        self._server.start()
        # Clients watch the status heartbeat in wall time (actionlib's stops with a sim clock).
        wall_status_heartbeat(self._server)
        rospy.loginfo(f"task server: action {self.action_name}, tasks: {', '.join(self.service.known_tasks())}")

    def shutdown(self, timeout: float = 5.0) -> None:
        """Report what the monitor has not reported yet (shut the manager down first: its active
        task ends ABORTED) and stop the monitor."""
        try:
            self.service.poll()
        except Exception as exc:  # noqa: BLE001 - shutting down regardless
            rospy.logwarn(f"task server: last status report failed: {exc}")
        self.service.shutdown(timeout)
        self._reset_srv.shutdown("task server shut down")
        if self._estop_sub is not None:
            self._estop_sub.unregister()

    # -- actionlib callbacks (short, non-blocking) -------------------------------------------
    # Strings up to the JSON bound here: the task name's own bound (MAX_TASK_NAME) is parse_goal's.
    @guarded_goal("task server", result_of=lambda reason: TaskResult(state=INVALID, result=reason),
                  string_limit=MAX_JSON_BYTES)
    def _on_goal(self, handle) -> None:
        goal = handle.get_goal()
        goal_id = handle.get_goal_id().id
        with self._lock:
            try:
                task = self.service.submit(goal.name, goal.parameters_json)
            except GoalRejected as exc:
                self._reject(handle, goal, goal_id, str(exc), exc.kind)
                return
            self._handles[task.id] = handle
            self._tasks[goal_id] = task
            handle.set_accepted(f"task {task.id} submitted")
        rospy.loginfo(f"task server: goal {goal_id} -> task {task.id} {short_repr(task.parameters)}")

    def _reject(self, handle, goal, goal_id: str, reason: str, kind: str) -> None:
        reason = short_text(reason)
        rospy.logwarn(f"task server: goal {goal_id} ({short_repr(goal.name)}) rejected: {reason}")
        handle.set_rejected(TaskResult(state=kind, result=reason), reason)
        self._status_pub.publish(status_message(
            {"task_id": "", "name": goal.name[:MAX_TASK_NAME], "state": kind, "result": reason, "message": reason,
             "running_behaviour": "", "stamp": rospy.get_time()}, goal_id))

    @guarded_cancel("task server")
    def _on_cancel(self, handle) -> None:
        goal_id = handle.get_goal_id().id
        with self._lock:
            task = self._tasks.get(goal_id)
        if task is None:
            rospy.logwarn(f"task server: cancel of unknown or finished goal {goal_id!r} ignored")
            return
        state = self.service.cancel(task)
        rospy.loginfo(f"task server: cancel of goal {goal_id} (task {task.id}, now {state.name})")

    def _on_estop(self, message: Bool) -> None:
        if message.data:
            self.manager.trip_guard(f"e-stop message on {self._estop_topic}")
        self.manager.set_estop_flag(bool(message.data))

    @guarded_service(TriggerResponse, "task server: reset_guard")
    def _on_reset_guard(self, _request) -> TriggerResponse:
        if self.manager.reset_guard():
            return TriggerResponse(success=True, message="global guard reset")
        return TriggerResponse(success=False, message="global guard still asserted by its source")

    # -- monitor thread callbacks ------------------------------------------------------------
    def _goal_id_of(self, task: Task) -> str:
        for goal_id, known in self._tasks.items():
            if known is task:
                return goal_id
        return ""

    def _on_update(self, task: Task, status: TaskStatus) -> None:
        with self._lock:
            handle = self._handles.get(task.id)
            goal_id = self._goal_id_of(task)
        self._status_pub.publish(status_message(status, goal_id))
        # Also once the task is complete: its result waits for the arm to stop (on_done), and the
        # last feedback before it says the final state and progress (e.g. 12/12).
        if handle is not None:
            handle.publish_feedback(TaskFeedback(state=status.state, message=status.message[:2000],
                                                 running_behaviour=status.running_behaviour,
                                                 progress=progress_message(status.progress)))

    def _on_done(self, task: Task, status: TaskStatus) -> None:
        with self._lock:
            handle = self._handles.pop(task.id, None)
            goal_id = self._goal_id_of(task)
            self._tasks.pop(goal_id, None)
        self._status_pub.publish(status_message(status, goal_id))
        if handle is None:
            return
        result = TaskResult(state=status.state, result=status.result, progress=progress_message(status.progress))
        text = f"task {task.id} {status.state}: {status.result}"[:1000]
        state = task.get_state()
        if handle.get_goal_status().status not in (GoalStatus.ACTIVE, GoalStatus.PREEMPTING):
            rospy.logwarn(f"task server: goal {goal_id} no longer active; result {text} not sent")
            return
        if state is TaskStates.SUCCEEDED:
            handle.set_succeeded(result, text)
        elif state is TaskStates.CANCELLED:
            handle.set_canceled(result, text)
        else:
            handle.set_aborted(result, text)
        rospy.loginfo(f"task server: goal {goal_id}: {text}")



# -- the generic node ---------------------------------------------------------------------------
def _require(value: Any, what: str) -> Any:
    if value in (None, ""):
        raise ValueError(f"task_server: parameter {what} is required")
    return value


def main() -> int:
    """The task_server node: params choose the commander and the application's manager factory.

    Private parameters:
      factory (str, required)      'module:function' called as function(arm_commander, **factory_args)
                                   returning an unstarted TaskManager
      factory_args (dict)          keyword arguments of the factory
      commander_factory (str)      'module:function' returning a GeneralCommander, called with
                                   **commander_args (default: task_trees.ros.commanders:ros_commander)
      commander_args (dict)        keyword arguments of the commander factory
      commander_ready_timeout (s)  longest wait for the commander to become READY (default 60)
      action_name (str)            the Task action (default 'task', resolved in the node's namespace)
      status_topic (str)           task status topic, task_trees_pkg/TaskStatus (default 'task_status')
      tree_prefix (str)            introspection topics/services prefix (default '~tree')
      introspection_rate (Hz)      ascii/tip publication rate (default 2)
      snapshot_dir (str)           where snapshots go ('' = no files)
      snapshot_at_start (bool)     write a snapshot (dot, png, ascii, table) at start (default true)
      snapshot_png (bool)          render PNGs with graphviz (default true)
      snapshot_max_width (px)      widest PNG: the tree is cut into parts that fit, beside the
                                   whole tree as SVG and an html index (default 2000; 0: one PNG)
      monitor_rate (Hz)            feedback/status polling rate (default 20)
      stop_timeout (s)             longest wait for the arm to stop before a result (default 5)
      estop_topic (str)            std_msgs/Bool e-stop topic ('' = none)
      joint_states_topic (str)     with a commander whose core runs in this process (the node owns
                                   the sim): publish its joint states there ('' = none)
    """
    from task_trees.manager.task_service import FactoryError

    rospy.init_node("task_server")
    try:
        commander, manager, joint_states = _commander_and_manager()
    except (ValueError, FactoryError, RuntimeError) as exc:
        rospy.logfatal(str(exc))
        return 2
    manager.start()
    introspection = _introspection(manager)
    server = RosTaskServer(manager, action_name=rospy.get_param("~action_name", "task"),
                           status_topic=rospy.get_param("~status_topic", "task_status"),
                           monitor_rate_hz=float(rospy.get_param("~monitor_rate", 20.0)),
                           stop_timeout=float(rospy.get_param("~stop_timeout", 5.0)),
                           estop_topic=rospy.get_param("~estop_topic", ""))
    server.start()
    stop = _Stopper(commander, manager, server, introspection, joint_states)
    # A client shutdown hook runs before rospy closes its connections (SIGTERM, SIGINT, a
    # shutdown request): the running command is cancelled at the commander and the active goal
    # gets its ABORTED result while they can still be sent. After rospy.spin() it would be too late.
    rospy.on_shutdown(stop)
    rospy.spin()
    stop()
    return 0


class _Stopper:
    """Stops the node's parts once, in order: the manager (its active task ends ABORTED and its
    running command is aborted), the server (reports it), introspection, the commander's core."""

    def __init__(self, commander: Any, manager: Any, server: RosTaskServer, introspection: Any,
                 joint_states: Any) -> None:
        self._parts = (commander, manager, server, introspection, joint_states)
        self._lock = threading.Lock()
        self._done = False

    def __call__(self) -> None:
        with self._lock:
            if self._done:
                return
            self._done = True
        commander, manager, server, introspection, joint_states = self._parts
        manager.shutdown()
        server.shutdown()
        introspection.shutdown()
        if joint_states is not None:
            joint_states.stop()
        shutdown_core = getattr(getattr(commander, "core", None), "shutdown", None)
        if shutdown_core is not None:
            shutdown_core(5.0)


def _commander_and_manager() -> tuple:
    """(commander, unstarted manager, joint-state publisher or None) from the private params;
    ValueError / FactoryError / RuntimeError naming the problem."""
    from task_trees.manager.task_service import build_manager, load_factory
    from task_trees.ros.commanders import JointStatePublisher

    factory = _require(rospy.get_param("~factory", ""), "~factory")
    factory_args = rospy.get_param("~factory_args", {}) or {}
    commander_spec = rospy.get_param("~commander_factory", "task_trees.ros.commanders:ros_commander")
    commander_args = rospy.get_param("~commander_args", {}) or {}
    if not isinstance(factory_args, dict) or not isinstance(commander_args, dict):
        raise ValueError(f"task_server: ~factory_args and ~commander_args must be dicts, got "
                         f"{factory_args!r} and {commander_args!r}")
    commander = load_factory(commander_spec)(**commander_args)
    ready_timeout = float(rospy.get_param("~commander_ready_timeout", 60.0))
    if not commander.wait_for_ready_to_move(ready_timeout):
        raise RuntimeError(f"task_server: the commander ({commander_spec}) was not ready within "
                           f"{ready_timeout:g} s")
    manager = build_manager(factory, commander, factory_args)
    joint_states_topic = rospy.get_param("~joint_states_topic", "")
    joint_states = JointStatePublisher(commander.core, joint_states_topic) if joint_states_topic else None
    return commander, manager, joint_states


def _introspection(manager: Any) -> Any:
    """The tree's introspection topics and services, with the start snapshot when asked for."""
    from task_trees.ros.introspection import TreeIntrospection

    snapshot_dir = rospy.get_param("~snapshot_dir", "")
    introspection = TreeIntrospection(manager.tree, prefix=rospy.get_param("~tree_prefix", "~tree"),
                                      rate_hz=float(rospy.get_param("~introspection_rate", 2.0)),
                                      snapshot_dir=snapshot_dir,
                                      snapshot_png=bool(rospy.get_param("~snapshot_png", True)),
                                      snapshot_max_width=float(rospy.get_param("~snapshot_max_width", 2000)))
    if snapshot_dir and rospy.get_param("~snapshot_at_start", True):
        try:
            paths = introspection.write_snapshot()
            rospy.loginfo(f"task server: tree snapshot written: {paths}")
        except Exception as exc:  # noqa: BLE001 - a missing graphviz must not stop the server
            rospy.logwarn(f"task server: snapshot into {snapshot_dir!r} failed: {exc}")
    return introspection
