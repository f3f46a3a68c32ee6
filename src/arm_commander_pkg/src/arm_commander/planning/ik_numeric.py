"""Generic numerical inverse kinematics: damped least squares (Levenberg-Marquardt) with random
restarts, joint limits respected by projection.

Works for any RobotModel (tested on the UR10 and the Franka Panda). Three goal kinds:

    * ``IkMode.POSE``: full 6-D pose of a frame,
    * ``IkMode.POSITION``: position of the frame origin, orientation free,
    * ``IkMode.ORIENTATION``: orientation of the frame, position free.

Each attempt iterates q <- clip(q - J^T (J J^T + lambda I)^{-1} r, lower, upper), with the
residual r and its exact Jacobian J (log-map Jacobians from Pinocchio) and the damping
lambda = |r|^2 + lambda_min (Sugihara's choice: large steps are damped far from the goal, Newton
steps near it give quadratic convergence to the 1e-9 tolerance). Attempts start from the seed,
then from uniformly random configurations. An attempt is abandoned when it stalls (typically
against a joint limit or in a local minimum of a redundant arm).

The caller passes a Data workspace (``robot.new_data()``); nothing here keeps state.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Iterator

import numpy as np
import pinocchio as pin

from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import unit_quaternion
from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.robot_model import RobotModel, check_pose

#: Gain of the residual-dependent damping (lambda = DAMPING_GAIN * |r|^2 + lambda_min).
DAMPING_GAIN = 0.1


class IkMode(str, Enum):
    """Which part of the target an IK solution must match."""

    POSE = "pose"
    POSITION = "position"
    ORIENTATION = "orientation"


@dataclass(frozen=True)
class NumericIkOptions:
    """Settings of the numerical solver.

    Attributes:
        max_iterations: iterations per attempt.
        max_attempts: attempts in total (the seed, then random restarts).
        position_tolerance: [m] success threshold on the position error.
        orientation_tolerance: [rad] success threshold on the rotation angle error.
        min_damping: lambda_min of the damping lambda = |r|^2 + lambda_min.
        max_step: [rad or m] largest change of one joint per iteration (keeps the linearisation
            meaningful far from the goal).
        stall_iterations: abandon an attempt whose residual did not shrink by 1 % in this many
            iterations.
    """

    max_iterations: int = 150
    max_attempts: int = 40
    position_tolerance: float = 1e-9
    orientation_tolerance: float = 1e-9
    min_damping: float = 1e-12
    max_step: float = 0.6
    stall_iterations: int = 12

    def __post_init__(self):
        for name in ("max_iterations", "max_attempts", "stall_iterations"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < 1:
                raise InvalidInputError(f"NumericIkOptions.{name} must be an integer >= 1, got {v!r}")
        for name in ("position_tolerance", "orientation_tolerance", "max_step"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidInputError(f"NumericIkOptions.{name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.min_damping) and self.min_damping >= 0):
            raise InvalidInputError(f"NumericIkOptions.min_damping must be >= 0, got "
                                    f"{self.min_damping!r}")


@dataclass(frozen=True)
class NumericIkAttempt:
    """Outcome of one attempt (converged or not)."""

    q: np.ndarray
    converged: bool
    position_error: float
    orientation_error: float
    iterations: int
    start: str  # "seed" or "random"


class _Goal:
    """Residual and Jacobian of one goal kind, evaluated on a Data workspace."""

    def __init__(self, mode: IkMode, target: pin.SE3):
        self.mode = mode
        self.target = target
        self.p_t = np.array(target.translation)
        self.R_t = np.array(target.rotation)

    def errors(self, model, data, q, fid):
        """(position error, orientation error, frame placement) by forward kinematics only."""
        pin.forwardKinematics(model, data, q)
        M = pin.updateFramePlacement(model, data, fid)
        dp = M.translation - self.p_t
        w = pin.log3(M.rotation.T @ self.R_t)
        return math.sqrt(float(dp @ dp)), math.sqrt(float(w @ w)), M

    def evaluate(self, model, data, q, fid):
        """(residual, jacobian, position error, orientation error)."""
        pin.computeJointJacobians(model, data, q)
        M = pin.updateFramePlacement(model, data, fid)
        p, R = M.translation, M.rotation
        pos_err = float(np.linalg.norm(p - self.p_t))
        R_err = R.T @ self.R_t
        rot_vec = pin.log3(R_err)
        rot_err = float(np.linalg.norm(rot_vec))
        if self.mode is IkMode.POSE:
            iMd = M.actInv(self.target)
            r = pin.log6(iMd).vector
            Jl = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)
            J = -pin.Jlog6(iMd.inverse()) @ Jl
        elif self.mode is IkMode.POSITION:
            r = p - self.p_t
            J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        else:
            r = rot_vec
            Jl = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)[3:]
            J = -pin.Jlog3(R_err) @ R_err.T @ Jl
        return r, J, pos_err, rot_err

    def satisfied(self, pos_err, rot_err, opts: NumericIkOptions) -> bool:
        if self.mode is IkMode.POSITION:
            return pos_err <= opts.position_tolerance
        if self.mode is IkMode.ORIENTATION:
            return rot_err <= opts.orientation_tolerance
        return pos_err <= opts.position_tolerance and rot_err <= opts.orientation_tolerance


def solve_from(robot: RobotModel, q0: np.ndarray, target: pin.SE3, frame_id: int,
               data: pin.Data, mode: IkMode = IkMode.POSE,
               options: NumericIkOptions = NumericIkOptions(), respect_limits: bool = True,
               start: str = "seed") -> NumericIkAttempt:
    """One damped-least-squares attempt from q0 (already validated).

    With ``respect_limits`` every iterate is clipped into the joint limits (so a converged
    result is within them); without it the limits are ignored, which the front-end uses to tell
    "no solution" from "solutions only outside the limits".
    """
    model = robot.model
    lower, upper = robot.lower, robot.upper
    goal = _Goal(mode, target)
    q = np.array(q0, dtype=float)
    if respect_limits:
        np.clip(q, lower, upper, out=q)
    best_norm = math.inf
    last_progress = 0
    eye = np.eye(6 if mode is IkMode.POSE else 3)
    # A start that already satisfies the goal (the closed-form seeds) costs one FK only.
    pos_err, rot_err, _ = goal.errors(model, data, q, frame_id)
    if goal.satisfied(pos_err, rot_err, options):
        return NumericIkAttempt(q, True, pos_err, rot_err, 0, start)
    for it in range(options.max_iterations + 1):
        r, J, pos_err, rot_err = goal.evaluate(model, data, q, frame_id)
        if goal.satisfied(pos_err, rot_err, options):
            return NumericIkAttempt(q, True, pos_err, rot_err, it, start)
        norm = float(r @ r)
        if norm < 0.99 * best_norm:
            best_norm, last_progress = norm, it
        elif it - last_progress >= options.stall_iterations:
            break
        if it == options.max_iterations:
            break
        lam = DAMPING_GAIN * norm + options.min_damping
        dq = -J.T @ np.linalg.solve(J @ J.T + lam * eye, r)
        big = float(np.max(np.abs(dq)))
        if big > options.max_step:
            dq *= options.max_step / big
        q = q + dq
        if respect_limits:
            np.clip(q, lower, upper, out=q)
    return NumericIkAttempt(q, False, pos_err, rot_err, it, start)


def attempts(robot: RobotModel, target: pin.SE3, frame_id: int, seed: np.ndarray,
             data: pin.Data, rng: np.random.Generator, mode: IkMode = IkMode.POSE,
             options: NumericIkOptions = NumericIkOptions(), respect_limits: bool = True,
             max_attempts: int | None = None) -> Iterator[NumericIkAttempt]:
    """Attempts from the seed, then from random configurations (lazily, for the front-end to
    stop at the first acceptable solution)."""
    n = options.max_attempts if max_attempts is None else max_attempts
    for k in range(n):
        q0 = seed if k == 0 else robot.random_configuration(rng)
        yield solve_from(robot, q0, target, frame_id, data, mode, options, respect_limits,
                         "seed" if k == 0 else "random")


def rotation_from(orientation, name: str = "orientation") -> np.ndarray:
    """A validated 3x3 rotation from a rotation matrix or a unit quaternion [x, y, z, w]."""
    try:
        a = np.array(orientation, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: not numeric: {orientation!r}") from exc
    if a.shape == (4,):
        q = unit_quaternion(a.tolist(), name, error=InvalidInputError, norm_tolerance=1e-6)
        return tf.quaternion_to_matrix(q)
    if a.shape != (3, 3):
        raise InvalidInputError(f"{name}: expected a 3x3 rotation matrix or a quaternion "
                                f"[x, y, z, w], got shape {a.shape}")
    T = np.eye(4)
    T[:3, :3] = a
    return check_pose(T, name)[:3, :3]
