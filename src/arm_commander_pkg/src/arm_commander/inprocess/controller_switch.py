"""The controller switch of the in-process core over the SimDriver's controller manager (the
velocity controller for servo moves, back to the trajectory controller after a reset's play).
A mixin of InProcessCore."""
from __future__ import annotations

from typing import Any, Tuple

__all__ = ["InProcessControllerSwitch"]


class InProcessControllerSwitch:
    """``select_controller`` and its helpers over ``self.driver`` (a SimDriver)."""

    driver: Any

    def select_controller(self, servo: bool, timeout: float = 10.0) -> Tuple[bool, str]:
        """The sim driver's controller switch (velocity controller for ``servo``)."""
        c = self.driver.controllers
        wanted = c.velocity if servo else c.trajectory
        why = self._switch(velocity=bool(servo))
        return (False, why) if why else (True, f"controllers: {wanted} running")

    def _switch(self, velocity: bool) -> str:
        """The sim's controller switch to (velocity=True, STRICT) or from the velocity controller
        (BEST_EFFORT: after a stop during servo the controller stopper already stopped it)."""
        c = self.driver.controllers
        start, stop = (c.velocity, c.trajectory) if velocity else (c.trajectory, c.velocity)
        ok, message = self.driver.switch_controllers([start], [stop], 2 if velocity else 1)
        return "" if ok else f"switching the controllers (start {start}, stop {stop}) failed: {message}"

    def _restore_trajectory_controller(self) -> Tuple[bool, str]:
        """After a reset's play: the trajectory controller running again, the velocity one not."""
        c = self.driver.controllers
        running = {info.name for info in self.driver.list_controllers() if info.state == "running"}
        if c.trajectory in running and c.velocity not in running:
            return True, f"controllers: {c.trajectory} running"
        why = self._switch(velocity=False)
        return (False, why) if why else (True, f"controllers: switched back to {c.trajectory}")
