"""What a mission runner, a rostest or a benchmark watches of an arm over ROS.

`ArmObserver` subscribes the arm's joint states (motion intervals, velocities, rest), the
driver's safety mode (protective stops and e-stops), the driver's trajectory action goals and
results (their planned durations, how many were sent) and, optionally, the latched topics an
application publishes its results on (typed messages: the latest of each is kept). Its callbacks only record; the
queries copy under a lock. `wait_for` is the one wall-clock bounded poll those programs share.

Names are ur_robot_driver's (relative: resolved in the caller's namespace) unless given.
"""
from __future__ import annotations

import math
import threading
import time
from typing import Any, Callable, Dict, Mapping, Optional, Tuple

import numpy as np

MOVING_VELOCITY = 1e-3      # rad/s: a joint state with any joint faster counts as motion

__all__ = ["ArmObserver", "MOVING_VELOCITY", "wait_for"]


def wait_for(predicate: Callable[[], bool], timeout: float, interval: float = 0.02) -> bool:
    """Poll `predicate` until it is true or `timeout` wall seconds passed; its last value."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


class ArmObserver:
    """Records joint states, non-NORMAL safety modes, trajectory goals and an application's topics.

    ``topics`` maps a key to (topic, message class), e.g. ``{"report": ("pick_report",
    PickReport)}``; the latest message of each is ``latest(key)``."""

    def __init__(self, joint_states: str = "joint_states", safety_mode: str = "ur_hardware_interface/safety_mode",
                 trajectory_action: str = "scaled_pos_joint_traj_controller/follow_joint_trajectory",
                 topics: Optional[Mapping[str, Tuple[str, Any]]] = None) -> None:
        import rospy
        from control_msgs.msg import FollowJointTrajectoryActionGoal, FollowJointTrajectoryActionResult
        from sensor_msgs.msg import JointState
        from ur_dashboard_msgs.msg import SafetyMode
        self._rospy = rospy
        self._lock = threading.Lock()
        self.latest_joint_state: Any = None
        self.motion_time = 0.0             # sim s with some joint faster than MOVING_VELOCITY
        self._last_stamp: Optional[float] = None
        self._last_moving = False
        self.stops: list = []              # (stamp, mode name, message) of non-NORMAL statuses
        self.trajectories: dict = {}       # goal id -> {"planned": s, "start": stamp, "result": code}
        self._latest: Dict[str, Any] = {}
        self._subs = [
            rospy.Subscriber(joint_states, JointState, self._on_joint_state, queue_size=50),
            rospy.Subscriber(safety_mode, SafetyMode, self._on_safety_mode, queue_size=20),
            rospy.Subscriber(trajectory_action + "/goal", FollowJointTrajectoryActionGoal, self._on_traj_goal,
                             queue_size=20),
            rospy.Subscriber(trajectory_action + "/result", FollowJointTrajectoryActionResult, self._on_traj_result,
                             queue_size=20),
        ]
        for key, (topic, msg_class) in (topics or {}).items():
            self._subs.append(rospy.Subscriber(topic, msg_class, self._on_latest, callback_args=key, queue_size=5))

    # -- callbacks ------------------------------------------------------------------------
    def _on_joint_state(self, msg: Any) -> None:
        stamp = msg.header.stamp.to_sec()
        moving = bool(msg.velocity) and max(abs(v) for v in msg.velocity) > MOVING_VELOCITY
        with self._lock:
            if self._last_stamp is not None and stamp > self._last_stamp and (moving or self._last_moving):
                self.motion_time += stamp - self._last_stamp
            self._last_stamp, self._last_moving = stamp, moving
            self.latest_joint_state = msg

    def _on_safety_mode(self, msg: Any) -> None:
        from arm_commander.moves.robot_state import SAFETY_MODES, RobotState

        reason = RobotState(safety_mode=int(msg.mode)).blocking_reason()
        if reason:
            with self._lock:
                self.stops.append((self._rospy.get_time(), SAFETY_MODES.get(int(msg.mode), str(msg.mode)), reason))

    def _on_traj_goal(self, msg: Any) -> None:
        points = msg.goal.trajectory.points
        planned = points[-1].time_from_start.to_sec() if points else 0.0
        with self._lock:
            self.trajectories[msg.goal_id.id] = {"planned": planned, "start": msg.header.stamp.to_sec(),
                                                 "result": None}

    def _on_traj_result(self, msg: Any) -> None:
        with self._lock:
            entry = self.trajectories.setdefault(msg.status.goal_id.id, {"planned": 0.0, "start": None})
            entry["result"] = msg.result.error_code
            entry["status"] = msg.status.status

    def _on_latest(self, msg: Any, key: str) -> None:
        with self._lock:
            self._latest[key] = msg

    # -- queries --------------------------------------------------------------------------
    def latest(self, key: str) -> Any:
        """The latest message on the topic of ``key`` (None before the first)."""
        with self._lock:
            return self._latest.get(key)

    def joint_positions(self) -> Optional[np.ndarray]:
        with self._lock:
            msg = self.latest_joint_state
        return None if msg is None else np.asarray(msg.position, dtype=float)

    def max_joint_speed(self) -> float:
        with self._lock:
            msg = self.latest_joint_state
        return math.inf if msg is None or not msg.velocity else max(abs(v) for v in msg.velocity)

    def at_rest(self) -> bool:
        return self.max_joint_speed() < MOVING_VELOCITY

    def wait_at_rest(self, target: Optional[np.ndarray], timeout: float, tolerance: float = 0.02) -> bool:
        """Wait at most ``timeout`` wall s for the arm at rest (and within ``tolerance`` rad of
        ``target`` in every joint, unless None)."""
        def ok() -> bool:
            q = self.joint_positions()
            if q is None or not self.at_rest():
                return False
            return target is None or (q.shape == np.shape(target)
                                      and float(np.max(np.abs(q - np.asarray(target)))) <= tolerance)
        return wait_for(ok, timeout, 0.1)

    def protective_stops(self) -> list:
        with self._lock:
            return list(self.stops)

    def snapshot(self) -> dict:
        """Counters to difference over a task: motion time, trajectories and their planned time."""
        with self._lock:
            trajs = dict(self.trajectories)
            return {"motion_time": self.motion_time, "trajectory_ids": set(trajs),
                    "trajectory_time": sum(t["planned"] for t in trajs.values())}

    @staticmethod
    def difference(before: dict, after: dict) -> dict:
        return {"motion_time": after["motion_time"] - before["motion_time"],
                "trajectory_time": after["trajectory_time"] - before["trajectory_time"],
                "trajectories": len(after["trajectory_ids"] - before["trajectory_ids"])}

    def shutdown(self) -> None:
        for sub in self._subs:
            sub.unregister()
