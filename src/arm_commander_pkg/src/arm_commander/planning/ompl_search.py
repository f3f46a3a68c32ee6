"""The OMPL search of the motion planner: the state space and validity adapters, the planner
runs with their termination conditions, and the checked simplification of a found path.

``solve()`` of the bindings holds the GIL for the whole search (the validity checker is a Python
callable): a ROS node must plan in a worker process, see :mod:`.worker`.
"""
from __future__ import annotations

import math
import time
from typing import Callable, Dict, Optional, Sequence

import numpy as np

from arm_commander.planning.constraints import ConstraintChecker
from arm_commander.planning.plan_types import (
    DEFAULT_PLANNER,
    OPTIMIZING_PLANNERS,
    PlanFailure,
    PlannerOptions,
    PlanStatus,
    load_ompl,
)
from arm_commander.planning.state_checker import StateChecker

__all__ = ["OmplSearch"]

# A path check applied to a run's path: returns the path to keep or raises PlanFailure.
Finish = Callable[[np.ndarray], np.ndarray]


class OmplSearch:
    """OMPL planner runs for one robot (its joint space, bounded by the constraints' ranges)."""

    def __init__(self, robot) -> None:
        self.robot = robot
        self._ob, self._og = load_ompl()
        #: simplifications whose one-pass result failed the dense check (then done step by step)
        self.stepwise_simplifications = 0
        #: simplifications that kept the shortcut path without the smoothing (it failed densely)
        self.unsmoothed_simplifications = 0

    # -- adapters -------------------------------------------------------------------------------

    def space(self, checker: ConstraintChecker, state_checker: StateChecker, resolution: float,
              planner: str = DEFAULT_PLANNER):
        """(state space, space information, objects to keep alive as long as the latter)."""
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

    @staticmethod
    def state(si, q: np.ndarray):
        """A new OMPL state of ``si`` holding ``q``."""
        s = si.allocState()
        for i, v in enumerate(q):
            s[i] = float(v)
        return s

    def _goal(self, si, goals: Sequence[np.ndarray]):
        ob = self._ob
        if len(goals) == 1:
            goal = ob.GoalState(si)
            goal.setState(self.state(si, goals[0]))
            return goal
        goal = ob.GoalStates(si)
        for q in goals:
            goal.addState(self.state(si, q))
        return goal

    def _planner(self, si, pdef, opts: PlannerOptions, checker: ConstraintChecker):
        planner = getattr(self._og, opts.planner)(si)
        if hasattr(planner, "setRange"):
            if checker.has_cartesian:
                planner.setRange(opts.constrained_range)
            elif opts.planner_range is not None:
                planner.setRange(opts.planner_range)
        planner.setProblemDefinition(pdef)
        planner.setup()
        return planner

    def _termination(self, planner, pdef, budget: float, cancel_ptc, opts: PlannerOptions):
        """Time budget or cancel; plus the first exact solution (feasibility planners) or, with
        ``optimize_iterations``, that many iterations after it (optimising planners)."""
        ob = self._ob
        ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(budget), cancel_ptc)
        if opts.planner not in OPTIMIZING_PLANNERS:
            return ob.plannerOrTerminationCondition(ptc, ob.exactSolnPlannerTerminationCondition(pdef))
        if opts.optimize_iterations is None:
            return ptc
        return ob.plannerOrTerminationCondition(
            ptc, ob.PlannerTerminationCondition(_iterations_after_solution(planner, opts.optimize_iterations)))

    # -- search ---------------------------------------------------------------------------------

    def search(self, q_start, goals, checker, state_checker, opts: PlannerOptions, deadline: float,
               cancelled: Callable[[], bool], counters: Dict[str, int], resolution: Optional[float] = None,
               finish: Optional[Finish] = None) -> np.ndarray:
        """Run the planner (``opts.attempts`` runs sharing the time left) and return the first
        path found, simplified if asked. With ``finish`` (the dense re-check), a run's path is
        passed through it; when it fails (FAILED), the next run is tried, and up to
        ``opts.dense_retries`` extra runs are added, while time remains; the last such failure
        is raised if no run succeeds."""
        ob = self._ob
        _space, si, _keep = self.space(checker, state_checker, resolution or opts.resolution, opts.planner)
        start = self.state(si, q_start)
        goal = self._goal(si, goals)
        cancel_ptc = ob.PlannerTerminationCondition(cancelled)
        runs, retries, attempt = opts.attempts, 0, 0
        rejected: PlanFailure | None = None  # the last path that failed ``finish``
        status = None
        while attempt < runs:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise rejected if rejected is not None else PlanFailure(PlanStatus.TIMEOUT, "timeout")
            counters["attempts"] += 1
            budget = remaining / (runs - attempt)
            attempt += 1
            if opts.planner in OPTIMIZING_PLANNERS:
                budget *= 0.8  # they use all they get: leave time to simplify, check and repair
            pdef = ob.ProblemDefinition(si)
            pdef.addStartState(start)
            pdef.setGoal(goal)
            planner = self._planner(si, pdef, opts, checker)
            status = planner.solve(self._termination(planner, pdef, budget, cancel_ptc, opts))
            if cancelled():
                raise PlanFailure(PlanStatus.CANCELLED, "cancelled")
            if not pdef.hasExactSolution():
                continue
            path = self._run_path(si, pdef, state_checker, opts, deadline)
            if finish is None:
                return path
            try:
                return finish(path)
            except PlanFailure as failure:
                if failure.status is not PlanStatus.FAILED:
                    raise  # cancelled
                rejected = failure
                if attempt >= runs and retries < opts.dense_retries:
                    retries += 1
                    runs += 1
        raise _search_failure(rejected, runs, attempt, deadline, opts.planner, status)

    def _run_path(self, si, pdef, state_checker: StateChecker, opts: PlannerOptions, deadline: float) -> np.ndarray:
        solution = pdef.getSolutionPath()
        if opts.simplify:
            return self.simplify(si, solution, state_checker, deadline)
        return _path_array(solution, self.robot.nq)

    def simplify(self, si, path, state_checker: StateChecker, deadline: float) -> np.ndarray:
        """Shortcut, then smooth; returns the waypoints (the OMPL ``path`` is modified).

        A fixed sequence rather than ``PathSimplifier.simplify(time)``, which keeps iterating
        for its whole budget: on the UR10 in the benchmark cell this sequence takes ~8 ms and
        leaves paths ~10 % longer than 35 ms of ``simplify`` (bench/planning.py).

        OMPL validates the motions it changes at the search resolution only, and the B-spline
        smoothing also keeps states it never checks: its ``subdivide()`` inserts the midpoint
        of every segment, which can lie between the states the search checked, inside an
        obstacle (a small sphere) or outside a constraint band. So each step's result is
        checked at the dense resolution and kept only if it is no worse than what it
        replaces: densely valid, or (when the input already failed densely, to be repaired
        segment-wise) with every waypoint valid. Otherwise the step is undone.

        Checked lazily: the whole sequence runs first and its result is checked once; when
        that fails, the path before the smoothing is checked; only when that fails too are the
        steps redone one by one, each checked as above. Most paths pass the first check: one
        dense check instead of one per step (plus the cached segment results of the
        StateChecker) cut the CPU time of the searched queries of the benchmark cell from 57
        to 16 ms (bench/planning.py).
        """
        og = self._og
        simplifier = og.PathSimplifier(si)
        steps = (simplifier.reduceVertices, simplifier.partialShortcutPath, simplifier.reduceVertices,
                 simplifier.collapseCloseVertices, lambda p: simplifier.smoothBSpline(p, 3))
        original = og.PathGeometric(path)
        shortcut = None
        for step in steps:
            if time.perf_counter() >= deadline:
                break
            if step is steps[-1]:
                shortcut = og.PathGeometric(path)
            step(path)
        states = _path_array(path, self.robot.nq)
        if state_checker.check_path(states)[0] < 0:
            return states
        if shortcut is not None:  # the smoothing is what fails most: the shortcut path without it
            states = _path_array(shortcut, self.robot.nq)
            if state_checker.check_path(states)[0] < 0:
                self.unsmoothed_simplifications += 1
                return states
        self.stepwise_simplifications += 1
        path.assign(original)
        return self._simplify_stepwise(path, steps, state_checker, deadline)

    def _simplify_stepwise(self, path, steps, state_checker: StateChecker, deadline: float) -> np.ndarray:
        """The steps one at a time, each kept only if its result is no worse (see simplify)."""
        n = self.robot.nq
        og = self._og

        def quality(states: np.ndarray) -> int:  # 2 densely valid, 1 valid waypoints, 0 neither
            if state_checker.check_path(states)[0] < 0:
                return 2
            return 1 if all(state_checker.valid(q) for q in states) else 0

        best = _path_array(path, n)
        best_quality = quality(best)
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


def _iterations_after_solution(planner, iterations: int) -> Callable[[], bool]:
    """A termination callable (evaluated once per planner iteration) that fires ``iterations``
    evaluations after the optimising ``planner`` has its first solution (a finite best cost;
    these planners hand the path to the problem definition only when they stop): a budget
    counted in iterations, so a seeded run ends at the same point whatever the machine's load."""
    left = [int(iterations)]

    def done() -> bool:
        if left[0] <= 0:
            return True
        if math.isfinite(planner.bestCost().value()):
            left[0] -= 1
        return False

    return done


def _search_failure(rejected: PlanFailure | None, runs: int, attempt: int, deadline: float, planner: str,
                    status) -> PlanFailure:
    """Why no run gave a path: the last dense re-check failure, the time, or the planner status."""
    if rejected is not None:
        if runs > 1:
            return PlanFailure(rejected.status, f"{rejected.reason} (last of {attempt} planner runs)")
        return rejected
    if time.perf_counter() >= deadline:
        return PlanFailure(PlanStatus.TIMEOUT, "timeout")
    described = status.asString() if status is not None else "not run"
    return PlanFailure(PlanStatus.FAILED, f"no path found ({planner} status {described})")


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
            return state_checker.motion_free(a, b, resolution, ee_step)

    return BatchMotionValidator(si)


def _path_array(path, n: int) -> np.ndarray:
    """The waypoints of an OMPL ``PathGeometric`` as an (N, n) array."""
    return np.array([s[0:n] for s in path.getStates()], dtype=float).reshape(-1, n)


