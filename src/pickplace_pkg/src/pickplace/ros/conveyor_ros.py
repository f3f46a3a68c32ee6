"""The conveyor's ROS interfaces, in the sim driver's process (a driver ``ros_plugins`` entry:
``pickplace.ros.conveyor_ros:conveyor_ros``).

  service     conveyor/set_speed (pickplace_pkg/SetConveyorSpeed): 0 stops, at most max_speed
  subscribes  conveyor/speed_command (std_msgs/Float64): the same, for a topic-driven setpoint
  publishes   conveyor/state (pickplace_pkg/ConveyorState) at state_rate
              sim/object_truth (pickplace_pkg/DetectedObjects) at truth_rate: the TRUE poses of
              the objects (top face centre, in the world), for scoring perception only

Names and rates are the driver node's private parameters under ``~plugin_params/conveyor`` (keys of
:class:`ConveyorRosConfig`), resolved in the node's namespace. Callbacks only hand the value
to the conveyor (thread-safe, never blocking); the publishers run in their own threads paced
by ROS time (sim time under /use_sim_time).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import rospy
from geometry_msgs.msg import Pose, Vector3
from pickplace_pkg.msg import ConveyorState, DetectedObject, DetectedObjects
from pickplace_pkg.srv import SetConveyorSpeed, SetConveyorSpeedResponse
from std_msgs.msg import Float64

from arm_commander.geometry.transforms import matrix_to_pose
from arm_commander.validation.config_loader import from_mapping, spec
from arm_commander.validation.ros.callbacks import guarded_service
from pickplace.conveyor import Conveyor, ConveyorCounts, ObjectTruth

__all__ = ["ConveyorRos", "ConveyorRosConfig", "conveyor_ros", "state_msg", "truth_msg"]


@dataclass(frozen=True)
class ConveyorRosConfig:
    """The ``~plugin_params/conveyor`` parameters of the driver node."""

    set_speed_service: str = "conveyor/set_speed"
    speed_command_topic: str = "conveyor/speed_command"
    state_topic: str = "conveyor/state"
    truth_topic: str = "sim/object_truth"
    frame_id: str = "world"
    state_rate: float = spec(10.0, positive=True, maximum=100.0)
    truth_rate: float = spec(10.0, non_negative=True, maximum=100.0)   # 0: no truth topic


def state_msg(stamp: rospy.Time, counts: ConveyorCounts) -> ConveyorState:
    """pickplace_pkg/ConveyorState of the conveyor's counts."""
    msg = ConveyorState(speed=counts.speed, running=counts.running, spawned=counts.spawned,
                        on_belt=counts.on_belt, rejected=counts.rejected, in_bin=counts.in_bin,
                        dropped=counts.dropped)
    msg.header.stamp = stamp
    return msg


def truth_msg(stamp: rospy.Time, frame_id: str, objects: Sequence[ObjectTruth]) -> DetectedObjects:
    """pickplace_pkg/DetectedObjects of the true objects (on the belt, held or moving)."""
    msg = DetectedObjects()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    for o in objects:
        if o.where == "in_bin":
            continue
        position, quaternion = matrix_to_pose(o.top_pose)
        d = DetectedObject(id=o.id, child_frame_id=o.name, shape=o.shape, colour=o.colour, confidence=1.0,
                           observations=1, yaw_rate=o.yaw_rate)
        d.header.stamp, d.header.frame_id = rospy.Time.from_sec(o.time) if stamp.is_zero() else stamp, frame_id
        d.pose = Pose()
        d.pose.position.x, d.pose.position.y, d.pose.position.z = (float(v) for v in position)
        d.pose.orientation.x, d.pose.orientation.y, d.pose.orientation.z, d.pose.orientation.w = \
            (float(v) for v in quaternion)
        d.linear_velocity = Vector3(*(float(v) for v in o.linear_velocity))
        d.size = Vector3(*(float(v) for v in o.size))
        msg.objects.append(d)
    return msg


class ConveyorRos:
    """The interfaces of one Conveyor (see the module docstring)."""

    def __init__(self, conveyor: Conveyor, config: ConveyorRosConfig, stamp: Callable[[float], rospy.Time]):
        self.conveyor = conveyor
        self.config = config
        self._stamp = stamp
        self._stop = threading.Event()
        self.state_pub = rospy.Publisher(config.state_topic, ConveyorState, queue_size=5)
        self.truth_pub = rospy.Publisher(config.truth_topic, DetectedObjects, queue_size=5) \
            if config.truth_rate > 0 else None
        self.service = rospy.Service(config.set_speed_service, SetConveyorSpeed, self._on_set_speed)
        rospy.Subscriber(config.speed_command_topic, Float64, self._on_speed_command, queue_size=10)
        threading.Thread(target=self._loop, args=(config.state_rate, self._publish_state),
                         name="conveyor-state", daemon=True).start()
        if self.truth_pub is not None:
            threading.Thread(target=self._loop, args=(config.truth_rate, self._publish_truth),
                             name="conveyor-truth", daemon=True).start()

    @guarded_service(SetConveyorSpeedResponse, "conveyor: set_speed")
    def _on_set_speed(self, request) -> SetConveyorSpeedResponse:
        ok, message = self.conveyor.set_speed(request.speed)
        if not ok:
            rospy.logwarn(f"conveyor: set_speed refused: {message}")
        return SetConveyorSpeedResponse(success=ok, message=message)

    def _on_speed_command(self, msg: Float64) -> None:
        ok, message = self.conveyor.set_speed(msg.data)
        if not ok:
            rospy.logwarn(f"conveyor: {self.config.speed_command_topic}: {message}")

    def _publish_state(self) -> None:
        counts = self.conveyor.state()
        self.state_pub.publish(state_msg(self._stamp(counts.time), counts))

    def _publish_truth(self) -> None:
        objects = self.conveyor.true_objects()
        time = objects[0].time if objects else self.conveyor.state().time
        if self.truth_pub is not None:
            self.truth_pub.publish(truth_msg(self._stamp(time), self.config.frame_id, objects))

    def _loop(self, rate: float, publish: Callable[[], None]) -> None:
        period = rospy.Duration.from_sec(1.0 / rate)
        while not (self._stop.is_set() or rospy.is_shutdown()):
            try:
                rospy.sleep(period)
            except (rospy.ROSInterruptException, rospy.ROSTimeMovedBackwardsException):
                if rospy.is_shutdown():
                    return
                continue
            try:
                publish()
            except Exception as exc:  # noqa: BLE001 - logged; the loop goes on
                rospy.logerr_throttle(10.0, f"conveyor: publishing failed: {exc}")

    def shutdown(self) -> None:
        """Stop the publishing threads and the service."""
        self._stop.set()
        self.service.shutdown("sim driver shutting down")


def conveyor_ros(driver: Any, plugins: Sequence[Any]) -> ConveyorRos:
    """The ``ros_plugins`` factory: the interfaces of the Conveyor among ``plugins``."""
    conveyor = next((p for p in plugins if isinstance(p, Conveyor)), None)
    if conveyor is None:
        raise ValueError("pickplace.ros.conveyor_ros: no conveyor among the sim plug-ins "
                         "(cell_config:=pickplace.cell:cell_description names it)")
    config = from_mapping(ConveyorRosConfig, rospy.get_param("~plugin_params/conveyor", {}),
                          source=f"{rospy.get_name()} private parameters", path="plugin_params.conveyor")
    use_sim_time = bool(rospy.get_param("/use_sim_time", False))

    def stamp(sim_time: float) -> rospy.Time:
        return rospy.Time.from_sec(sim_time) if use_sim_time else rospy.Time.now()
    return ConveyorRos(conveyor, config, stamp)
