"""The vocabulary of motion planning: goals, options, results, the OMPL planner names.

Shared by the search (:mod:`.ompl_search`), the planner (:mod:`.planner`) and the Cartesian
path (:mod:`.cartesian`); it holds no algorithm.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import threading
from typing import Callable, Sequence, Tuple, Union

import numpy as np

from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.checks import is_number, short_repr
from arm_commander.validation.planning_limits import MAX_PLANNING_TIME

__all__ = ["JointGoal", "PoseGoal", "PositionGoal", "OrientationGoal", "Goal", "PlanStatus",
           "PlanResult", "PlannerOptions", "available_planners", "DEFAULT_PLANNER", "CancelSource",
           "PlanFailure", "cancel_fn", "OPTIMIZING_PLANNERS", "seed_ompl", "load_ompl"]

DEFAULT_PLANNER = "RRTConnect"

# OMPL geometric planners the bindings may expose. Asymptotically optimal ones run until the time
# limit (that is what they are for) unless ``PlannerOptions.optimize_iterations`` bounds them.
# PRM and PRMstar are left out on purpose: their solve() checks for a solution in a second C++
# thread that calls our Python validity checker, which needs the GIL that the bindings' solve()
# keeps holding while it joins that thread: a deadlock (observed with the bindings of ompl 2.0.1).
_PLANNER_NAMES = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar",
                  "FMT", "BFMT", "KPIECE1", "BKPIECE1", "LBKPIECE1")
OPTIMIZING_PLANNERS = {"RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar"}


def load_ompl():
    """The bindings' ``base`` and ``geometric`` modules, with OMPL's console log at warnings."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    # OMPL logs every solve at INFO level to stdout; keep it to warnings and errors.
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    return ob, og


def available_planners() -> list[str]:
    """Names of the OMPL geometric planners exposed by the installed bindings."""
    try:
        _, og = load_ompl()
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
            box_wall_east (forearm_link with box_wall_east)", "start state violates path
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
        time_limit: wall-time budget of the whole plan call [s], at most MAX_PLANNING_TIME (60 s).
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
            planning times on the benchmark cell's queries (bench/planning.py). None: OMPL's
            default.
        constrained_range: planner step [rad] when orientation/position constraints apply
            (short extensions stay inside the constraint band).
        optimize_iterations: for the asymptotically optimal planners (RRTstar ...): end a run
            this many planner iterations after its first exact solution instead of at the time
            limit. With ``seed`` the result then does not depend on the machine's load (the
            time limit still bounds the call). None (default): they optimise until the time
            is up.
        certify_edges: check motions (search, simplification, dense re-check) with the edge
            certifier of :mod:`.edge_certify` where the backend supports it (coal) and there are
            no path constraints: stretches proven free by clearance and motion bounds at every
            instant, dense states checked only where the robot passes closer than the bounds
            can prove. False (default; on the benchmark cell the certifier checks about as many
            states and is slower, bench/planning.py): every dense state is checked.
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
    optimize_iterations: int | None = None
    certify_edges: bool = False

    def validated(self) -> "PlannerOptions":
        """This object, once every field is checked (UnknownNameError/InvalidInputError)."""
        names = available_planners()
        if self.planner not in names:
            raise UnknownNameError("planner", self.planner, names)
        for field in ("time_limit", "resolution", "dense_joint_step", "dense_ee_step", "constrained_range"):
            _positive_number(field, getattr(self, field))
        if self.time_limit > MAX_PLANNING_TIME:
            raise InvalidInputError(f"planner option time_limit: {short_repr(self.time_limit)} is more than the "
                                    f"maximum of {MAX_PLANNING_TIME:g} s")
        if self.planner_range is not None:
            _positive_number("planner_range", self.planner_range)
        for field in ("attempts", "goal_samples", "ik_attempts"):
            _integer(field, getattr(self, field), 1, "a positive integer")
        _integer("dense_retries", self.dense_retries, 0, "a non-negative integer")
        if self.optimize_iterations is not None:
            _integer("optimize_iterations", self.optimize_iterations, 1, "None or a positive integer")
        if not isinstance(self.certify_edges, bool):
            raise InvalidInputError(f"planner option certify_edges: {self.certify_edges!r} must be True or False")
        v = self.seed
        if v is not None and (not _is_int(v) or not 0 < v < 2 ** 32):
            raise InvalidInputError(f"planner option seed: {v!r} must be None or an integer in [1, 2**32)")
        return self


def _is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def _positive_number(field: str, v) -> None:
    if not is_number(v) or not math.isfinite(v) or v <= 0:
        raise InvalidInputError(f"planner option {field}: {v!r} must be a positive number")


def _integer(field: str, v, minimum: int, what: str) -> None:
    if not _is_int(v) or v < minimum:
        raise InvalidInputError(f"planner option {field}: {v!r} must be {what}")


def seed_ompl(seed: int) -> None:
    """Re-seed OMPL's global seed generator: the random generators created afterwards (planner,
    samplers, simplifier) draw the same seeds, so the same query replays the same search. OMPL
    logs an error when seeds were drawn before; the re-seeding works all the same."""
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)


CancelSource = Union[None, threading.Event, Callable[[], bool], object]


def cancel_fn(cancel: CancelSource) -> Callable[[], bool]:
    """``cancel`` (None, an Event or a callable) as a callable returning True once cancelled."""
    if cancel is None:
        return lambda: False
    if hasattr(cancel, "is_set"):
        return cancel.is_set  # threading.Event and multiprocessing.Event alike
    if callable(cancel):
        return lambda: bool(cancel())
    raise InvalidInputError(f"cancel: {cancel!r} is neither an Event nor a callable")


class PlanFailure(Exception):
    """Ends the planning pipeline with a status and a reason (caught by the planner, never
    raised to its callers)."""

    def __init__(self, status: PlanStatus, reason: str) -> None:
        super().__init__(reason)
        self.status, self.reason = status, reason


