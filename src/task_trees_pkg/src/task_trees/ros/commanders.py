"""Commander factories for the generic task server node (param ~commander_factory).

* `inprocess_commander(**options)`: a GeneralCommander over an InProcessCore (planning library
  and the PyBullet SimDriver in the node's own process; no commander node, no driver node).
* `ros_commander(**options)`: a GeneralCommander over the ROS core, a client of the commander
  node of launch/commander.launch / launch/arm.launch.

Named `ros_*` because the ROS core needs rospy; the in-process one does not, but lives here so
that the node's commander choice is one parameter.
"""
from __future__ import annotations

import threading
import time
from typing import Any, Optional, Sequence

import rospy
from sensor_msgs.msg import JointState

from arm_commander.api.general_commander import GeneralCommander


def inprocess_commander(*, robot_config: str = "", cell: str = "", cell_arg: str = "", sim_config: str = "",
                        real_time_factor: Optional[float] = None, initial_positions: Optional[Sequence[float]] = None,
                        name: str = "arm", command_timeout: float = 600.0, ready_timeout: float = 120.0,
                        velocity_scaling: Optional[float] = None, acceleration_scaling: Optional[float] = None
                        ) -> GeneralCommander:
    """A GeneralCommander over a new InProcessCore. Empty `robot_config` / `sim_config` take the
    in-process core's defaults (its robot config and config/sim_driver.yaml); `cell` is a cell
    description YAML path, a 'module:function' factory (called with `cell_arg`), or '' for the
    robot alone. `velocity_scaling` / `acceleration_scaling`: None keeps the robot config's
    default scaling (0.1 unless it says otherwise)."""
    from arm_commander.inprocess.core import InProcessCore

    core = InProcessCore(robot_config or None, cell or None, cell_arg=cell_arg, sim_config=sim_config or None,
                         real_time_factor=real_time_factor, initial_positions=initial_positions,
                         ready_timeout=ready_timeout)
    commander = GeneralCommander(core, name=name, command_timeout=command_timeout)
    commander.set_scaling(velocity_scaling, acceleration_scaling)
    return commander


def ros_commander(**options: Any) -> GeneralCommander:
    """A GeneralCommander over the ROS core (client of the commander node)."""
    try:
        from arm_commander.ros.client_core import RosCore
    except ImportError as exc:
        raise RuntimeError("the ROS core of the commander (arm_commander.ros.client_core) is not available "
                           f"({exc}); use commander_factory:=task_trees.ros.commanders:inprocess_commander") from exc
    name = options.pop("name", "arm")
    command_timeout = float(options.pop("command_timeout", 600.0))
    scaling = options.pop("velocity_scaling", None), options.pop("acceleration_scaling", None)
    commander = GeneralCommander(RosCore(**options), name=name, command_timeout=command_timeout)
    commander.set_scaling(*scaling)   # None: the robot config's default scaling (0.1 unless it says otherwise)
    return commander


class JointStatePublisher:
    """Publishes the joint states of a core's buffer (an in-process core: the node owns the sim)
    as sensor_msgs/JointState on `topic`, at most every `min_period` wall seconds. Stamps are
    robot time. The buffer listener runs in the sim thread and only publishes (non-blocking)."""

    def __init__(self, core: Any, topic: str, min_period: float = 0.02) -> None:
        buffer = getattr(core, "joint_states", None)
        if buffer is None or not hasattr(buffer, "add_listener"):
            raise ValueError(f"joint state publisher: core {type(core).__name__} has no joint-state buffer")
        self._pub = rospy.Publisher(topic, JointState, queue_size=10)
        self._min_period = float(min_period)
        self._last = 0.0
        self._lock = threading.Lock()
        self._remove = buffer.add_listener(self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        now = time.monotonic()
        with self._lock:
            if now - self._last < self._min_period:
                return
            self._last = now
        msg = JointState(name=list(sample.names), position=list(sample.position), velocity=list(sample.velocity))
        msg.header.stamp = rospy.Time.from_sec(max(0.0, float(sample.time)))
        try:
            self._pub.publish(msg)
        except rospy.ROSException:
            pass   # shutting down

    def stop(self) -> None:
        self._remove()
        self._pub.unregister()
