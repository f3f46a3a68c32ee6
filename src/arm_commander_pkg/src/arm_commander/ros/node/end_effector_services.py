"""End-effector services of the commander node: the robot config's named end-effector commands
(``end_effector_commands``, or the node's ``~end_effector_commands`` parameter) switched through
the driver's ``ur_hardware_interface/set_io`` (ur_msgs/SetIO) and read back from its
``ur_hardware_interface/io_states`` (ur_msgs/IOStates), the interfaces of ur_robot_driver (names:
the robot config's ``driver`` section, ``set_io`` / ``io_states``). The held object is attached
in the node's planning scene (:mod:`arm_commander.moves.end_effector` has the rules).

  ~end_effector/list       (ListEndEffectorCommands)  commands, their states, detaching states, sensors
  ~end_effector/set        (SetEndEffector)           success = valid request; switched = the I/O shows it
  ~end_effector/get_state  (GetEndEffectorState)      the state the outputs show, sensors, attached objects
"""
from __future__ import annotations

import threading
from typing import List, Mapping, Optional, Sequence, Tuple

import rospy
from arm_commander_pkg.msg import EndEffectorCommand as EndEffectorCommandMsg
from arm_commander_pkg.srv import (
    GetEndEffectorState,
    GetEndEffectorStateResponse,
    ListEndEffectorCommands,
    ListEndEffectorCommandsResponse,
    SetEndEffector,
    SetEndEffectorResponse,
)
from ur_msgs.msg import IOStates
from ur_msgs.srv import SetIO, SetIORequest

from arm_commander.moves.end_effector import EndEffectorController, IoReading
from arm_commander.planning.driver_interfaces import DriverInterfaces
from arm_commander.planning.end_effector_config import EndEffectorCommand
from arm_commander.ros.errors import service_handler
from arm_commander.ros.node.group_services import GroupServices
from arm_commander.ros.service_call import call_service


def reading_of(msg: IOStates, stamp: float) -> IoReading:
    """The IoReading of an IOStates message (pins by their ``pin`` field; no flags = unknown)."""
    def by_pin(states, convert) -> tuple:
        values = {int(s.pin): convert(s.state) for s in states}
        return tuple(values.get(i, convert(0)) for i in range(max(values, default=-1) + 1))
    flags = by_pin(msg.flag_states, bool) if msg.flag_states else None
    return IoReading(by_pin(msg.digital_in_states, bool), by_pin(msg.digital_out_states, bool),
                     by_pin(msg.analog_out_states, float), flags, stamp)


class _GroupScene:
    """The controller's scene calls over the node's move group (under the node's scene lock)."""

    def __init__(self, services: "EndEffectorServices"):
        self.s = services

    def attach_object(self, name: str, link: Optional[str] = None, touch_links: Sequence[str] = ()) -> None:
        self.s._change(self.s.group.attach_object, name, link or None, tuple(touch_links), self.s.current_q())

    def detach_object(self, name: str) -> None:
        self.s._change(self.s.group.detach_object, name, self.s.current_q())

    def object_names(self) -> List[str]:
        return self.s.group.object_names()

    def attached_object_names(self) -> List[str]:
        return self.s.group.attached_object_names()


class EndEffectorServices(GroupServices):
    """The end-effector services (see the module docstring). ``commands``: the validated
    commands; ``driver``: the driver's interface names; ``io_timeout``: longest wait for the
    driver's set_io answer and for its io_states to show a switch [wall s]."""

    def __init__(self, names: dict, group, current_q, lock, changed, *, commands: Mapping[str, EndEffectorCommand],
                 driver: DriverInterfaces, io_timeout: float = 2.0) -> None:
        self.driver = driver
        self.io_timeout = float(io_timeout)
        self._reading: Optional[IoReading] = None
        self._reading_lock = threading.Lock()
        self.controller = EndEffectorController(commands, self._set_io, self._read_io, _GroupScene(self),
                                                confirm_timeout=io_timeout,
                                                driver=f"the driver ({driver.set_io or 'no set_io'})")
        if driver.io_states:
            self._sub = rospy.Subscriber(driver.io_states, IOStates, self._on_io, queue_size=5)
        super().__init__(names, group, current_q, lock, changed)

    def _advertise(self, names: dict) -> list:
        return [
            rospy.Service(names["list_end_effector_commands"], ListEndEffectorCommands, self.list_commands),
            rospy.Service(names["set_end_effector"], SetEndEffector, self.set_end_effector),
            rospy.Service(names["get_end_effector_state"], GetEndEffectorState, self.get_state),
        ]

    # ------------------------------------------------------------------ the driver's side
    def _on_io(self, msg: IOStates) -> None:
        reading = reading_of(msg, rospy.get_time())
        with self._reading_lock:
            self._reading = reading

    def _read_io(self) -> Optional[IoReading]:
        with self._reading_lock:
            return self._reading

    def _set_io(self, fun: int, pin: int, state: float) -> Tuple[bool, str]:
        response, why = call_service(self.driver.set_io, SetIO, SetIORequest(fun=fun, pin=pin, state=state),
                                     timeout=self.io_timeout, what="the driver's set_io")
        if response is None:
            return False, why
        return bool(response.success), ("" if response.success else
                                        "the driver answered success = false (SetIO has no reason field: see its log)")

    # ------------------------------------------------------------------ services
    @service_handler(ListEndEffectorCommandsResponse, "list end-effector commands")
    def list_commands(self, _req):
        return {"commands": [EndEffectorCommandMsg(name=c.name, states=list(c.states), detach_states=list(c.detach),
                                                   sensors=list(c.sensors))
                             for c in self.controller.commands.values()]}

    @service_handler(SetEndEffectorResponse, "set end-effector")
    def set_end_effector(self, req):
        self.controller.calls(req.command, req.state)        # unknown command / state: an error answer
        if not self.driver.set_io:
            return {"switched": False, "message": f"{req.command} {req.state}: the driver offers no I/O "
                    "(driver.set_io and driver.io_states are empty); nothing switched"}
        try:
            ok, message = self.controller.switch(req.command, req.state, req.attach_object or None,
                                                 req.link or None, tuple(req.touch_links))
        finally:
            self.changed()   # a client waits for the registry after a set (attached or not)
        (rospy.loginfo if ok else rospy.logwarn)(f"commander: set_end_effector: {message}")
        return {"switched": ok, "message": message}

    @service_handler(GetEndEffectorStateResponse, "get end-effector state")
    def get_state(self, req):
        state = self.controller.state(req.command)
        return {"state": state.state or "", "sensor_names": list(state.sensors),
                "sensor_states": list(state.sensors.values()), "stamp": state.stamp,
                "attached": list(state.attached)}
