"""The controller manager of the simulated UR driver, without ROS.

Controllers as ur_robot_driver's bringup loads them: the trajectory controller (running at
start) and the joint group velocity controller (loaded, not started) claim the same joints, so
they are exclusive; the joint state and speed scaling state controllers always run.
`switch` follows controller_manager's SwitchController: STRICT fails on an unknown controller,
on starting a running one or stopping one that is not running; BEST_EFFORT skips those; a switch
that would leave both claiming controllers running fails (a resource conflict) and changes
nothing. Like ur_robot_driver's controller_stopper, `program_stopped` stops the claiming
controllers and `program_started` restarts those it stopped.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

BEST_EFFORT = 1
STRICT = 2


@dataclass
class Controller:
    """One loaded controller; `state` is "initialized" (never started), "running" or "stopped"."""

    name: str
    type: str
    hardware_interface: str
    claims_joints: bool
    state: str = "initialized"


@dataclass(frozen=True)
class ControllerInfo:
    """A ListControllers entry."""

    name: str
    state: str
    type: str
    hardware_interface: str
    resources: Tuple[str, ...]


class ControllerManager:
    """Which controller owns the joints. Not thread-safe (the driver's state lock guards it)."""

    def __init__(self, joints: Sequence[str], trajectory: str, velocity: str,
                 always_running: Sequence[str] = ("joint_state_controller", "speed_scaling_state_controller")):
        self.joints = tuple(joints)
        self.trajectory, self.velocity = trajectory, velocity
        self.controllers: Dict[str, Controller] = {
            trajectory: Controller(trajectory, "position_controllers/ScaledJointTrajectoryController",
                                   "scaled_controllers::ScaledPositionJointInterface", True, "running"),
            velocity: Controller(velocity, "velocity_controllers/JointGroupVelocityController",
                                 "hardware_interface::VelocityJointInterface", True),
        }
        for name in always_running:
            kind = _STATE_TYPES.get(name, "joint_state_controller/JointStateController")
            self.controllers[name] = Controller(name, kind, "hardware_interface::JointStateInterface", False, "running")
        self._stopped_by_program: List[str] = []

    def running(self, name: str) -> bool:
        """Whether controller `name` runs."""
        c = self.controllers.get(name)
        return c is not None and c.state == "running"

    @property
    def active(self) -> str:
        """The claiming controller that runs ("" if none)."""
        for c in self.controllers.values():
            if c.claims_joints and c.state == "running":
                return c.name
        return ""

    def list(self) -> List[ControllerInfo]:
        """Every loaded controller."""
        return [ControllerInfo(c.name, c.state, c.type, c.hardware_interface,
                               self.joints if c.claims_joints else ())
                for c in self.controllers.values()]

    def switch(self, start: Sequence[str], stop: Sequence[str],
               strictness: int) -> Tuple[bool, str, List[str], List[str]]:
        """(ok, message, stopped, started); on failure nothing changes."""
        if strictness not in (0, BEST_EFFORT, STRICT):
            # A bad code is refused rather than taken as BEST_EFFORT (ros_control would): the caller
            # meant something we cannot know.
            return False, (f"strictness {strictness!r} is not BEST_EFFORT ({BEST_EFFORT}) or STRICT ({STRICT}) "
                           "(0 = BEST_EFFORT)"), [], []
        if strictness == 0:
            strictness = BEST_EFFORT  # controller_manager defaults an unset strictness to BEST_EFFORT
        to_stop, to_start = [], []
        for name in stop:
            c = self.controllers.get(name)
            if c is None or c.state != "running":
                why = "no controller with this name exists" if c is None else "it is not running"
                if strictness == STRICT:
                    return False, f"Could not stop controller with name '{name}' because {why}", [], []
                continue
            to_stop.append(name)
        for name in start:
            c = self.controllers.get(name)
            if c is None or (c.state == "running" and name not in to_stop):
                why = "no controller with this name exists" if c is None else "it is already running"
                if strictness == STRICT:
                    return False, f"Could not start controller with name '{name}' because {why}", [], []
                continue
            to_start.append(name)
        after = {n for n, c in self.controllers.items() if c.claims_joints and c.state == "running"}
        after = (after - set(to_stop)) | {n for n in to_start if self.controllers[n].claims_joints}
        if len(after) > 1:
            return False, (f"Could not switch controllers, due to resource conflict: {sorted(after)} "
                           f"would all claim {list(self.joints)}"), [], []
        for name in to_stop:
            self.controllers[name].state = "stopped"
        for name in to_start:
            self.controllers[name].state = "running"
        return True, f"stopped {to_stop}, started {to_start}", to_stop, to_start

    def program_stopped(self) -> List[str]:
        """controller_stopper: stop the claiming controllers; the names it stopped."""
        stopped = [c.name for c in self.controllers.values() if c.claims_joints and c.state == "running"]
        for name in stopped:
            self.controllers[name].state = "stopped"
        if stopped:
            self._stopped_by_program = stopped
        return stopped

    def program_started(self) -> List[str]:
        """controller_stopper: restart what `program_stopped` stopped (unless another claims)."""
        names, self._stopped_by_program = self._stopped_by_program, []
        if self.active:
            return []
        for name in names:
            self.controllers[name].state = "running"
        return names


_STATE_TYPES = {"joint_state_controller": "joint_state_controller/JointStateController",
                "speed_scaling_state_controller": "scaled_controllers/SpeedScalingStateController"}
