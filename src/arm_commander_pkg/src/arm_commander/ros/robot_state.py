"""The UR driver's robot state and its reset, for the commander node.

:class:`RobotStateSubscriber` feeds a :class:`~arm_commander.moves.robot_state.RobotStateMonitor`
from the driver's topics (names from the robot config's ``driver`` section; an empty name is not
subscribed): ``ur_hardware_interface/robot_mode`` (ur_dashboard_msgs/RobotMode),
``ur_hardware_interface/safety_mode`` (ur_dashboard_msgs/SafetyMode),
``ur_hardware_interface/robot_program_running`` (std_msgs/Bool), ``speed_scaling_factor``
(std_msgs/Float64). Callbacks only store (a non-finite speed scaling is refused, logged
naming the topic); each subscribed topic is expected (a move is held back with "no robot state
on <topic>" until its first message).

:func:`reset_robot` is what the teach pendant's operator does after a protective stop, through
the dashboard: ``dashboard/unlock_protective_stop`` when the safety mode is PROTECTIVE_STOP,
then ``dashboard/play`` when the program is not running (the real robot needs it), waiting
(bounded) until the robot state shows the robot ready again, then (after a play) back to the
trajectory controller if the controller stopper restarted another
(:func:`~arm_commander.ros.controller_switch.restore_trajectory_controller`). Every service call
is bounded (:func:`~arm_commander.ros.service_call.call_service`).
"""
from __future__ import annotations

import time
from typing import List, Optional, Tuple

import rospy
from std_msgs.msg import Bool, Float64
from std_srvs.srv import Trigger
from ur_dashboard_msgs.msg import RobotMode, SafetyMode

from arm_commander.moves.robot_state import RobotStateMonitor, reset_sequence
from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.ros.controller_switch import restore_trajectory_controller
from arm_commander.ros.service_call import call_service

__all__ = ["RobotStateSubscriber", "reset_robot"]


class RobotStateSubscriber:
    """Subscribes the driver's state topics into ``monitor`` (see the module docstring)."""

    def __init__(self, names: DriverInterfaces, monitor: Optional[RobotStateMonitor] = None) -> None:
        self.names = names
        self.monitor = monitor if monitor is not None else RobotStateMonitor()
        m = self.monitor
        self._subs: List[rospy.Subscriber] = []

        def sub(name: str, msg_type, fn) -> None:
            if name:
                self._subs.append(rospy.Subscriber(name, msg_type, fn, queue_size=10))

        def scaling(msg) -> None:
            refused = m.update(speed_scaling=float(msg.data))
            if refused:
                rospy.logwarn_throttle(5.0, f"commander: {refused}")
        m.expect(**{field: rospy.resolve_name(name) if name else ""
                    for field, name in (("robot_mode", names.robot_mode), ("safety_mode", names.safety_mode),
                                        ("program_running", names.program_running),
                                        ("speed_scaling", names.speed_scaling))})
        sub(names.robot_mode, RobotMode, lambda msg: m.update(robot_mode=int(msg.mode)))
        sub(names.safety_mode, SafetyMode, lambda msg: m.update(safety_mode=int(msg.mode)))
        sub(names.program_running, Bool, lambda msg: m.update(program_running=bool(msg.data)))
        sub(names.speed_scaling, Float64, scaling)

    def topics(self) -> List[str]:
        return [s.resolved_name for s in self._subs]

    def shutdown(self) -> None:
        for s in self._subs:
            s.unregister()


def _trigger(name: str, timeout: float) -> Tuple[bool, str]:
    """Call a std_srvs/Trigger dashboard service, waiting for it and its answer at most
    ``timeout`` wall seconds in all."""
    answer, why = call_service(name, Trigger, None, timeout, what="the dashboard")
    if answer is None:
        return False, why
    return bool(answer.success), f"{rospy.resolve_name(name)}: {answer.message}"


def reset_robot(names: DriverInterfaces, monitor: RobotStateMonitor, timeout: float = 10.0) -> Tuple[bool, str]:
    """Unlock a protective stop and play the program if it stopped, through the dashboard
    services (:func:`~arm_commander.moves.robot_state.reset_sequence`), then back to the
    trajectory controller if needed; (ok, what was done)."""
    deadline = time.monotonic() + timeout
    services = {"unlock_protective_stop": names.unlock_protective_stop, "play": names.play}

    def call(command: str) -> Tuple[bool, str]:
        return _trigger(services[command], max(0.1, deadline - time.monotonic()))

    def restore(budget: float) -> Tuple[bool, str]:
        # The controller stopper restarts its controllers on the same program-running edge: let it.
        time.sleep(min(0.5, budget / 4))
        return restore_trajectory_controller(names, max(0.1, budget - min(0.5, budget / 4)))
    return reset_sequence(monitor, call, timeout, can_unlock=bool(names.unlock_protective_stop),
                          can_play=bool(names.play),
                          restore_controllers=restore if names.switch_controller else None)
