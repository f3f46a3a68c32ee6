"""Joint-space motion planning with OMPL (PyPI ``ompl`` bindings) over a planning scene.

:class:`MotionPlanner` plans from a start configuration to a goal:

* :class:`JointGoal` (a configuration), :class:`PoseGoal` (full pose of a link),
  :class:`PositionGoal` (position only), :class:`OrientationGoal` (orientation only). The
  Cartesian goals are turned into several distinct IK solutions (kinematics engineer's
  ``ik_solutions`` / ``solve_position_ik`` / ``solve_orientation_ik``) that are valid in the
  scene and satisfy the path constraints; OMPL gets them all as ``GoalStates`` and connects to
  whichever is easiest.
* optional :class:`~.constraints.PathConstraints`: joint ranges shrink the state space bounds,
  orientation/position constraints are part of the state validity checker.

Pipeline of :meth:`MotionPlanner.plan` (every step can end it with a reason):

1. validate the inputs (bad input raises; a physically invalid start or goal is a failed result
   whose reason names what collides or which constraint is violated);
2. try the straight joint-space segment to each goal state (checked densely, see 5): for most
   moves in an uncluttered cell that *is* the shortest path, and it costs a few milliseconds;
3. a tight orientation constraint (under :data:`~.projected_search.TIGHT_TOLERANCE` about a
   constrained axis, where rejecting sampled states finds next to nothing) is planned on its
   manifold instead (:mod:`.projected_search`: OMPL's ProjectedStateSpace, method "projected");
   a timeout under orientation/position constraints names them and suggests wider tolerances;
   otherwise run the OMPL planner (RRTConnect by default, any of :func:`available_planners`)
   with a termination condition that fires on the time limit or on the cancel event/callable
   (and, for the optimising planners with ``optimize_iterations``, a fixed number of
   iterations after the first exact solution); ``attempts`` restarts share the time limit;
4. simplify (OMPL's shortcutting + B-spline smoothing), each step re-checked at the dense
   resolution and undone if it made the path worse (see :meth:`MotionPlanner._simplify`);
5. re-check the path densely: every segment is interpolated so that no joint moves more than
   ``dense_joint_step`` and the end-effector no more than ``dense_ee_step`` between checked
   states, and each of them must be collision free and satisfy the constraints. A segment that
   fails is re-planned locally at the dense resolution (across any invalid waypoint, to the
   next valid one); if that fails, the planner runs again (``attempts``, plus up to
   ``dense_retries`` runs while time remains), and if no run's path passes, the plan fails
   ("path failed dense re-check ..."); a bad path is never returned.

``solve()`` of the bindings holds the GIL for the whole search (the validity checker is a Python
callable): a ROS node must plan in a worker process, see :mod:`.worker`.
"""
from __future__ import annotations

import dataclasses
import time
from typing import Callable, Sequence

import numpy as np

from arm_commander.geometry.poses import pose_matrix
from arm_commander.planning.constraints import ConstraintChecker, PathConstraints, rotation_matrix
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.ompl_search import OmplSearch
from arm_commander.planning.plan_types import (
    DEFAULT_PLANNER,
    CancelSource,
    Goal,
    JointGoal,
    OrientationGoal,
    PlanFailure,
    PlannerOptions,
    PlanResult,
    PlanStatus,
    PoseGoal,
    PositionGoal,
    available_planners,
    cancel_fn,
    seed_ompl,
)
from arm_commander.planning.projected_search import projected_search, projected_term
from arm_commander.planning.state_checker import StateChecker, collision_phrase, reach_bounds
from arm_commander.validation.checks import finite_vector

__all__ = ["JointGoal", "PoseGoal", "PositionGoal", "OrientationGoal", "Goal", "PlanStatus",
           "PlanResult", "PlannerOptions", "MotionPlanner", "StateChecker", "available_planners",
           "DEFAULT_PLANNER", "CancelSource", "collision_phrase", "reach_bounds"]

def failure_reason(failure: PlanFailure, checker: ConstraintChecker) -> str:
    """The reason of a failed plan; a timeout under orientation/position constraints names them:
    the search samples joint states and keeps those within the constraints, so tight tolerances
    leave it almost nothing to keep."""
    reason = failure.reason
    if failure.status is not PlanStatus.TIMEOUT or not checker.has_cartesian:
        return reason
    named = "; ".join(checker.describe())
    return (f"{reason} under path constraints: {named}; few sampled states satisfy tolerances this tight: "
            "widen the tolerances (e.g. 0.1 rad or more about the constrained axes) or raise time_limit")


class MotionPlanner:
    """Plans collision-free, constraint-satisfying joint paths in one planning scene.

    The planner reads the scene at each call (objects added since are taken into account). It
    is not thread-safe (the scene's backend is a single workspace); use one planner and scene
    per thread, or a :class:`~.worker.PlanningWorker`.
    """

    def __init__(self, scene, options: PlannerOptions | None = None) -> None:
        self.scene = scene
        self.robot = scene.robot
        self.options = (options or PlannerOptions()).validated()
        #: the OMPL runs of this planner (its counters say how often a simplification fell back)
        self.ompl = OmplSearch(self.robot)
        self._search = self.ompl.search
        #: the StateChecker.stats of the last plan call (validator, motions, states checked)
        self.last_check_stats: Callable[[], dict] = dict

    # -- public --------------------------------------------------------------------------------

    def plan(self, start, goal: Goal, constraints: PathConstraints | None = None, *,
             cancel: CancelSource = None, options: PlannerOptions | None = None, **overrides) -> PlanResult:
        # long: the pipeline of the module docstring in order (start, goals, direct, projected,
        # search), one call per step; split, its shared state would need passing around
        """Plan from ``start`` to ``goal``.

        Args:
            start: start configuration (``robot.joint_names`` order).
            goal: a :class:`JointGoal`, :class:`PoseGoal`, :class:`PositionGoal` or
                :class:`OrientationGoal`.
            constraints: path constraints every state of the path must satisfy.
            cancel: a ``threading.Event`` / ``multiprocessing.Event`` or a callable; when it is
                set the search stops and the result has status CANCELLED, reason "cancelled".
            options: replaces the planner's default options for this call.
            **overrides: individual option fields (``planner="KPIECE1"``, ``time_limit=0.5`` ...).

        Raises:
            InvalidInputError / UnknownNameError: malformed start, goal, constraints or options
                (unknown planner, link or joint names), with the offending value named.
        """
        t0 = time.perf_counter()
        opts = dataclasses.replace(options or self.options, **overrides).validated() if (
            options or overrides) else self.options
        robot = self.robot
        q_start = robot.check_configuration(start, "start")
        checker = ConstraintChecker(robot, constraints)
        goal_fn = self._goal_resolver(goal)  # validates the goal's fields
        cancelled = cancel_fn(cancel)
        state_checker = StateChecker(self.scene, checker, opts.dense_joint_step, opts.dense_ee_step,
                                     certify=opts.certify_edges)
        self.last_check_stats = state_checker.stats  # what the checks of the last plan call did
        deadline = t0 + opts.time_limit
        if opts.seed is not None:
            seed_ompl(opts.seed)
        counters = {"attempts": 0, "repaired": 0, "goals": 0}

        def result(success, path, reason="", status=PlanStatus.SUCCESS, method=""):
            path = np.asarray(path, dtype=float).reshape(-1, robot.nq)
            return PlanResult(success, path, time.perf_counter() - t0, opts.planner, reason, status,
                              tuple(robot.joint_names), path[-1].copy() if len(path) else None, method,
                              counters["goals"], counters["attempts"], counters["repaired"])

        try:
            self._check_start(q_start, state_checker, checker)
            q_start = np.clip(q_start, robot.lower, robot.upper)  # rounding beyond a limit (<= 1e-9)
            goals = goal_fn(q_start, state_checker, checker, opts)
            counters["goals"] = len(goals)
            if cancelled():
                raise PlanFailure(PlanStatus.CANCELLED, "cancelled")
            q_direct = self._direct(q_start, goals, state_checker, deadline) if opts.try_direct else None
            if q_direct is not None:
                return result(True, [q_start, q_direct], method="direct")
            projected = self._projected(q_start, goals, checker, state_checker, opts, deadline, cancelled, counters)
            if projected is not None:
                return result(True, projected, method="projected")
            def dense(path):
                return self._dense_validate(path, checker, state_checker, opts, deadline, cancelled, counters)

            path = self._search(q_start, goals, checker, state_checker, opts, deadline, cancelled, counters,
                                finish=dense)
            return result(True, path, method="planner")
        except PlanFailure as failure:
            return result(False, np.zeros((0, robot.nq)), failure_reason(failure, checker), failure.status)

    @staticmethod
    def _direct(q_start, goals, state_checker: StateChecker, deadline: float):
        """The nearest goal whose straight joint-space segment from the start is densely valid, or None."""
        for q_goal in sorted(goals, key=lambda g: float(np.max(np.abs(g - q_start)))):
            if state_checker.segment_valid(q_start, q_goal):
                return q_goal
            if time.perf_counter() > deadline:
                raise PlanFailure(PlanStatus.TIMEOUT, "timeout")
        return None

    def _projected(self, q_start, goals, checker, state_checker, opts, deadline, cancelled, counters):
        """The path of the search on a tight orientation constraint's manifold; None when there is
        no such constraint or the start or every goal is off it (then the rejection search runs)."""
        if projected_term(checker) is None:
            return None
        try:
            return projected_search(self.robot, q_start, goals, checker, state_checker, opts, deadline, cancelled,
                                    counters)
        except PlanFailure as failure:
            if failure.status is not PlanStatus.FAILED:
                raise  # timeout or cancelled
            return None

    # -- validation of start and goals ---------------------------------------------------------

    def _check_start(self, q: np.ndarray, state_checker: StateChecker, checker: ConstraintChecker) -> None:
        violations = self.robot.limit_violations(q, tol=1e-9)
        if violations:
            raise PlanFailure(PlanStatus.INVALID_START,
                              "start state outside joint limits: " + ", ".join(map(str, violations)))
        validity = self.scene.is_state_valid(q)
        if validity.colliding_pairs:
            raise PlanFailure(PlanStatus.INVALID_START,
                              "start state in " + collision_phrase(self.scene, validity.colliding_pairs))
        bad = checker.violations(q)
        if bad:
            raise PlanFailure(PlanStatus.INVALID_START, "start state violates path constraint: " + "; ".join(bad))

    def _goal_resolver(self, goal) -> Callable:
        if isinstance(goal, JointGoal):
            q_goal = self._joint_goal_vector(goal)
            return lambda q0, sc, ck, opts: self._joint_goal(q_goal, sc, ck)
        if isinstance(goal, PoseGoal):
            T = pose_matrix(goal.pose, "pose goal", error=InvalidInputError)
            link = self._goal_link(goal.link)
            return lambda q0, sc, ck, opts: self._ik_goals("pose", T, link, q0, sc, ck, opts)
        if isinstance(goal, PositionGoal):
            T = np.eye(4)
            T[:3, 3] = finite_vector(goal.position, 3, "position goal", error=InvalidInputError)
            link = self._goal_link(goal.link)
            return lambda q0, sc, ck, opts: self._ik_goals("position", T, link, q0, sc, ck, opts)
        if isinstance(goal, OrientationGoal):
            T = np.eye(4)
            T[:3, :3] = rotation_matrix(goal.orientation, "orientation goal")
            link = self._goal_link(goal.link)
            return lambda q0, sc, ck, opts: self._ik_goals("orientation", T, link, q0, sc, ck, opts)
        raise InvalidInputError(f"goal: {goal!r} is not a JointGoal, PoseGoal, PositionGoal or OrientationGoal")

    def _goal_link(self, link: str | None) -> str:
        link = self.robot.end_effector_link if link is None else link
        self.robot.frame_id(link)  # UnknownNameError naming the link
        return link

    def _joint_goal_vector(self, goal: JointGoal) -> np.ndarray:
        robot = self.robot
        values: Sequence[float]
        if isinstance(goal.positions, dict):
            unknown = [n for n in goal.positions if n not in robot.joint_names]
            if unknown:
                raise UnknownNameError("joint (joint goal)", unknown[0], robot.joint_names)
            missing = [n for n in robot.joint_names if n not in goal.positions]
            if missing:
                raise InvalidInputError(f"joint goal: no value for joints {missing}")
            values = [goal.positions[n] for n in robot.joint_names]
        else:
            values = goal.positions
        return robot.check_configuration(values, "joint goal")

    def _joint_goal(self, q: np.ndarray, state_checker: StateChecker, checker: ConstraintChecker) -> list:
        violations = self.robot.limit_violations(q, tol=1e-9)
        if violations:
            raise PlanFailure(PlanStatus.INVALID_GOAL, "goal outside joint limits: " + ", ".join(map(str, violations)))
        q = np.clip(q, self.robot.lower, self.robot.upper)
        validity = self.scene.is_state_valid(q)
        if validity.colliding_pairs:
            raise PlanFailure(PlanStatus.INVALID_GOAL,
                              "goal in " + collision_phrase(self.scene, validity.colliding_pairs))
        bad = checker.violations(q)
        if bad:
            raise PlanFailure(PlanStatus.INVALID_GOAL, "goal violates path constraint: " + "; ".join(bad))
        return [q]

    def _ik_goals(self, mode: str, T: np.ndarray, link: str, q_start: np.ndarray,
                  state_checker: StateChecker, checker: ConstraintChecker, opts: PlannerOptions) -> list:
        """Distinct valid IK solutions for a Cartesian goal, nearest the start first."""
        from arm_commander.planning import kinematics

        robot = self.robot
        rejected: list[np.ndarray] = []  # explained only if every solution is rejected

        def validity(q):
            if state_checker.valid(q):
                return True
            if len(rejected) < 8:
                rejected.append(np.array(q))
            return False

        solutions: list[np.ndarray] = []
        rng = np.random.default_rng(0)  # reproducible goal sets for the same query
        last = None
        if mode == "pose":
            solutions = list(kinematics.ik_solutions(robot, T, link, q_start, validity,
                                                     max_solutions=opts.goal_samples, rng=rng))
            if not solutions:
                last = kinematics.solve_ik(robot, T, link, q_start, validity, rng=rng)
                if last.success and last.q is not None:
                    solutions = [last.q]
        else:
            solve = kinematics.solve_position_ik if mode == "position" else kinematics.solve_orientation_ik
            target = T[:3, 3] if mode == "position" else T[:3, :3]
            seeds = [q_start] + [robot.random_configuration(rng) for _ in range(opts.ik_attempts - 1)]
            for seed in seeds:
                last = solve(robot, target, link, seed, validity, rng=rng)
                q = last.q
                if q is not None and last.success and not any(np.max(np.abs(q - s)) < 1e-3 for s in solutions):
                    solutions.append(q)
                    if len(solutions) >= opts.goal_samples:
                        break
        if solutions:
            return [np.clip(q, robot.lower, robot.upper) for q in solutions]
        if rejected:
            rejections = [state_checker.explain(q) for q in rejected]
            collision = next((r for r in rejections if r.startswith("collision") or r.startswith("self")), None)
            if collision is not None:
                raise PlanFailure(PlanStatus.INVALID_GOAL, "goal in " + collision)
            raise PlanFailure(PlanStatus.INVALID_GOAL, "goal " + rejections[0])
        message = last.message if last is not None else f"no IK solution for the {mode} goal of {link}"
        reason = getattr(last, "reason", "unreachable")
        if str(reason) == "joint limits":
            raise PlanFailure(PlanStatus.UNREACHABLE, f"unreachable within the joint limits: {message}")
        raise PlanFailure(PlanStatus.UNREACHABLE, f"unreachable: {message}")

    # -- search --------------------------------------------------------------------------------

    def _dense_validate(self, path: np.ndarray, checker, state_checker: StateChecker, opts, deadline,
                        cancelled, counters) -> np.ndarray:
        """Return ``path`` if every densely interpolated state is valid; re-plan failing segments
        locally at the dense resolution; fail rather than return a bad path."""
        out = [path[0]]
        k = 0
        while k < len(path) - 1:
            a, b = out[-1], path[k + 1]
            bad = state_checker.first_invalid_on_segment(a, b)
            k += 1
            if bad is None:
                out.append(b)
                continue
            # An invalid waypoint is bridged: re-plan to the next valid one (the last waypoint is
            # a validated goal state).
            while k < len(path) - 1 and not state_checker.valid(path[k]):
                k += 1
            b = path[k]
            if not state_checker.valid(b):
                raise PlanFailure(PlanStatus.FAILED, "path failed dense re-check: waypoint " + state_checker.explain(b))
            counters["repaired"] += 1
            local_opts = dataclasses.replace(opts, simplify=False, attempts=1)
            try:
                piece = self._search(a, [b], checker, state_checker, local_opts, deadline, cancelled, counters,
                                     resolution=opts.dense_joint_step)
            except PlanFailure as failure:
                if failure.status is PlanStatus.CANCELLED:
                    raise
                raise PlanFailure(PlanStatus.FAILED, f"path failed dense re-check ({state_checker.explain(bad)}) "
                                  f"and the segment could not be re-planned: {failure.reason}") from None
            for j in range(len(piece) - 1):
                if state_checker.first_invalid_on_segment(piece[j], piece[j + 1]) is not None:
                    raise PlanFailure(PlanStatus.FAILED, "path failed dense re-check after repair: "
                                      + state_checker.explain(bad))
            out.extend(piece[1:])
        return np.array(out)


# Planners that only call the two-argument checkMotion(s1, s2), which the batched validator
