"""What the ROS core adds for programs written against the published arm_commander.

* :func:`ensure_node`: the published GeneralCommander called ``rospy.init_node`` itself when the
  program had not; the ROS core does the same (anonymous, a name of the caller's choice), with a
  warning saying so.
* :func:`core_for_robot`: ``RosCore.for_robot('ur10')``: the robot config by name
  (:mod:`arm_commander.planning.robot_registry`) and a check that the commander node drives that
  robot (a client of another robot's node would move the wrong arm).
* :func:`invoke_service`: a bounded call of any ROS service (published ``invoke_service``).
* :func:`select_controller`: the driver's controller switch (published ``controller_select``),
  names from the robot config's ``driver`` section.
"""
from __future__ import annotations

import os
import threading
import time
from typing import Any, Dict, Optional, Sequence, Tuple

import rospy

from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.ros.controller_switch import BEST_EFFORT, switch_controllers
from arm_commander.ros.errors import CommanderNodeError
from arm_commander.ros.service_call import call_service
from arm_commander.validation.checks import short_repr

__all__ = ["ensure_node", "core_for_robot", "invoke_service", "select_controller", "core_select_controller",
           "DEFAULT_NODE_NAME"]

#: Node name of a program that did not call rospy.init_node (anonymous: a suffix makes it unique).
DEFAULT_NODE_NAME = "arm_commander_client"


def ensure_node(node_name: Optional[str] = None) -> bool:
    """Initialise this process's ROS node (``node_name``, anonymous) unless it has one already;
    whether it did. Signal handlers are only installed from the main thread (rospy's rule)."""
    if rospy.core.is_initialized():
        return False
    name = node_name or DEFAULT_NODE_NAME
    if not isinstance(name, str) or not name.replace("_", "").isalnum() or name[0].isdigit():
        raise ValueError(f"node_name: {short_repr(name)} is not a ROS node base name (letters, digits, _)")
    main = threading.current_thread() is threading.main_thread()
    rospy.init_node(name, anonymous=True, disable_signals=not main)
    rospy.logwarn(f"RosCore: this program had not called rospy.init_node(); initialised the node "
                  f"{rospy.get_name()} on its behalf (call rospy.init_node('my_node') at its start to choose)")
    return True


def core_for_robot(cls, robot_name: str, *, robot_config_dirs: Optional[Sequence[str]] = None,
                   commander_ns: str = "commander", **options: Any):
    """A ``cls`` (RosCore) connected to the commander node at ``commander_ns`` that drives the
    robot config named ``robot_name``; CommanderNodeError when the node's robot is another."""
    from arm_commander.planning.robot_config import RobotConfig
    from arm_commander.planning.robot_registry import find_robot_config

    wanted = RobotConfig.load(find_robot_config(robot_name, robot_config_dirs))
    core = cls(commander_ns, **options)
    if core._robot_name != wanted.robot_name or tuple(core.joint_names()) != tuple(wanted.joint_names):
        core.shutdown()
        raise CommanderNodeError(f"GeneralCommander({robot_name!r}): the commander node {core.ns} drives robot "
                                 f"{core._robot_name!r}, not {wanted.robot_name!r} ({wanted.source}); start "
                                 f"the node with that robot config or pass commander_ns")
    return core


def core_wait_until_ready(core, timeout: float) -> bool:
    """RosCore.wait_until_ready: ready (joint states, frame registry, move action) and the node
    accepting moves, within ``timeout`` wall s."""
    deadline = time.monotonic() + max(0.0, float(timeout))
    while time.monotonic() < deadline and not rospy.is_shutdown() and not (
            core.is_ready() and core.motion.node_accepts_moves()):
        if core.is_ready():     # only the node's status to wait for (latched, 10 Hz)
            time.sleep(min(0.02, max(0.0, deadline - time.monotonic())))
        core.joint_states.wait_for_sample(-float("inf"), min(0.1, max(0.0, deadline - time.monotonic())))
        core.frames.wait_for_registry(0.05)
    return core.is_ready() and core.motion.node_accepts_moves()


def core_plans_ahead(core) -> bool:
    """RosCore.plans_ahead: from the commander node's params (read once), ``plan_ahead`` not false
    and no ``shared_workspace`` (which refuses plan-only goals)."""
    known = getattr(core, "_plans_ahead", None)
    if known is None:
        known = core._plans_ahead = bool(rospy.get_param(core.ns + "/plan_ahead", True)) and \
            not rospy.get_param(core.ns + "/shared_workspace", "")
    return known


def invoke_service(name: str, service_class: Any, fields: Dict[str, Any], timeout: float) -> Any:
    """The response of service ``name`` called with ``fields`` (waiting for the service and its
    answer within ``timeout`` wall s in all); CommanderNodeError naming the service otherwise."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"invoke_service: ns must be a service name, got {short_repr(name)}")
    request_class = getattr(service_class, "_request_class", None)
    if request_class is None:
        raise TypeError(f"invoke_service: cls must be a ROS service class (e.g. std_srvs.srv.Trigger), "
                        f"got {short_repr(service_class)}")
    try:
        request = request_class(**fields)
    except (TypeError, AttributeError) as exc:
        raise TypeError(f"invoke_service({name!r}): {exc}") from None
    response, why = call_service(name, service_class, request, timeout, what="invoke_service")
    if response is None:
        raise CommanderNodeError(why)
    return response


def core_select_controller(core, servo: bool, timeout: float = 10.0) -> Tuple[bool, str]:
    """RosCore.select_controller: the driver's controller switch, names from the node's robot config."""
    from arm_commander.planning.robot_config import RobotConfig

    path = rospy.get_param(core.ns + "/robot_config", "")
    if not path or not os.path.isfile(path):
        return False, f"robot config {path!r} of {core.ns} not readable here: no driver controller names"
    return select_controller(RobotConfig.load(path).driver, servo, timeout)


def select_controller(driver: DriverInterfaces, servo: bool, timeout: float) -> Tuple[bool, str]:
    """Start the velocity (``servo``) or trajectory controller and stop the other (BEST_EFFORT,
    as the published controller_select: one already in the wanted state is no failure)."""
    if not (driver.switch_controller and driver.trajectory_controller):
        return False, "the robot config's driver has no controller manager (driver.switch_controller)"
    if servo and not driver.velocity_controller:
        return False, "the robot config's driver has no velocity controller (driver.velocity_controller)"
    start, stop = ((driver.velocity_controller, driver.trajectory_controller) if servo
                   else (driver.trajectory_controller, driver.velocity_controller))
    why = switch_controllers(driver, start, stop, BEST_EFFORT, timeout)
    return (False, why) if why else (True, f"controllers: {start} running, {stop or '-'} stopped")
