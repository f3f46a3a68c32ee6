"""The driver's controller switches, for the commander node (bounded service calls).

:func:`switch_controllers` is one ``controller_manager/switch_controller`` call;
:func:`restore_trajectory_controller` makes the trajectory controller the running one again
(``controller_manager/list_controllers``, next to switch_controller, then a BEST_EFFORT switch
when needed): after a stop during servo, ur_robot_driver's controller stopper stops the
velocity controller and restarts it on ``play``, and every trajectory would be rejected.
"""
from __future__ import annotations

from typing import Optional, Set, Tuple

from controller_manager_msgs.srv import ListControllers, SwitchController, SwitchControllerRequest

from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.ros.service_call import call_service

__all__ = ["switch_controllers", "running_controllers", "restore_trajectory_controller", "list_controllers_name",
           "STRICT", "BEST_EFFORT"]

STRICT, BEST_EFFORT = SwitchControllerRequest.STRICT, SwitchControllerRequest.BEST_EFFORT


def list_controllers_name(driver: DriverInterfaces) -> str:
    """The list_controllers service next to the driver's switch_controller ("" = none)."""
    if not driver.switch_controller:
        return ""
    head, _, _ = driver.switch_controller.rpartition("/")
    return f"{head}/list_controllers" if head else "list_controllers"


def switch_controllers(driver: DriverInterfaces, start: str, stop: str, strictness: int, timeout: float) -> str:
    """One controller switch (start ``start``, stop ``stop``; "" = none), waiting and calling
    within ``timeout`` wall seconds; why it failed ("" = done)."""
    word = "STRICT" if strictness == STRICT else "BEST_EFFORT"
    request = SwitchControllerRequest(start_controllers=[start] if start else [],
                                      stop_controllers=[stop] if stop else [],
                                      strictness=strictness, start_asap=False, timeout=timeout)
    response, why = call_service(driver.switch_controller, SwitchController, request, timeout,
                                 what="controller_manager switch_controller")
    if response is None:
        return f"switching the controllers (start {start or '-'}, stop {stop or '-'}, {word}) failed: {why}"
    if not response.ok:
        return f"{driver.switch_controller} refused to start {start or '-'} and stop {stop or '-'} ({word})"
    return ""


def running_controllers(driver: DriverInterfaces, timeout: float) -> Tuple[Optional[Set[str]], str]:
    """The names of the controllers running now, or (None, why not)."""
    response, why = call_service(list_controllers_name(driver), ListControllers, None, timeout,
                                 what="controller_manager list_controllers")
    if response is None:
        return None, why
    return {c.name for c in response.controller if c.state == "running"}, ""


def restore_trajectory_controller(driver: DriverInterfaces, timeout: float) -> Tuple[bool, str]:
    """Make the trajectory controller the running one (stop the velocity controller if it runs),
    bounded by ``timeout`` wall seconds: (ok, what was done)."""
    if not (driver.switch_controller and driver.trajectory_controller):
        return True, "no controller manager configured"
    running, why = running_controllers(driver, timeout / 2)
    if running is None:
        return False, f"could not check the controllers: {why}"
    traj, vel = driver.trajectory_controller, driver.velocity_controller
    if traj in running and (not vel or vel not in running):
        return True, f"controllers: {traj} running"
    why = switch_controllers(driver, "" if traj in running else traj, vel if vel and vel in running else "",
                             BEST_EFFORT, timeout / 2)
    if why:
        return False, why
    return True, f"controllers: switched back to {traj}" + (f" (stopped {vel})" if vel in running else "")
