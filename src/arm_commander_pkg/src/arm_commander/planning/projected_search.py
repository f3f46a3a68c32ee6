"""Planning on the manifold of a tight orientation constraint (OMPL's ProjectedStateSpace).

The default search samples joint states and rejects those outside the path constraints. With a
tolerance of 0.01 rad about two axes (the published "fix rotation" idiom: 0.01, 6.28, 0.01) almost
no sampled state is kept, and the search times out. Here the constraint becomes equations
``f(q) = 0`` (the deviation about each constrained axis, see
:func:`~.constraints.orientation_deviation`); OMPL projects every sampled and interpolated state
onto them (Newton steps with a numerical Jacobian), so the tree grows along the constraint. The
path's states are OMPL's geodesic interpolation (spacing ``opts.resolution``), and it is
returned only if the state checker finds every straight segment between them valid at its dense
resolution (collisions and every path constraint at its real tolerance).
"""
from __future__ import annotations

import math
import time
from typing import Callable, Dict, Sequence

import numpy as np

from arm_commander.planning.constraints import ConstraintChecker, orientation_deviation
from arm_commander.planning.plan_types import PlanFailure, PlannerOptions, PlanStatus, load_ompl
from arm_commander.planning.state_checker import StateChecker

__all__ = ["TIGHT_TOLERANCE", "projected_term", "projected_search"]

#: A constrained axis tolerance [rad] below which the orientation constraint is planned on its
#: manifold: above it, rejection sampling keeps enough states.
TIGHT_TOLERANCE = 0.05


def projected_term(checker: ConstraintChecker):
    """The one tight orientation constraint term (link frame id, R_ref^T, free axes, smallest
    constrained tolerance) to plan on its manifold, or None (none, or more than one)."""
    terms = [t for t in checker.orientation_terms
             if min(tol for tol, free in zip(t[4], t[5], strict=True) if not free) < TIGHT_TOLERANCE]
    if len(terms) != 1:
        return None
    _, _, fid, RrefT, tol, free = terms[0]
    return fid, RrefT, free, float(min(t for t, f in zip(tol, free, strict=True) if not f))


def _constraint_class(ob):
    class OrientationManifold(ob.Constraint):
        """f(q): the deviation about the constrained axes (0 on the manifold)."""

        def __init__(self, robot, fid, RrefT, free) -> None:
            self.axes = [i for i in range(3) if not free[i]]
            super().__init__(robot.nq, len(self.axes))
            self.robot, self.fid, self.RrefT, self.free = robot, fid, RrefT, free
            self.data = robot.new_data()

        def value(self, q: np.ndarray) -> np.ndarray:
            return orientation_deviation(self.RrefT @ self._rotation(q), self.free)[self.axes]

        def _rotation(self, q: np.ndarray) -> np.ndarray:
            import pinocchio as pin

            model = self.robot.model
            pin.forwardKinematics(model, self.data, q)
            pin.updateFramePlacement(model, self.data, self.fid)
            return self.data.oMf[self.fid].rotation

        def function(self, x, out) -> None:
            out[:] = self.value(np.asarray(x, dtype=float))

        def jacobian(self, x, out) -> None:
            # The reference-frame angular velocity's constrained components: exact on the
            # manifold (zero deviation), close near it, which is where the projection works.
            import pinocchio as pin

            J = pin.computeFrameJacobian(self.robot.model, self.data, np.asarray(x, dtype=float), self.fid,
                                         pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[3:]
            out[:, :] = (self.RrefT @ J)[self.axes]

    return OrientationManifold


def _values(space, state, n: int) -> np.ndarray:
    return np.array([space.getValueAddressAtIndex(state, i) for i in range(n)], dtype=float)


def projected_search(robot, q_start: np.ndarray, goals: Sequence[np.ndarray], checker: ConstraintChecker,
                     state_checker: StateChecker, opts: PlannerOptions, deadline: float,
                     cancelled: Callable[[], bool], counters: Dict[str, int]) -> np.ndarray:
    """A path from ``q_start`` to one of ``goals`` along the tight orientation constraint
    (:func:`projected_term` must not be None). Raises PlanFailure (TIMEOUT, CANCELLED, or
    FAILED when the start or no goal lies on the constraint's manifold)."""
    ob, og = load_ompl()
    fid, RrefT, free, tight = projected_term(checker)
    n = robot.nq
    constraint = _constraint_class(ob)(robot, fid, RrefT, free)
    constraint.setTolerance(min(1e-4, 0.05 * tight))
    if np.max(np.abs(constraint.value(q_start))) > 0.25 * tight:
        raise PlanFailure(PlanStatus.FAILED, "start not on the orientation constraint")
    goals = [g for g in goals if np.max(np.abs(constraint.value(g))) <= 0.25 * tight]
    if not goals:
        raise PlanFailure(PlanStatus.FAILED, "no goal state on the orientation constraint")
    ambient = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(checker.lower[i]))
        bounds.setHigh(i, float(checker.upper[i]))
    ambient.setBounds(bounds)
    space = ob.ProjectedStateSpace(ambient, constraint)
    space.setDelta(opts.resolution)
    si = ob.ConstrainedSpaceInformation(space)
    valid = state_checker.valid
    si.setStateValidityChecker(lambda s: valid(_values(space, s, n)))
    si.setup()
    try:
        return _solve(ob, og, si, space, constraint, q_start, goals, opts, state_checker, deadline, cancelled,
                      counters)
    finally:
        # The checker's closure holds ``space``, which ``si`` holds: a cycle through C++ that
        # Python's collector cannot see (it would keep both alive, and nanobind reports leaks).
        si.setStateValidityChecker(_always_valid)


def _always_valid(_state) -> bool:
    return True


def _solve(ob, og, si, space, constraint, q_start, goals, opts, state_checker, deadline, cancelled,
           counters) -> np.ndarray:
    n = len(q_start)

    def state(q):
        s = space.allocState()
        s.copy([float(v) for v in q])
        return s

    goal = ob.GoalStates(si)
    keep = [state(g) for g in goals]
    for s in keep:
        goal.addState(s)
    start = state(q_start)
    cancel_ptc = ob.PlannerTerminationCondition(cancelled)
    while True:
        remaining = deadline - time.perf_counter()
        if remaining <= 0:
            raise PlanFailure(PlanStatus.TIMEOUT, "timeout")
        counters["attempts"] += 1
        pdef = ob.ProblemDefinition(si)
        pdef.addStartState(start)
        pdef.setGoal(goal)
        planner = og.RRTConnect(si)
        planner.setRange(opts.constrained_range)
        planner.setProblemDefinition(pdef)
        planner.setup()
        ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(remaining), cancel_ptc)
        planner.solve(ob.plannerOrTerminationCondition(ptc, ob.exactSolnPlannerTerminationCondition(pdef)))
        if cancelled():
            raise PlanFailure(PlanStatus.CANCELLED, "cancelled")
        if not pdef.hasExactSolution():
            continue
        path = pdef.getSolutionPath()
        if opts.simplify and time.perf_counter() < deadline:
            simplifier = og.PathSimplifier(si)
            simplifier.reduceVertices(path)
            simplifier.ropeShortcutPath(path)
        path.interpolate()
        states = np.array([_values(space, s, n) for s in path.getStates()]).reshape(-1, n)
        states = np.vstack([q_start, states[1:]]) if len(states) else states
        if len(states) >= 2 and state_checker.check_path(states)[0] < 0:
            return states
        if math.isfinite(remaining) and time.perf_counter() >= deadline:
            raise PlanFailure(PlanStatus.TIMEOUT, "timeout")
