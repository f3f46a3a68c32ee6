"""From a MoveRequest with partial targets and reference frames to a planning problem.

:func:`resolve_request` reads the current configuration ``q`` once and fills every ``None``
component of the request from it, *in the request's reference frame*: ``move_to_position(z=0.1,
reference_frame="fixture")`` keeps the current x and y as seen from the fixture, and the current
orientation. Frames are resolved through the :class:`~.frames.FrameTree` (links, scene
objects, custom frames). The result is a :class:`PlanningProblem` in the planning frame: either
a planner goal (joint / pose / position / orientation) or cartesian waypoints, plus the path
constraints compiled for the planning library.

Errors are :class:`MoveError` with a CommanderErrorCode and a message naming the value.
"""
from __future__ import annotations

import dataclasses
from typing import Any, List, Optional, Sequence, Tuple, cast

import numpy as np

from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.poses import TargetError
from arm_commander.api.requests import MoveKind, MoveRequest, PoseSpec
from arm_commander.api.states import CommanderErrorCode
from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import pose_matrix
from arm_commander.planning.constraints import (
    JointConstraint,
    OrientationConstraint,
    PathConstraints,
    PositionConstraint,
)
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.planner import JointGoal, OrientationGoal, PoseGoal, PositionGoal

__all__ = ["MoveError", "PlanningProblem", "resolve_request", "error_from_exception"]


class MoveError(Exception):
    """A move cannot be planned or executed; ``code`` says why, the message names the value."""

    def __init__(self, code: CommanderErrorCode, message: str) -> None:
        super().__init__(message)
        self.code = CommanderErrorCode(code)
        self.message = message


def error_from_exception(exc: BaseException, context: str = "") -> MoveError:
    """The MoveError of a validation exception of the planning library or of targets."""
    prefix = f"{context}: " if context else ""
    if isinstance(exc, MoveError):
        return exc
    if isinstance(exc, UnknownNameError):
        return MoveError(CommanderErrorCode.UNKNOWN_NAME, prefix + str(exc))
    if isinstance(exc, (InvalidInputError, TargetError, ValueError)):
        return MoveError(CommanderErrorCode.INVALID_INPUT, prefix + str(exc))
    return MoveError(CommanderErrorCode.INTERNAL, prefix + f"{type(exc).__name__}: {exc}")


@dataclasses.dataclass(frozen=True)
class PlanningProblem:
    """A move in the planning frame, ready for the planner or the cartesian path.

    goal: the planner goal (None for a cartesian move).
    waypoints: cartesian waypoints of ``link`` (4x4, planning frame); empty for planned moves.
    target: the pose of ``link`` the move ends at (planning frame; None for joint-space moves);
        ``check_position`` / ``check_orientation`` say which part of it is prescribed.
    """

    kind: MoveKind
    link: str
    start: np.ndarray
    goal: object
    waypoints: Tuple[np.ndarray, ...]
    constraints: PathConstraints
    target: Optional[np.ndarray]
    check_position: bool = True
    check_orientation: bool = True

    @property
    def cartesian(self) -> bool:
        return self.goal is None


def _fill_pose(spec: PoseSpec, current: np.ndarray) -> np.ndarray:
    """The pose of ``spec`` with None components taken from ``current`` (both in one frame)."""
    return spec.filled(current)


def _xyz(values: Sequence[float]) -> Tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))


def _joint_goal(request: MoveRequest, q: np.ndarray, robot: Any, named_poses: Any) -> np.ndarray:
    names = robot.joint_names
    if request.kind is MoveKind.NAMED:
        return named_poses.values(request.named_pose)
    values = list(request.joint_positions)
    if request.joint_names:
        goal = q.copy()
        for n, v in zip(request.joint_names, values, strict=False):
            if n not in names:
                raise UnknownNameError("joint (joint pose)", n, names)
            if v is not None:
                goal[names.index(n)] = v
        return goal
    if len(values) != len(names):
        raise InvalidInputError(f"joint pose: expected {len(names)} values {list(names)}, got "
                                f"{len(values)}: {values}")
    return np.array([q[i] if v is None else float(v) for i, v in enumerate(values)])


def _constraints(request: MoveRequest, q: np.ndarray, frames: Any, link: str) -> PathConstraints:
    orient: List[OrientationConstraint] = []
    pos: List[PositionConstraint] = []
    joints: List[JointConstraint] = []
    robot = frames.robot
    for i, c in enumerate(request.constraints):
        where = f"path constraint [{i}]"
        if isinstance(c, OrientationConstraintSpec):
            c_link = c.link or link
            robot.frame_id(c_link)
            if c.orientation is None:
                R = robot.frame_pose(q, c_link)[:3, :3]       # keep the orientation at the start
            else:
                R_local = (tf.rpy_to_matrix(c.orientation) if len(c.orientation) == 3
                           else tf.quaternion_to_matrix(c.orientation))
                R = frames.to_planning(tf.make_transform((0, 0, 0), R_local), c.frame, q)[:3, :3]
            orient.append(OrientationConstraint(R, _xyz(c.tolerance), c_link))
        elif isinstance(c, PositionConstraintSpec):
            c_link = c.link or link
            robot.frame_id(c_link)
            box = None if c.frame is None else frames.pose(c.frame, q)
            if c.box_pose is not None:
                # A rotated (or shifted) box: its own frame placed in the constraint's frame.
                placed = pose_matrix(list(c.box_pose), f"{where}.box_pose", error=InvalidInputError)
                box = placed if box is None else box @ placed
            pos.append(PositionConstraint(_xyz(c.minimum), _xyz(c.maximum), c_link, box))
        elif isinstance(c, JointConstraintSpec):
            if c.joint not in robot.joint_names:
                raise UnknownNameError(f"joint ({where})", c.joint, robot.joint_names)
            joints.append(JointConstraint(c.joint, c.minimum, c.maximum))
        else:
            raise InvalidInputError(f"{where}: {c!r} is not a constraint spec")
    return PathConstraints(tuple(orient), tuple(pos), tuple(joints))


def resolve_request(request: MoveRequest, q: Sequence[float], frames: Any, named_poses: Any) -> PlanningProblem:
    """The planning problem of ``request`` at configuration ``q`` (see the module docstring).

    Raises MoveError (UNKNOWN_NAME for unknown frames, links, joints and named poses,
    INVALID_INPUT for malformed values).
    """
    robot = frames.robot
    try:
        request = request.validated()
        q0 = np.asarray(robot.check_configuration(q, "current joint positions"), dtype=float)
        link = request.link or robot.end_effector_link
        if not robot.has_frame(link):
            raise UnknownNameError("end-effector link", link, robot.link_names)
        constraints = _constraints(request, q0, frames, link)
        kind = request.kind
        if kind in (MoveKind.NAMED, MoveKind.JOINT):
            goal = _joint_goal(request, q0, robot, named_poses)
            return PlanningProblem(kind, link, q0, JointGoal(cast(Sequence[float], goal)), (), constraints, None)
        move = _CartesianMove(request, q0, frames, link, constraints)
        if kind is MoveKind.DISPLACEMENT:
            return move.displacement()
        if kind in (MoveKind.MULTI_POSE, MoveKind.MULTI_POSITION):
            return move.waypoints()
        return move.single_target()
    except MoveError:
        raise
    except (UnknownNameError, InvalidInputError, TargetError, ValueError) as exc:
        raise error_from_exception(exc) from None


class _CartesianMove:
    """The pose-space kinds of one request at one configuration (planning frame throughout)."""

    def __init__(self, request: MoveRequest, q: np.ndarray, frames: Any, link: str,
                 constraints: PathConstraints) -> None:
        self.request, self.q, self.frames, self.link, self.constraints = request, q, frames, link, constraints
        self.frame = request.frame
        self.T_frame = frames.pose(self.frame, q) if self.frame is not None else np.eye(4)
        self.T_link = frames.robot.frame_pose(q, link)

    def _problem(self, goal: object, waypoints: Tuple[np.ndarray, ...], target: np.ndarray,
                 check_position: bool = True, check_orientation: bool = True) -> PlanningProblem:
        return PlanningProblem(self.request.kind, self.link, self.q, goal, waypoints, self.constraints, target,
                               check_position, check_orientation)

    def displacement(self) -> PlanningProblem:
        """The current link pose moved along the axes of the request's frame."""
        goal_T = self.T_link.copy()
        goal_T[:3, 3] += self.T_frame[:3, :3] @ np.asarray(self.request.displacement, dtype=float)
        if self.request.cartesian:
            return self._problem(None, (goal_T,), goal_T)
        return self._problem(PoseGoal(goal_T, self.link), (), goal_T)

    def waypoints(self) -> PlanningProblem:
        """Cartesian waypoints; None components come from the pose at the start of the move (in
        the waypoint's frame), as the published arm_commander documents, not from the previous
        waypoint."""
        q, frames, T_frame = self.q, self.frames, self.T_frame
        waypoints = []
        for spec in self.request.targets:
            if spec.frame is not None and spec.frame != self.frame:
                T_spec = frames.pose(spec.frame, q)
                world = T_spec @ _fill_pose(spec, np.linalg.inv(T_spec) @ self.T_link)
            else:
                world = T_frame @ _fill_pose(spec, np.linalg.inv(T_frame) @ self.T_link)
            waypoints.append(world)
        return self._problem(None, tuple(waypoints), waypoints[-1])

    def single_target(self) -> PlanningProblem:
        """POSE / POSITION / ORIENTATION: one target, None components read in its frame."""
        request, link = self.request, self.link
        spec = request.targets[0]
        spec_frame = spec.frame or self.frame
        T_ref = self.frames.pose(spec_frame, self.q) if spec_frame is not None else np.eye(4)
        goal_T = T_ref @ _fill_pose(spec, np.linalg.inv(T_ref) @ self.T_link)
        check_p, check_o = True, True
        goal: object
        if request.kind is MoveKind.POSITION and request.free_orientation:
            goal, check_o = PositionGoal(goal_T[:3, 3].copy(), link), False
        elif request.kind is MoveKind.ORIENTATION and request.free_position:
            goal, check_p = OrientationGoal(goal_T[:3, :3].copy(), link), False
        else:
            goal = PoseGoal(goal_T, link)
        if request.cartesian:
            if not (check_p and check_o):
                raise InvalidInputError("a cartesian move needs a complete target pose "
                                        "(free_orientation/free_position are for planned moves)")
            return self._problem(None, (goal_T,), goal_T)
        return self._problem(goal, (), goal_T, check_p, check_o)
