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
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Mapping, Sequence, Union

import numpy as np
import pinocchio as pin

from arm_commander.planning.errors import InvalidInputError, ModelError, UnknownNameError

#: Range given to URDF ``continuous`` joints (which Pinocchio would otherwise model with a
#: 2-dimensional unit-complex configuration): ±2π, like the UR joints, so that every joint of a
#: group is a scalar with finite bounds that samplers and IK can use.
CONTINUOUS_JOINT_RANGE = 2.0 * math.pi

#: Default acceleration-limit policy, used for a joint when neither the URDF (which has no field
#: for it) nor the ``acceleration_limits`` configuration gives one: the joint reaches its
#: velocity limit in this many seconds, i.e. a_max = v_max / DEFAULT_ACCELERATION_RAMP_TIME.
DEFAULT_ACCELERATION_RAMP_TIME = 0.5

#: Tolerance of :func:`check_pose` on ``R^T R - I`` and on the homogeneous last row.
ROTATION_TOLERANCE = 1e-6

_EYE3 = np.eye(3)

_REFERENCE_FRAMES = {
    "world": pin.ReferenceFrame.WORLD,
    "local": pin.ReferenceFrame.LOCAL,
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
}

AccelerationConfig = Union[None, float, Sequence[float], Mapping[str, float], str, os.PathLike]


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
    exact rotation.
    """
    if isinstance(pose, pin.SE3):
        return np.array(pose.homogeneous, dtype=float)
    try:
        T = np.array(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: not a numeric 4x4 matrix: {pose!r}") from exc
    if T.shape != (4, 4):
        raise InvalidInputError(f"{name}: expected a 4x4 homogeneous matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise InvalidInputError(f"{name}: contains NaN or inf: {T.tolist()}")
    if np.max(np.abs(T[3] - (0.0, 0.0, 0.0, 1.0))) > ROTATION_TOLERANCE:
        raise InvalidInputError(f"{name}: last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    R = T[:3, :3]
    err = float(np.abs(R.T @ R - _EYE3).max())
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if err > ROTATION_TOLERANCE or det <= 0.0:
        raise InvalidInputError(
            f"{name}: rotation block is not a proper rotation (max |R^T R - I| = {err:.3g}, "
            f"det = {det:.6g}): {R.tolist()}")
    T[3] = (0.0, 0.0, 0.0, 1.0)
    if err > 1e-12:
        # Within tolerance but not exact (e.g. a float32 quaternion): use the nearest rotation,
        # so that solvers converging to 1e-9 aim at a reachable orientation.
        U, _, Vt = np.linalg.svd(R)
        T[:3, :3] = U @ Vt
    return T


def _joint_table(root: ET.Element) -> tuple[dict[str, ET.Element], dict[str, list[ET.Element]], str]:
    """Joints by name, the joints leaving each link (document order) and the root link name."""
    joints = {j.get("name"): j for j in root.findall("joint")}
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for j in root.findall("joint"):
        parent = j.find("parent").get("link")
        child = j.find("child").get("link")
        children.setdefault(parent, []).append(j)
        child_links.add(child)
    links = [link.get("name") for link in root.findall("link")]
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise ModelError(f"URDF must have exactly one root link, found {roots}")
    return joints, children, roots[0]


def _default_end_effector(children: Mapping[str, list[ET.Element]], joint: ET.Element) -> str:
    """The deepest leaf link below ``joint`` (ties: the one defined last in the URDF)."""
    best: tuple[int, int, str] | None = None
    order = 0
    stack = [(joint.find("child").get("link"), 0)]
    while stack:
        link, depth = stack.pop(0)
        below = children.get(link, [])
        if not below:
            order += 1
            key = (depth, order, link)
            if best is None or key[:2] > best[:2]:
                best = key
        for j in below:
            stack.append((j.find("child").get("link"), depth + 1))
    assert best is not None
    return best[2]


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
        path = os.fspath(urdf_path) if urdf_path is not None else ""
        if urdf_string is None:
            try:
                with open(path, "r", encoding="utf-8") as fh:
                    urdf_string = fh.read()
            except OSError as exc:
                raise ModelError(f"cannot read URDF {path!r}: {exc}") from exc
        where = path or "<urdf string>"
        try:
            root = ET.fromstring(urdf_string)
        except ET.ParseError as exc:
            raise ModelError(f"{where}: not valid XML: {exc}") from exc
        xml_joints, children, root_link = _joint_table(root)

        # Continuous joints become revolute ones with a finite range (see CONTINUOUS_JOINT_RANGE).
        rewritten = False
        for j in xml_joints.values():
            if j.get("type") == "continuous":
                j.set("type", "revolute")
                limit = j.find("limit")
                if limit is None:
                    limit = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
                limit.set("lower", repr(-CONTINUOUS_JOINT_RANGE))
                limit.set("upper", repr(CONTINUOUS_JOINT_RANGE))
                rewritten = True
        if rewritten:
            urdf_string = ET.tostring(root, encoding="unicode")
        try:
            full = pin.buildModelFromXML(urdf_string)
        except Exception as exc:  # Pinocchio raises plain RuntimeError/ValueError
            raise ModelError(f"{where}: Pinocchio cannot build a model: {exc}") from exc

        movable = [full.names[i] for i in range(1, full.njoints)]
        for i in range(1, full.njoints):
            if full.joints[i].nq != 1 or full.joints[i].nv != 1:
                # Only floating/planar joints get here (continuous ones were rewritten above).
                raise ModelError(f"{where}: joint {full.names[i]!r} has {full.joints[i].nq} "
                                 "configuration variables; only 1-DoF joints are supported")
        if joint_names is None:
            group = list(movable)
        else:
            group = [str(n) for n in joint_names]
            for n in group:
                if n not in movable:
                    kind = "fixed joint" if n in xml_joints else "joint"
                    raise UnknownNameError(f"{kind} (not a movable joint of {where})", n, movable)
            if len(set(group)) != len(group):
                raise InvalidInputError(f"joint_names has duplicates: {group}")
        if not group:
            raise ModelError(f"{where}: the planning group has no joints")

        # Lock the other joints at their configured value (default 0), clipped into their limits.
        locked_positions = dict(locked_positions or {})
        for n in locked_positions:
            if n not in movable:
                raise UnknownNameError("joint (locked_positions)", n, movable)
            if n in group:
                raise InvalidInputError(f"locked_positions: {n!r} is in the planning group")
        q_ref = np.zeros(full.nq)
        locked: dict[str, float] = {}
        lock_ids = []
        for n in movable:
            if n in group:
                continue
            jid = full.getJointId(n)
            iq = full.joints[jid].idx_q
            lo, hi = full.lowerPositionLimit[iq], full.upperPositionLimit[iq]
            v = float(locked_positions.get(n, 0.0))
            if not math.isfinite(v):
                raise InvalidInputError(f"locked_positions[{n!r}] = {v} is not finite")
            v = float(np.clip(v, lo, hi)) if lo <= hi else v
            q_ref[iq] = v
            locked[n] = v
            lock_ids.append(jid)
        model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full.copy()
        model_names = [model.names[i] for i in range(1, model.njoints)]
        if model_names != group:
            # Pinocchio orders joints along the tree; the group order must match it so that
            # q[i] <-> joint_names[i] without a permutation in every call.
            raise ModelError(f"joint_names must follow the kinematic-tree order {model_names}, "
                             f"got {group}")
        model.name = os.path.splitext(os.path.basename(path))[0] if path else model.name

        # Position limits (optionally narrowed by configuration).
        lower = model.lowerPositionLimit.copy()
        upper = model.upperPositionLimit.copy()
        for n, lim in (position_limits or {}).items():
            if n not in group:
                raise UnknownNameError("joint (position_limits)", n, group)
            try:
                lo, hi = (float(x) for x in lim)
            except (TypeError, ValueError) as exc:
                raise InvalidInputError(f"position_limits[{n!r}] must be (lower, upper), "
                                        f"got {lim!r}") from exc
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise InvalidInputError(f"position_limits[{n!r}] = ({lo}, {hi}) is not a finite "
                                        "interval with lower <= upper")
            lower[group.index(n)], upper[group.index(n)] = lo, hi
        for i, n in enumerate(group):
            if not (np.isfinite(lower[i]) and np.isfinite(upper[i]) and lower[i] <= upper[i]):
                raise ModelError(f"{where}: joint {n!r} has no usable position limits "
                                 f"[{lower[i]}, {upper[i]}]; give position_limits")
        model.lowerPositionLimit = lower
        model.upperPositionLimit = upper

        # Velocity limits.
        vel = np.array(model.velocityLimit, dtype=float)
        for n, v in (velocity_limits or {}).items():
            if n not in group:
                raise UnknownNameError("joint (velocity_limits)", n, group)
            v = float(v)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(f"velocity_limits[{n!r}] = {v} must be finite and > 0")
            vel[group.index(n)] = v
        for i, n in enumerate(group):
            if not (np.isfinite(vel[i]) and vel[i] > 0):
                raise ModelError(f"{where}: joint {n!r} has velocity limit {vel[i]}; give a "
                                 "positive one in the URDF or in velocity_limits")
        model.velocityLimit = vel

        acc, sources = _acceleration_limits(acceleration_limits, group, vel)

        if end_effector_link is None:
            last = xml_joints[group[-1]]
            end_effector_link = _default_end_effector(children, last)
        robot = cls(model, urdf_path=path, joint_names=group, end_effector_link="",
                    base_frame=root_link, velocity_limits=vel, acceleration_limits=acc,
                    acceleration_limit_sources=sources, locked_joints=locked,
                    joint_links={n: (xml_joints[n].find("parent").get("link"),
                                     xml_joints[n].find("child").get("link")) for n in group})
        robot.frame_id(end_effector_link)  # raises UnknownNameError for a bad name
        robot._ee = str(end_effector_link)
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


def _acceleration_limits(config: AccelerationConfig, group: Sequence[str],
                         vel: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Resolve the acceleration-limit configuration (see RobotModel.from_urdf)."""
    acc = vel / DEFAULT_ACCELERATION_RAMP_TIME
    sources = ["default"] * len(group)
    where = "acceleration_limits"
    values: dict[int, float] = {}
    if config is None:
        pass
    elif isinstance(config, (str, os.PathLike)):
        where = os.fspath(config)
        values = _load_joint_limits_yaml(where, group)
    elif isinstance(config, Mapping):
        for n, a in config.items():
            if n not in group:
                raise UnknownNameError("joint (acceleration_limits)", n, group)
            values[group.index(n)] = a
    elif np.isscalar(config):
        values = {i: config for i in range(len(group))}
    else:
        seq = list(config)  # type: ignore[arg-type]
        if len(seq) != len(group):
            raise InvalidInputError(f"acceleration_limits: expected {len(group)} values "
                                    f"{list(group)}, got {len(seq)}: {seq}")
        values = dict(enumerate(seq))
    for i, a in values.items():
        try:
            a = float(a)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{where}: {group[i]}: acceleration limit {a!r} is not a "
                                    "number") from exc
        if not (math.isfinite(a) and a > 0):
            raise InvalidInputError(f"{where}: {group[i]}: acceleration limit {a} must be finite "
                                    "and > 0")
        acc[i] = a
        sources[i] = "config"
    return acc, sources


def _load_joint_limits_yaml(path: str, group: Sequence[str]) -> dict[int, float]:
    """Acceleration limits of a MoveIt-style joint_limits.yaml (joints not in the group ignored)."""
    import yaml  # only needed for this input form

    try:
        with open(path, "r", encoding="utf-8") as fh:
            doc = yaml.safe_load(fh) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ModelError(f"cannot read joint limits {path!r}: {exc}") from exc
    limits = doc.get("joint_limits", doc) if isinstance(doc, dict) else None
    if not isinstance(limits, dict):
        raise ModelError(f"{path}: expected a mapping 'joint_limits: {{joint: {{...}}}}'")
    out: dict[int, float] = {}
    for name, entry in limits.items():
        if name not in group or not isinstance(entry, dict):
            continue
        if entry.get("has_acceleration_limits", True) is False:
            continue
        if "max_acceleration" in entry:
            out[group.index(name)] = entry["max_acceleration"]
    return out
