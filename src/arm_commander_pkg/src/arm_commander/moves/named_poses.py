"""Named joint-space poses of one planning group: list, add, remove, save to and load from YAML.

The YAML form is the ``named_poses`` section of the robot config
(``config/robots/<robot>.yaml``)::

    named_poses:
      home: {shoulder_pan_joint: 0.0, shoulder_lift_joint: -1.57, ...}
      stow: {...}

:meth:`NamedPoses.load` reads a file with that section (a robot config or a file written by
:meth:`NamedPoses.save`) or a bare mapping of the same shape. Every pose must give every joint
of the group, finite and within the joint limits; a file with one bad entry loads nothing and
the error names the file, the pose and the joint. Thread-safe.
"""
from __future__ import annotations

import math
import os
import tempfile
import threading
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import check_name, is_number, is_sequence, short_repr
from arm_commander.validation.config_loader import read_yaml_file

__all__ = ["NamedPoses"]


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
    def save(self, path: str) -> None:
        """Write every pose to ``path`` (YAML with a ``named_poses`` section), atomically."""
        import yaml

        if not isinstance(path, (str, os.PathLike)) or not str(path):
            raise InvalidInputError(f"named poses file: {path!r} is not a path")
        path = os.fspath(path)
        doc = {"joint_names": list(self.joint_names), "named_poses": self.as_dict()}
        directory = os.path.dirname(os.path.abspath(path))
        try:
            os.makedirs(directory, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=".named_poses.", dir=directory)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                yaml.safe_dump(doc, fh, sort_keys=False, default_flow_style=None)
            os.replace(tmp, path)
        except OSError as exc:
            raise InvalidInputError(f"named poses file {path!r}: cannot write: {exc}") from None

    def read(self, path: str) -> Dict[str, np.ndarray]:
        """The validated poses of a YAML file, without adding them."""
        path = os.fspath(path)
        doc = read_yaml_file(path, error=InvalidInputError, what="named poses file")
        if isinstance(doc, Mapping) and "named_poses" in doc:
            doc = doc["named_poses"]
        if doc is None:
            doc = {}
        if not isinstance(doc, Mapping):
            raise InvalidInputError(f"{path}: expected a mapping 'named_poses: {{name: {{joint: value}}}}', "
                                    f"got {type(doc).__name__}")
        return {self._check_name(n, path): self._check_values(v, f"{path}: named_poses.{n}") for n, v in doc.items()}

    def load(self, path: str, replace: bool = False) -> List[str]:
        """Add the poses of ``path`` (replacing all current poses if ``replace``); all or nothing.
        Returns the names loaded."""
        poses = self.read(path)
        with self._lock:
            if replace:
                self._poses = dict(poses)
            else:
                self._poses.update(poses)
        return list(poses)
