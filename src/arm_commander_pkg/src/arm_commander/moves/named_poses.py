"""Named joint-space poses of one planning group: list, add, remove, save to and load from YAML.

The YAML form is the ``named_poses`` section of the robot config
(``config/robots/<robot>.yaml``)::

    named_poses:
      home: {shoulder_pan_joint: 0.0, shoulder_lift_joint: -1.57, ...}
      stow: {...}

:meth:`NamedPoses.load` reads a file with that section (a robot config or a file written by
:meth:`NamedPoses.save`) or a bare mapping of the same shape. Every pose must give every joint
of the group, finite and within the joint limits; a file with one bad entry loads nothing and
the error names the file, the pose and the joint; ``replace`` from a file without poses is
refused. Saving is atomic and replaces only a named-pose file (never a robot config or any
other file); both can be confined to allowed directories
(:class:`~arm_commander.validation.safe_files.AllowedDirs`), as the commander node's services
are. Thread-safe.
"""
from __future__ import annotations

import math
import os
import threading
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import check_name, is_number, is_sequence, short_repr
from arm_commander.validation.config_loader import read_yaml_file
from arm_commander.validation.safe_files import AllowedDirs, atomic_write

__all__ = ["NamedPoses", "is_named_pose_file"]


class NamedPoses:
    """Named configurations of a planning group, validated against its joint limits."""

    def __init__(self, joint_names: Sequence[str], lower: Sequence[float], upper: Sequence[float],
                 poses: Optional[Mapping[str, Any]] = None, source: str = "named poses") -> None:
        self.joint_names: Tuple[str, ...] = tuple(joint_names)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self._lock = threading.Lock()
        self._poses: Dict[str, np.ndarray] = {}
        for name, values in (poses or {}).items():
            self._poses[self._check_name(name, source)] = self._check_values(values, f"{source}: {name}")

    # -------------------------------------------------------------- validation
    @staticmethod
    def _check_name(name: Any, where: str) -> str:
        return check_name(name, f"{where}: pose name", error=InvalidInputError)

    def _check_values(self, values: Any, where: str) -> np.ndarray:
        n = len(self.joint_names)
        if isinstance(values, Mapping):
            unknown = [j for j in values if j not in self.joint_names]
            if unknown:
                raise UnknownNameError(f"joint ({where})", unknown[0], self.joint_names)
            missing = [j for j in self.joint_names if j not in values]
            if missing:
                raise InvalidInputError(f"{where}: no value for joints {missing}")
            seq = [values[j] for j in self.joint_names]
        elif is_sequence(values):
            seq = list(values)
            if len(seq) != n:
                raise InvalidInputError(f"{where}: expected {n} joint values {list(self.joint_names)}, "
                                        f"got {len(seq)}: {short_repr(list(seq))}")
        else:
            raise InvalidInputError(f"{where}: expected a list of {n} joint values or a mapping joint -> "
                                    f"value, got {short_repr(values)}")
        out = np.empty(n)
        for i, (j, v) in enumerate(zip(self.joint_names, seq, strict=False)):
            if not is_number(v):
                raise InvalidInputError(f"{where}: {j} = {short_repr(v)} is not a number")
            v = float(v)
            if not math.isfinite(v):
                raise InvalidInputError(f"{where}: {j} = {v} is not finite")
            if not self.lower[i] - 1e-9 <= v <= self.upper[i] + 1e-9:
                raise InvalidInputError(f"{where}: {j} = {v} is outside the joint limits "
                                        f"[{self.lower[i]:.6g}, {self.upper[i]:.6g}]")
            out[i] = v
        out.setflags(write=False)
        return out

    # -------------------------------------------------------------- queries and edits
    def names(self) -> List[str]:
        with self._lock:
            return list(self._poses)

    def __contains__(self, name: object) -> bool:
        with self._lock:
            return name in self._poses

    def values(self, name: str) -> np.ndarray:
        """The configuration of ``name`` (group order); UnknownNameError naming it if unknown."""
        with self._lock:
            try:
                return self._poses[name].copy()
            except (KeyError, TypeError):
                raise UnknownNameError("named pose", name, tuple(self._poses)) from None

    def get(self, name: str) -> Dict[str, float]:
        """The configuration of ``name`` as joint -> value."""
        return dict(zip(self.joint_names, (float(v) for v in self.values(name)), strict=False))

    def add(self, name: str, values: Any) -> None:
        """Add or replace ``name`` (a list in group order or a mapping joint -> value)."""
        name = self._check_name(name, "add_named_pose")
        q = self._check_values(values, f"named pose {name!r}")
        with self._lock:
            self._poses[name] = q

    def remove(self, name: str) -> None:
        with self._lock:
            if name not in self._poses:
                raise UnknownNameError("named pose", name, tuple(self._poses))
            del self._poses[name]

    def as_dict(self) -> Dict[str, Dict[str, float]]:
        with self._lock:
            return {n: dict(zip(self.joint_names, (float(v) for v in q), strict=False)) for n, q in self._poses.items()}

    # -------------------------------------------------------------- files
    def save(self, path: str, *, allowed: Optional[AllowedDirs] = None) -> str:
        """Write every pose to ``path`` (YAML with a ``named_poses`` section), atomically (a temp
        file in the same directory, fsync, rename; no temp file is left on any failure).
        ``allowed``: confine ``path`` to these directories (symlinks and ``..`` resolved first;
        a relative path lands in the first one, missing directories below it are created).
        An existing file is replaced only if it is a named-pose file (:func:`is_named_pose_file`):
        a robot config or any other file is never overwritten. Returns the path written."""
        import yaml

        if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
            raise InvalidInputError(f"named poses file: {short_repr(path)} is not a path")
        doc = {"joint_names": list(self.joint_names), "named_poses": self.as_dict()}
        text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
        return atomic_write(os.fspath(path), text, overwrite=is_named_pose_file, what="named poses file",
                            error=InvalidInputError, make_dirs=True, allowed=allowed)

    def read(self, path: str, *, allowed: Optional[AllowedDirs] = None) -> Dict[str, np.ndarray]:
        """The validated poses of a YAML file (regular, size-bounded), without adding them."""
        path = os.fspath(path) if allowed is None else allowed.resolve(path, what="named poses file",
                                                                         error=InvalidInputError)
        doc = read_yaml_file(path, error=InvalidInputError, what="named poses file")
        if isinstance(doc, Mapping) and "named_poses" in doc:
            doc = doc["named_poses"]
        if doc is None:
            doc = {}
        if not isinstance(doc, Mapping):
            raise InvalidInputError(f"{path}: expected a mapping 'named_poses: {{name: {{joint: value}}}}', "
                                    f"got {type(doc).__name__}")
        return {self._check_name(n, path): self._check_values(v, f"{path}: named_poses.{n}") for n, v in doc.items()}

    def load(self, path: str, replace: bool = False, *, allowed: Optional[AllowedDirs] = None) -> List[str]:
        """Add the poses of ``path`` (replacing all current poses if ``replace``); all or nothing:
        every entry is validated before any is applied. ``replace`` with a file that holds no
        pose is refused (it would silently remove every pose). Returns the names loaded."""
        poses = self.read(path, allowed=allowed)
        if replace and not poses:
            raise InvalidInputError(f"named poses file {os.fspath(path)!r} holds no named pose; replace=true would "
                                    "remove every pose; nothing changed")
        with self._lock:
            if replace:
                self._poses = dict(poses)
            else:
                self._poses.update(poses)
        return list(poses)


#: The top-level keys of a file :meth:`NamedPoses.save` writes.
_SAVED_KEYS = frozenset({"joint_names", "named_poses"})


def is_named_pose_file(path: str) -> bool:
    """True if ``path`` is a named-pose file as :meth:`NamedPoses.save` writes it (a YAML mapping
    with ``named_poses`` and at most ``joint_names`` besides), so saving may replace it; a robot
    config, an empty file or anything else is not."""
    try:
        doc = read_yaml_file(path, error=InvalidInputError, what="named poses file")
    except InvalidInputError:
        return False
    return isinstance(doc, Mapping) and "named_poses" in doc and set(doc) <= _SAVED_KEYS and \
        isinstance(doc["named_poses"], (Mapping, type(None)))
