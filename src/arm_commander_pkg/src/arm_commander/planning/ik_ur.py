"""Closed-form inverse kinematics of UR-type arms (UR3/UR5/UR10 and their e-series).

The solver does not assume any particular URDF convention or robot size. It reads the joint axes
of the Pinocchio model at q = 0 and checks the UR structure:

    axis1 ⟂ axis2, axis1 ∩ axis2;  axis2 ∥ axis3 ∥ axis4;  axis4 ⟂ axis5, axis4 ∩ axis5;
    axis5 ⟂ axis6, axis5 ∩ axis6.

From the axis lines it builds Denavit-Hartenberg frames with the UR pattern
alpha = (π/2, 0, 0, π/2, -π/2, 0), a = (0, a2, a3, 0, 0, 0), d = (d1, 0, 0, d4, d5, d6)
(offsets along the parallel axes 2-4 all land in d4), plus

    * ``base_transform``: the DH base frame in the model's base frame (e.g. ``world`` with a
      pedestal below ``base_link``),
    * joint signs and offsets: theta_dh = sign * q + offset (URDF joint zero vs DH zero),
    * a constant tool transform from the DH flange to every frame rigidly attached to the last
      joint (``tool0``, ``ee_tip``, ...).

The result is verified against Pinocchio's forward kinematics on random configurations before
the solver accepts the robot (:class:`UnsupportedKinematicsError` otherwise, naming the check).

IK (the derivation follows the geometry above; cf. Hawkins 2013 for the same closed form):
    wrist centre p5 = p6 - d6 z6;  theta1 from (p5 . z1) = d4  (2 solutions)
    theta5 from (z6 . z1) = cos theta5                          (2 solutions)
    theta6 from z1 expressed in the flange frame
    theta2, theta3 from the planar 2R problem of axes 2-3       (2 solutions)
    theta4 = theta234 - theta2 - theta3
giving up to 8 solutions. Joints of UR arms have ±2π ranges, so each solution has up to 2^6
2π-shifted equivalents; :func:`nearest_equivalent` picks, per joint, the one nearest a seed
within the limits (optimal because the limits are a box and the distance is a sum over joints).

The arithmetic is scalar ``math`` on purpose: for 8 solutions of 6 joints, numpy's per-call
overhead dominates the flops (a numpy version over the 8 branches took 12 x as long, 99 vs
8 us), and this path is the hot loop of IK-heavy planning; the front-end's side is in ik_fast.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from arm_commander.planning.errors import InvalidInputError, UnsupportedKinematicsError
from arm_commander.planning.robot_model import RobotModel

TWO_PI = 2.0 * math.pi

#: |s5| below this is treated as the wrist singularity (axes 4 and 6 aligned), where only
#: theta4 + theta6 is determined; theta6 is then taken from the seed.
WRIST_SINGULARITY = 1e-9

#: Slack (relative) on the acos/asin arguments so that poses exactly on the workspace boundary,
#: computed by FK in floating point, are not rejected.
_BOUNDARY_SLACK = 1e-10


@dataclass(frozen=True)
class URParameters:
    """DH parameters of a UR-type arm (metres), in the official UR sign convention when the
    URDF follows it (UR10: d1 0.1273, a2 -0.612, a3 -0.5723, d4 0.163941, d5 0.1157, d6 0.0922)."""

    d1: float
    a2: float
    a3: float
    d4: float
    d5: float
    d6: float


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _closest_points(p1, w1, p2, w2):
    """Closest points of two lines (p + t w), or None for parallel lines."""
    n = np.cross(w1, w2)
    nn = float(n @ n)
    if nn < 1e-18:
        return None
    d = p2 - p1
    t1 = float(np.cross(d, w2) @ n) / nn
    t2 = float(np.cross(d, w1) @ n) / nn
    return p1 + t1 * w1, p2 + t2 * w2


def _angle_about(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> float:
    """Signed angle rotating unit vector a onto b about ``axis`` (a, b ⟂ axis)."""
    return math.atan2(float(np.cross(a, b) @ axis), float(a @ b))


def _frame(origin, x, z) -> np.ndarray:
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, origin
    return T


def _wrap(a: float) -> float:
    """a wrapped to (-π, π]."""
    a = math.fmod(a + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) as a 4x4 matrix."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


class URKinematics:
    """Closed-form IK of a UR-type 6-joint group, with parameters detected from the model.

    Immutable after construction; thread-safe (no scratch state is kept).

    Attributes:
        robot: the RobotModel it was built for.
        params: detected :class:`URParameters`.
        base_transform: 4x4 pose of the DH base frame in ``robot.base_frame``.
        joint_signs, joint_offsets: theta_dh = sign * q + offset.
        flange_frame: the frame used to define d6 (``tool0`` when the model has it).
        tool_frames: names of frames usable as IK frames (rigidly attached to the last joint).
    """

    ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

    def __init__(self, robot: RobotModel, flange_frame: str | None = None,
                 structure_tolerance: float = 1e-6, verify_tolerance: float | None = None,
                 verify_samples: int = 16):
        """Detect the UR structure of ``robot``.

        Args:
            robot: a 6-joint group of revolute joints.
            flange_frame: frame whose origin defines d6 (default ``tool0`` if it is attached to
                the last joint, else ``robot.end_effector_link``). Any choice gives the same IK.
            structure_tolerance: allowed deviation (rad for angles between axes, m for axis
                distances) from the ideal UR geometry. Slightly off-nominal (calibrated) arms can
                be accepted with a larger value: the closed form is then only a seed that the
                front-end's Newton refinement corrects.
            verify_tolerance: max FK difference (m / rad) between the detected DH model and
                Pinocchio on random configurations; default 1000 * structure_tolerance.
            verify_samples: number of random configurations for that check.

        Raises:
            UnsupportedKinematicsError: the group is not UR-like; the message names the check.
        """
        self.robot = robot
        model = robot.model
        tol = float(structure_tolerance)
        if robot.nq != 6:
            raise UnsupportedKinematicsError(f"UR closed-form IK needs 6 joints, "
                                             f"{robot.joint_names} has {robot.nq}")
        data = model.createData()
        q0 = np.zeros(6)
        pin.computeJointJacobians(model, data, q0)
        pin.framesForwardKinematics(model, data, q0)
        w, p = _joint_axes(robot, np.array(data.J))
        i12, i45, i56 = _ur_axis_points(w, p, robot.joint_names, tol)
        signs = np.ones(6)
        signs[2] = 1.0 if w[2] @ w[1] > 0 else -1.0
        signs[3] = 1.0 if w[3] @ w[1] > 0 else -1.0
        z = [w[0], w[1], w[1], w[1], w[4], w[5]]  # z_{j-1} of the DH frames = axis of joint j
        o0, x0, (d1, a2, a3, d4, d5), offsets, x5 = _dh_frames(robot, data, w, p, z, (i12, i45, i56))
        flange_frame = _flange_frame(robot, flange_frame)
        f = data.oMf[robot.frame_id(flange_frame)].translation
        d6 = float((f - i56) @ z[5])

        self.params = URParameters(d1, a2, a3, d4, d5, d6)
        self.flange_frame = flange_frame
        self.joint_signs = signs
        self.joint_offsets = offsets
        self.base_transform = _frame(o0, x0, z[0])
        self._base_inv = np.linalg.inv(self.base_transform)
        flange0 = _frame(i56 + d6 * z[5], x5, z[5])  # x6 = x5
        # Tool transforms (DH flange -> frame) of every frame that moves with the last joint.
        tools = {}
        for name in robot.frame_names:
            fid = robot.frame_id(name)
            if model.frames[fid].parentJoint == model.njoints - 1:
                tools[name] = np.linalg.inv(flange0) @ data.oMf[fid].homogeneous
        self._tool = tools
        self._tool_inv = {k: np.linalg.inv(v) for k, v in tools.items()}
        self.tool_frames = tuple(tools)
        self._dh = (d1, a2, a3, d4, d5, d6, *signs.tolist(), *offsets.tolist())  # floats, hot path
        self._verify(verify_tolerance if verify_tolerance is not None else 1000.0 * tol,
                     verify_samples)

    # ------------------------------------------------------------------ forward model
    def dh_angles(self, q) -> np.ndarray:
        """DH joint angles of model configuration q."""
        return self.joint_signs * np.asarray(q, dtype=float) + self.joint_offsets

    def forward(self, q, frame: str | None = None) -> np.ndarray:
        """Pose of ``frame`` in the model base frame by the detected DH model (for checks)."""
        th = self.dh_angles(q)
        P = self.params
        d = (P.d1, 0.0, 0.0, P.d4, P.d5, P.d6)
        a = (0.0, P.a2, P.a3, 0.0, 0.0, 0.0)
        T = self.base_transform.copy()
        for j in range(6):
            T = T @ dh_transform(th[j], d[j], a[j], self.ALPHA[j])
        return T @ self.tool_transform(frame)

    def tool_transform(self, frame: str | None = None) -> np.ndarray:
        """Constant pose of ``frame`` in the DH flange frame."""
        frame = self.robot.end_effector_link if frame is None else frame
        try:
            return self._tool[frame]
        except KeyError:
            self.robot.frame_id(frame)  # UnknownNameError for names the model lacks
            raise InvalidInputError(
                f"frame {frame!r} does not move rigidly with {self.robot.joint_names[-1]!r}; "
                f"closed-form IK frames: {', '.join(self.tool_frames)}") from None

    def supports_frame(self, frame: str) -> bool:
        """Whether ``frame`` can be the IK frame of the closed form."""
        return frame in self._tool

    def _verify(self, tol: float, samples: int) -> None:
        rng = np.random.default_rng(12345)
        data = self.robot.new_data()
        frame = self.flange_frame
        for _ in range(samples):
            q = rng.uniform(-math.pi, math.pi, 6)
            T_model = self.robot.frame_pose(q, frame, data)
            T_dh = self.forward(q, frame)
            err = max(float(np.max(np.abs(T_model[:3, 3] - T_dh[:3, 3]))),
                      float(np.max(np.abs(T_model[:3, :3] - T_dh[:3, :3]))))
            if err > tol:
                raise UnsupportedKinematicsError(
                    f"detected UR parameters {self.params} reproduce the model's FK only to "
                    f"{err:.3g} (> {tol:.3g}) at q = {q.tolist()}")

    # ------------------------------------------------------------------ inverse
    def solutions(self, target_pose: np.ndarray, frame: str | None = None,
                  seed_q6: float = 0.0) -> list[list[float]]:
        """All closed-form solutions (up to 8) for ``frame`` at ``target_pose`` (4x4, model
        base frame; not validated here, see kinematics.solve_ik), as lists of model joint values
        wrapped to (-π, π]. Empty when the pose is out of reach.

        ``seed_q6`` is the value given to the last joint at the wrist singularity, where only
        the sum of joints 4 and 6 is determined.
        """
        return [[_wrap(v) for v in q] for q in self.raw_solutions(target_pose, frame, seed_q6)]

    def raw_solutions(self, target_pose: np.ndarray, frame: str | None = None,
                      seed_q6: float = 0.0) -> list[list[float]]:
        """Like :meth:`solutions` but without wrapping the angles (any 2π shift)."""
        return self._solve_dh(self.dh_target(target_pose, frame), seed_q6)

    def dh_target(self, target_pose: np.ndarray, frame: str | None = None) -> list[list[float]]:
        """The DH flange pose (rows of a 4x4, DH base frame) that puts ``frame`` at
        ``target_pose`` (model base frame)."""
        frame = self.robot.end_effector_link if frame is None else frame
        Ti = self._tool_inv.get(frame)
        if Ti is None:
            self.tool_transform(frame)  # raises the error that names the frame
        return (self._base_inv @ target_pose @ Ti).tolist()

    def solve_dh(self, T: list[list[float]], seed_q6: float) -> list[list[float]]:
        """The branches (unwrapped, model joint values) for the DH flange pose ``T`` of
        :meth:`dh_target`; the front-end's hot path calls the two steps itself."""
        return self._solve_dh(T, seed_q6)

    def _solve_dh(self, T: list[list[float]], seed_q6: float) -> list[list[float]]:
        # long: one closed-form derivation (shoulder -> wrist 5 -> wrist 6 -> planar elbow), its
        # eight branches nested as the algebra branches; split, the geometric steps that share
        # c1/s1, c5/s5 and c6/s6 would be scattered, and this is the hot path in plain floats.
        (d1, a2, a3, d4, d5, d6, sg0, sg1, sg2, sg3, sg4, sg5,
         of0, of1, of2, of3, of4, of5) = self._dh
        cos, sin, atan2, acos, asin = math.cos, math.sin, math.atan2, math.acos, math.asin
        r00, r01, r02, px = T[0]
        r10, r11, r12, py = T[1]
        r20, r21, r22, pz = T[2]
        # wrist centre (origin of DH frame 5)
        wx, wy, wz = px - d6 * r02, py - d6 * r12, pz - d6 * r22
        r = math.hypot(wx, wy)
        if r < abs(d4) * (1.0 - _BOUNDARY_SLACK) or r == 0.0:
            return []
        ratio = max(-1.0, min(1.0, d4 / r))
        phi = atan2(wy, wx)
        asn = asin(ratio)
        out: list[list[float]] = []
        s6_seed = (seed_q6 * sg5 + of5)
        for th1 in (phi + asn, phi + math.pi - asn):
            c1, s1 = cos(th1), sin(th1)
            # z1 = (s1, -c1, 0): cos(theta5) = z6 . z1
            c5 = r02 * s1 - r12 * c1
            c5 = 1.0 if c5 > 1.0 else (-1.0 if c5 < -1.0 else c5)  # (no min/max calls: hot)
            t5 = acos(c5)
            for th5 in (t5, -t5):
                s5 = sin(th5)
                # z1 in the flange frame is (s5 c6, -s5 s6, c5)
                zx = r00 * s1 - r10 * c1      # z1 . x6
                zy = r01 * s1 - r11 * c1      # z1 . y6
                if abs(s5) < WRIST_SINGULARITY:
                    th6 = s6_seed
                else:
                    th6 = atan2(-zy / s5, zx / s5)
                c6, s6 = cos(th6), sin(th6)
                # z4 = -(s6 x6 + c6 y6); x5 = c6 x6 - s6 y6; z5 = z6; x4 = c5 x5 - s5 z5
                z4x = -(s6 * r00 + c6 * r01)
                z4y = -(s6 * r10 + c6 * r11)
                z4z = -(s6 * r20 + c6 * r21)
                x5x, x5y, x5z = c6 * r00 - s6 * r01, c6 * r10 - s6 * r11, c6 * r20 - s6 * r21
                x4x, x4y, x4z = c5 * x5x - s5 * r02, c5 * x5y - s5 * r12, c5 * x5z - s5 * r22
                # O3 = wrist centre - d5 z4 - d4 z1, in frame 1 (x1 = (c1, s1, 0), y1 = z0)
                o3x = wx - d5 * z4x - d4 * s1
                o3y = wy - d5 * z4y + d4 * c1
                o3z = wz - d5 * z4z
                X = o3x * c1 + o3y * s1
                Y = o3z - d1
                c3 = (X * X + Y * Y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
                if abs(c3) > 1.0 + _BOUNDARY_SLACK:
                    continue
                c3 = 1.0 if c3 > 1.0 else (-1.0 if c3 < -1.0 else c3)
                t3 = acos(c3)
                th234 = atan2(x4z, x4x * c1 + x4y * s1)
                base2 = atan2(Y, X)
                for th3 in (t3, -t3):
                    s3 = sin(th3)
                    th2 = base2 - atan2(a3 * s3, a2 + a3 * c3)
                    th4 = th234 - th2 - th3
                    out.append([(th1 - of0) * sg0, (th2 - of1) * sg1, (th3 - of2) * sg2,
                                (th4 - of3) * sg3, (th5 - of4) * sg4, (th6 - of5) * sg5])
        return out


def nearest_equivalent(q: list[float], seed: list[float], lower: list[float],
                       upper: list[float], tol: float = 1e-9) -> list[float] | None:
    """The 2π-shifted variant of revolute configuration q nearest ``seed`` within the limits
    (each joint independently), or None if some joint has no variant within its limits.

    Values within ``tol`` outside a limit are clipped onto it (closed-form solutions of poses
    computed at a limit land there up to rounding).
    """
    out = []
    floor, ceil = math.floor, math.ceil
    for v, s, lo, hi in zip(q, seed, lower, upper, strict=False):
        k = round((s - v) / TWO_PI)
        kmin = ceil((lo - tol - v) / TWO_PI)
        kmax = floor((hi + tol - v) / TWO_PI)
        if kmin > kmax:
            return None
        k = kmin if k < kmin else (kmax if k > kmax else k)
        x = v + k * TWO_PI
        out.append(lo if x < lo else (hi if x > hi else x))
    return out


def nearest_equivalents(solutions: np.ndarray, seed: np.ndarray, lower: np.ndarray,
                        upper: np.ndarray, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`nearest_equivalent` for a (k x n) array of solutions.

    Returns (shifted solutions (k x n), mask of the rows that have an equivalent within limits).
    Rows outside the mask hold the unconstrained nearest-to-seed variant (for messages).
    """
    k = np.round((seed - solutions) / TWO_PI)
    kmin = np.ceil((lower - tol - solutions) / TWO_PI)
    kmax = np.floor((upper + tol - solutions) / TWO_PI)
    ok = np.all(kmin <= kmax, axis=1)
    kc = np.minimum(np.maximum(k, kmin), kmax)
    kc[~ok] = k[~ok]
    shifted = solutions + kc * TWO_PI
    shifted[ok] = np.clip(shifted[ok], lower, upper)
    return shifted, ok


def _joint_axes(robot: RobotModel, J: np.ndarray) -> tuple[list, list]:
    """(unit axis, point of the axis line closest to the origin) of each joint, from the
    zero-configuration Jacobian; UnsupportedKinematicsError for a joint that is not revolute."""
    w, p = [], []
    for j in range(6):
        v, om = J[:3, j], J[3:, j]
        n = np.linalg.norm(om)
        if n < 0.5:
            raise UnsupportedKinematicsError(
                f"UR closed-form IK needs revolute joints; {robot.joint_names[j]!r} is not")
        om = om / n
        w.append(om)
        p.append(np.cross(om, v / n))
    return w, p


def _ur_axis_points(w: list, p: list, names: Sequence[str], tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Check the UR axis structure (1 perpendicular to 2; 2, 3, 4 parallel; 4 perpendicular to
    5, 5 to 6; the intersecting pairs intersect) and return the points where axes 1-2, 4-5 and
    5-6 meet."""
    def perpendicular(i, k):
        if abs(float(w[i] @ w[k])) > tol:
            raise UnsupportedKinematicsError(
                f"not UR kinematics: axes of {names[i]!r} and {names[k]!r} are not "
                f"perpendicular (cos = {float(w[i] @ w[k]):.3g})")

    def parallel(i, k):
        if np.linalg.norm(np.cross(w[i], w[k])) > tol:
            raise UnsupportedKinematicsError(
                f"not UR kinematics: axes of {names[i]!r} and {names[k]!r} are not parallel")

    def intersection(i, k):
        cp = _closest_points(p[i], w[i], p[k], w[k])
        if cp is None or np.linalg.norm(cp[0] - cp[1]) > tol:
            dist = "parallel" if cp is None else f"{np.linalg.norm(cp[0] - cp[1]):.3g} m apart"
            raise UnsupportedKinematicsError(
                f"not UR kinematics: axes of {names[i]!r} and {names[k]!r} do not "
                f"intersect ({dist})")
        return 0.5 * (cp[0] + cp[1])

    perpendicular(0, 1)
    parallel(1, 2)
    parallel(1, 3)
    perpendicular(3, 4)
    perpendicular(4, 5)
    return intersection(0, 1), intersection(3, 4), intersection(4, 5)


def _dh_frames(robot: RobotModel, data, w: list, p: list, z: list, points: tuple):
    """(frame-0 origin, frame-0 x axis, (d1, a2, a3, d4, d5), joint offsets, x5) of the DH model."""
    i12, i45, i56 = points
    # Frame 0 origin: the parent link of joint 1 (base_link) projected onto axis 1, so that
    # d1 is the usual shoulder height.
    links = robot.joint_links(robot.joint_names[0])
    parent_link = links[0] if links and robot.has_frame(links[0]) else robot.base_frame
    b = data.oMf[robot.frame_id(parent_link)].translation
    o0 = p[0] + float((b - p[0]) @ w[0]) * w[0]
    d1 = float((i12 - o0) @ z[0])
    x1 = _unit(np.cross(z[0], z[1]))
    x0 = x1  # theta1 offset 0 by choice of the (otherwise free) base x axis
    offsets = np.zeros(6)
    o1 = i12

    def foot(origin, j):
        """Foot of the perpendicular from ``origin`` onto the axis of joint j."""
        return p[j] + float((origin - p[j]) @ w[j]) * w[j]

    def planar_link(o_from, o_to, x_prev):
        v = o_to - o_from
        v = v - float(v @ z[1]) * z[1]
        n = np.linalg.norm(v)
        if n < 1e-6:
            raise UnsupportedKinematicsError("not UR kinematics: a link of the parallel "
                                             "axes 2-4 has zero length")
        x = v / n
        if x @ x_prev < -1e-9:  # keep the UR convention: zero pose stretched, a2, a3 < 0
            x = -x
        return x, float(v @ x)

    o2 = foot(o1, 2)
    x2, a2 = planar_link(o1, o2, x1)
    offsets[1] = _angle_about(x1, x2, z[1])
    o3 = foot(o2, 3)
    x3, a3 = planar_link(o2, o3, x2)
    offsets[2] = _angle_about(x2, x3, z[2])
    d4 = float((i45 - o3) @ z[3])
    x4 = _unit(np.cross(z[3], z[4]))
    offsets[3] = _angle_about(x3, x4, z[3])
    d5 = float((i56 - i45) @ z[4])
    x5 = _unit(np.cross(z[5], z[4]))
    offsets[4] = _angle_about(x4, x5, z[4])
    return o0, x0, (d1, a2, a3, d4, d5), offsets, x5


def _flange_frame(robot: RobotModel, flange_frame: str | None) -> str:
    """The frame defining d6: the given one, else ``tool0`` if it moves with the last joint,
    else the end-effector link; it must move with the last joint."""
    if flange_frame is None:
        on_last = robot.has_frame("tool0") and robot.parent_joint_index("tool0") == 5
        flange_frame = "tool0" if on_last else robot.end_effector_link
    if robot.parent_joint_index(flange_frame) != 5:
        raise UnsupportedKinematicsError(f"flange frame {flange_frame!r} does not move "
                                         f"with the last joint {robot.joint_names[5]!r}")
    return flange_frame
