"""Robot model of the planning library: a Pinocchio model of one planning group, built from a URDF.

A :class:`RobotModel` is immutable after construction: the kinematic model, the joint limits and
the group never change. Every algorithm that needs scratch memory takes a ``pin.Data`` workspace
(``robot.new_data()``), so threads and processes share one model and keep their own Data. The
``data=None`` convenience uses one Data per thread, kept in thread-local storage, so it is safe
too (but a caller that interleaves calls must not keep references into it).

Conventions:
    * q is a float vector of length ``nq``, one entry per joint of ``joint_names`` (in that order).
      Only revolute and prismatic joints are supported in the group (continuous joints of the
      URDF are loaded as revolute joints limited to ±2π, see :data:`CONTINUOUS_JOINT_RANGE`).
    * Poses are 4x4 homogeneous matrices in ``base_frame`` (the URDF's root link).
    * Joints of the URDF that are not in the group are locked (at 0, or at the value given in
      ``locked_positions``, clipped into their limits).
"""
from __future__ import annotations

import math
import os
import threading
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from arm_commander.geometry.poses import ROTATION_TOLERANCE as KERNEL_ROTATION_TOLERANCE
from arm_commander.geometry.poses import check_transform
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.urdf_model import (  # noqa: F401  (re-exported: public names of this module)
    CONTINUOUS_JOINT_RANGE,
    DEFAULT_ACCELERATION_RAMP_TIME,
    AccelerationConfig,
    build_group_model,
)

#: Tolerance of :func:`check_pose` on ``R^T R - I`` and on the homogeneous last row.
ROTATION_TOLERANCE = KERNEL_ROTATION_TOLERANCE

_REFERENCE_FRAMES = {
    "world": pin.ReferenceFrame.WORLD,
    "local": pin.ReferenceFrame.LOCAL,
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
}



@dataclass(frozen=True)
class LimitViolation:
    """One joint outside its position limits (for messages and IK failure reports)."""

    joint: str
    value: float
    lower: float
    upper: float

    def __str__(self) -> str:
        return f"{self.joint}={self.value:.6g} outside [{self.lower:.6g}, {self.upper:.6g}]"


def check_pose(pose, name: str = "pose") -> np.ndarray:
    """Validate a rigid transform and return it as a new 4x4 float array.

    Accepts a 4x4 array-like or a ``pin.SE3``. Raises :class:`InvalidInputError` naming ``name``
    when the shape is wrong, an entry is NaN/inf, the last row is not [0, 0, 0, 1], or the
    rotation block is not orthonormal with determinant +1 (within :data:`ROTATION_TOLERANCE`).
    A rotation block that is orthonormal only within the tolerance is replaced by the nearest
    exact rotation. (The kernel's :func:`arm_commander.geometry.poses.check_transform`.)
    """
    return check_transform(pose, name, error=InvalidInputError, tolerance=ROTATION_TOLERANCE)


class RobotModel:
    """Kinematic model of one planning group (Pinocchio Model reduced to the group's joints).

    Attributes (read-only):
        urdf_path: the URDF file the model was built from ("" when built from a string).
        model: the reduced ``pin.Model`` (one configuration entry per group joint). Treat as const.
        joint_names: the planning group, in configuration order.
        nq: number of group joints.
        lower, upper: position limits [rad or m].
        velocity_limits: [rad/s or m/s], from the URDF (or the ``velocity_limits`` override).
        acceleration_limits: [rad/s^2 or m/s^2], from configuration or the default policy.
        acceleration_limit_sources: per joint, "config" or "default" (which policy applied).
        end_effector_link: the default frame for IK and poses.
        base_frame: the root link of the URDF; every pose is expressed in it.
        locked_joints: the URDF joints outside the group and the value they are locked at.
    """

    def __init__(self, model: pin.Model, *, urdf_path: str, joint_names: Sequence[str],
                 end_effector_link: str, base_frame: str, velocity_limits: np.ndarray,
                 acceleration_limits: np.ndarray, acceleration_limit_sources: Sequence[str],
                 locked_joints: Mapping[str, float],
                 joint_links: Mapping[str, tuple[str, str]] | None = None):
        """Use :meth:`from_urdf`; this constructor trusts its (already validated) arguments."""
        self._joint_links = dict(joint_links or {})
        self._model = model
        self._urdf_path = urdf_path
        self._joint_names = tuple(joint_names)
        self._nq = len(self._joint_names)
        self._lower = _readonly(model.lowerPositionLimit)
        self._upper = _readonly(model.upperPositionLimit)
        self._velocity = _readonly(velocity_limits)
        self._acceleration = _readonly(acceleration_limits)
        self._acc_sources = tuple(acceleration_limit_sources)
        self._ee = end_effector_link
        self._base = base_frame
        self._locked = dict(locked_joints)
        # Frame lookup: a name resolves to its BODY (link) frame first, then any other frame type,
        # so a link and a joint sharing a name behave predictably.
        ids: dict[str, int] = {}
        for i, f in enumerate(model.frames):
            if f.type == pin.FrameType.BODY and f.name not in ids:
                ids[f.name] = i
        for i, f in enumerate(model.frames):
            ids.setdefault(f.name, i)
        ids.setdefault(base_frame, 0)
        self._frame_ids = ids
        self._link_frames = tuple((f.name, i) for i, f in enumerate(model.frames)
                                  if f.type == pin.FrameType.BODY)
        self._tls = threading.local()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(cls, urdf_path: str | os.PathLike, joint_names: Sequence[str] | None = None,
                  end_effector_link: str | None = None,
                  acceleration_limits: AccelerationConfig = None, *,
                  velocity_limits: Mapping[str, float] | None = None,
                  position_limits: Mapping[str, tuple[float, float]] | None = None,
                  locked_positions: Mapping[str, float] | None = None,
                  urdf_string: str | None = None) -> "RobotModel":
        """Build the model of a planning group from a URDF file.

        Args:
            urdf_path: URDF file (ignored for reading when ``urdf_string`` is given, but kept
                as ``urdf_path`` for reference).
            joint_names: the planning group, in configuration order. Default: every movable
                joint of the URDF in kinematic-tree (Pinocchio) order.
            end_effector_link: default IK/pose frame. Default: the deepest leaf link below the
                last group joint (ties: the one defined last in the URDF).
            acceleration_limits: the URDF has no acceleration limits, so they come from here:
                a float (all joints), a sequence (one per group joint), a mapping joint -> value
                (missing joints use the default), or the path of a MoveIt-style
                ``joint_limits.yaml`` (``joint_limits: {name: {max_acceleration: ...}}``).
                Joints without a configured value get velocity_limit /
                :data:`DEFAULT_ACCELERATION_RAMP_TIME`.
            velocity_limits: overrides of the URDF velocity limits, joint -> value.
            position_limits: narrower (or replacement) position limits, joint -> (lower, upper).
            locked_positions: values of non-group joints (default 0, clipped into limits).
            urdf_string: URDF XML to use instead of reading ``urdf_path``.

        Raises:
            ModelError: unreadable URDF, zero/missing velocity limits, inverted limits.
            UnknownNameError: a joint or link name that the URDF does not have.
            InvalidInputError: a non-finite or non-positive configured limit.
        """
        g = build_group_model(urdf_path, joint_names, end_effector_link, acceleration_limits, velocity_limits,
                              position_limits, locked_positions, urdf_string)
        robot = cls(g.model, urdf_path=g.path, joint_names=g.joint_names, end_effector_link="",
                    base_frame=g.base_frame, velocity_limits=g.velocity_limits,
                    acceleration_limits=g.acceleration_limits,
                    acceleration_limit_sources=g.acceleration_limit_sources, locked_joints=g.locked_joints,
                    joint_links=g.joint_links)
        robot.frame_id(g.end_effector_link)  # raises UnknownNameError for a bad name
        robot._ee = g.end_effector_link
        return robot

    # ------------------------------------------------------------------ properties
    @property
    def model(self) -> pin.Model:
        """The reduced Pinocchio model (do not modify it)."""
        return self._model

    @property
    def urdf_path(self) -> str:
        return self._urdf_path

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._joint_names

    @property
    def nq(self) -> int:
        return self._nq

    @property
    def lower(self) -> np.ndarray:
        return self._lower

    @property
    def upper(self) -> np.ndarray:
        return self._upper

    @property
    def velocity_limits(self) -> np.ndarray:
        return self._velocity

    @property
    def acceleration_limits(self) -> np.ndarray:
        return self._acceleration

    @property
    def acceleration_limit_sources(self) -> tuple[str, ...]:
        return self._acc_sources

    @property
    def end_effector_link(self) -> str:
        return self._ee

    @property
    def base_frame(self) -> str:
        return self._base

    @property
    def locked_joints(self) -> dict[str, float]:
        return dict(self._locked)

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Every frame name the model knows (links, joints, fixed joints)."""
        return tuple(self._frame_ids)

    @property
    def link_names(self) -> tuple[str, ...]:
        """Names of the URDF links (Pinocchio BODY frames), in model order."""
        return tuple(n for n, _ in self._link_frames)

    def __repr__(self) -> str:
        return (f"RobotModel({self._model.name!r}, joints={list(self._joint_names)}, "
                f"ee={self._ee!r}, base={self._base!r})")

    # ------------------------------------------------------------------ derived models
    def with_limits(self, *, position_limits: Mapping[str, tuple[float, float]] | None = None,
                    velocity_limits: Mapping[str, float] | None = None,
                    acceleration_limits: Mapping[str, float] | None = None) -> "RobotModel":
        """A copy of this model with some limits replaced (this model is left unchanged)."""
        model = self._model.copy()
        lower, upper = self._lower.copy(), self._upper.copy()
        vel, acc = self._velocity.copy(), self._acceleration.copy()
        sources = list(self._acc_sources)
        for n, lim in (position_limits or {}).items():
            i = self.joint_index(n)
            lo, hi = (float(x) for x in lim)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise InvalidInputError(f"position_limits[{n!r}] = ({lo}, {hi}) is not a finite "
                                        "interval with lower <= upper")
            lower[i], upper[i] = lo, hi
        for n, v in (velocity_limits or {}).items():
            v = float(v)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"velocity_limits[{n!r}] = {v} must be finite and > 0")
            vel[self.joint_index(n)] = v
        for n, a in (acceleration_limits or {}).items():
            a = float(a)
            if not (math.isfinite(a) and a > 0):
                raise InvalidInputError(f"acceleration_limits[{n!r}] = {a} must be finite and > 0")
            i = self.joint_index(n)
            acc[i], sources[i] = a, "config"
        model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit = lower, upper, vel
        return RobotModel(model, urdf_path=self._urdf_path, joint_names=self._joint_names,
                          end_effector_link=self._ee, base_frame=self._base,
                          velocity_limits=vel, acceleration_limits=acc,
                          acceleration_limit_sources=sources, locked_joints=self._locked,
                          joint_links=self._joint_links)

    # ------------------------------------------------------------------ workspaces and lookups
    def new_data(self) -> pin.Data:
        """A fresh Pinocchio workspace for this model (one per thread/process)."""
        return self._model.createData()

    def workspace(self, data: pin.Data | None = None) -> pin.Data:
        """``data`` itself, or (for None) this thread's default workspace of this model."""
        if data is not None:
            return data
        d = getattr(self._tls, "data", None)
        if d is None:
            d = self._tls.data = self._model.createData()
        return d

    def frame_id(self, frame: str) -> int:
        """Pinocchio frame index of ``frame``; UnknownNameError if the model has no such frame."""
        try:
            return self._frame_ids[frame]
        except (KeyError, TypeError):
            raise UnknownNameError("frame", frame, self.link_names) from None

    def has_frame(self, frame: str) -> bool:
        """Whether ``frame`` names a frame of the model."""
        return isinstance(frame, str) and frame in self._frame_ids

    def joint_index(self, joint: str) -> int:
        """Index of a group joint in q; UnknownNameError if it is not in the group."""
        try:
            return self._joint_names.index(joint)
        except ValueError:
            raise UnknownNameError("joint", joint, self._joint_names) from None

    # ------------------------------------------------------------------ configurations
    def check_configuration(self, q, name: str = "q") -> np.ndarray:
        """Validate a configuration and return it as a new float array of length nq.

        Raises InvalidInputError naming ``name`` and the offending value for a non-numeric
        input, a wrong length or a NaN/inf entry. Limits are *not* checked (see within_limits).
        """
        try:
            arr = np.array(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{name}: not a numeric vector: {q!r}") from exc
        if arr.ndim != 1 or arr.shape[0] != self._nq:
            raise InvalidInputError(f"{name}: expected {self._nq} joint values "
                                    f"{list(self._joint_names)}, got shape {arr.shape}: {q!r}")
        if not np.all(np.isfinite(arr)):
            bad = [f"{self._joint_names[i]}={arr[i]}" for i in np.flatnonzero(~np.isfinite(arr))]
            raise InvalidInputError(f"{name}: non-finite joint values {', '.join(bad)}")
        return arr

    def within_limits(self, q, tol: float = 0.0) -> bool:
        """Whether every joint of q lies in [lower - tol, upper + tol]."""
        q = self.check_configuration(q)
        return bool(np.all(q >= self._lower - tol) and np.all(q <= self._upper + tol))

    def limit_violations(self, q, tol: float = 0.0) -> list[LimitViolation]:
        """The joints of q outside [lower - tol, upper + tol] (empty when within limits)."""
        q = self.check_configuration(q)
        bad = np.flatnonzero((q < self._lower - tol) | (q > self._upper + tol))
        return [LimitViolation(self._joint_names[i], float(q[i]), float(self._lower[i]),
                               float(self._upper[i])) for i in bad]

    def clip_to_limits(self, q) -> np.ndarray:
        """q with every joint clipped into its position limits."""
        return np.clip(self.check_configuration(q), self._lower, self._upper)

    def random_configuration(self, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """A configuration drawn uniformly within the position limits.

        ``rng`` is a numpy Generator (or a seed for a new one); pass your own Generator for
        reproducible sequences.
        """
        if not isinstance(rng, np.random.Generator):
            rng = np.random.default_rng(rng)
        return rng.uniform(self._lower, self._upper)

    # ------------------------------------------------------------------ kinematics
    def frame_pose(self, q, frame: str | None = None, data: pin.Data | None = None) -> np.ndarray:
        """Pose (4x4) of ``frame`` (default: end_effector_link) in base_frame at configuration q."""
        fid = self.frame_id(self._ee if frame is None else frame)
        q = self.check_configuration(q)
        d = self.workspace(data)
        pin.forwardKinematics(self._model, d, q)
        return pin.updateFramePlacement(self._model, d, fid).homogeneous.copy()

    def frame_placement(self, q, frame: str | None = None, data: pin.Data | None = None) -> pin.SE3:
        """Like :meth:`frame_pose` but returns a ``pin.SE3`` (a copy)."""
        fid = self.frame_id(self._ee if frame is None else frame)
        q = self.check_configuration(q)
        d = self.workspace(data)
        pin.forwardKinematics(self._model, d, q)
        return pin.SE3(pin.updateFramePlacement(self._model, d, fid))

    def link_poses(self, q, data: pin.Data | None = None) -> dict[str, np.ndarray]:
        """Pose (4x4, base_frame) of every link (URDF link = Pinocchio BODY frame) at q."""
        q = self.check_configuration(q)
        d = self.workspace(data)
        pin.framesForwardKinematics(self._model, d, q)
        return {name: d.oMf[i].homogeneous.copy() for name, i in self._link_frames}

    def jacobian(self, q, frame: str | None = None, data: pin.Data | None = None,
                 reference: str = "local_world_aligned") -> np.ndarray:
        """Frame Jacobian (6 x nq, rows [linear; angular]) of ``frame`` at q.

        reference:
            "local_world_aligned" (default): velocity of the frame origin, in base_frame axes;
            "world": spatial velocity at the base_frame origin, base_frame axes (Pinocchio WORLD);
            "local": velocity of the frame origin in the frame's own axes.
        """
        try:
            ref = _REFERENCE_FRAMES[reference]
        except (KeyError, TypeError):
            raise UnknownNameError("jacobian reference", reference, tuple(_REFERENCE_FRAMES)) from None
        fid = self.frame_id(self._ee if frame is None else frame)
        q = self.check_configuration(q)
        d = self.workspace(data)
        return pin.computeFrameJacobian(self._model, d, q, fid, ref).copy()

    def fixed_transform(self, from_frame: str, to_frame: str) -> np.ndarray | None:
        """The constant pose of ``to_frame`` in ``from_frame`` if both move with the same joint
        (or are both fixed to the base), else None."""
        a, b = self.frame_id(from_frame), self.frame_id(to_frame)
        fa, fb = self._model.frames[a], self._model.frames[b]
        if fa.parentJoint != fb.parentJoint:
            return None
        return (fa.placement.inverse() * fb.placement).homogeneous.copy()

    def joint_links(self, joint: str) -> tuple[str, str] | None:
        """(parent link, child link) of a group joint, as written in the URDF (None when the
        model was not built from a URDF)."""
        self.joint_index(joint)
        return self._joint_links.get(joint)

    def parent_joint_index(self, frame: str) -> int:
        """Index in q of the last group joint that moves ``frame`` (-1 if none moves it)."""
        return int(self._model.frames[self.frame_id(frame)].parentJoint) - 1


def _readonly(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr
