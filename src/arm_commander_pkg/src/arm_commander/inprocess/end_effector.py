"""End-effector commands of the in-process core: the robot config's ``end_effector_commands``
switched by ``SimDriver.set_io`` and read back from its I/O snapshot, the held object attached in
the core's planning scene (:mod:`arm_commander.moves.end_effector`). A mixin of InProcessCore."""
from __future__ import annotations

import threading
from typing import Dict, List, Optional, Sequence, Tuple

from arm_commander.api.end_effector import EndEffectorState
from arm_commander.moves.end_effector import EndEffectorController, IoReading

__all__ = ["InProcessEndEffector"]


class InProcessEndEffector:
    """The CommanderCore end-effector calls over ``self.driver`` (a SimDriver) and the core's
    scene; the controller is built on first use (after the driver)."""

    _eef_lock = threading.Lock()
    _eef: Optional[EndEffectorController] = None

    def _end_effector(self) -> EndEffectorController:
        with self._eef_lock:
            if self._eef is None:
                driver = self.driver  # type: ignore[attr-defined]
                self._eef = EndEffectorController(self.robot_config.end_effector_commands,  # type: ignore[attr-defined]
                                                  driver.set_io, self._io_reading, self,  # type: ignore[arg-type]
                                                  driver="the simulated driver")
            return self._eef

    def _io_reading(self) -> IoReading:
        io = self.driver.io_states()  # type: ignore[attr-defined]
        return IoReading(tuple(io.digital_in), tuple(io.digital_out), tuple(io.analog_out), None,
                         self.robot_time())  # type: ignore[attr-defined]

    def end_effector_commands(self) -> Dict[str, List[str]]:
        return self._end_effector().list()

    def set_end_effector(self, command: str, state: str, attach_object: Optional[str] = None,
                         link: Optional[str] = None, touch_links: Sequence[str] = ()) -> Tuple[bool, str]:
        return self._end_effector().switch(command, state, attach_object, link, touch_links)

    def end_effector_state(self, command: str) -> EndEffectorState:
        return self._end_effector().state(command)
