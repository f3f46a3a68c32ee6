"""Planning scene, collision backends and the sampled allowed-collision matrix.

The robot is the UR10 of urdf/ur10_camera.urdf with the ACM of config/robots/ur10_camera.yaml;
obstacles are the CGRAS cell's boxes (config/cgras_cell.yaml) or objects placed per test.
"""
from __future__ import annotations

import pickle

import numpy as np
import pytest

from arm_commander.geometry.transforms import make_transform, xyzrpy_to_matrix
from arm_commander.planning.acm import AllowedCollisionMatrix, adjacent_link_pairs, sample_allowed_collisions
from arm_commander.planning.collision import Box, CoalBackend, Cylinder, Mesh, PyBulletBackend, Sphere
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.scene import PlanningScene, pose_matrix

# A reachable, collision-free configuration with the camera over the tank, pointing down.
Q_OVER_TANK = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])


def random_states(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    return [robot.random_configuration(rng) for _ in range(n)]


# ----------------------------------------------------------------------------------------------
# objects and poses

def test_pose_formats_agree():
    T = xyzrpy_to_matrix([0.1, 0.2, 0.3, 0.4, -0.5, 0.6])
    from scipy.spatial.transform import Rotation
    quat = Rotation.from_matrix(T[:3, :3]).as_quat()
    np.testing.assert_allclose(pose_matrix([0.1, 0.2, 0.3, 0.4, -0.5, 0.6]), T, atol=1e-12)
    np.testing.assert_allclose(pose_matrix([0.1, 0.2, 0.3, *quat]), T, atol=1e-12)
    np.testing.assert_allclose(pose_matrix(T), T)


def test_every_shape_kind_collides_where_it_is_placed(robot, config, tmp_path):
    ee = robot.frame_pose(Q_OVER_TANK)[:3, 3]
    obj = tmp_path / "cube.obj"
    obj.write_text("".join(f"v {x} {y} {z}\n" for x in (-.05, .05) for y in (-.05, .05) for z in (-.05, .05))
                   + "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n")
    shapes = {"box": Box((0.1, 0.1, 0.1)), "sphere": Sphere(0.05), "cylinder": Cylinder(0.05, 0.1),
              "mesh": Mesh(str(obj)), "hull": Mesh(str(obj), convex=True)}
    for name, shape in shapes.items():
        s = PlanningScene(robot, config.acm())
        s.add_object(name, shape, make_transform(ee))
        validity = s.is_state_valid(Q_OVER_TANK)
        assert not validity.valid, name
        assert name in validity.colliding_objects, (name, validity)
        s.move_object(name, make_transform(ee + [0.0, 0.0, 1.0]))
        assert s.is_state_valid(Q_OVER_TANK).valid, name


def camera_down_at(robot, position):
    """A configuration with the camera pointing down, its front face at ``position``."""
    from arm_commander.planning.kinematics import solve_ik

    T = make_transform(position, np.diag([1.0, -1.0, -1.0]))
    result = solve_ik(robot, T, seed=Q_OVER_TANK)
    assert result.success, result.message
    return result.q


def test_cell_scene_names_the_colliding_object(scene, robot):
    assert scene.is_state_valid(Q_OVER_TANK).valid
    q = camera_down_at(robot, [1.01, 0.0, 0.70])  # inside the east wall of the tank
    validity = scene.is_state_valid(q)
    assert not validity.valid
    assert "tank_wall_x_pos" in validity.colliding_objects, validity
    assert "tank_wall_x_pos" in validity.describe()


def test_distance_and_contacts(scene, robot):
    d = scene.min_distance(Q_OVER_TANK)
    assert d.distance > 0.0 and d.body_b in scene.object_names() and d.body_a in robot.link_names
    ee = robot.frame_pose(Q_OVER_TANK)[:3, 3]
    scene.add_sphere("probe", 0.05, ee)
    d = scene.min_distance(Q_OVER_TANK)
    assert d.distance < 0.0 and d.body_b == "probe"
    contacts = scene.contacts(Q_OVER_TANK)
    assert contacts and all(c.depth > 0 for c in contacts if c.body_b == "probe")
    assert {c.body_b for c in contacts} == {"probe"}


def test_workspace_bounds_make_states_invalid(scene, robot):
    scene.set_workspace_bounds([-2, -2, -0.1], [2, 2, 2.5])
    assert scene.is_state_valid(Q_OVER_TANK).valid
    top = max(T[2, 3] for T in robot.link_poses(Q_OVER_TANK).values())
    scene.set_workspace_bounds([-2, -2, -0.1], [2, 2, top - 0.05])
    validity = scene.is_state_valid(Q_OVER_TANK)
    assert not validity.valid
    assert "workspace_bounds[z_max]" in validity.colliding_objects
    scene.clear_workspace_bounds()
    assert scene.is_state_valid(Q_OVER_TANK).valid


def test_joint_limits_make_states_invalid(scene):
    q = Q_OVER_TANK.copy()
    q[2] = 3.5
    validity = scene.is_state_valid(q)
    assert not validity.valid and "elbow_joint" in validity.limit_violations[0]


# ----------------------------------------------------------------------------------------------
# attached objects

def test_attached_object_keeps_relative_pose_and_moves_with_link(scene, robot):
    ee = robot.frame_pose(Q_OVER_TANK)
    pose = ee @ make_transform((0.0, 0.0, 0.1))  # just beyond the camera's front face
    scene.add_box("sample", (0.04, 0.04, 0.04), pose)
    scene.attach_object("sample", Q_OVER_TANK)
    np.testing.assert_allclose(scene.attached_object_pose("sample", Q_OVER_TANK), pose, atol=1e-12)
    q2 = Q_OVER_TANK + np.array([0.3, 0.1, -0.1, 0.2, 0.0, 0.5])
    np.testing.assert_allclose(scene.attached_object_pose("sample", q2),
                               robot.frame_pose(q2) @ make_transform((0, 0, 0.1)), atol=1e-12)
    scene.detach_object("sample", q2)
    np.testing.assert_allclose(scene.get_object("sample").pose, robot.frame_pose(q2) @ make_transform((0, 0, 0.1)),
                               atol=1e-12)


def test_attached_object_may_touch_its_link_and_touch_links(scene, robot):
    # A box around the camera housing overlaps it (and wrist_3) by construction.
    scene.add_attached_object("sleeve", Box((0.14, 0.14, 0.2)), "camera_housing", make_transform((0, 0, 0.1)),
                              touch_links=["wrist_3_link"])
    assert scene.is_state_valid(Q_OVER_TANK).valid


def test_attached_object_collides_where_the_robot_alone_does_not(scene, robot):
    q = Q_OVER_TANK
    ee = robot.frame_pose(q)
    # An obstacle 0.25 m beyond the camera: the bare robot is clear of it...
    scene.add_box("post", (0.06, 0.06, 0.06), ee @ make_transform((0, 0, 0.25)))
    assert scene.is_state_valid(q).valid
    # ...a 0.3 m probe carried by the end-effector reaches into it.
    scene.add_attached_object("probe", Box((0.02, 0.02, 0.3)), None, make_transform((0, 0, 0.15)))
    validity = scene.is_state_valid(q)
    assert not validity.valid and ("probe", "post") in validity.colliding_pairs
    scene.remove_object("probe")
    assert scene.is_state_valid(q).valid


# ----------------------------------------------------------------------------------------------
# bad input leaves the scene unchanged

@pytest.mark.parametrize("call, expected", [
    (lambda s: s.add_box("b", (0.1, 0.1, 0.1), [0, 0, float("nan"), 0, 0, 0]), "nan"),
    (lambda s: s.add_box("b", (0.1, 0.1, 0.1), [0, 0, 1]), "got 3: [0, 0, 1]"),
    (lambda s: s.add_box("b", (0.1, -0.2, 0.1), np.eye(4)), "-0.2"),
    (lambda s: s.add_sphere("b", 0.0, [0, 0, 1]), "0.0"),
    (lambda s: s.add_cylinder("b", 0.1, -1, np.eye(4)), "-1"),
    (lambda s: s.add_box("tank_wall_x_pos", (0.1, 0.1, 0.1), np.eye(4)), "tank_wall_x_pos"),
    (lambda s: s.add_box("forearm_link", (0.1, 0.1, 0.1), np.eye(4)), "forearm_link"),
    (lambda s: s.add_box("", (0.1, 0.1, 0.1), np.eye(4)), "''"),
    (lambda s: s.add_mesh("m", "/no/such/mesh.stl", np.eye(4)), "/no/such/mesh.stl"),
    (lambda s: s.remove_object("ghost"), "ghost"),
    (lambda s: s.move_object("ghost", np.eye(4)), "ghost"),
    (lambda s: s.attach_object("tank_floor", Q_OVER_TANK, link="no_such_link"), "no_such_link"),
    (lambda s: s.attach_object("tank_floor", [0.0, 1.0]), "expected 6"),
    (lambda s: s.attach_object("tank_floor", Q_OVER_TANK, touch_links=["nope"]), "nope"),
    (lambda s: s.set_workspace_bounds([0, 0, 1], [1, 1, 0.5]), "z"),
    (lambda s: s.allow_collision("forearm_link", "ghost"), "ghost"),
    (lambda s: s.is_state_valid([0.0] * 5), "expected 6"),
    (lambda s: s.is_state_valid([0.0] * 5 + [float("nan")]), "nan"),
])
def test_bad_input_raises_naming_the_value_and_changes_nothing(scene, call, expected):
    before = (scene.version, scene.object_names(), scene.acm.entries(), scene.workspace_bounds,
              {n: o.pose.copy() for n, o in scene.objects.items()})
    with pytest.raises(InvalidInputError) as info:
        call(scene)
    assert expected.lower() in str(info.value).lower()
    after = (scene.version, scene.object_names(), scene.acm.entries(), scene.workspace_bounds,
             {n: o.pose.copy() for n, o in scene.objects.items()})
    assert before[:4] == after[:4]
    assert all(np.array_equal(before[4][n], after[4][n]) for n in before[4])
    assert scene.is_state_valid(Q_OVER_TANK).valid  # the backend was left consistent too


def test_unknown_backend_is_named(robot):
    with pytest.raises(UnknownNameError, match="bullet3"):
        PlanningScene(robot, backend="bullet3")


# ----------------------------------------------------------------------------------------------
# snapshots

def test_snapshot_roundtrip_through_pickle(scene, robot):
    scene.add_attached_object("probe", Box((0.02, 0.02, 0.3)), None, make_transform((0, 0, 0.15)))
    scene.set_workspace_bounds([-2, -2, -0.1], [2, 2, 2.5])
    scene.allow_collision("probe", "tank_floor")
    copy = PlanningScene.from_snapshot(robot, pickle.loads(pickle.dumps(scene.snapshot())))
    assert copy.object_names() == scene.object_names()
    assert copy.acm == scene.acm and copy.workspace_bounds == scene.workspace_bounds
    for q in random_states(robot, 200, seed=3):
        assert copy.is_state_valid(q) == scene.is_state_valid(q)
    copy.remove_object("tank_wall_x_pos")
    assert "tank_wall_x_pos" in scene.object_names()  # copies are independent


# ----------------------------------------------------------------------------------------------
# backends

def test_broadphase_batch_and_pair_queries_agree(scene, robot):
    states = random_states(robot, 400, seed=1)
    narrow = CoalBackend(robot, scene.acm, use_broadphase=False)
    snap = scene.snapshot()
    narrow.rebuild(snap.objects, snap.attached, snap.bounds, scene.acm)
    flags = [scene.in_collision(q) for q in states]
    assert 0.2 < np.mean(flags) < 0.9  # the sample has both kinds
    assert flags == [narrow.in_collision(q) for q in states]
    assert flags == [bool(scene.is_state_valid(q).colliding_pairs) for q in states]
    first = next(i for i, f in enumerate(flags) if f)
    assert scene.first_collision(np.array(states)) == first
    free = np.array([q for q, f in zip(states, flags, strict=False) if not f])
    assert scene.first_collision(free) == -1


def test_pybullet_backend_agrees_with_coal(make_cell_scene, robot):
    scenes = [make_cell_scene(backend=b) for b in ("coal", "pybullet")]
    assert isinstance(scenes[1].backend, PyBulletBackend)
    states = random_states(robot, 300, seed=2)
    agree = [scenes[0].in_collision(q) == scenes[1].in_collision(q) for q in states]
    # Bullet pads shapes with a small collision margin, so grazing contacts may differ.
    assert np.mean(agree) > 0.95
    q = camera_down_at(robot, [1.01, 0.0, 0.70])
    for s in scenes:
        assert "tank_wall_x_pos" in s.is_state_valid(q).colliding_objects, s.backend_name


# ----------------------------------------------------------------------------------------------
# allowed-collision matrix by sampling

def test_acm_sampling_disables_adjacent_and_never_colliding_pairs(robot):
    backend = CoalBackend(robot)
    acm, report = sample_allowed_collisions(robot, backend, samples=1500, seed=4)
    adjacent = adjacent_link_pairs(robot, backend.robot_links)
    assert frozenset(("upper_arm_link", "forearm_link")) in adjacent
    assert frozenset(("wrist_3_link", "camera_housing")) in adjacent
    for pair in adjacent:
        assert acm.reason(*pair) == "adjacent"
    for pair, count in report.collision_counts.items():
        if count == 0:
            assert acm.reason(*pair) == "never"
        elif count < 0.95 * report.samples:
            assert not acm.is_allowed(*pair), pair
    # The forearm can hit the pedestal: that pair must stay checked.
    assert report.collision_counts[frozenset(("forearm_link", "robot_pedestal"))] > 0
    assert not acm.is_allowed("forearm_link", "robot_pedestal")
    assert AllowedCollisionMatrix.from_list(acm.to_list()) == acm


def test_acm_bad_entries_are_named():
    with pytest.raises(InvalidInputError, match="sometimes"):
        AllowedCollisionMatrix([("a", "b", "sometimes")])
    with pytest.raises(InvalidInputError, match="'a'"):
        AllowedCollisionMatrix([("a", "a", "user")])
