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
3. otherwise run the OMPL planner (RRTConnect by default, any of :func:`available_planners`)
   with a termination condition that fires on the time limit or on the cancel event/callable;
   ``attempts`` restarts share the time limit;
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
import enum
import math
import threading
import time
from typing import Callable, Sequence, Tuple, Union

import numpy as np

from arm_commander.planning.constraints import ConstraintChecker, PathConstraints, rotation_matrix
from arm_commander.planning.errors import InvalidInputError, UnknownNameError

__all__ = ["JointGoal", "PoseGoal", "PositionGoal", "OrientationGoal", "Goal", "PlanStatus",
           "PlanResult", "PlannerOptions", "MotionPlanner", "StateChecker", "available_planners",
           "DEFAULT_PLANNER"]

DEFAULT_PLANNER = "RRTConnect"

# OMPL geometric planners the bindings may expose. Asymptotically optimal ones run until the time
# limit (that is what they are for). PRM and PRMstar are left out on purpose: their solve()
# checks for a solution in a second C++ thread that calls our Python validity checker, which
# needs the GIL that the bindings' solve() keeps holding while it joins that thread: a deadlock
# (observed with the bindings of ompl 2.0.1).
_PLANNER_NAMES = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar",
                  "FMT", "BFMT", "KPIECE1", "BKPIECE1", "LBKPIECE1")
_OPTIMIZING = {"RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar"}


def _ompl():
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    # OMPL logs every solve at INFO level to stdout; keep it to warnings and errors.
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    return ob, og


def available_planners() -> list[str]:
    """Names of the OMPL geometric planners exposed by the installed bindings."""
    try:
        _, og = _ompl()
    except ImportError:
        return []
    return [name for name in _PLANNER_NAMES if hasattr(og, name)]


# ----------------------------------------------------------------------------------------------
# Goals
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class JointGoal:
    """Reach this configuration: a sequence in ``robot.joint_names`` order or a name->value map."""

    positions: Union[Sequence[float], dict]


@dataclasses.dataclass(frozen=True)
class PoseGoal:
    """Bring ``link`` (default: end-effector) to ``pose`` (4x4/xyzrpy/xyzq, scene frame)."""

    pose: object
    link: str | None = None


@dataclasses.dataclass(frozen=True)
class PositionGoal:
    """Bring the origin of ``link`` to ``position`` (scene frame), orientation free."""

    position: Sequence[float]
    link: str | None = None


@dataclasses.dataclass(frozen=True)
class OrientationGoal:
    """Give ``link`` the ``orientation`` (3x3, quaternion xyzw or rpy; scene frame), position free."""

    orientation: object
    link: str | None = None


Goal = Union[JointGoal, PoseGoal, PositionGoal, OrientationGoal]


class PlanStatus(str, enum.Enum):
    """Outcome class of a plan (a str, so it serialises plainly)."""

    SUCCESS = "success"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"
    UNREACHABLE = "unreachable"
    TIMEOUT = "timeout"
    CANCELLED = "cancelled"
    FAILED = "failed"


@dataclasses.dataclass(frozen=True)
class PlanResult:
    """Result of :meth:`MotionPlanner.plan`.

    Attributes:
        success: a path was found and passed the dense re-check.
        path: (N, nq) waypoints from the start to the goal state (empty on failure).
        planning_time: wall time of the whole call [s].
        planner: the planner asked for (e.g. "RRTConnect").
        reason: "" on success; otherwise why, e.g. "goal in collision with object
            tank_wall_east (forearm_link with tank_wall_east)", "start state violates path
            constraint: ...", "timeout", "cancelled", "unreachable: ...".
        status: the outcome class.
        joint_names: order of the columns of ``path``.
        goal_state: the goal configuration reached (last row of ``path``).
        method: "direct" (straight joint-space segment) or "planner" (OMPL search).
        goal_candidates: number of valid goal states offered to the planner.
        attempts: planner runs made.
        repaired_segments: segments re-planned after the dense re-check.
    """

    success: bool
    path: np.ndarray
    planning_time: float
    planner: str
    reason: str = ""
    status: PlanStatus = PlanStatus.SUCCESS
    joint_names: Tuple[str, ...] = ()
    goal_state: np.ndarray | None = None
    method: str = ""
    goal_candidates: int = 0
    attempts: int = 0
    repaired_segments: int = 0

    def __bool__(self) -> bool:
        return self.success

    def path_length(self) -> float:
        """Joint-space length of the path (sum of Euclidean segment lengths) [rad]."""
        if len(self.path) < 2:
            return 0.0
        return float(np.sum(np.linalg.norm(np.diff(self.path, axis=0), axis=1)))


@dataclasses.dataclass(frozen=True)
class PlannerOptions:
    """Tuning of :class:`MotionPlanner` (every field can be overridden per call).

    Attributes:
        planner: OMPL planner name (see :func:`available_planners`).
        time_limit: wall-time budget of the whole plan call [s].
        attempts: planner runs (restarts) sharing the time limit; stops at the first success.
        simplify: shortcut and smooth the planner's path.
        resolution: joint-space distance [rad] between states checked on a motion during search.
        dense_joint_step: max joint motion [rad] between states of the final dense re-check.
        dense_ee_step: max end-effector motion [m] between states of the final dense re-check.
        goal_samples: distinct IK goal states to collect for Cartesian goals.
        ik_attempts: IK calls (seeds) spent collecting them for position/orientation goals.
        try_direct: try the straight joint-space segment before searching.
        dense_retries: extra planner runs (time limit permitting) when every run's path failed
            the dense re-check and could not be repaired; each run samples anew.
        seed: seed OMPL's random number generator at the start of each plan call, making it
            reproducible (tests, debugging). OMPL's generator is process-global: it affects every
            planner of the process. None (default): not seeded, OMPL's random seed.
        planner_range: longest tree extension [rad] of planners that have one (RRT family,
            KPIECE family). OMPL's default, a fifth of the space's extent, is 5.8 rad for the
            UR10's +-2 pi joints; 1 rad gave 1.07x instead of 1.7x path lengths and shorter
            planning times on the CGRAS queries (bench/planning.py). None: OMPL's default.
        constrained_range: planner step [rad] when orientation/position constraints apply
            (short extensions stay inside the constraint band).
    """

    planner: str = DEFAULT_PLANNER
    time_limit: float = 1.0
    attempts: int = 1
    simplify: bool = True
    resolution: float = 0.05
    dense_joint_step: float = 0.01
    dense_ee_step: float = 0.015
    goal_samples: int = 6
    ik_attempts: int = 12
    try_direct: bool = True
    dense_retries: int = 2
    seed: int | None = None
    planner_range: float | None = 1.0
    constrained_range: float = 0.15

    def validated(self) -> "PlannerOptions":
        names = available_planners()
        if self.planner not in names:
            raise UnknownNameError("planner", self.planner, names)
        for field in ("time_limit", "resolution", "dense_joint_step", "dense_ee_step", "constrained_range",
                      "planner_range"):
            v = getattr(self, field)
            if field == "planner_range" and v is None:
                continue
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise InvalidInputError(f"planner option {field}: {v!r} must be a positive number")
        for field in ("attempts", "goal_samples", "ik_attempts"):
            v = getattr(self, field)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise InvalidInputError(f"planner option {field}: {v!r} must be a positive integer")
        v = self.dense_retries
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
            raise InvalidInputError(f"planner option dense_retries: {v!r} must be a non-negative integer")
        v = self.seed
        if v is not None and (not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not 0 < v < 2 ** 32):
            raise InvalidInputError(f"planner option seed: {v!r} must be None or an integer in [1, 2**32)")
        return self


def _seed_ompl(seed: int) -> None:
    """Re-seed OMPL's global seed generator: the random generators created afterwards (planner,
    samplers, simplifier) draw the same seeds, so the same query replays the same search. OMPL
    logs an error when seeds were drawn before; the re-seeding works all the same."""
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)


# ----------------------------------------------------------------------------------------------
# State and motion checking (shared with cartesian paths)
# ----------------------------------------------------------------------------------------------

class StateChecker:
    """Collision + constraint checks of states and of densely interpolated motions.

    A straight joint-space segment a -> b is checked at ``n`` evenly spaced states with ``n``
    large enough that between consecutive states no joint moves more than the joint step and
    the end-effector moves no more than the end-effector step. The end-effector bound is
    conservative and needs no forward kinematics: a joint's motion moves the end-effector by at
    most |dq| times its reach (the length of the chain from the joint to the end-effector), so
    ``n >= sum_i reach_i |dq_i| / ee_step`` guarantees it.
    """

    def __init__(self, scene, constraints: ConstraintChecker, dense_joint_step: float = 0.01,
                 dense_ee_step: float = 0.015, ee_link: str | None = None) -> None:
        self.scene = scene
        self.robot = scene.robot
        self.constraints = constraints
        self.joint_step = float(dense_joint_step)
        self.ee_step = float(dense_ee_step)
        self.ee_link = ee_link or self.robot.end_effector_link
        self._reach = reach_bounds(self.robot, self.ee_link)
        self._data = self.robot.new_data()
        self.checks = 0

    def valid(self, q: np.ndarray) -> bool:
        """Collision free and within the constraints (``q`` a validated array within limits)."""
        self.checks += 1
        if self.scene.in_collision(q):
            return False
        return self.constraints.empty or self.constraints.satisfied(q, self._data)

    def explain(self, q: np.ndarray) -> str:
        """Why ``q`` is invalid ("" if it is valid), naming objects and constraints."""
        validity = self.scene.is_state_valid(q)
        if validity.limit_violations:
            return "outside joint limits: " + ", ".join(validity.limit_violations)
        if validity.colliding_pairs:
            return collision_phrase(self.scene, validity.colliding_pairs)
        violations = self.constraints.violations(q)
        if violations:
            return "violates path constraint: " + "; ".join(violations)
        return ""

    def segment_states(self, a: np.ndarray, b: np.ndarray, joint_step: float | None = None,
                       ee_step: float | None = None) -> np.ndarray:
        """States strictly after ``a`` up to and including ``b`` (see the class docstring)."""
        delta = b - a
        js = self.joint_step if joint_step is None else joint_step
        es = self.ee_step if ee_step is None else ee_step
        n = max(1, int(math.ceil(float(np.max(np.abs(delta))) / js)),
                int(math.ceil(float(np.dot(self._reach, np.abs(delta))) / es)))
        return a + np.outer(np.arange(1, n + 1) / n, delta)

    def first_invalid(self, states: np.ndarray) -> int:
        """Index of the first invalid state of ``states`` (in order), or -1."""
        self.checks += len(states)
        k = self.scene.first_collision(states)
        if self.constraints.empty:
            return k
        limit = len(states) if k < 0 else k
        for j in range(limit):
            if not self.constraints.satisfied(states[j], self._data):
                return j
        return k

    def first_invalid_on_segment(self, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
        """The first invalid state of the dense interpolation a -> b (``b`` included), or None."""
        states = self.segment_states(a, b)
        k = self.first_invalid(states)
        return None if k < 0 else states[k]

    def check_path(self, path: np.ndarray) -> Tuple[int, np.ndarray | None]:
        """(index of the first segment with an invalid dense state, that state) or (-1, None).

        An invalid first waypoint is reported as segment 0.
        """
        if len(path) == 0:
            return -1, None
        if not self.valid(path[0]):
            return 0, path[0]
        for k in range(len(path) - 1):
            bad = self.first_invalid_on_segment(path[k], path[k + 1])
            if bad is not None:
                return k, bad
        return -1, None


def reach_bounds(robot, link: str) -> np.ndarray:
    """Per planning joint, an upper bound on the distance from the joint to ``link``'s origin
    (0 for joints that do not move the link; 1 for prismatic joints: dx = dq)."""
    model = robot.model
    fid = robot.frame_id(link)
    frame = model.frames[fid]
    reach = np.zeros(robot.nq)
    chain = []
    j = frame.parentJoint
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    # chain runs from the link's joint up to the root; accumulate lengths outward-in.
    length = float(np.linalg.norm(frame.placement.translation))
    prismatic_extent = 0.0
    for j in chain:
        joint = model.joints[j]
        iq = joint.idx_q
        if joint.shortname().startswith("JointModelP"):  # PX, PY, PZ, PrismaticUnaligned
            reach[iq] = 1.0
            prismatic_extent += max(abs(model.lowerPositionLimit[iq]), abs(model.upperPositionLimit[iq]))
        else:
            reach[iq] = length + prismatic_extent
        length += float(np.linalg.norm(model.jointPlacements[j].translation))
    return reach


def collision_phrase(scene, pairs: Sequence[Tuple[str, str]]) -> str:
    """'collision with object X (link with X, ...)' or 'self-collision (a with b)'."""
    objects = [b for _, b in pairs if scene.has_object(b) or b.startswith("workspace_bounds")]
    objects += [a for a, _ in pairs if scene.has_object(a)]
    detail = ", ".join(f"{a} with {b}" for a, b in pairs)
    if objects:
        return f"collision with object {objects[0]} ({detail})"
    return f"self-collision ({detail})"


# ----------------------------------------------------------------------------------------------
# Planner
# ----------------------------------------------------------------------------------------------

CancelSource = Union[None, threading.Event, Callable[[], bool], object]


def _cancel_fn(cancel: CancelSource) -> Callable[[], bool]:
    if cancel is None:
        return lambda: False
    if hasattr(cancel, "is_set"):
        return cancel.is_set  # threading.Event and multiprocessing.Event alike
    if callable(cancel):
        return lambda: bool(cancel())
    raise InvalidInputError(f"cancel: {cancel!r} is neither an Event nor a callable")


class _Failure(Exception):
    """Internal: ends the pipeline with a status and a reason."""

    def __init__(self, status: PlanStatus, reason: str) -> None:
        super().__init__(reason)
        self.status, self.reason = status, reason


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
        self._ob, self._og = _ompl()

    # -- public --------------------------------------------------------------------------------

    def plan(self, start, goal: Goal, constraints: PathConstraints | None = None, *,
             cancel: CancelSource = None, options: PlannerOptions | None = None, **overrides) -> PlanResult:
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
        cancelled = _cancel_fn(cancel)
        state_checker = StateChecker(self.scene, checker, opts.dense_joint_step, opts.dense_ee_step)
        deadline = t0 + opts.time_limit
        if opts.seed is not None:
            _seed_ompl(opts.seed)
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
                raise _Failure(PlanStatus.CANCELLED, "cancelled")
            if opts.try_direct:
                for q_goal in sorted(goals, key=lambda g: float(np.max(np.abs(g - q_start)))):
                    if state_checker.first_invalid_on_segment(q_start, q_goal) is None:
                        return result(True, [q_start, q_goal], method="direct")
                    if time.perf_counter() > deadline:
                        raise _Failure(PlanStatus.TIMEOUT, "timeout")
            def dense(path):
                return self._dense_validate(path, checker, state_checker, opts, deadline, cancelled, counters)

            path = self._search(q_start, goals, checker, state_checker, opts, deadline, cancelled, counters,
                                finish=dense)
            return result(True, path, method="planner")
        except _Failure as failure:
            return result(False, np.zeros((0, robot.nq)), failure.reason, failure.status)

    # -- validation of start and goals ---------------------------------------------------------

    def _check_start(self, q: np.ndarray, state_checker: StateChecker, checker: ConstraintChecker) -> None:
        violations = self.robot.limit_violations(q, tol=1e-9)
        if violations:
            raise _Failure(PlanStatus.INVALID_START,
                           "start state outside joint limits: " + ", ".join(map(str, violations)))
        validity = self.scene.is_state_valid(q)
        if validity.colliding_pairs:
            raise _Failure(PlanStatus.INVALID_START,
                           "start state in " + collision_phrase(self.scene, validity.colliding_pairs))
        bad = checker.violations(q)
        if bad:
            raise _Failure(PlanStatus.INVALID_START, "start state violates path constraint: " + "; ".join(bad))

    def _goal_resolver(self, goal) -> Callable:
        robot = self.robot
        if isinstance(goal, JointGoal):
            q_goal = self._joint_goal_vector(goal)
            return lambda q0, sc, ck, opts: self._joint_goal(q_goal, sc, ck)
        if isinstance(goal, PoseGoal):
            from arm_commander.planning.scene import pose_matrix

            T = pose_matrix(goal.pose, "pose goal")
            link = self._goal_link(goal.link)
            return lambda q0, sc, ck, opts: self._ik_goals("pose", T, link, q0, sc, ck, opts)
        if isinstance(goal, PositionGoal):
            p = np.array(goal.position, dtype=float) if _numeric(goal.position) else None
            if p is None or p.shape != (3,) or not np.all(np.isfinite(p)):
                raise InvalidInputError(f"position goal: {goal.position!r} must be 3 finite numbers")
            T = np.eye(4)
            T[:3, 3] = p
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
            raise _Failure(PlanStatus.INVALID_GOAL, "goal outside joint limits: " + ", ".join(map(str, violations)))
        q = np.clip(q, self.robot.lower, self.robot.upper)
        validity = self.scene.is_state_valid(q)
        if validity.colliding_pairs:
            raise _Failure(PlanStatus.INVALID_GOAL, "goal in " + collision_phrase(self.scene, validity.colliding_pairs))
        bad = checker.violations(q)
        if bad:
            raise _Failure(PlanStatus.INVALID_GOAL, "goal violates path constraint: " + "; ".join(bad))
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
                if last.success:
                    solutions = [last.q]
        else:
            solve = kinematics.solve_position_ik if mode == "position" else kinematics.solve_orientation_ik
            target = T[:3, 3] if mode == "position" else T[:3, :3]
            seeds = [q_start] + [robot.random_configuration(rng) for _ in range(opts.ik_attempts - 1)]
            for seed in seeds:
                last = solve(robot, target, link, seed, validity, rng=rng)
                if last.success and not any(np.max(np.abs(last.q - s)) < 1e-3 for s in solutions):
                    solutions.append(last.q)
                    if len(solutions) >= opts.goal_samples:
                        break
        if solutions:
            return [np.clip(q, robot.lower, robot.upper) for q in solutions]
        if rejected:
            rejections = [state_checker.explain(q) for q in rejected]
            collision = next((r for r in rejections if r.startswith("collision") or r.startswith("self")), None)
            if collision is not None:
                raise _Failure(PlanStatus.INVALID_GOAL, "goal in " + collision)
            raise _Failure(PlanStatus.INVALID_GOAL, "goal " + rejections[0])
        message = last.message if last is not None else f"no IK solution for the {mode} goal of {link}"
        reason = getattr(last, "reason", "unreachable")
        if str(reason) == "joint limits":
            raise _Failure(PlanStatus.UNREACHABLE, f"unreachable within the joint limits: {message}")
        raise _Failure(PlanStatus.UNREACHABLE, f"unreachable: {message}")

    # -- search --------------------------------------------------------------------------------

    def _space(self, checker: ConstraintChecker, state_checker: StateChecker, resolution: float,
               planner: str = DEFAULT_PLANNER):
        ob = self._ob
        n = self.robot.nq
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(checker.lower[i]))
            bounds.setHigh(i, float(checker.upper[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        valid = state_checker.valid

        def is_valid(state) -> bool:
            return valid(np.array(state[0:n]))

        si.setStateValidityChecker(is_valid)
        si.setStateValidityCheckingResolution(min(1.0, resolution / max(space.getMaximumExtent(), 1e-9)))
        validator = None
        if planner in _BATCH_MOTION_PLANNERS:
            validator = _make_motion_validator(ob, si, state_checker, resolution)
            si.setMotionValidator(validator)
        si.setup()
        # The caller keeps ``validator`` alive as long as ``si`` (the bindings do not own it).
        return space, si, (is_valid, validator)

    def _state(self, si, q: np.ndarray):
        s = si.allocState()
        for i, v in enumerate(q):
            s[i] = float(v)
        return s

    def _search(self, q_start, goals, checker, state_checker, opts, deadline, cancelled, counters,
                resolution=None, finish=None) -> np.ndarray:
        """Run the planner (``opts.attempts`` runs sharing the time left) and return the first
        path found, simplified if asked. With ``finish`` (the dense re-check), a run's path is
        passed through it; when it fails (FAILED), the next run is tried, and up to
        ``opts.dense_retries`` extra runs are added, while time remains; the last such failure
        is raised if no run succeeds."""
        ob, og = self._ob, self._og
        n = self.robot.nq
        space, si, _keep = self._space(checker, state_checker, resolution or opts.resolution, opts.planner)
        start = self._state(si, q_start)
        if len(goals) == 1:
            goal = ob.GoalState(si)
            goal.setState(self._state(si, goals[0]))
        else:
            goal = ob.GoalStates(si)
            for q in goals:
                goal.addState(self._state(si, q))
        cancel_ptc = ob.PlannerTerminationCondition(cancelled)
        runs, retries, attempt = opts.attempts, 0, 0
        rejected: _Failure | None = None  # the last path that failed ``finish``
        status = None
        while attempt < runs:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                if rejected is not None:
                    raise rejected
                raise _Failure(PlanStatus.TIMEOUT, "timeout")
            counters["attempts"] += 1
            budget = remaining / (runs - attempt)
            attempt += 1
            if opts.planner in _OPTIMIZING:
                budget *= 0.8  # they use all they get: leave time to simplify, check and repair
            pdef = ob.ProblemDefinition(si)
            pdef.addStartState(start)
            pdef.setGoal(goal)
            planner = getattr(og, opts.planner)(si)
            if hasattr(planner, "setRange"):
                if checker.has_cartesian:
                    planner.setRange(opts.constrained_range)
                elif opts.planner_range is not None:
                    planner.setRange(opts.planner_range)
            planner.setProblemDefinition(pdef)
            planner.setup()
            ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(budget), cancel_ptc)
            if opts.planner not in _OPTIMIZING:
                ptc = ob.plannerOrTerminationCondition(ptc, ob.exactSolnPlannerTerminationCondition(pdef))
            status = planner.solve(ptc)
            if cancelled():
                raise _Failure(PlanStatus.CANCELLED, "cancelled")
            if pdef.hasExactSolution():
                solution = pdef.getSolutionPath()
                if opts.simplify:
                    path = self._simplify(si, solution, state_checker, deadline)
                else:
                    path = _path_array(solution, n)
                if finish is None:
                    return path
                try:
                    return finish(path)
                except _Failure as failure:
                    if failure.status is not PlanStatus.FAILED:
                        raise  # cancelled
                    rejected = failure
                    if attempt >= runs and retries < opts.dense_retries:
                        retries += 1
                        runs += 1
        if rejected is not None:
            if runs > 1:
                raise _Failure(rejected.status, f"{rejected.reason} (last of {attempt} planner runs)")
            raise rejected
        if time.perf_counter() >= deadline:
            raise _Failure(PlanStatus.TIMEOUT, "timeout")
        raise _Failure(PlanStatus.FAILED, f"no path found ({opts.planner} status {status.asString()})")

    def _simplify(self, si, path, state_checker: StateChecker, deadline: float) -> np.ndarray:
        """Shortcut, then smooth; returns the waypoints (the OMPL ``path`` is modified).

        A fixed sequence rather than ``PathSimplifier.simplify(time)``, which keeps iterating
        for its whole budget: on the UR10 in the CGRAS cell this sequence takes ~8 ms and
        leaves paths ~10 % longer than 35 ms of ``simplify`` (bench/planning.py).

        OMPL validates the motions it changes at the search resolution only, and the B-spline
        smoothing also keeps states it never checks: its ``subdivide()`` inserts the midpoint
        of every segment, which can lie between the states the search checked, inside an
        obstacle (a small sphere) or outside a constraint band. So each step's result is
        checked at the dense resolution and kept only if it is no worse than what it
        replaces: densely valid, or (when the input already failed densely, to be repaired
        segment-wise) with every waypoint valid. Otherwise the step is undone.
        """
        n = self.robot.nq
        simplifier = self._og.PathSimplifier(si)
        og = self._og

        def quality(states: np.ndarray) -> int:  # 2 densely valid, 1 valid waypoints, 0 neither
            if state_checker.check_path(states)[0] < 0:
                return 2
            return 1 if all(state_checker.valid(q) for q in states) else 0

        best = _path_array(path, n)
        best_quality = quality(best)
        steps = (simplifier.reduceVertices, simplifier.partialShortcutPath, simplifier.reduceVertices,
                 simplifier.collapseCloseVertices, lambda p: simplifier.smoothBSpline(p, 3))
        for step in steps:
            if time.perf_counter() >= deadline:
                break
            backup = og.PathGeometric(path)
            step(path)
            states = _path_array(path, n)
            q = quality(states)
            if q == 2 or (q >= best_quality and q >= 1):
                best, best_quality = states, q
            else:
                path.assign(backup)  # undo the step; the next one starts from the kept path
        return best

    # -- dense re-check ------------------------------------------------------------------------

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
                raise _Failure(PlanStatus.FAILED, "path failed dense re-check: waypoint " + state_checker.explain(b))
            counters["repaired"] += 1
            local_opts = dataclasses.replace(opts, simplify=False, attempts=1)
            try:
                piece = self._search(a, [b], checker, state_checker, local_opts, deadline, cancelled, counters,
                                     resolution=opts.dense_joint_step)
            except _Failure as failure:
                if failure.status is PlanStatus.CANCELLED:
                    raise
                raise _Failure(PlanStatus.FAILED, f"path failed dense re-check ({state_checker.explain(bad)}) "
                               f"and the segment could not be re-planned: {failure.reason}") from None
            for j in range(len(piece) - 1):
                if state_checker.first_invalid_on_segment(piece[j], piece[j + 1]) is not None:
                    raise _Failure(PlanStatus.FAILED, "path failed dense re-check after repair: "
                                   + state_checker.explain(bad))
            out.extend(piece[1:])
        return np.array(out)


# Planners that only call the two-argument checkMotion(s1, s2), which the batched validator
# below implements; the KPIECE family also asks for the last valid state of a motion, so they
# keep OMPL's own discrete motion validator (one Python validity call per state).
_BATCH_MOTION_PLANNERS = {"RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "SORRTstar", "FMT", "BFMT",
                          "BITstar", "AORRTC"}


def _make_motion_validator(ob, si, state_checker: StateChecker, resolution: float):
    """An OMPL MotionValidator that checks a whole motion in one batched collision call."""
    n = state_checker.robot.nq
    # During the search only the joint step matters; the end-effector step is left loose
    # (4x the joint resolution at 1 m of reach) because the final dense re-check enforces it.
    ee_step = 4.0 * resolution

    class BatchMotionValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2, *last_valid):
            a = np.array(s1[0:n])
            b = np.array(s2[0:n])
            states = state_checker.segment_states(a, b, resolution, ee_step)
            return state_checker.first_invalid(states) < 0

    return BatchMotionValidator(si)


def _path_array(path, n: int) -> np.ndarray:
    """The waypoints of an OMPL ``PathGeometric`` as an (N, n) array."""
    return np.array([s[0:n] for s in path.getStates()], dtype=float).reshape(-1, n)


def _numeric(value) -> bool:
    try:
        np.array(value, dtype=float)
        return True
    except (TypeError, ValueError):
        return False
