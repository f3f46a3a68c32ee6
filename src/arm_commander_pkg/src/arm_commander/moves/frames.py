"""The frame tree of the commander: the planning frame, robot links, scene objects, custom frames.

Every frame resolves to a pose in the planning frame (the robot model's root, e.g. ``world``)
at a joint configuration ``q``:

* the planning frame: identity;
* a robot frame (link, or any other frame of the URDF such as ``ee_tip``): forward kinematics;
* a world object of the planning scene: its pose; an attached object: its link's pose at ``q``
  times its relative pose;
* a custom frame: its parent's pose times its relative pose. Parents may be any frame,
  custom frames included; cycles are refused when a frame is added or re-parented. A custom
  frame given a velocity moves (:mod:`~.frame_motion`): its relative pose is extrapolated from
  the pose given at its stamp to the robot time of :attr:`FrameTree.clock` (or a given time).

Names are unique across the kinds: a custom frame cannot take the name of a link or an object
(and the move group refuses objects named like a custom frame). A custom frame whose parent
object was removed stays defined, and resolving it fails with a message naming the missing
parent.

Not thread-safe by itself: the move group serialises access with its lock.
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from arm_commander.geometry.poses import check_transform
from arm_commander.moves.frame_motion import FrameMotion, check_stamp, check_velocity, extrapolate
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import check_name

__all__ = ["FrameTree"]

#: Longest chain of custom frames (a guard against pathological configurations).
MAX_DEPTH = 64


class FrameTree:
    """Frames over one robot model and one planning scene (see the module docstring)."""

    def __init__(self, robot: Any, scene: Any) -> None:
        self.robot = robot
        self.scene = scene
        self._custom: Dict[str, Tuple[str, np.ndarray]] = {}
        self._motion: Dict[str, FrameMotion] = {}
        #: Robot time now [s] (moving frames are extrapolated to it); None: frames do not move.
        self.clock: Optional[Callable[[], float]] = None

    # -------------------------------------------------------------- naming
    @property
    def planning_frame(self) -> str:
        return self.robot.base_frame

    def kind(self, name: str) -> Optional[str]:
        """"planning", "robot", "object", "attached", "custom" or None for an unknown name."""
        if not isinstance(name, str):
            return None
        if name == self.planning_frame:
            return "planning"
        if name in self._custom:
            return "custom"
        if name in self.scene.objects:
            return "object"
        if name in self.scene.attached_objects:
            return "attached"
        if self.robot.has_frame(name):
            return "robot"
        return None

    def has(self, name: str) -> bool:
        return self.kind(name) is not None

    def names(self) -> Tuple[str, ...]:
        """Every known frame name (planning frame, robot frames, objects, custom frames)."""
        out = dict.fromkeys((self.planning_frame,) + tuple(self.robot.frame_names))
        out.update(dict.fromkeys(self.scene.object_names()))
        out.update(dict.fromkeys(self._custom))
        return tuple(out)

    def check_name_free(self, name: object, what: str) -> str:
        """``name`` if no frame uses it yet, else InvalidInputError naming what uses it."""
        name = check_name(name, f"{what} name", error=InvalidInputError)
        kind = self.kind(name)
        if kind is not None:
            used = {"planning": "the planning frame", "robot": "a frame of the robot model",
                    "object": "a scene object", "attached": "an attached object",
                    "custom": "a custom frame"}[kind]
            raise InvalidInputError(f"{what} name: {name!r} is already used by {used}")
        return name

    def _unknown(self, name: object, what: str = "frame") -> UnknownNameError:
        known = (self.planning_frame,) + tuple(self._custom) + tuple(self.scene.object_names()) + \
            tuple(self.robot.link_names)
        return UnknownNameError(what, name, known)

    # -------------------------------------------------------------- custom frames
    def custom_names(self) -> List[str]:
        return list(self._custom)

    def now(self) -> float:
        """Robot time of the clock [s] (0 without one)."""
        return 0.0 if self.clock is None else float(self.clock())

    def custom(self, name: str, at: Optional[float] = None) -> Tuple[str, np.ndarray]:
        """(parent, relative pose) of a custom frame, a moving one's at robot time ``at``
        (None: now)."""
        try:
            parent, pose = self._custom[name]
        except (KeyError, TypeError):
            raise UnknownNameError("custom frame", name, tuple(self._custom)) from None
        return parent, self._relative(name, pose, at)

    def _relative(self, name: str, pose: np.ndarray, at: Optional[float]) -> np.ndarray:
        motion = self._motion.get(name)
        if motion is None:
            return pose.copy()
        t = self.now() if at is None else at
        return extrapolate(pose, motion.velocity, t - motion.stamp)

    def motion(self, name: str) -> Optional[FrameMotion]:
        """The velocity and stamp of a moving custom frame (None: it does not move)."""
        self.custom(name)
        return self._motion.get(name)

    def moving_ancestor(self, name: str) -> Optional[str]:
        """The first frame of ``name``'s custom-frame chain (itself first) that has a motion."""
        for frame in self._chain(name):
            if frame in self._motion:
                return frame
        return None

    def saved(self, name: str) -> Tuple[str, np.ndarray, Optional[FrameMotion]]:
        """Everything about a custom frame, for :meth:`restore`."""
        self.custom(name)
        parent, pose = self._custom[name]
        return parent, pose.copy(), self._motion.get(name)

    def restore(self, name: str, saved: Tuple[str, np.ndarray, Optional[FrameMotion]]) -> None:
        parent, pose, motion = saved
        self._custom[name] = (parent, pose)
        self._set_motion(name, motion)

    def _set_motion(self, name: str, motion: Optional[FrameMotion]) -> None:
        if motion is None:
            self._motion.pop(name, None)
        else:
            self._motion[name] = motion

    def add_custom(self, name: str, pose: Any, parent: Optional[str] = None, *, velocity: Any = None,
                   stamp: Any = None) -> None:
        """Add custom frame ``name`` at ``pose`` (4x4) relative to ``parent`` (default: the
        planning frame); with ``velocity`` (6, parent axes) it moves from ``pose`` at robot time
        ``stamp`` (None: now)."""
        self.check_name_free(name, "custom frame")
        parent = self.planning_frame if parent is None else parent
        if not self.has(parent):
            raise self._unknown(parent, f"parent frame of custom frame {name!r}")
        T = check_transform(pose, f"custom frame {name!r} pose", error=InvalidInputError)
        v = check_velocity(velocity, f"custom frame {name!r} velocity")
        t = check_stamp(stamp, f"custom frame {name!r} stamp")
        self._custom[name] = (parent, T)
        self._set_motion(name, None if v is None else FrameMotion(v, self.now() if t is None else t))

    def update_custom(self, name: str, pose: Any = None, parent: Optional[str] = None, *, velocity: Any = None,
                      stamp: Any = None) -> None:
        """New pose and/or parent and/or velocity of a custom frame (None: unchanged); a cycle is
        refused. A moving frame's pose is the one at ``stamp`` (None: now); without a new pose it
        carries on from where it is now, at the new velocity."""
        v = check_velocity(velocity, f"custom frame {name!r} velocity")
        t = check_stamp(stamp, f"custom frame {name!r} stamp")
        old_parent, old_pose = self.custom(name, t)
        new_parent = old_parent if parent is None else parent
        if parent is not None:
            if not self.has(parent):
                raise self._unknown(parent, f"parent frame of custom frame {name!r}")
            if self._would_cycle(name, parent):
                raise InvalidInputError(f"custom frame {name!r}: parent {parent!r} would make a cycle "
                                        f"({' -> '.join(self._chain(parent))} -> {name})")
        new_pose = old_pose if pose is None else check_transform(pose, f"custom frame {name!r} pose",
                                                                 error=InvalidInputError)
        self._custom[name] = (new_parent, new_pose)
        old = self._motion.get(name)
        if v is not None or old is not None:
            self._set_motion(name, FrameMotion(old.velocity if v is None else v,  # type: ignore[union-attr]
                                               self.now() if t is None else t))

    def remove_custom(self, name: str) -> None:
        self.custom(name)
        del self._custom[name]
        self._motion.pop(name, None)

    def _chain(self, name: str) -> List[str]:
        out = [name]
        while name in self._custom and len(out) <= MAX_DEPTH:
            name = self._custom[name][0]
            out.append(name)
        return out

    def _would_cycle(self, name: str, parent: str) -> bool:
        return name == parent or name in self._chain(parent)

    # -------------------------------------------------------------- poses
    def pose(self, name: str, q: Any, at: Optional[float] = None) -> np.ndarray:
        """Pose (4x4) of frame ``name`` in the planning frame at configuration ``q`` (moving
        frames: at robot time ``at``, None: now)."""
        chain: List[Tuple[str, np.ndarray]] = []
        current = name
        for _ in range(MAX_DEPTH + 1):
            kind = self.kind(current)
            if kind != "custom":
                break
            parent, T = self._custom[current]
            chain.append((current, self._relative(current, T, at)))
            current = parent
        else:
            raise InvalidInputError(f"frame {name!r}: custom frame chain longer than {MAX_DEPTH}")
        if kind is None:
            if chain:
                raise UnknownNameError(f"parent frame of custom frame {chain[-1][0]!r} (it was removed?)",
                                       current, tuple(self.scene.object_names()) + tuple(self.robot.link_names))
            raise self._unknown(name)
        base = self._leaf_pose(current, kind, q)
        for _, T in reversed(chain):
            base = base @ T
        return base

    def _leaf_pose(self, name: str, kind: str, q: Any) -> np.ndarray:
        if kind == "planning":
            return np.eye(4)
        if kind == "object":
            return np.array(self.scene.objects[name].pose, dtype=float)
        if kind == "attached":
            return np.asarray(self.scene.attached_object_pose(name, q), dtype=float)
        return self.robot.frame_pose(q, name)

    def relative(self, frame: str, reference: Optional[str], q: Any) -> np.ndarray:
        """Pose of ``frame`` in ``reference`` (None: the planning frame) at ``q``."""
        T = self.pose(frame, q)
        if reference is None or reference == self.planning_frame:
            return T
        return np.linalg.inv(self.pose(reference, q)) @ T

    def to_planning(self, T_in_frame: Any, frame: Optional[str], q: Any) -> np.ndarray:
        """A pose given in ``frame`` (None: planning frame) expressed in the planning frame."""
        T = np.asarray(T_in_frame, dtype=float)
        if frame is None or frame == self.planning_frame:
            return T.copy()
        return self.pose(frame, q) @ T

    def parents(self) -> Dict[str, str]:
        """Custom frame -> parent frame."""
        return {n: p for n, (p, _) in self._custom.items()}
