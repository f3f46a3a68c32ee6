"""The watchdog for orphaned goals of our action servers (ROS side of `validation/owner_watch.py`):
the sim driver's trajectory goals, the commander's move and servo goals.

The owner of a FollowJointTrajectory goal is the node that sent it: rospy stamps the received
ActionGoal with the connection header's ``callerid``. A wall-clock thread (``rate`` Hz, never
the physics loop) probes every owner of an active goal:

1. the owner's node API (XML-RPC ``getPid``, ``probe_timeout`` wall seconds, the URI looked up
   from the master once per goal): connection refused = the process is gone (SIGKILL, crash,
   clean exit), GONE at once; a timeout = UNKNOWN;
2. the action's status publisher: an owner that was subscribed to ``<action>/status`` and no
   longer is has gone (a clean shutdown closes the connection);
3. a master that no longer knows the node: GONE; a master that does not answer: UNKNOWN.

Goals whose owner is GONE, or UNKNOWN for ``unresponsive_timeout`` s, are stopped with the
cancel ramp and ABORTED with the reason ("the goal's owner /commander is gone (its node API
... refused the connection)"). Detection latency after a SIGKILL: one watchdog period (0.1 s at
10 Hz) plus the probe (a refused loopback connection takes well under 10 ms); the
rostest_commander_liveness rostest measures it end to end.
"""
from __future__ import annotations

import http.client
import threading
import time
import xmlrpc.client
from typing import Callable, Dict, Hashable, Optional, Set

import rosgraph
import rospy

from arm_commander.validation.owner_watch import Liveness, OwnerWatch, Verdict

__all__ = ["OwnerProbe", "OrphanWatchdog", "goal_owner", "node_proxy"]


def goal_owner(handle) -> str:
    """The node that sent the goal of an actionlib ServerGoalHandle ("" when rospy did not record
    it): rospy stamps each received message with its connection header's ``callerid``."""
    header = getattr(getattr(handle, "goal", None), "_connection_header", None) or {}
    return str(header.get("callerid", ""))


class _TimeoutTransport(xmlrpc.client.Transport):
    """xmlrpc transport whose connection has a timeout (the stdlib's has none)."""

    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def node_proxy(uri: str, timeout: float) -> xmlrpc.client.ServerProxy:
    """An XML-RPC proxy of a ROS node or master API whose calls time out after ``timeout`` s
    (the stdlib's never do: a hung node would hang the caller)."""
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout), allow_none=True)


class OwnerProbe:
    """Probes one node name: master lookup (cached per URI), node API ping, status connection."""

    def __init__(self, status_publisher: rospy.Publisher, timeout: float = 0.5) -> None:
        self._status = status_publisher
        self.timeout = timeout
        self._uris: Dict[str, str] = {}
        self._seen_on_status: Set[str] = set()
        self._me = rospy.get_name()

    def forget(self, owner: str) -> None:
        """Drop cached knowledge of ``owner`` (its goals ended): a restarted node of the same name
        is a new owner."""
        self._uris.pop(owner, None)
        self._seen_on_status.discard(owner)

    def _lookup(self, owner: str) -> "str | Verdict":
        uri = self._uris.get(owner)
        if uri:
            return uri
        try:
            code, message, uri = node_proxy(rosgraph.get_master_uri(), self.timeout).lookupNode(self._me, owner)
        except (OSError, http.client.HTTPException, xmlrpc.client.Error) as exc:
            return Verdict(Liveness.UNKNOWN, f"the master did not answer: {exc}")
        if code != 1:
            return Verdict(Liveness.GONE, f"the master does not know the node: {message}")
        self._uris[owner] = uri
        return uri

    def __call__(self, owner: str) -> Verdict:
        if owner == self._me:
            return Verdict(Liveness.ALIVE)
        connected = self._status.impl.has_connection(owner)
        if connected:
            self._seen_on_status.add(owner)
        elif owner in self._seen_on_status:
            return Verdict(Liveness.GONE, "it left the action's status topic")
        uri = self._lookup(owner)
        if isinstance(uri, Verdict):
            return uri
        try:
            node_proxy(uri, self.timeout).getPid(self._me)
        except ConnectionRefusedError:
            return Verdict(Liveness.GONE, f"its node API {uri} refused the connection")
        except (OSError, http.client.HTTPException, xmlrpc.client.Error) as exc:
            return Verdict(Liveness.UNKNOWN, f"its node API {uri} did not answer: {type(exc).__name__}: {exc}")
        return Verdict(Liveness.ALIVE)


class OrphanWatchdog:
    """The wall-clock thread that aborts goals whose owner is gone (see the module docstring)."""

    def __init__(self, probe: OwnerProbe, abort: Callable[[Hashable, str], None], *, rate: float = 10.0,
                 unresponsive_timeout: float = 3.0, name: str = "sim_driver: trajectory") -> None:
        self._name = name
        self.watch = OwnerWatch(unresponsive_timeout)
        self._probe = probe
        self._abort = abort
        self._period = 1.0 / rate
        self._owners: Dict[Hashable, str] = {}
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._loop, name="orphan-watchdog", daemon=True)
        self._thread.start()

    def track(self, goal_id: Hashable, owner: Optional[str]) -> None:
        if owner:
            with self._lock:
                self._owners[goal_id] = owner
            self.watch.track(goal_id, owner)

    def forget(self, goal_id: Hashable) -> None:
        self.watch.forget(goal_id)
        with self._lock:
            owner = self._owners.pop(goal_id, None)
            still = owner in self._owners.values()
        if owner and not still:
            self._probe.forget(owner)

    def _loop(self) -> None:
        while not rospy.is_shutdown():
            time.sleep(self._period)  # wall time: the watchdog must not stop with a stopped clock
            if not len(self.watch):
                continue
            try:
                for goal_id, reason in self.watch.check(self._probe, time.monotonic()):
                    rospy.logwarn(f"{self._name} goal {goal_id} orphaned: {reason}; stopping")
                    self._abort(goal_id, reason)
            except Exception as exc:  # the watchdog must survive a probe's surprise
                rospy.logerr_throttle(10.0, f"{self._name}: orphan watchdog failed: {type(exc).__name__}: {exc}")
