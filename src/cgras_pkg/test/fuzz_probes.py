"""Probes of the fuzz rostest: one input to a service, an action server or a topic, and what
came back (a :class:`fuzz_rig.Answer`), every wait bounded.

* :class:`ServiceProbe` calls a service in a worker thread (rospy's call itself has no timeout).
* :class:`ActionProbe` speaks the action protocol on the raw topics (goal ids of its own,
  stamp 0 so no earlier cancel-by-stamp applies, cancels right after the goal when asked) and
  waits for the goal's result message.
* :class:`TopicProbe` publishes and then checks the subscribing nodes still answer.
* :func:`wrong_type_service`, :func:`garbage_to_service`, :func:`wrong_type_topic`,
  :func:`bad_slave_call`: the protocol level (md5sum mismatch, garbage bytes on the TCPROS port,
  bad XML-RPC calls to a node's slave API).
"""
from __future__ import annotations

import itertools
import socket
import struct
import time
from typing import Any, Callable, Dict, Optional, Sequence

import roslib.message
import rospy
import rosservice
from actionlib_msgs.msg import GoalID, GoalStatus

from arm_commander.ros.service_call import CallTimeout, bounded
from fuzz_rig import Answer, node_proxy

ANSWER_BOUND = 10.0   # wall s: a service reply or a goal's terminal state
TERMINAL = {GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED,
            GoalStatus.RECALLED, GoalStatus.LOST}


def _text_of(response: Any) -> str:
    parts = []
    for name in ("message", "error_string", "status_message", "result"):
        value = getattr(response, name, None)
        if isinstance(value, str) and value:
            parts.append(value)
    return " | ".join(parts)


class ServiceProbe:
    """Calls one service with bad requests."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.cls = rosservice.get_service_class_by_name(name)
        self.request_class = self.cls._request_class
        self.proxy = rospy.ServiceProxy(name, self.cls, persistent=True)

    def request(self, **fields: Any) -> Any:
        """A request of this service with ``fields`` set."""
        return self.request_class(**fields)

    def call(self, request: Any, bound: float = ANSWER_BOUND) -> Answer:
        """The answer to ``request``: rejected when success is false or the call failed."""
        start = time.monotonic()
        try:
            resp = bounded(lambda: self.proxy.call(request), bound, self.name)
        except CallTimeout as exc:
            self.proxy = rospy.ServiceProxy(self.name, self.cls, persistent=True)   # the old one is stuck
            return Answer(False, False, str(exc), time.monotonic() - start)
        except (rospy.ServiceException, rospy.ROSException, OSError, struct.error, TypeError, ValueError) as exc:
            self.proxy.close()
            self.proxy = rospy.ServiceProxy(self.name, self.cls, persistent=True)
            return Answer(True, True, f"{type(exc).__name__}: {exc}", time.monotonic() - start)
        seconds = time.monotonic() - start
        success = getattr(resp, "success", None)
        text = _text_of(resp)
        if success is None and hasattr(resp, "ok"):
            success = bool(resp.ok)   # controller_manager's answers
        return Answer(True, success is False, text or str(resp)[:500], seconds)


class ActionProbe:
    """Sends goals to one action server on its raw topics."""

    _ids = itertools.count()

    def __init__(self, name: str, action_type: str) -> None:
        self.name = name
        self.type = action_type
        self.goal_class = roslib.message.get_message_class(action_type[: -len("Action")] + "Goal")
        action_goal = roslib.message.get_message_class(action_type + "Goal")
        action_result = roslib.message.get_message_class(action_type + "Result")
        self.results: Dict[str, Any] = {}
        self.goal_pub = rospy.Publisher(name + "/goal", action_goal, queue_size=100)
        self.cancel_pub = rospy.Publisher(name + "/cancel", GoalID, queue_size=100)
        self.action_goal = action_goal
        self.result_sub = rospy.Subscriber(name + "/result", action_result, self._on_result, queue_size=200)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not (
                self.goal_pub.get_num_connections() and self.cancel_pub.get_num_connections()
                and self.result_sub.get_num_connections()):
            time.sleep(0.02)
        time.sleep(0.2)

    def _on_result(self, msg: Any) -> None:
        self.results[msg.status.goal_id.id] = msg

    def goal(self, **fields: Any) -> Any:
        """A goal message of this action with ``fields`` set."""
        return self.goal_class(**fields)

    def cancel(self, goal_id: str = "", stamp: Optional[rospy.Time] = None) -> None:
        """Publish a cancel request."""
        self.cancel_pub.publish(GoalID(id=goal_id, stamp=stamp or rospy.Time(0)))

    def send(self, goal: Any, cancel: bool = False, bound: float = ANSWER_BOUND,
             goal_id: Optional[str] = None) -> Answer:
        """Send ``goal`` (and cancel it at once when asked); the answer is its result message."""
        gid = goal_id if goal_id is not None else f"fuzz-{next(self._ids)}-{time.monotonic_ns()}"
        msg = self.action_goal()
        msg.header.stamp = rospy.Time.now()
        msg.goal_id = GoalID(id=gid, stamp=rospy.Time(0))
        msg.goal = goal
        start = time.monotonic()
        self.goal_pub.publish(msg)
        if cancel:
            self.cancel(gid)
        deadline = start + bound
        while gid not in self.results and time.monotonic() < deadline:
            time.sleep(0.002)
        seconds = time.monotonic() - start
        result = self.results.pop(gid, None)
        if result is None:
            self.cancel(gid)   # do not leave it running
            return Answer(False, False, f"no result for goal {gid} within {bound:g} s", seconds)
        status = result.status.status
        text = " | ".join(t for t in (result.status.text, _text_of(result.result)) if t)
        state = getattr(result.result, "state", "")
        rejected = status != GoalStatus.SUCCEEDED or state in ("ERROR", "INVALID", "ABORTED", "FAILED")
        answer = Answer(True, rejected, f"[{_STATUS_NAMES.get(status, status)}] {text}", seconds)
        if cancel and status not in TERMINAL:
            answer.problems.append(f"status {status} after cancel")
        return answer


_STATUS_NAMES = {v: k for k, v in GoalStatus.__dict__.items() if k.isupper() and isinstance(v, int)}


class TopicProbe:
    """Publishes bad messages on one topic; the answer is that the subscribers still answer."""

    def __init__(self, topic: str, msg_class: Any, pings: Sequence[Callable[[], Answer]],
                 status_topic: Optional[str] = None) -> None:
        self.topic = topic
        self.msg_class = msg_class
        self.pub = rospy.Publisher(topic, msg_class, queue_size=100)
        self.pings = pings
        self.status: list = []
        if status_topic:
            from std_msgs.msg import String
            rospy.Subscriber(status_topic, String, lambda m: self.status.append(m.data), queue_size=50)
        deadline = time.monotonic() + 10.0
        while not self.pub.get_num_connections() and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(0.2)

    def publish(self, msg: Any, settle: float = 0.05, expect_status: bool = False,
                bound: float = ANSWER_BOUND) -> Answer:
        """Publish ``msg``; wait ``settle`` s, then ping every subscriber (and, for a topic with a
        status echo, wait for the status message naming the problem)."""
        start = time.monotonic()
        before = len(self.status)
        self.pub.publish(msg)
        time.sleep(settle)
        message = "published"
        if expect_status:
            deadline = start + bound
            while len(self.status) == before and time.monotonic() < deadline:
                time.sleep(0.005)
            if len(self.status) == before:
                return Answer(False, False, f"no status message on the echo of {self.topic}", time.monotonic() - start)
            message = self.status[-1]
        problems = []
        for ping in self.pings:
            reply = ping()
            if not reply.answered:
                problems.append(f"a subscriber stopped answering: {reply.message}")
        answer = Answer(True, True, message, time.monotonic() - start, problems)
        return answer


def wrong_type_service(name: str, wrong_cls: Any) -> Answer:
    """Call ``name`` with a request of another service type (md5sum mismatch)."""
    probe = rospy.ServiceProxy(name, wrong_cls)
    start = time.monotonic()
    try:
        bounded(lambda: probe.call(wrong_cls._request_class()), ANSWER_BOUND, name)
    except CallTimeout as exc:
        return Answer(False, False, str(exc), time.monotonic() - start)
    except Exception as exc:  # noqa: BLE001 - the refusal is the expected answer
        return Answer(True, True, f"{type(exc).__name__}: {exc}", time.monotonic() - start)
    finally:
        probe.close()
    return Answer(True, False, "a request of the wrong type was answered", time.monotonic() - start)


def garbage_to_service(name: str, payload: bytes) -> Answer:
    """Open the service's TCPROS port and send ``payload``; the answer is the server closing
    the connection (or sending an error header) within the bound."""
    uri = rosservice.get_service_uri(name)
    host, port = uri[len("rosrpc://"):].rstrip("/").rsplit(":", 1)
    start = time.monotonic()
    try:
        with socket.create_connection((host, int(port)), timeout=ANSWER_BOUND) as sock:
            sock.settimeout(ANSWER_BOUND)
            sock.sendall(payload)
            try:
                sock.shutdown(socket.SHUT_WR)
                data = sock.recv(4096)
            except socket.timeout:
                return Answer(False, False, "the connection stayed open without an answer", time.monotonic() - start)
            except OSError as exc:
                data = str(exc).encode()
    except OSError as exc:
        return Answer(False, False, f"cannot connect to {uri}: {exc}", time.monotonic() - start)
    text = data[4:].decode("latin-1", "replace") if data else "closed"
    return Answer(True, True, text[:500] or "closed", time.monotonic() - start)


def wrong_type_topic(topic: str, wrong_class: Any, msg: Any, settle: float = 0.3) -> Answer:
    """Advertise ``topic`` with a wrong message type and publish: the subscribers must refuse the
    connection (md5sum mismatch) and stay up."""
    start = time.monotonic()
    pub = rospy.Publisher(topic, wrong_class, queue_size=10)
    time.sleep(settle)
    pub.publish(msg)
    connections = pub.get_num_connections()
    pub.unregister()
    if connections:
        return Answer(True, False, f"{connections} subscriber(s) took a message of the wrong type",
                      time.monotonic() - start)
    return Answer(True, True, "refused (md5sum mismatch)", time.monotonic() - start)


def bad_slave_call(uri: str, method: str, *args: Any) -> Answer:
    """A bad call to a node's XML-RPC slave API; the answer is any reply (a fault or an error code)."""
    start = time.monotonic()
    try:
        reply = node_proxy(uri, ANSWER_BOUND).__getattr__(method)(*args)
    except socket.timeout as exc:
        return Answer(False, False, f"{method}: no answer ({exc})", time.monotonic() - start)
    except Exception as exc:  # noqa: BLE001 - a fault is an answer
        return Answer(True, True, f"{type(exc).__name__}: {str(exc)[:300]}", time.monotonic() - start)
    code = reply[0] if isinstance(reply, (list, tuple)) and reply else None
    return Answer(True, code != 1, str(reply)[:300], time.monotonic() - start)
