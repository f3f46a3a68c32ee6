"""Checks urdf/ur10_camera.urdf against an independent UR10 description and against its own brief.

The reference is example-robot-data's ``ur10_robot.urdf`` (classic ur_description layout). Both
are loaded with Pinocchio and the placement base_link -> tool0 is compared over 1,000 seeded
random configurations. A second test perturbs one kinematic parameter in a temporary copy and
checks that the comparison notices, so the first test cannot pass vacuously.
"""
from __future__ import annotations

import glob
import os
import re
import site
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pybullet
import pytest

REPO = Path(__file__).resolve().parents[3]
OUR_URDF = REPO / "urdf" / "ur10_camera.urdf"
REFERENCE_RELPATH = "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur10_robot.urdf"

ARM_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
              "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
VELOCITY_LIMITS = [2.16, 2.16, 3.15, 3.2, 3.2, 3.2]
EFFORT_LIMITS = [330.0, 330.0, 150.0, 56.0, 56.0, 56.0]
MASSES = {"base_link": 4.0, "shoulder_link": 7.778, "upper_arm_link": 12.93, "forearm_link": 3.87,
          "wrist_1_link": 1.96, "wrist_2_link": 1.96, "wrist_3_link": 0.202}
# Links with physical extent: each must carry collision geometry made of primitives.
BODY_LINKS = ["robot_pedestal", "base_link", "shoulder_link", "upper_arm_link", "forearm_link",
              "wrist_1_link", "wrist_2_link", "wrist_3_link", "camera_housing"]
# Pure frames: no geometry, but an inertial so that PyBullet keeps them as links.
FRAME_LINKS = ["base", "tool0", "ee_tip", "camera_optical_frame", "range_finder_frame"]
# Pairs whose collision geometry may touch: kinematic neighbours (frames without geometry skipped).
ADJACENT = {frozenset(p) for p in [
    ("robot_pedestal", "base_link"), ("base_link", "shoulder_link"),
    ("shoulder_link", "upper_arm_link"), ("upper_arm_link", "forearm_link"),
    ("forearm_link", "wrist_1_link"), ("wrist_1_link", "wrist_2_link"),
    ("wrist_2_link", "wrist_3_link"), ("wrist_3_link", "camera_housing")]}
N_CONFIGS = 1000
TOL = 1e-6


def find_reference_urdf() -> Path:
    """Locates example-robot-data's ur10_robot.urdf in any site-packages / sys.path entry.

    The example_robot_data Python module does not import in this venv, so the file is found by
    its installed path instead of through the module.
    """
    roots = list(sys.path) + site.getsitepackages() + [site.getusersitepackages()]
    for root in roots:
        if not root or not os.path.isdir(root):
            continue
        hits = glob.glob(os.path.join(root, REFERENCE_RELPATH))
        if hits:
            return Path(hits[0])
    raise FileNotFoundError(
        f"example-robot-data's {REFERENCE_RELPATH} not found under any of {roots}; "
        "install example-robot-data (see requirements.txt)")


def tool0_in_base(model: pin.Model, q: np.ndarray) -> pin.SE3:
    """Placement of tool0 relative to base_link at configuration q."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    base = data.oMf[model.getFrameId("base_link")]
    tool = data.oMf[model.getFrameId("tool0")]
    return base.actInv(tool)


def config_in_model(model: pin.Model, q_named: dict[str, float]) -> np.ndarray:
    """Builds a configuration vector of `model` from joint-name -> angle (revolute joints only)."""
    q = pin.neutral(model)
    for name, angle in q_named.items():
        jid = model.getJointId(name)
        if jid >= model.njoints:
            raise KeyError(f"joint {name!r} not in model {model.name!r}")
        q[model.joints[jid].idx_q] = angle
    return q


def max_fk_errors(ours: pin.Model, ref: pin.Model, n: int, seed: int) -> tuple[float, float]:
    """Largest translation (m) and rotation (rad) difference of base_link->tool0 over n configs."""
    rng = np.random.default_rng(seed)
    lower = np.array([ours.lowerPositionLimit[ours.joints[ours.getJointId(j)].idx_q] for j in ARM_JOINTS])
    upper = np.array([ours.upperPositionLimit[ours.joints[ours.getJointId(j)].idx_q] for j in ARM_JOINTS])
    worst_pos = worst_rot = 0.0
    for _ in range(n):
        angles = dict(zip(ARM_JOINTS, rng.uniform(lower, upper), strict=False))
        a = tool0_in_base(ours, config_in_model(ours, angles))
        b = tool0_in_base(ref, config_in_model(ref, angles))
        worst_pos = max(worst_pos, float(np.linalg.norm(a.translation - b.translation)))
        worst_rot = max(worst_rot, float(np.linalg.norm(pin.log3(b.rotation.T @ a.rotation))))
    return worst_pos, worst_rot


@pytest.fixture(scope="module")
def our_model() -> pin.Model:
    return pin.buildModelFromUrdf(str(OUR_URDF))


@pytest.fixture(scope="module")
def reference_model() -> pin.Model:
    return pin.buildModelFromUrdf(str(find_reference_urdf()))


@pytest.fixture(scope="module")
def urdf_tree() -> ET.Element:
    return ET.parse(OUR_URDF).getroot()


def test_tool0_matches_reference_over_random_configurations(our_model, reference_model):
    pos_err, rot_err = max_fk_errors(our_model, reference_model, N_CONFIGS, seed=20240611)
    assert pos_err < TOL, f"tool0 position differs from the reference by up to {pos_err:.3g} m"
    assert rot_err < TOL, f"tool0 orientation differs from the reference by up to {rot_err:.3g} rad"


def test_reference_comparison_detects_a_perturbed_parameter(tmp_path, reference_model):
    # d5 off by 0.1 mm must be caught: proves the comparison above is sensitive at 1e-6 scale.
    text = OUR_URDF.read_text()
    perturbed, count = re.subn(r'(<joint name="wrist_3_joint".*?<origin xyz="0 0 )0\.1157"',
                               r'\g<1>0.1158"', text, flags=re.S)
    assert count == 1, "could not find wrist_3_joint's d5 origin to perturb"
    path = tmp_path / "perturbed.urdf"
    path.write_text(perturbed)
    pos_err, _ = max_fk_errors(pin.buildModelFromUrdf(str(path)), reference_model, 50, seed=1)
    assert pos_err > 1e-5


def test_joint_names_order_and_limits(our_model):
    assert [our_model.names[i] for i in range(1, our_model.njoints)] == ARM_JOINTS
    np.testing.assert_allclose(our_model.velocityLimit, VELOCITY_LIMITS, rtol=0, atol=1e-12)
    np.testing.assert_allclose(our_model.effortLimit, EFFORT_LIMITS, rtol=0, atol=1e-12)
    two_pi = 2 * np.pi
    expected_upper = [two_pi, two_pi, np.pi, two_pi, two_pi, two_pi]
    np.testing.assert_allclose(our_model.upperPositionLimit, expected_upper, atol=1e-9)
    np.testing.assert_allclose(our_model.lowerPositionLimit, -np.array(expected_upper), atol=1e-9)


def test_link_masses_are_ur10_values(urdf_tree):
    for link in urdf_tree.findall("link"):
        name = link.get("name")
        if name in MASSES:
            mass = float(link.find("inertial/mass").get("value"))
            assert mass == pytest.approx(MASSES[name]), f"{name}: mass {mass}"


def test_every_body_link_has_primitive_collision_geometry(urdf_tree):
    links = {link.get("name"): link for link in urdf_tree.findall("link")}
    for name in BODY_LINKS:
        assert name in links, f"link {name} missing"
        collisions = links[name].findall("collision")
        assert collisions, f"link {name} has no collision geometry"
        for c in collisions:
            shapes = [g.tag for g in c.find("geometry")]
            assert shapes and set(shapes) <= {"box", "cylinder", "sphere"}, f"{name}: {shapes}"
    # Anything else that has geometry must be in BODY_LINKS, so no body escapes the check.
    with_geometry = {n for n, link in links.items()
                     if link.find("collision") is not None or link.find("visual") is not None}
    assert with_geometry == set(BODY_LINKS)
    for name in FRAME_LINKS:
        assert links[name].find("inertial") is not None, f"frame link {name} needs an inertial for PyBullet"


def test_end_effector_frames_relative_to_tool0(our_model):
    data = our_model.createData()
    q = np.random.default_rng(3).uniform(-3, 3, our_model.nq)
    pin.framesForwardKinematics(our_model, data, q)
    tool0 = data.oMf[our_model.getFrameId("tool0")]

    def rel(name):
        return tool0.actInv(data.oMf[our_model.getFrameId(name)])

    for name in ("ee_tip", "camera_optical_frame", "range_finder_frame"):
        np.testing.assert_allclose(rel(name).translation, [0, 0, 0.15], atol=1e-12)
    np.testing.assert_allclose(rel("ee_tip").rotation, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(rel("camera_optical_frame").rotation, np.eye(3), atol=1e-12)
    beam = rel("range_finder_frame").rotation
    # sensor_msgs/Range: x along the beam, which leaves the housing along tool0 z.
    np.testing.assert_allclose(beam[:, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(beam[:, 1], [0, 1, 0], atol=1e-12)


def test_robot_sits_on_pedestal(our_model):
    data = our_model.createData()
    pin.framesForwardKinematics(our_model, data, pin.neutral(our_model))
    base = data.oMf[our_model.getFrameId("base_link")]
    np.testing.assert_allclose(base.translation, [0, 0, 0.80], atol=1e-12)
    np.testing.assert_allclose(base.rotation, np.eye(3), atol=1e-12)


def test_pinocchio_geometry_model_has_every_collision_element(urdf_tree):
    _, collision_model, _ = pin.buildModelsFromUrdf(str(OUR_URDF))
    expected = sum(len(link.findall("collision")) for link in urdf_tree.findall("link"))
    assert len(collision_model.geometryObjects) == expected


def test_pybullet_loads_every_link_without_self_contact_between_non_neighbours(urdf_tree):
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(OUR_URDF), useFixedBase=True,
                                 flags=pybullet.URDF_USE_SELF_COLLISION, physicsClientId=client)
        n = pybullet.getNumJoints(body, physicsClientId=client)
        names = {pybullet.getJointInfo(body, j, physicsClientId=client)[12].decode(): j for j in range(n)}
        names[pybullet.getBodyInfo(body, physicsClientId=client)[0].decode()] = -1
        expected = {link.get("name") for link in urdf_tree.findall("link")}
        assert set(names) == expected
        index_to_name = {j: nm for nm, j in names.items()}
        touching = pybullet.getClosestPoints(body, body, 0.0, physicsClientId=client)
        pairs = {frozenset((index_to_name[c[3]], index_to_name[c[4]])) for c in touching if c[3] != c[4]}
        assert pairs - ADJACENT == set(), f"non-adjacent links touch at zero configuration: {pairs - ADJACENT}"
    finally:
        pybullet.disconnect(client)
