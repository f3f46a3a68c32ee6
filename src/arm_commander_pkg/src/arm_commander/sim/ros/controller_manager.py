"""controller_manager's services and the velocity controller's command topic of the sim node.

  <controller_manager>/switch_controller (controller_manager_msgs/SwitchController),
  <controller_manager>/list_controllers (ListControllers),
  <velocity_command> (std_msgs/Float64MultiArray, rad/s in the controller's joint order).

Answers come from the driver's state lock; the hand-over of the joints happens on the
simulation thread at its next step.
"""
from __future__ import annotations

import rospy
from controller_manager_msgs.msg import ControllerState, HardwareInterfaceResources
from controller_manager_msgs.srv import (
    ListControllers,
    ListControllersResponse,
    SwitchController,
    SwitchControllerResponse,
)
from std_msgs.msg import Float64MultiArray

from arm_commander.sim.config import TopicsConfig
from arm_commander.sim.driver import SimDriver
from arm_commander.validation.ros.callbacks import guarded_service


def _join(prefix: str, name: str) -> str:
    return f"{prefix.rstrip('/')}/{name}" if prefix else name


class ControllerManagerServer:
    """switch_controller, list_controllers and the velocity command subscriber."""

    def __init__(self, driver: SimDriver, topics: TopicsConfig):
        self.driver = driver
        cm = topics.controller_manager
        rospy.Service(_join(cm, "switch_controller"), SwitchController, self._on_switch)
        rospy.Service(_join(cm, "list_controllers"), ListControllers, self._on_list)
        rospy.Subscriber(topics.velocity_command, Float64MultiArray, self._on_velocity, queue_size=10)

    @guarded_service(SwitchControllerResponse, "sim_driver: switch_controller")
    def _on_switch(self, request) -> SwitchControllerResponse:
        ok, message = self.driver.switch_controllers(request.start_controllers, request.stop_controllers,
                                                     request.strictness)
        (rospy.loginfo if ok else rospy.logerr)(f"sim_driver: switch_controller: {message}")
        return SwitchControllerResponse(ok=ok)

    @guarded_service(ListControllersResponse, "sim_driver: list_controllers")
    def _on_list(self, _request) -> ListControllersResponse:
        states = []
        for c in self.driver.list_controllers():
            claimed = [HardwareInterfaceResources(hardware_interface=c.hardware_interface,
                                                  resources=list(c.resources))] if c.resources else []
            states.append(ControllerState(name=c.name, state=c.state, type=c.type, claimed_resources=claimed))
        return ListControllersResponse(controller=states)

    def _on_velocity(self, msg: Float64MultiArray) -> None:
        ok, message = self.driver.velocity_command(msg.data)
        if not ok:
            rospy.logerr_throttle(1.0, f"sim_driver: {message}")
