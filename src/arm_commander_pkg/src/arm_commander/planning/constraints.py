"""Path constraints: what every state of a planned or cartesian path has to satisfy.

Three kinds, combined in :class:`PathConstraints`:

* :class:`OrientationConstraint`: a link's orientation stays within per-axis tolerances of a
  reference orientation. The deviation is the rotation vector of ``R_ref^T R_link`` (the
  rotation from the reference to the link, in the reference's axes); each of its components
  must stay within the tolerance about that axis. (MoveIt's ``ROTATION_VECTOR`` parameterisation.)
  A tolerance of pi or more (up to 2*pi, the published arm_commander's 6.28 idiom) leaves that
  axis free: the rotation about it is taken out first (swing-twist decomposition), and only the
  deviation about the constrained axes counts (:func:`orientation_deviation`).
* :class:`PositionConstraint`: a link's origin stays inside a box (``minimum``/``maximum``
  corners in the box frame, which is the scene frame unless ``box_pose`` places it).
* :class:`JointConstraint`: a joint stays within ``[minimum, maximum]`` (absolute bounds, not
  MoveIt's "position plus tolerances" and not the published arm_commander's [min, min+max]).

:class:`ConstraintChecker` compiles the constraints against a robot model: names are resolved
once, :meth:`ConstraintChecker.satisfied` is the fast predicate of the planner's inner loop,
:meth:`ConstraintChecker.violations` says in words what is violated.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Tuple

import numpy as np

from arm_commander.geometry import transforms as tf
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import finite_vector, is_number, is_sequence

__all__ = ["OrientationConstraint", "PositionConstraint", "JointConstraint", "PathConstraints",
           "ConstraintChecker", "rotation_matrix", "orientation_deviation", "MAX_ORIENTATION_TOLERANCE"]

#: Largest orientation tolerance [rad] (2*pi, with room for the published 6.28 written as 6.2832);
#: pi or more means free about that axis.
MAX_ORIENTATION_TOLERANCE = 2.0 * math.pi + 1e-3


def rotation_matrix(value, name: str = "orientation") -> np.ndarray:
    """A rotation given as 3x3, 4x4 (its rotation block), quaternion [x, y, z, w] or rpy (3)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: not a rotation (3x3, quaternion xyzw or rpy): {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: contains NaN or inf: {arr.tolist()}")
    if arr.shape == (4, 4):
        arr = arr[:3, :3]
    if arr.shape == (3, 3):
        err = float(np.max(np.abs(arr.T @ arr - np.eye(3))))
        if err > 1e-6 or np.linalg.det(arr) <= 0:
            raise InvalidInputError(f"{name}: not a proper rotation matrix (max |R^T R - I| = {err:.3g}): "
                                    f"{arr.tolist()}")
        return arr.copy()
    if arr.shape == (4,):
        norm = float(np.linalg.norm(arr))
        if norm < 1e-9:
            raise InvalidInputError(f"{name}: quaternion {arr.tolist()} has zero norm")
        return tf.quaternion_to_matrix((arr / norm).tolist())
    if arr.shape == (3,):
        return tf.rpy_to_matrix(arr.tolist())
    raise InvalidInputError(f"{name}: expected 3x3, 4x4, quaternion [x, y, z, w] or rpy [r, p, y]; "
                            f"got shape {arr.shape}: {value!r}")


def _vector3(value, name: str) -> Tuple[float, float, float]:
    """Three finite numbers; one number (or a list of one) stands for all three axes."""
    if is_number(value) or (is_sequence(value) and len(value) == 1):
        value = list(np.reshape(np.asarray(value, dtype=object), -1)) * 3
    x, y, z = finite_vector(value, 3, name, error=InvalidInputError)
    return (float(x), float(y), float(z))


@dataclasses.dataclass(frozen=True)
class OrientationConstraint:
    """Keep ``link`` (default: the end-effector) within ``tolerance`` [rad] about each axis
    (x, y, z of the reference) of ``orientation`` (scene frame; 3x3, quaternion xyzw or rpy)."""

    orientation: np.ndarray
    tolerance: Tuple[float, float, float] = (0.1, 0.1, 0.1)
    link: str | None = None

    def __post_init__(self) -> None:
        R = rotation_matrix(self.orientation, "orientation constraint: orientation")
        R.setflags(write=False)
        tol = _vector3(self.tolerance, "orientation constraint: tolerance")
        if any(t <= 0 or t > MAX_ORIENTATION_TOLERANCE for t in tol):
            raise InvalidInputError(f"orientation constraint: tolerance {list(tol)} must be in (0, 2*pi] rad per "
                                    "axis (pi or more: free about that axis; over 2*pi: degrees given?)")
        object.__setattr__(self, "orientation", R)
        object.__setattr__(self, "tolerance", tol)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, OrientationConstraint) and self.link == other.link
                and self.tolerance == other.tolerance and np.array_equal(self.orientation, other.orientation))

    __hash__ = None  # type: ignore[assignment]


@dataclasses.dataclass(frozen=True)
class PositionConstraint:
    """Keep the origin of ``link`` (default: the end-effector) inside the box
    [``minimum``, ``maximum``] of the box frame (``box_pose`` in the scene frame; default identity)."""

    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]
    link: str | None = None
    box_pose: np.ndarray | None = None

    def __post_init__(self) -> None:
        lo = _vector3(self.minimum, "position constraint: minimum")
        hi = _vector3(self.maximum, "position constraint: maximum")
        bad = [axis for axis, a, b in zip("xyz", lo, hi, strict=False) if a > b]
        if bad:
            raise InvalidInputError(f"position constraint: minimum {list(lo)} exceeds maximum {list(hi)} "
                                    f"on axis {', '.join(bad)}")
        object.__setattr__(self, "minimum", lo)
        object.__setattr__(self, "maximum", hi)
        if self.box_pose is not None:
            from arm_commander.planning.robot_model import check_pose

            T = check_pose(self.box_pose, "position constraint: box_pose")
            T.setflags(write=False)
            object.__setattr__(self, "box_pose", T)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PositionConstraint):
            return False
        same_pose = (self.box_pose is None and other.box_pose is None) or (
            self.box_pose is not None and other.box_pose is not None
            and np.array_equal(self.box_pose, other.box_pose))
        return (self.link == other.link and self.minimum == other.minimum and self.maximum == other.maximum
                and same_pose)

    __hash__ = None  # type: ignore[assignment]


@dataclasses.dataclass(frozen=True)
class JointConstraint:
    """Keep ``joint`` within [``minimum``, ``maximum``] (absolute values, rad or m)."""

    joint: str
    minimum: float
    maximum: float

    def __post_init__(self) -> None:
        try:
            lo, hi = float(self.minimum), float(self.maximum)
        except (TypeError, ValueError):
            raise InvalidInputError(f"joint constraint {self.joint!r}: bounds [{self.minimum!r}, {self.maximum!r}] "
                                    "are not numbers") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InvalidInputError(f"joint constraint {self.joint!r}: bounds [{lo}, {hi}] must be finite")
        if lo > hi:
            raise InvalidInputError(f"joint constraint {self.joint!r}: minimum {lo} exceeds maximum {hi}")
        object.__setattr__(self, "minimum", lo)
        object.__setattr__(self, "maximum", hi)


@dataclasses.dataclass(frozen=True)
class PathConstraints:
    """The constraints every state of a path must satisfy (all of them at once)."""

    orientation: Tuple[OrientationConstraint, ...] = ()
    position: Tuple[PositionConstraint, ...] = ()
    joints: Tuple[JointConstraint, ...] = ()

    def __post_init__(self) -> None:
        for field, cls in (("orientation", OrientationConstraint), ("position", PositionConstraint),
                           ("joints", JointConstraint)):
            value = getattr(self, field)
            if isinstance(value, cls):
                value = (value,)
            value = tuple(value)
            for item in value:
                if not isinstance(item, cls):
                    raise InvalidInputError(f"path constraints: {field} entry {item!r} is not a {cls.__name__}")
            object.__setattr__(self, field, value)

    @property
    def empty(self) -> bool:
        return not (self.orientation or self.position or self.joints)

    @classmethod
    def of(cls, *constraints) -> "PathConstraints":
        """Group loose constraint objects by kind."""
        o = [c for c in constraints if isinstance(c, OrientationConstraint)]
        p = [c for c in constraints if isinstance(c, PositionConstraint)]
        j = [c for c in constraints if isinstance(c, JointConstraint)]
        kinds = (OrientationConstraint, PositionConstraint, JointConstraint)
        other = [c for c in constraints if not isinstance(c, kinds)]
        if other:
            raise InvalidInputError(f"path constraints: {other[0]!r} is not a constraint")
        return cls(tuple(o), tuple(p), tuple(j))


def _log3(R: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.asarray(pin.log3(R))


def orientation_deviation(R: np.ndarray, free: Tuple[bool, ...]) -> np.ndarray:
    """The deviation [rad about x, y, z] of the rotation ``R`` (reference to link, in the
    reference's axes) that a constraint free about the ``free`` axes checks (0 on those).

    None free: the rotation vector of ``R``. One free axis a: the swing that carries a onto
    ``R``'s a (any rotation about a itself is allowed). Two free: the twist angle about the one
    constrained axis. All free: zeros.
    """
    n_free = sum(free)
    if n_free == 0:
        return _log3(R)
    out = np.zeros(3)
    if n_free == 3:
        return out
    if n_free == 1:
        a = free.index(True)
        v0, v1, v2 = (float(x) for x in R[:, a])
        # e_a x v written out (np.cross costs ~30 us: this runs in the planner's inner loop)
        axis = np.array(((0.0, -v2, v1), (v2, 0.0, -v0), (-v1, v0, 0.0))[a])
        s, c = math.sqrt(float(axis @ axis)), min(1.0, max(-1.0, (v0, v1, v2)[a]))
        if s < 1e-12:   # a kept (no swing) or flipped (a half turn about an undetermined axis)
            return out if c > 0 else np.where(np.arange(3) == a, 0.0, math.pi)
        return axis / s * math.atan2(s, c)
    b = free.index(False)
    x, y, z, w = tf.matrix_to_quaternion(R)
    angle = 2.0 * math.atan2((x, y, z)[b], w)
    out[b] = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return out


class ConstraintChecker:
    """Path constraints compiled for one robot model (names resolved, bounds intersected)."""

    def __init__(self, robot, constraints: PathConstraints | None) -> None:
        if constraints is None:
            constraints = PathConstraints()
        if not isinstance(constraints, PathConstraints):
            raise InvalidInputError(f"path constraints: {constraints!r} is not a PathConstraints")
        self.robot = robot
        self.constraints = constraints
        ee = robot.end_effector_link
        self._orientation = []
        for c in constraints.orientation:
            link = ee if c.link is None else c.link
            fid = robot.frame_id(link)  # UnknownNameError names the link
            free = tuple(t >= math.pi for t in c.tolerance)   # pi or more: free about that axis
            if not all(free):   # a constraint free about every axis constrains nothing
                self._orientation.append((c, link, fid, c.orientation.T.copy(), np.asarray(c.tolerance), free))
        self._position = []
        for pc in constraints.position:
            link = ee if pc.link is None else pc.link
            fid = robot.frame_id(link)
            inv = np.eye(4) if pc.box_pose is None else np.linalg.inv(pc.box_pose)
            self._position.append((pc, link, fid, inv, np.asarray(pc.minimum), np.asarray(pc.maximum)))
        lower, upper = np.array(robot.lower, dtype=float), np.array(robot.upper, dtype=float)
        for jc in constraints.joints:
            if jc.joint not in robot.joint_names:
                raise UnknownNameError("joint (joint constraint)", jc.joint, robot.joint_names)
            i = robot.joint_names.index(jc.joint)
            lo, hi = max(lower[i], jc.minimum), min(upper[i], jc.maximum)
            if lo > hi:
                raise InvalidInputError(f"joint constraint {jc.joint!r}: [{jc.minimum}, {jc.maximum}] does not "
                                        f"overlap the joint limits [{robot.lower[i]}, {robot.upper[i]}]")
            lower[i], upper[i] = lo, hi
        self.lower, self.upper = lower, upper
        self._has_joint = bool(constraints.joints)
        self._frames = sorted({f[2] for f in self._orientation} | {f[2] for f in self._position})
        self._data = robot.new_data()

    @property
    def empty(self) -> bool:
        return self.constraints.empty

    @property
    def orientation_terms(self) -> list:
        """The compiled orientation constraints: (constraint, link, frame id, R_ref^T, tolerances,
        free axes) each."""
        return list(self._orientation)

    def describe(self) -> list[str]:
        """The orientation/position constraints the search checks state by state, in words."""
        out = [f"orientation constraint on {link} (tolerance {list(c.tolerance)} rad about x, y, z)"
               for c, link, *_ in self._orientation]
        out += [f"position constraint on {link} (box [{list(pc.minimum)}, {list(pc.maximum)}])"
                for pc, link, *_ in self._position]
        return out

    @property
    def has_cartesian(self) -> bool:
        """Whether any constraint needs forward kinematics (orientation or position)."""
        return bool(self._orientation or self._position)

    def _placements(self, q: np.ndarray, data):
        import pinocchio as pin

        model = self.robot.model
        pin.forwardKinematics(model, data, q)
        for fid in self._frames:
            pin.updateFramePlacement(model, data, fid)
        return data.oMf

    def satisfied(self, q: np.ndarray, data=None) -> bool:
        """Whether ``q`` (a validated array) satisfies every constraint."""
        if self._has_joint and (np.any(q < self.lower - 1e-9) or np.any(q > self.upper + 1e-9)):
            return False
        if not self._orientation and not self._position:
            return True
        oMf = self._placements(q, self._data if data is None else data)
        for _, _, fid, RrefT, tol, free in self._orientation:
            if np.any(np.abs(orientation_deviation(RrefT @ oMf[fid].rotation, free)) > tol):
                return False
        for _, _, fid, inv, lo, hi in self._position:
            p = inv[:3, :3] @ oMf[fid].translation + inv[:3, 3]
            if np.any(p < lo) or np.any(p > hi):
                return False
        return True

    def violations(self, q, data=None) -> list[str]:
        """Each violated constraint in words (empty if ``q`` satisfies all)."""
        q = self.robot.check_configuration(q)
        out = []
        for jc in self.constraints.joints:
            i = self.robot.joint_names.index(jc.joint)
            if not (jc.minimum - 1e-9 <= q[i] <= jc.maximum + 1e-9):
                out.append(f"joint constraint {jc.joint} in [{jc.minimum:.6g}, {jc.maximum:.6g}]: value {q[i]:.6g}")
        if self._orientation or self._position:
            oMf = self._placements(q, self._data if data is None else data)
            for c, link, fid, RrefT, tol, free in self._orientation:
                err = orientation_deviation(RrefT @ oMf[fid].rotation, free)
                if np.any(np.abs(err) > tol):
                    out.append(f"orientation constraint on {link}: deviation {np.round(err, 4).tolist()} rad "
                               f"about the reference x, y, z exceeds tolerance {list(c.tolerance)}")
            for pc, link, fid, inv, lo, hi in self._position:
                p = inv[:3, :3] @ oMf[fid].translation + inv[:3, 3]
                if np.any(p < lo) or np.any(p > hi):
                    out.append(f"position constraint on {link}: position {np.round(p, 4).tolist()} outside box "
                               f"[{list(pc.minimum)}, {list(pc.maximum)}]")
        return out
