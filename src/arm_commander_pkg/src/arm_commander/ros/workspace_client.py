"""The commander node's client of the ``workspace_arbiter`` node, with the interface of
:class:`~arm_commander.planning.shared_workspace.SharedWorkspace` that the move pipeline uses
(:class:`~arm_commander.moves.shared_moves.WorkspaceGate`): ``version``, ``wait_for_change``,
``obstacles_for``, ``reserve`` (a Reservation, or WorkspaceConflict naming the arm in the way),
``release``, ``blocking_arm``, ``arms``. The arbiter follows the arms' joint states itself, so
``register`` and ``update_state`` do nothing here.

Every call is bounded (``timeout`` wall seconds); an arbiter that does not answer makes
``obstacles_for`` / ``reserve`` raise RuntimeError naming it (the move fails, nothing moves).
"""
from __future__ import annotations

import threading
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np
import rospy
from arm_commander_pkg.srv import GetWorkspaceObstacles, ReleaseMotion, ReserveMotion
from std_msgs.msg import UInt64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from arm_commander.moves.shared_moves import WorkspaceGate
from arm_commander.planning.collision.shapes import Sphere, WorldBody
from arm_commander.planning.shared_workspace import Reservation, WorkspaceConflict, wait_for_version
from arm_commander.ros.service_call import CallTimeout, bounded

__all__ = ["WorkspaceClient", "workspace_gate"]


class WorkspaceClient:
    """SharedWorkspace's interface over the arbiter ``namespace`` (e.g. ``/workspace_arbiter``)."""

    def __init__(self, namespace: str, joint_names: Sequence[str], timeout: float = 10.0) -> None:
        ns = namespace.rstrip("/")
        self.namespace = ns
        self.joint_names = tuple(joint_names)
        self.timeout = float(timeout)
        self._cond = threading.Condition()
        self._version = 0
        self._arms: set = set()
        self._found: set = set()      # the services found once (looked up again after a failure)
        self._reserve = rospy.ServiceProxy(f"{ns}/reserve", ReserveMotion)
        self._release = rospy.ServiceProxy(f"{ns}/release", ReleaseMotion)
        self._obstacles = rospy.ServiceProxy(f"{ns}/obstacles", GetWorkspaceObstacles)
        self._sub = rospy.Subscriber(f"{ns}/changes", UInt64, self._on_change, queue_size=5)

    # ------------------------------------------------------------------ changes
    def _on_change(self, msg: UInt64) -> None:
        with self._cond:
            self._version = int(msg.data)
            self._cond.notify_all()

    @property
    def version(self) -> int:
        with self._cond:
            return self._version

    def wait_for_change(self, timeout: float, since: Optional[int] = None) -> bool:
        """Wait at most ``timeout`` wall seconds for the arbiter's change count to differ from ``since``."""
        return wait_for_version(self._cond, lambda: self._version, timeout, since)

    # ------------------------------------------------------------------ calls
    def _call(self, proxy, what: str, *args):
        try:
            # Looking the service up costs a master call and a connection: once, until a call fails.
            if what not in self._found:
                proxy.wait_for_service(self.timeout)
                self._found.add(what)
            # rospy's call itself has no timeout: a hung arbiter must not hang the move thread
            # (nor the release at the end of every move).
            return bounded(lambda: proxy(*args), self.timeout, f"the arbiter's {what} service")
        except (rospy.ROSException, rospy.ServiceException, CallTimeout) as exc:
            self._found.discard(what)
            raise RuntimeError(f"workspace arbiter {self.namespace}: {what} failed: {exc}") from None

    def obstacles_for(self, arm: str) -> List[WorldBody]:
        """The other arms as planning-scene spheres (in ``arm``'s planning frame)."""
        resp = self._call(self._obstacles, "obstacles", arm)
        if not resp.success:
            raise RuntimeError(f"workspace arbiter {self.namespace}: obstacles: {resp.message}")
        bodies = []
        for name, c, r in zip(resp.names, resp.centres, resp.radii, strict=True):
            pose = np.eye(4)
            pose[:3, 3] = (c.x, c.y, c.z)
            bodies.append(WorldBody(name, Sphere(float(r)), pose))
            self._arms.add(name.split("/", 1)[0])
        with self._cond:
            if resp.version > self._version:
                self._version = int(resp.version)
        return bodies

    def reserve(self, arm: str, path_q, margin: float = 0.0) -> Reservation:
        Q = np.asarray(path_q, dtype=float)
        traj = JointTrajectory(joint_names=list(self.joint_names),
                               points=[JointTrajectoryPoint(positions=list(q)) for q in Q])
        resp = self._call(self._reserve, "reserve", arm, traj, float(margin))
        if resp.granted:
            return Reservation(resp.reservation_id, arm, np.zeros((0, 3)), np.zeros(0))
        if resp.blocking_arm:
            self._arms.add(resp.blocking_arm)
            raise WorkspaceConflict(arm, resp.blocking_arm, resp.distance, "", float("nan"), message=resp.message)
        raise RuntimeError(f"workspace arbiter {self.namespace}: reserve: {resp.message}")

    def release(self, arm: str, reservation_id: str) -> bool:
        return bool(self._call(self._release, "release", arm, reservation_id).success)

    def blocking_arm(self, message: str, arm: str) -> Optional[str]:
        """The other arm whose obstacle a planning failure names (``<other>/...``), if any."""
        for other in sorted(self._arms):
            if other != arm and f"{other}/" in message:
                return other
        return None

    def arms(self) -> Tuple[str, ...]:
        return tuple(sorted(self._arms))

    def register(self, arm: str, sphere_model) -> None:
        """Nothing: the arbiter registers the arms of its configuration."""

    def update_state(self, arm: str, q, wait: bool = True) -> bool:
        """Nothing: the arbiter follows the arms' joint states itself."""
        return True

    def close(self) -> None:
        self._sub.unregister()
        for proxy in (self._reserve, self._release, self._obstacles):
            proxy.close()


def workspace_gate(namespace: str, arm: str, joint_names: Sequence[str], wait_timeout: float,
                   sphere_model: Any = None) -> WorkspaceGate:
    """The move pipeline's gate for arm ``arm`` through the arbiter ``namespace`` (a name relative
    to the node's namespace, as ROS resolves it); ``sphere_model``: the arm's (its stream zones'
    margins)."""
    return WorkspaceGate(WorkspaceClient(rospy.resolve_name(namespace), joint_names), arm, wait_timeout,
                         sphere_model=sphere_model)
