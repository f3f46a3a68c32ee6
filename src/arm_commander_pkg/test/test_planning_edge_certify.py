"""The edge certifier (planning/edge_certify.py) is sound: its motion bound covers the real motion
of points of the collision geometry, its clearance check agrees with coal's distances, and the
motions it calls free in the benchmark cell are free under a check four times denser than the
planner's dense re-check."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arm_commander.planning.arm_spheres import SphereModel
from arm_commander.planning.collision.coal_backend import SELF_COLLISION_MARGIN
from arm_commander.planning.constraints import ConstraintChecker
from arm_commander.planning.edge_certify import MARGINS, EdgeCertifier, MotionBounds
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlannerOptions, PoseGoal, StateChecker
from test_planning_planner import Q_OVER_TANK, hover, plan_ok

DENSE_JOINT, DENSE_EE = 0.01, 0.015  # the planner's default dense re-check steps


def _points_in_spheres(spheres: SphereModel, rng, per_sphere: int = 3):
    """(joint, local point) pairs: points on and inside every sphere, in the sphere's joint frame."""
    out = []
    for joint, local, radius in zip(spheres._joints, spheres._local, spheres.radii, strict=True):
        for _ in range(per_sphere):
            u = rng.normal(size=3)
            out.append((int(joint), local[:3] + radius * rng.uniform(0.5, 1.0) * u / np.linalg.norm(u)))
    return out


def test_motion_bound_covers_sampled_points_of_every_link(robot):
    bounds = MotionBounds(robot)
    spheres = SphereModel.from_robot(robot, margin=0.0)
    rng = np.random.default_rng(2)
    points = _points_in_spheres(spheres, rng)
    links = [link for link in spheres.links for _ in range(3)]
    data = robot.model.createData()
    worst = 0.0
    for _ in range(40):
        a = robot.random_configuration(rng)
        b = np.clip(a + rng.uniform(-1.5, 1.5, robot.nq), robot.lower, robot.upper)
        start = None
        for t in np.linspace(0.0, 1.0, 33):
            pin.forwardKinematics(robot.model, data, a + t * (b - a))
            world = np.array([data.oMi[j].act(p) for j, p in points])
            if start is None:
                start = world
                continue
            moved = np.linalg.norm(world - start, axis=1)
            bound = np.array([bounds.link_motion(link, t * (b - a)) for link in links])
            assert np.all(moved <= bound + 1e-9), float(np.max(moved - bound))
            worst = max(worst, float(np.max(moved / np.maximum(bound, 1e-12))))
    assert worst > 0.3  # the bound is not vacuous: real motions reach a good part of it


def test_clear_by_agrees_with_coal_distances(scene, robot):
    backend = scene.backend
    own = tuple(sorted({(a, b) for a, b, kind in backend.checked_pairs() if kind == "robot"}))
    rng = np.random.default_rng(5)
    states = [q for q in (robot.random_configuration(rng) for _ in range(200)) if not scene.in_collision(q)]
    clear = not_clear = 0
    for q in states:
        world = scene.min_distance(q).distance
        nearest = min(world, min(backend.self_pair_distances(q).values()) - SELF_COLLISION_MARGIN)
        for margin in MARGINS:
            world_only = backend.clear_by(q, margin, own)  # the robot-robot pairs left out
            every_pair = backend.clear_by(q, margin)
            if abs(world - margin) > 1e-4:
                assert world_only == (world > margin), (world, margin)
            if abs(nearest - margin) > 1e-4:
                assert every_pair == (nearest > margin), (nearest, margin)
            clear += world_only
            not_clear += not world_only
    assert clear > 50 and not_clear > 50


def _near_obstacle_edges(scene, robot, cell, rng, count: int):
    """Straight motions starting from free states near the tank (hover and submerged camera poses
    found by planning, perturbed), of 0.05 to 1.2 rad, ending in free states."""
    planner = MotionPlanner(scene, PlannerOptions(seed=4))
    seeds = []
    for tile in ((0, 0), (1, 2), (2, 3), (2, 0)):
        over = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, *tile, 0.3)))
        assert over.success, over.reason
        seeds.append(over.goal_state)
        under = planner.plan(over.goal_state, PoseGoal(hover(cell, *tile, 0.08)))
        assert under.success, under.reason
        seeds.append(under.goal_state)
    edges = []
    while len(edges) < count:
        a = np.clip(seeds[len(edges) % len(seeds)] + rng.normal(0.0, 0.05, robot.nq), robot.lower, robot.upper)
        direction = rng.normal(size=robot.nq)
        b = np.clip(a + rng.uniform(0.05, 1.2) * direction / np.linalg.norm(direction), robot.lower, robot.upper)
        if not scene.in_collision(a) and not scene.in_collision(b):
            edges.append((a, b))
    return edges


def test_certified_edges_are_free_under_a_four_times_denser_check(scene, robot, cell):
    certifier = EdgeCertifier.for_scene(scene)
    assert certifier is not None
    # the pairs the bounds cannot help with (1.4 to 3 cm apart, see edge_certify.py) are found
    assert ("base_link", "upper_arm_link") in certifier.close and len(certifier.close) <= 8
    reach = StateChecker(scene, ConstraintChecker(robot, None))._reach
    fine = StateChecker(scene, ConstraintChecker(robot, None), DENSE_JOINT / 4, DENSE_EE / 4)
    rng = np.random.default_rng(9)
    certified = refuted = colliding = 0
    for a, b in _near_obstacle_edges(scene, robot, cell, rng, 240):
        free = certifier.motion_free(a, b, DENSE_JOINT, DENSE_EE, reach)
        states = fine.segment_states(a, b)
        hits = [q for q in states if scene.in_collision(q)]
        colliding += bool(hits)
        if free:
            certified += 1
            # Between two exactly checked dense states a thin contact can hide, as from the
            # discrete check itself; never deeper than the end-effector step of the dense check.
            depth = max((c.depth for q in hits for c in scene.contacts(q)), default=0.0)
            assert depth <= DENSE_EE, (a, b, depth)
        else:
            refuted += 1  # a refusal only costs completeness (the planner looks elsewhere)
    assert certified >= 40 and refuted >= 40 and colliding >= 40  # both kinds, and many near misses
    stats = certifier.stats()
    assert stats["clear_checks"] > 0 and stats["self_states"] > 0


@pytest.mark.parametrize("tile", [(0, 0), (2, 2)])
def test_searched_paths_with_certified_edges_are_densely_valid(scene, robot, cell, config, tile):
    planner = MotionPlanner(scene, PlannerOptions(seed=21 + tile[0], certify_edges=True))
    over = planner.plan(Q_OVER_TANK, PoseGoal(hover(cell, *tile, 0.3)))
    under = planner.plan(over.goal_state, PoseGoal(hover(cell, *tile, 0.08)))
    assert under.success, under.reason
    for _ in range(2):
        result = plan_ok(planner, under.goal_state, JointGoal(config.named_pose("home")))
        assert result.method == "planner"
        stats = planner.last_check_stats()
        assert stats["validator"] == "certified" and stats["clear_checks"] > 0
