"""The workspace arbiter node (``rosrun arm_commander_pkg workspace_arbiter``): one
:class:`~arm_commander.planning.shared_workspace.SharedWorkspace` for the arms of a cell, so each
arm's commander plans around the others and never into their reserved motions.

It knows each arm's sphere model (from its robot config: the prefixed robots of a shared cell
carry their base pose in the URDF) and follows each arm's joint states. The commander nodes use
it through :class:`~arm_commander.ros.workspace_client.WorkspaceClient` (commander param
``shared_workspace`` = this node's name).

Services (private names):
  ~reserve   (ReserveMotion)         reserve an arm's planned trajectory, or refuse naming the arm in the way
  ~release   (ReleaseMotion)         the motion is over
  ~obstacles (GetWorkspaceObstacles) the other arms' spheres + reserved sweeps for one arm's planning
Topics:
  ~changes      (std_msgs/UInt64, latched)  the change count: a reservation, release, or an arm moved
  ~min_distance (std_msgs/Float64)          closest approach between the arms' sphere models now [m]

A reservation whose owner (the node that called ~reserve) is gone is released (the orphan
watchdog of the action servers, :mod:`arm_commander.validation.ros.goal_owners`): a killed
commander does not block the other arms.

Parameters (private):
  arms ([])          list of {name, robot_config, joint_states (default <namespace or name>/joint_states)}
  arms_file ("")     or a YAML file with such an ``arms:`` list (other keys of an entry are ignored:
                     the same file can configure the sim driver); relative robot_config paths are
                     relative to the file; package:// URLs are accepted
  padding (0.05), planning_inflation (0.04), max_obstacles (160), sweep_step (0.03)  the
                     SharedWorkspace's options [m]
  min_distance_rate (10.0) [Hz of wall time]; 0 = not published
"""
from __future__ import annotations

import dataclasses
import os
import sys
import threading
from typing import Any, Dict, List

import numpy as np
import rospy
from arm_commander_pkg.srv import (
    GetWorkspaceObstacles,
    GetWorkspaceObstaclesResponse,
    ReleaseMotion,
    ReleaseMotionResponse,
    ReserveMotion,
    ReserveMotionResponse,
)
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, UInt64

from arm_commander.api.joint_states import JointStateSample
from arm_commander.moves.shared_moves import StateFeed
from arm_commander.planning.arm_spheres import SphereModel
from arm_commander.planning.robot_config import RobotConfig
from arm_commander.planning.shared_workspace import SharedWorkspace, WorkspaceConflict
from arm_commander.ros.convert import joint_vector
from arm_commander.validation.config_loader import from_mapping, read_yaml_file, spec
from arm_commander.validation.package_paths import resolve_resource_path
from arm_commander.validation.ros.callbacks import guarded_service
from arm_commander.validation.ros.goal_owners import OrphanWatchdog, OwnerProbe

__all__ = ["ArmEntry", "ArbiterParams", "WorkspaceArbiter", "main"]


@dataclasses.dataclass
class ArmEntry:
    """One arm of the cell."""

    name: str = spec(non_empty=True)
    robot_config: str = spec(non_empty=True)
    joint_states: str = ""


@dataclasses.dataclass
class ArbiterParams:
    """The node's private parameters (see the module docstring)."""

    arms: List[ArmEntry] = dataclasses.field(default_factory=list)
    arms_file: str = ""
    padding: float = spec(0.05, non_negative=True)
    planning_inflation: float = spec(0.04, non_negative=True)
    max_obstacles: int = spec(160, positive=True)
    sweep_step: float = spec(0.03, positive=True)
    min_distance_rate: float = spec(10.0, non_negative=True)

    def arm_entries(self) -> List[ArmEntry]:
        """``arms`` plus the arms of ``arms_file``; ValueError naming a bad or repeated entry."""
        entries = list(self.arms)
        if self.arms_file:
            path = resolve_resource_path(self.arms_file, "arms_file")
            data = read_yaml_file(path, error=ValueError, what="arms file")
            if not isinstance(data, dict) or not isinstance(data.get("arms"), list):
                raise ValueError(f"{path}: expected a mapping with an 'arms' list")
            for i, raw in enumerate(data["arms"]):
                if not isinstance(raw, dict):
                    raise ValueError(f"{path}: arms[{i}]: expected a mapping, got {raw!r}")
                keep = {k: raw[k] for k in ("name", "robot_config", "joint_states") if k in raw}
                if not keep.get("joint_states") and raw.get("namespace"):
                    keep["joint_states"] = f"{str(raw['namespace']).rstrip('/')}/joint_states"
                entry = from_mapping(ArmEntry, keep, source=f"{path}: arms[{i}]")
                config = entry.robot_config
                if not config.startswith(("package://", "file://", "/")):
                    config = os.path.join(os.path.dirname(os.path.abspath(path)), config)
                entries.append(dataclasses.replace(entry, robot_config=config))
        names = [e.name for e in entries]
        if len(entries) < 1:
            raise ValueError("no arms: give the param 'arms' or 'arms_file'")
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"arms: repeated names {repeated}")
        return entries


class WorkspaceArbiter:
    """The node's services and topics over one SharedWorkspace (see the module docstring)."""

    def __init__(self, params: ArbiterParams) -> None:
        self.ws = SharedWorkspace(params.padding, planning_inflation=params.planning_inflation,
                                  max_obstacles=params.max_obstacles, sweep_step=params.sweep_step)
        self.joints: Dict[str, tuple] = {}
        self.frames: Dict[str, str] = {}
        self._subscribers = []
        for entry in params.arm_entries():
            config = RobotConfig.load(resolve_resource_path(entry.robot_config, f"arm {entry.name} robot_config"))
            robot = config.robot_model()
            self.ws.register(entry.name, SphereModel.from_robot(robot))
            self.joints[entry.name] = tuple(robot.joint_names)
            self.frames[entry.name] = robot.base_frame
            feed = StateFeed(self.ws, entry.name, robot.joint_names)
            topic = entry.joint_states or f"/{entry.name}/joint_states"
            self._subscribers.append(rospy.Subscriber(topic, JointState, self._on_joint_state(feed), queue_size=5))
        self._changes = rospy.Publisher("~changes", UInt64, queue_size=1, latch=True)
        self._distance = rospy.Publisher("~min_distance", Float64, queue_size=1)
        self._owners = OrphanWatchdog(OwnerProbe(self._changes), self._orphaned, name="workspace_arbiter")
        self._held: Dict[str, str] = {}       # reservation id -> arm
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.services = [rospy.Service("~reserve", ReserveMotion, self.reserve),
                         rospy.Service("~release", ReleaseMotion, self.release),
                         rospy.Service("~obstacles", GetWorkspaceObstacles, self.obstacles)]
        self._threads = [threading.Thread(target=self._publish_changes, name="arbiter-changes", daemon=True)]
        if params.min_distance_rate > 0:
            self._threads.append(threading.Thread(target=self._publish_distance, args=(params.min_distance_rate,),
                                                  name="arbiter-distance", daemon=True))
        for t in self._threads:
            t.start()

    # ------------------------------------------------------------------ inputs
    @staticmethod
    def _on_joint_state(feed: StateFeed):
        def callback(msg: JointState) -> None:
            stamp = msg.header.stamp.to_sec() if msg.header.stamp else 0.0
            feed(JointStateSample(stamp, tuple(msg.name), tuple(msg.position), tuple(msg.velocity)))
        return callback

    def _arm(self, name: str) -> str:
        if name not in self.joints:
            raise ValueError(f"unknown arm {name!r} (known: {sorted(self.joints)})")
        return name

    # ------------------------------------------------------------------ services
    @guarded_service(ReserveMotionResponse, "workspace_arbiter: reserve")
    def reserve(self, req):
        arm = self._arm(req.arm)
        traj = req.trajectory
        if not traj.points:
            return ReserveMotionResponse(granted=False, message="reserve: the trajectory has no points")
        Q = np.stack([joint_vector(traj.joint_names, p.positions, self.joints[arm], f"trajectory point {i}")
                      for i, p in enumerate(traj.points)])
        try:
            res = self.ws.reserve(arm, Q, margin=float(req.margin))
        except WorkspaceConflict as exc:
            return ReserveMotionResponse(granted=False, blocking_arm=exc.blocking_arm, distance=exc.distance,
                                         message=str(exc))
        # The new reservation replaced the arm's earlier ones (one motion at a time; a stream zone
        # renews itself so): forget them, or the owner watchdog would track them for ever.
        current = set(self.ws.reservations(arm))
        with self._lock:
            replaced = [rid for rid, a in self._held.items() if a == arm and rid not in current]
            self._held[res.id] = arm
        for rid in replaced:
            self._forget(rid)
        owner = str((getattr(req, "_connection_header", None) or {}).get("callerid", ""))
        self._owners.track(res.id, owner)
        return ReserveMotionResponse(granted=True, reservation_id=res.id, message=f"{arm}: reserved {res.id}")

    @guarded_service(ReleaseMotionResponse, "workspace_arbiter: release")
    def release(self, req):
        arm = self._arm(req.arm)
        released = self.ws.release(arm, req.reservation_id)
        self._forget(req.reservation_id)
        return ReleaseMotionResponse(success=released, message=(f"{arm}: released {req.reservation_id}" if released
                                     else f"{arm}: {req.reservation_id!r} was not held"))

    @guarded_service(GetWorkspaceObstaclesResponse, "workspace_arbiter: obstacles")
    def obstacles(self, req):
        arm = self._arm(req.arm)
        version = self.ws.version
        bodies = self.ws.obstacles_for(arm)
        return GetWorkspaceObstaclesResponse(
            success=True, message=f"{len(bodies)} obstacles", frame_id=self.frames[arm],
            names=[b.name for b in bodies], centres=[Point(*b.pose[:3, 3]) for b in bodies],
            radii=[b.shape.radius for b in bodies], version=version)

    def _forget(self, reservation_id: str) -> None:
        with self._lock:
            self._held.pop(reservation_id, None)
        self._owners.forget(reservation_id)

    def _orphaned(self, reservation_id: Any, reason: str) -> None:
        with self._lock:
            arm = self._held.get(reservation_id)
        if arm is not None and self.ws.release(arm, reservation_id):
            rospy.logwarn(f"workspace_arbiter: released {reservation_id} of {arm}: {reason}")
        self._forget(reservation_id)

    # ------------------------------------------------------------------ outputs
    def _publish_changes(self) -> None:
        last = None
        while not self._stop.is_set() and not rospy.is_shutdown():
            version = self.ws.version
            if version != last:
                self._changes.publish(UInt64(version))
                last = version
            self.ws.wait_for_change(0.5, version)

    def _publish_distance(self, rate: float) -> None:
        while not self._stop.wait(1.0 / rate) and not rospy.is_shutdown():
            gap = self.ws.min_distance()[0]
            if np.isfinite(gap):
                self._distance.publish(Float64(gap))

    def shutdown(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(2.0)


def main() -> int:
    """Entry point of nodes/workspace_arbiter."""
    rospy.init_node("workspace_arbiter")
    try:
        params = from_mapping(ArbiterParams, rospy.get_param("~", {}), source=f"{rospy.get_name()} private parameters")
        node = WorkspaceArbiter(params)
    except (ValueError, OSError) as exc:
        rospy.logfatal(f"workspace_arbiter cannot start: {exc}")
        return 1
    rospy.on_shutdown(node.shutdown)
    rospy.loginfo(f"workspace_arbiter: arms {sorted(node.joints)}, padding {params.padding} m")
    rospy.spin()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
