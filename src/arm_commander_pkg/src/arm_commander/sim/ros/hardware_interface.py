"""ur_robot_driver's hardware-interface and dashboard interfaces of the sim driver node.

In the arm's namespace, with ur_robot_driver's names (parameters ``~topics/hardware_interface``,
``~topics/dashboard``, ``~topics/speed_scaling``):

  <hw>/robot_mode (ur_dashboard_msgs/RobotMode, latched), <hw>/safety_mode (SafetyMode, latched),
  <hw>/robot_program_running (std_msgs/Bool, latched), speed_scaling_factor (std_msgs/Float64),
  <hw>/io_states (ur_msgs/IOStates), <hw>/set_speed_slider (ur_msgs/SetSpeedSliderFraction),
  <hw>/set_io (ur_msgs/SetIO), <dashboard>/{play, pause, stop, power_on, power_off, brake_release,
  unlock_protective_stop, close_safety_popup, close_popup} (std_srvs/Trigger),
  <dashboard>/{get_robot_mode, get_safety_mode, program_running} (ur_dashboard_msgs queries).

Every service answers from the driver's state lock; none waits for the simulation thread.
"""
from __future__ import annotations

from typing import Optional

import rospy
from std_msgs.msg import Bool, Float64
from std_srvs.srv import Trigger, TriggerResponse
from ur_dashboard_msgs.msg import RobotMode, SafetyMode
from ur_dashboard_msgs.srv import (
    GetRobotMode,
    GetRobotModeResponse,
    GetSafetyMode,
    GetSafetyModeResponse,
    IsProgramRunning,
    IsProgramRunningResponse,
)
from ur_msgs.msg import Analog, Digital, IOStates
from ur_msgs.srv import SetIO, SetIOResponse, SetSpeedSliderFraction, SetSpeedSliderFractionResponse

from arm_commander.sim.config import TopicsConfig
from arm_commander.sim.driver import SimDriver
from arm_commander.sim.io import IOSnapshot
from arm_commander.sim.ur_controller import DASHBOARD_COMMANDS, RobotState
from arm_commander.validation.ros.callbacks import guarded_service


def _join(prefix: str, name: str) -> str:
    return f"{prefix.rstrip('/')}/{name}" if prefix else name


def io_states_msg(io: IOSnapshot) -> IOStates:
    """ur_msgs/IOStates of the pins (analog outputs as currents, inputs as voltages)."""
    msg = IOStates()
    msg.digital_in_states = [Digital(pin=i, state=s) for i, s in enumerate(io.digital_in)]
    msg.digital_out_states = [Digital(pin=i, state=s) for i, s in enumerate(io.digital_out)]
    msg.flag_states = []
    msg.analog_in_states = [Analog(pin=i, domain=Analog.VOLTAGE, state=v) for i, v in enumerate(io.analog_in)]
    msg.analog_out_states = [Analog(pin=i, domain=Analog.CURRENT, state=v) for i, v in enumerate(io.analog_out)]
    return msg


class HardwareInterfaceServer:
    """Publishers and services of ur_hardware_interface and its dashboard client."""

    def __init__(self, driver: SimDriver, topics: TopicsConfig, speed_queue_size: Optional[int] = 20):
        """`speed_queue_size`: of speed_scaling_factor, published at 125 Hz of sim time from the
        simulation thread (None: synchronous, see `SimDriverNode.attach`)."""
        self.driver = driver
        self._speed_msg = Float64()
        hw, dash = topics.hardware_interface, topics.dashboard
        self.robot_mode_pub = rospy.Publisher(_join(hw, "robot_mode"), RobotMode, queue_size=5, latch=True)
        self.safety_mode_pub = rospy.Publisher(_join(hw, "safety_mode"), SafetyMode, queue_size=5, latch=True)
        self.program_pub = rospy.Publisher(_join(hw, "robot_program_running"), Bool, queue_size=5, latch=True)
        self.speed_pub = rospy.Publisher(topics.speed_scaling, Float64, queue_size=speed_queue_size)
        self.io_pub = rospy.Publisher(_join(hw, "io_states"), IOStates, queue_size=5)
        rospy.Service(_join(hw, "set_speed_slider"), SetSpeedSliderFraction, self._on_slider)
        rospy.Service(_join(hw, "set_io"), SetIO, self._on_set_io)
        for command in DASHBOARD_COMMANDS:
            rospy.Service(_join(dash, command), Trigger, self._trigger(command))
        rospy.Service(_join(dash, "get_robot_mode"), GetRobotMode, self._on_get_robot_mode)
        rospy.Service(_join(dash, "get_safety_mode"), GetSafetyMode, self._on_get_safety_mode)
        rospy.Service(_join(dash, "program_running"), IsProgramRunning, self._on_program_running)
        self._last_modes = None

    # ---------------------------------------------------------------- services (any thread)

    def _trigger(self, command: str):
        @guarded_service(TriggerResponse, f"sim_driver: dashboard {command}")
        def handle(_request) -> TriggerResponse:
            ok, answer = self.driver.dashboard(command)
            if not ok:
                rospy.logwarn(f"sim_driver: dashboard {command}: {answer}")
            return TriggerResponse(success=ok, message=answer)
        return handle

    @guarded_service(SetSpeedSliderFractionResponse, "sim_driver: set_speed_slider")
    def _on_slider(self, request) -> SetSpeedSliderFractionResponse:
        ok, message = self.driver.set_speed_slider(request.speed_slider_fraction)
        if not ok:
            rospy.logwarn(f"sim_driver: set_speed_slider: {message}")
        return SetSpeedSliderFractionResponse(success=ok)

    @guarded_service(SetIOResponse, "sim_driver: set_io")
    def _on_set_io(self, request) -> SetIOResponse:
        ok, message = self.driver.set_io(request.fun, request.pin, request.state)
        if not ok:
            rospy.logerr(f"sim_driver: set_io: {message}")
        return SetIOResponse(success=ok)

    @guarded_service(GetRobotModeResponse, "sim_driver: get_robot_mode")
    def _on_get_robot_mode(self, _request) -> GetRobotModeResponse:
        mode = self.driver.robot_state.modes.robot_mode
        return GetRobotModeResponse(robot_mode=RobotMode(mode=int(mode)), answer=f"Robotmode: {mode.name}",
                                    success=True)

    @guarded_service(GetSafetyModeResponse, "sim_driver: get_safety_mode")
    def _on_get_safety_mode(self, _request) -> GetSafetyModeResponse:
        mode = self.driver.robot_state.modes.safety_mode
        return GetSafetyModeResponse(safety_mode=SafetyMode(mode=int(mode)), answer=f"Safetymode: {mode.name}",
                                     success=True)

    @guarded_service(IsProgramRunningResponse, "sim_driver: program_running")
    def _on_program_running(self, _request) -> IsProgramRunningResponse:
        running = self.driver.robot_state.modes.program_running
        return IsProgramRunningResponse(answer=f"Program running: {str(running).lower()}",
                                        program_running=running, success=True)

    # ---------------------------------------------------------------- driver output (sim thread)

    def publish_state(self, state: RobotState) -> None:
        """Mode topics on change (latched)."""
        m = state.modes
        key = (m.robot_mode, m.safety_mode, m.program_running)
        if key == self._last_modes:
            return
        self._last_modes = key
        self.robot_mode_pub.publish(RobotMode(mode=int(m.robot_mode)))
        self.safety_mode_pub.publish(SafetyMode(mode=int(m.safety_mode)))
        self.program_pub.publish(Bool(data=m.program_running))

    def publish_speed_scaling(self, factor: float) -> None:
        if self.speed_pub.get_num_connections():   # serialised at once: one message object reused
            self._speed_msg.data = factor
            self.speed_pub.publish(self._speed_msg)

    def publish_io(self, io: IOSnapshot) -> None:
        self.io_pub.publish(io_states_msg(io))
