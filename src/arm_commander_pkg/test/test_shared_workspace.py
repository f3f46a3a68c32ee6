"""Shared-workspace planning, the ROS-free library: the sphere cover of an arm
(planning/arm_spheres.py) and the SharedWorkspace (planning/shared_workspace.py) on the two
prefixed UR10s of the two-arm cell (arm2 at x = 1.5 m, yaw = pi, facing arm1).

Real Pinocchio / coal models of the committed URDFs; no timing assertions.
"""
from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.planning.arm_spheres import SphereModel
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.robot_config import RobotConfig
from arm_commander.planning.shared_workspace import SharedWorkspace, WorkspaceConflict, decimate_spheres

ROOT = Path(__file__).resolve().parents[3]
ARM1 = ROOT / "config" / "robots" / "multi" / "arm1_ur10_camera.yaml"
ARM2 = ROOT / "config" / "robots" / "multi" / "arm2_ur10_camera.yaml"
PLAIN = ROOT / "config" / "robots" / "ur10_camera.yaml"
ARM2_BASE = [1.5, 0.0, 0.0, 0.0, 0.0, np.pi]
#: both arms at rest, leaning back, apart.
TUCKED = np.array([0.0, -2.4, 1.57, -1.57, -1.57, 0.0])
#: reaching towards the other arm (two arms there overlap; one there and the other leaning back do not).
REACH = np.array([0.0, -1.0, 1.0, -1.57, -1.57, 0.0])


@pytest.fixture(scope="module")
def robots():
    return {name: RobotConfig.load(str(path)).robot_model() for name, path in
            (("arm1", ARM1), ("arm2", ARM2), ("plain", PLAIN))}


@pytest.fixture(scope="module")
def models(robots):
    return {name: SphereModel.from_robot(robot) for name, robot in robots.items()}


def _workspace(models, **options) -> SharedWorkspace:
    ws = SharedWorkspace(**options)
    ws.register("arm1", models["arm1"])
    ws.register("arm2", models["arm2"])
    ws.update_state("arm1", TUCKED)
    ws.update_state("arm2", TUCKED)
    return ws


def _primitive_points(robot, q, rng, per_primitive=200):
    """Points inside (and on) every collision primitive of the robot at q, in the world frame."""
    import coal
    import pinocchio as pin

    geometry = pin.buildGeomFromUrdf(robot.model, robot.urdf_path, pin.GeometryType.COLLISION)
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    out = []
    for obj in geometry.geometryObjects:
        g = obj.geometry
        u = rng.uniform(-1.0, 1.0, (per_primitive, 3))
        u[: per_primitive // 4] = np.sign(u[: per_primitive // 4])        # corners / rims
        if isinstance(g, coal.Box):
            local = u * np.asarray(g.halfSide)
        elif isinstance(g, coal.Cylinder):
            angle, radius = np.pi * u[:, 0], g.radius * np.sqrt(np.abs(u[:, 1]))
            radius[: per_primitive // 4] = g.radius
            local = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), g.halfLength * u[:, 2]])
        elif isinstance(g, coal.Sphere):
            local = g.radius * u / np.maximum(1.0, np.linalg.norm(u, axis=1))[:, None]
        else:
            pytest.fail(f"unexpected primitive {type(g).__name__} in {robot.urdf_path}")
        M = data.oMi[obj.parentJoint].homogeneous @ obj.placement.homogeneous
        out.append(local @ M[:3, :3].T + M[:3, 3])
    return np.concatenate(out)


def test_spheres_cover_every_collision_primitive(robots, models):
    rng = np.random.default_rng(3)
    robot, model = robots["arm2"], models["arm2"]
    assert len(model) > 20 and set(model.links) >= {"arm2_forearm_link", "arm2_camera_housing"}
    for _ in range(5):
        q = robot.random_configuration(rng)
        points = _primitive_points(robot, q, rng)
        C = model.centres(q)
        # Inside the sphere without its margin: the cover itself is complete.
        inside = np.linalg.norm(points[:, None, :] - C[None], axis=2) <= (model.radii - model.margin)[None] + 1e-9
        assert inside.any(axis=1).all(), f"{(~inside.any(axis=1)).sum()} points uncovered at q = {q}"


def test_centres_in_the_world_frame_hand_placed_equals_prefixed(robots, models):
    plain = SphereModel.from_robot(robots["plain"], base_pose=tf.xyzrpy_to_matrix(ARM2_BASE))
    rng = np.random.default_rng(4)
    Q = np.stack([robots["arm2"].random_configuration(rng) for _ in range(4)])
    np.testing.assert_allclose(plain.centres_many(Q), models["arm2"].centres_many(Q), atol=1e-9)
    many = models["arm1"].centres_many(Q)
    assert many.shape == (4, len(models["arm1"]), 3)
    np.testing.assert_allclose(many[2], models["arm1"].centres(Q[2]))
    with pytest.raises(InvalidInputError, match=r"\(m, 6\)"):
        models["arm1"].centres_many(np.zeros((3, 5)))
    with pytest.raises(InvalidInputError, match="margin"):
        SphereModel.from_robot(robots["arm1"], margin=float("nan"))


def test_reserve_refuse_release(models):
    ws = _workspace(models)
    gap, a, b = ws.min_distance()
    assert gap > ws.padding and {a, b} == {"arm1", "arm2"}
    out = np.linspace(TUCKED, REACH, 15)
    granted = ws.reserve("arm1", out)
    assert granted.arm == "arm1" and ws.reservations("arm1") == (granted.id,)
    with pytest.raises(WorkspaceConflict) as refused:
        ws.reserve("arm2", out)
    assert refused.value.blocking_arm == "arm1" and refused.value.distance < ws.padding
    assert "arm 'arm1'" in str(refused.value) and "reserved motion" in str(refused.value)
    assert ws.reservations("arm2") == ()
    # The other arm's obstacles include the reserved sweep, named after the arm.
    names = [b.name for b in ws.obstacles_for("arm2")]
    assert names and all(n.startswith("arm1/") for n in names)
    assert ws.blocking_arm(f"goal in collision with object {names[0]}", "arm2") == "arm1"
    assert ws.release("arm1", granted.id) and not ws.release("arm1", granted.id)
    # arm1 is back at TUCKED (its state never left it): arm2 may go now.
    second = ws.reserve("arm2", out)
    # ... and now arm1 reaching out is refused by arm2's reservation, naming arm2.
    with pytest.raises(WorkspaceConflict, match="arm 'arm2'"):
        ws.reserve("arm1", out)
    # A state inside the other's path is refused too (nothing reserved).
    ws.release("arm2", second.id)
    ws.update_state("arm2", REACH)
    with pytest.raises(WorkspaceConflict, match="where it is now"):
        ws.reserve("arm1", out)
    assert ws.reservations("arm1") == ()


def test_bad_input_names_the_value(models):
    ws = _workspace(models)
    with pytest.raises(InvalidInputError, match="path_q"):
        ws.reserve("arm1", np.zeros((3, 4)))
    with pytest.raises(InvalidInputError, match="path_q"):
        ws.reserve("arm1", np.full((2, 6), np.nan))
    with pytest.raises(UnknownNameError, match="arm3"):
        ws.update_state("arm3", TUCKED)
    with pytest.raises(InvalidInputError, match="SphereModel"):
        ws.register("arm3", "spheres")
    with pytest.raises(InvalidInputError, match="padding"):
        SharedWorkspace(padding=-1.0)
    assert ws.reservations("arm1") == ()


def test_decimation_is_bounded_and_encloses(models):
    rng = np.random.default_rng(5)
    C, R = rng.uniform(-1.0, 1.0, (5000, 3)), rng.uniform(0.01, 0.1, 5000)
    D, Rd = decimate_spheres(C, R, 100)
    assert len(D) <= 100
    gaps = np.linalg.norm(C[:, None] - D[None], axis=2) + R[:, None] - Rd[None]
    assert (gaps <= 1e-9).any(axis=1).all(), "a sphere not enclosed by the decimated ones"
    ws = _workspace(models, max_obstacles=40)
    ws.reserve("arm1", np.linspace(TUCKED, TUCKED + [3.0, 0.5, -0.5, 0.0, 0.0, 0.0], 50))
    obstacles = ws.obstacles_for("arm2")
    assert 0 < len(obstacles) <= 40
    assert all(o.name.startswith("arm1/motion/") for o in obstacles)
    assert all(o.shape.radius > ws.padding for o in obstacles)
    assert all(o.name.startswith("arm2/motion/") for o in ws.obstacles_for("arm1"))   # 76 spheres > 40: merged
    at_rest = _workspace(models).obstacles_for("arm1")     # within the bound: the spheres themselves
    assert len(at_rest) == len(models["arm2"]) and all(o.name.startswith("arm2/arm2_") for o in at_rest)


def test_reservations_are_atomic_under_threads(models):
    ws = _workspace(models)
    out = np.linspace(TUCKED, REACH, 10)
    violations, grants = [], {"arm1": 0, "arm2": 0}
    stop = threading.Event()

    def contend(arm, other):
        for _ in range(25):
            try:
                res = ws.reserve(arm, out)
            except WorkspaceConflict:
                continue
            grants[arm] += 1
            if ws.reservations(other):
                violations.append((arm, ws.reservations(other)))
            ws.release(arm, res.id)

    def states():
        while not stop.is_set():
            ws.update_state("arm1", TUCKED)
            ws.update_state("arm2", TUCKED)

    feeder = threading.Thread(target=states)
    feeder.start()
    threads = [threading.Thread(target=contend, args=a) for a in (("arm1", "arm2"), ("arm2", "arm1"))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    stop.set()
    feeder.join(10)
    assert not violations
    assert grants["arm1"] > 0 and grants["arm2"] > 0
    assert ws.reservations("arm1") == ws.reservations("arm2") == ()


def test_wait_for_change(models):
    ws = _workspace(models)
    assert ws.wait_for_change(0.05) is False
    res = ws.reserve("arm1", np.linspace(TUCKED, REACH, 5))
    since = ws.version
    timer = threading.Timer(0.1, lambda: ws.release("arm1", res.id))
    timer.start()
    assert ws.wait_for_change(30.0, since) is True
    timer.join()
    ws.update_state("arm1", TUCKED + 1e-4)          # a tiny change wakes nobody
    assert ws.wait_for_change(0.05) is False


def test_an_arm_already_within_the_padding_may_move_away(models):
    """Arms placed closer than the padding (or moved without a reservation) are not stuck: a
    motion that never comes closer than its start is granted, one that does is refused, and the
    planning arm's start state is free of the other arm's (grown) obstacle spheres."""
    near = np.array([0.0, -1.8, 1.6, -1.57, -1.57, 0.0])        # arm2 here is 0.03 m from arm1 at REACH
    ws = _workspace(models)
    ws.update_state("arm1", REACH)
    ws.update_state("arm2", near)
    assert 0.0 < ws.min_distance()[0] < ws.padding
    away = ws.reserve("arm2", np.linspace(near, TUCKED, 10))
    ws.release("arm2", away.id)
    with pytest.raises(WorkspaceConflict, match="arm 'arm1'"):
        ws.reserve("arm2", np.linspace(near, REACH, 10))
    mine = models["arm2"].centres(near)
    for body in ws.obstacles_for("arm2"):
        gaps = np.linalg.norm(mine - body.pose[:3, 3], axis=1) - models["arm2"].radii - body.shape.radius
        assert gaps.min() >= 0.0, f"{body.name} reaches arm2's current spheres"
    assert ws.reservations("arm2") == ()


def test_an_arm_without_a_state_blocks_and_a_new_reservation_replaces_the_old(models):
    ws = SharedWorkspace()
    ws.register("arm1", models["arm1"])
    ws.register("arm2", models["arm2"])
    ws.update_state("arm1", TUCKED)
    # Where arm2 is is unknown (its joint states never came): nothing is granted near it.
    with pytest.raises(WorkspaceConflict, match="arm 'arm2' has no joint state yet") as refused:
        ws.reserve("arm1", np.linspace(TUCKED, REACH, 5))
    assert refused.value.blocking_arm == "arm2" and ws.reservations("arm1") == ()
    ws.update_state("arm2", TUCKED)
    first = ws.reserve("arm1", np.linspace(TUCKED, REACH, 5))
    # One motion at a time per arm: a reservation a failed release left behind is replaced.
    second = ws.reserve("arm1", np.linspace(TUCKED, REACH, 5))
    assert ws.reservations("arm1") == (second.id,) and first.id != second.id


def test_a_margin_grows_the_reserved_spheres_and_stream_zones_use_it(models):
    from arm_commander.moves.shared_moves import StreamZone, WorkspaceGate
    ws = _workspace(models)
    gap = ws.min_distance()[0]
    at = TUCKED[None, :]
    ws.release("arm1", ws.reserve("arm1", at, margin=gap - ws.padding - 0.05).id)   # fits
    with pytest.raises(WorkspaceConflict, match="arm 'arm2'"):
        ws.reserve("arm1", at, margin=gap)                                         # grown into arm2
    for bad in (float("nan"), -0.1, 2.5):
        with pytest.raises(InvalidInputError, match="margin"):
            ws.reserve("arm1", at, margin=bad)
    assert ws.reservations("arm1") == ()
    # A stream zone with the sphere model: one grown configuration, as wide as the star it stands for.
    zone = StreamZone(WorkspaceGate(ws, "arm1", sphere_model=models["arm1"]), span=0.1)
    margin = zone._margin(TUCKED)
    assert 0.05 < margin < 0.3
    assert zone.begin(TUCKED) == "" and len(ws.reservations("arm1")) == 1
    assert zone.check(TUCKED + 0.02) == ""            # inside the inner half: no renewal
    first = ws.reservations("arm1")
    assert zone.check(TUCKED + 0.07) == ""            # outside the inner half, inside the zone: renewed in a thread
    zone.end()
    assert ws.reservations("arm1") == ()
    assert first != ()
