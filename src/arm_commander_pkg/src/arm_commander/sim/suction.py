"""A suction gripper in the simulator: a sim plug-in (``arm_commander.sim.suction:suction_plugin``).

A real suction cup on a UR is switched by a digital output (a vacuum valve) and reports through
a digital input (a vacuum switch). The plug-in plays both: every physics step it reads the
output pin; while the vacuum is on and nothing is held, a dynamic body (mass > 0) whose surface
is within ``max_gap`` of the cup and whose face normal is within ``max_tilt_deg`` of the tool
axis is grasped: a PyBullet fixed constraint holds it at its current pose relative to the cup,
and the sensor input goes on. Vacuum off removes the constraint (the object falls or rests where
it is) and the sensor goes off. A grasp can fail: each switching-on draws once from a seeded
generator and misses with ``failure_probability`` (for tests of a retry), besides missing when
misaligned or too far.

Contacts of the cup's rigid group (the cup, the flange it sits on) with a dynamic body, and of
any robot link with the held body, are no protective stops (the cup is compliant, the held
object is part of the tool); contacts of the rest of the arm still are.

Configured from the cell description's extras under ``suction`` (pins are ur_msgs/SetIO's)::

    suction:
      cup_link: suction_cup        # the robot link of the cup (its collision shape touches)
      tool_frame: suction_tip      # z out of the cup, at its lip
      vacuum_output: 0             # digital output that switches the vacuum
      sensor_input: 0              # digital input of the vacuum sensor
      max_gap: 0.005               # m between the lip and the object's surface
      max_tilt_deg: 10.0
      failure_probability: 0.0
      seed: 0
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from arm_commander.sim.contacts import rigid_groups
from arm_commander.sim.plugins import robot_link
from arm_commander.validation.config_loader import ConfigError, from_mapping, spec

__all__ = ["SuctionConfig", "SuctionGripper", "suction_plugin", "SUCTION_EXTRA"]

#: The key of the cell description's extras the plug-in reads.
SUCTION_EXTRA = "suction"


@dataclass(frozen=True)
class SuctionConfig:
    """The suction gripper (see the module docstring)."""

    cup_link: str = "suction_cup"
    tool_frame: str = "suction_tip"
    vacuum_output: int = spec(0, non_negative=True, maximum=17)
    sensor_input: int = spec(0, non_negative=True, maximum=17)
    max_gap: float = spec(0.005, non_negative=True, maximum=0.05)
    max_tilt_deg: float = spec(10.0, non_negative=True, maximum=90.0)
    failure_probability: float = spec(0.0, unit_interval=True)
    seed: int = 0
    hold_force: float = spec(500.0, positive=True)    # N the constraint may apply


@dataclass(frozen=True)
class Grasp:
    """The body held: its id, name (the world's body name) and the sim time it was picked."""

    body: int
    name: str
    time: float


class SuctionGripper:
    """The plug-in (hooks ``after_world_built``, ``before_step``, ``contact_allowed``).

    A robot plug-in (``per_robot``): in a world of several robots, each robot that has the cup
    link (``cup_link`` or its prefixed name, e.g. ``arm2_suction_cup``) runs its own gripper on
    its own I/O; the others have none (`applies_to`).

    State readable from any thread: `held` (a Grasp or None), `attempts`, `misses`.
    """

    per_robot = True

    def __init__(self, config: SuctionConfig):
        self.config = config
        self._rng = np.random.default_rng(config.seed)
        self._lock = threading.Lock()
        self._world: Any = None
        self._tool_frame = config.tool_frame
        self._cup = -2
        self._tip = -2
        self._group: set = set()
        self._constraint: Optional[int] = None
        self._held: Optional[Grasp] = None
        self._vacuum = False
        self._doomed = False        # this switching-on draws a miss
        self.attempts = 0
        self.misses = 0

    # ------------------------------------------------------------------ state
    @property
    def held(self) -> Optional[Grasp]:
        """What the cup holds now (None if nothing)."""
        with self._lock:
            return self._held

    # ------------------------------------------------------------------ hooks
    def applies_to(self, world: Any) -> bool:
        """Whether the robot of `world` has the cup link (with or without its prefix)."""
        return robot_link(world, self.config.cup_link) is not None

    def after_world_built(self, world: Any, bodies: Any) -> None:
        cfg = self.config
        links: Dict[str, str] = {}
        for key, link in (("cup_link", cfg.cup_link), ("tool_frame", cfg.tool_frame)):
            found = robot_link(world, link)
            if found is None:
                raise ConfigError(f"suction.{key}: the robot has no link {link!r} "
                                  f"(links: {', '.join(sorted(world.link_index))})")
            links[key] = found
        self._world = world
        self._tool_frame = links["tool_frame"]
        self._cup, self._tip = world.link_index[links["cup_link"]], world.link_index[links["tool_frame"]]
        group = rigid_groups(world)
        self._group = {world.link_name[i] for i, g in group.items() if g == group[self._cup]}

    def contact_allowed(self, robot_link: str, body_id: int) -> bool:
        held = self._held
        if held is not None and body_id == held.body:
            return True
        return robot_link in self._group and self._dynamic(body_id)

    def before_step(self, world: Any, time: float, dt: float, io: Any) -> None:
        cfg = self.config
        vacuum = bool(io.digital_out[cfg.vacuum_output])
        if vacuum and not self._vacuum:
            self._doomed = bool(self._rng.random() < cfg.failure_probability)
            self.attempts += 1
        if not vacuum and self._vacuum and self._held is None:
            self.misses += 1    # switched off without having held anything
        self._vacuum = vacuum
        if self._held is not None and (not vacuum or not self._exists(self._held.body)):
            self._release()
        elif vacuum and self._held is None and not self._doomed:
            self._try_grasp(time)
        io.digital_in[cfg.sensor_input] = self._held is not None

    # ------------------------------------------------------------------ grasping
    def _dynamic(self, body: int) -> bool:
        # Not cached: PyBullet reuses the ids of removed bodies.
        try:
            return float(self._world.client.getDynamicsInfo(body, -1)[0]) > 0.0
        except Exception:  # a body removed meanwhile (pybullet.error): nothing to hold
            return False

    def _exists(self, body: int) -> bool:
        c = self._world.client
        return any(c.getBodyUniqueId(i) == body for i in range(c.getNumBodies()))

    def _candidate(self) -> Optional[Tuple[int, float]]:
        """(body, gap) of the nearest dynamic body within the gap of the cup and aligned."""
        w, cfg = self._world, self.config
        c = w.client
        _, rotation = w.link_pose(self._tool_frame)
        axis = rotation[:, 2]
        best: Optional[Tuple[int, float]] = None
        for i in range(c.getNumBodies()):
            body = c.getBodyUniqueId(i)
            if body == w.robot or not self._dynamic(body):
                continue
            for point in c.getClosestPoints(w.robot, body, cfg.max_gap, linkIndexA=self._cup):
                gap = max(0.0, float(point[8]))
                normal_on_body = np.asarray(point[7], dtype=float)  # from the body towards the cup
                tilt = math.degrees(math.acos(float(np.clip(-normal_on_body @ axis, -1.0, 1.0))))
                if tilt <= cfg.max_tilt_deg and (best is None or gap < best[1]):
                    best = (body, gap)
        return best

    def _try_grasp(self, time: float) -> None:
        found = self._candidate()
        if found is None:
            return
        body = found[0]
        w = self._world
        c = w.client
        # Constraint frames are given in the centres of mass frames: the link's (getLinkState's
        # first pose) and the body base's (getBasePositionAndOrientation is that frame).
        state = c.getLinkState(w.robot, self._cup, computeForwardKinematics=True)
        inv_pos, inv_orn = c.invertTransform(state[0], state[1])
        obj_pos, obj_orn = c.getBasePositionAndOrientation(body)
        rel_pos, rel_orn = c.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
        constraint = c.createConstraint(w.robot, self._cup, body, -1, c.JOINT_FIXED, [0, 0, 0],
                                        parentFramePosition=rel_pos, childFramePosition=[0, 0, 0],
                                        parentFrameOrientation=rel_orn, childFrameOrientation=[0, 0, 0, 1])
        c.changeConstraint(constraint, maxForce=self.config.hold_force)
        with self._lock:
            self._constraint = constraint
            self._held = Grasp(body, w.body_names.get(body, f"body {body}"), time)

    def _release(self) -> None:
        c = self._world.client
        if self._constraint is not None:
            try:
                c.removeConstraint(self._constraint)
            except Exception:  # the body went with its constraint (pybullet.error)
                pass
        with self._lock:
            self._constraint = None
            self._held = None


def suction_plugin(cell: Optional[Any]) -> SuctionGripper:
    """The plug-in factory: its config from ``cell.extras['suction']`` (defaults without it)."""
    extras = dict(getattr(cell, "extras", {}) or {}) if cell is not None else {}
    source = getattr(cell, "source", "<cell>")
    raw = extras.get(SUCTION_EXTRA) or {}
    return SuctionGripper(from_mapping(SuctionConfig, raw, source=source, path=f"extras.{SUCTION_EXTRA}"))
