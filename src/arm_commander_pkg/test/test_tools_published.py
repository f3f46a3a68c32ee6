"""arm_commander.tools (the published helper modules, ROS-free) and the moveit_msgs constraint
converter of the API: builders, conversions, comparisons, code maps, resource paths."""
from __future__ import annotations

import inspect
import logging
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from arm_commander.api import moveit_constraints
from arm_commander.api.constraints import JointConstraintSpec, OrientationConstraintSpec, PositionConstraintSpec
from arm_commander.api.moveit_constraints import is_moveit_constraint, specs_from_moveit
from arm_commander.api.poses import Header, Pose, PoseStamped, TargetError
from arm_commander.geometry import transforms as tf
from arm_commander.tools import messages as m
from arm_commander.tools import moveit_tools, pose_tools
from arm_commander.tools.rospkg_tools import PackageFile, ResourcePathError

REF = pathlib.Path("/work/ref/arm_commander/arm_commander/tools")
ROOT = pathlib.Path(__file__).resolve().parents[3]


# ------------------------------------------------------------------ names and signatures
PUBLISHED = {
    moveit_tools: {
        "create_path_orientation_constraint": ["link_name", "current_pose", "x_axis", "y_axis", "z_axis"],
        "create_path_joint_constraint": ["joint_name", "min_value", "max_value"],
        "create_position_constraint_on_link_orientation": ["link_name", "current_pose",
                                                           "dimensions_in_pose_orientation"],
        "create_position_constraint": ["link_name", "reference_frame", "xyz", "dimensions"],
        "create_position_constraint_from_bbox": ["link_name", "reference_frame", "bbox"],
        "create_code_to_string_map": ["the_class", "keep_full_uppercase", "omit_begin_underscore"],
    },
    pose_tools: {
        "list_to_pose": ["pose"], "list_to_pose_stamped": ["pose", "frame"], "pose_to_xyzq": ["pose"],
        "pose_to_xyzrpy": ["pose"], "list_to_xyzq": ["pose"], "list_to_xyzrpy": ["pose"],
        "transform_to_pose_stamped": ["transform"],
        "pose_stamped_to_transform_stamped": ["pose_stamped", "reference_frame"],
        "pose_stamped_to_point_stamped": ["pose_stamped"],
        "same_rpy_with_tolerence": ["rpy_1", "rpy_2", "tolerance"],
        "same_xyz_with_tolerence": ["xyz_1", "xyz_2", "tolerance"],
        "same_pose_with_tolerence": ["pose_1", "pose_2", "tolerance"],
        "same_joint_values_with_tolerence": ["joint_values_1", "joint_values_2", "tolerance"],
    },
}


@pytest.mark.parametrize("module", list(PUBLISHED), ids=lambda mod: mod.__name__)
def test_published_functions_exist_with_their_parameter_names(module):
    for name, params in PUBLISHED[module].items():
        sig = inspect.signature(getattr(module, name))
        assert list(sig.parameters)[:len(params)] == params, (name, sig)
    assert moveit_tools.MOVEIT_ERROR_CODE_MAP[1] == "SUCCESS"
    assert moveit_tools.GOAL_STATUS_MAP[4] == "ABORTED"


@pytest.mark.skipif(not REF.is_dir(), reason="published reference not extracted here")
def test_every_published_function_has_ours():
    import ast
    for mod, ours in ((REF / "moveit_tools.py", moveit_tools), (REF / "pose_tools.py", pose_tools)):
        names = [n.name for n in ast.parse(mod.read_text()).body if isinstance(n, ast.FunctionDef)]
        assert names and all(hasattr(ours, n) for n in names), [n for n in names if not hasattr(ours, n)]
    for method in ("resolve_to_file_uri", "resolve_to_file_or_http_uri", "resolve_to_path"):
        assert callable(getattr(PackageFile, method))


# ------------------------------------------------------------------ moveit_tools builders
def test_orientation_constraint_from_a_pose_stamped():
    pose = PoseStamped(Header("world"), pose_tools.list_to_pose([0.3, 0.1, 0.5, math.pi, 0.0, 0.5]))
    c = moveit_tools.create_path_orientation_constraint("tool0", pose, 0.05, 0.05, 6.28)
    assert isinstance(c, m.OrientationConstraint) and c.header.frame_id == "world" and c.link_name == "tool0"
    assert (c.absolute_x_axis_tolerance, c.absolute_z_axis_tolerance, c.weight) == (0.05, 6.28, 1.0)
    assert c.parameterization == m.OrientationConstraint.ROTATION_VECTOR
    [spec] = specs_from_moveit(c)
    assert isinstance(spec, OrientationConstraintSpec) and spec.frame == "world" and spec.link == "tool0"
    assert spec.tolerance == (0.05, 0.05, math.pi)          # 6.28 = free about z
    assert np.allclose(tf.quaternion_to_matrix(spec.orientation), tf.rpy_to_matrix([math.pi, 0, 0.5]), atol=1e-9)


def test_joint_constraint_bounds_min_to_max_and_says_where_the_published_differed(caplog):
    c = moveit_tools.create_path_joint_constraint("elbow_joint", 0.0, 1.2)
    assert specs_from_moveit(c) == [JointConstraintSpec("elbow_joint", 0.0, 1.2)]
    with caplog.at_level(logging.WARNING):
        c = moveit_tools.create_path_joint_constraint("elbow_joint", -1.0, 0.5)
    assert "published arm_commander bounded it to [-1, -0.5]" in caplog.text
    [spec] = specs_from_moveit(c)
    assert (spec.minimum, spec.maximum) == pytest.approx((-1.0, 0.5))
    with pytest.raises(ValueError, match="min_value 2.0 exceeds max_value 1.0"):
        moveit_tools.create_path_joint_constraint("elbow_joint", 2.0, 1.0)


def test_box_builders_axis_aligned_and_bbox_and_no_caller_list_mutation():
    xyz = [0.5, 0.0, 0.4]
    c = moveit_tools.create_position_constraint("tool0", "world", xyz, [0.2, 0.4, 0.1])
    assert xyz == [0.5, 0.0, 0.4]                              # the published extended it
    region = c.constraint_region
    assert region.primitives[0].type == m.SolidPrimitive.BOX and region.primitives[0].dimensions == [0.2, 0.4, 0.1]
    [spec] = specs_from_moveit(c)
    assert (spec.frame, spec.link, spec.box_pose) == ("world", "tool0", None)
    assert spec.minimum == pytest.approx((0.4, -0.2, 0.35)) and spec.maximum == pytest.approx((0.6, 0.2, 0.45))
    b = moveit_tools.create_position_constraint_from_bbox("tool0", "world", [0.2, -0.5, 0.2, 0.8, 0.5, 0.6])
    [spec] = specs_from_moveit(b)
    assert spec.minimum == pytest.approx((0.2, -0.5, 0.2)) and spec.maximum == pytest.approx((0.8, 0.5, 0.6))
    with pytest.raises(AssertionError, match="bbox"):        # the published raised AssertionError
        moveit_tools.create_position_constraint_from_bbox("tool0", "world", [0, 0, 0])
    with pytest.raises(ValueError, match="max must exceed min on axis y"):
        moveit_tools.create_position_constraint_from_bbox("tool0", "world", [0, 1, 0, 1, 0, 1])


def test_box_on_link_orientation_is_a_rotated_box_spec():
    pose = PoseStamped(Header("world"), pose_tools.list_to_pose([0.5, 0.2, 0.4, 0.0, 0.0, math.pi / 4]))
    c = moveit_tools.create_position_constraint_on_link_orientation("tool0", pose, [0.4, 0.06, 0.06])
    [spec] = specs_from_moveit(c)
    assert spec.frame == "world" and spec.minimum == pytest.approx((-0.2, -0.03, -0.03))
    assert spec.maximum == pytest.approx((0.2, 0.03, 0.03)) and len(spec.box_pose) == 7
    T = tf.pose_to_matrix(spec.box_pose[:3], spec.box_pose[3:])
    assert np.allclose(T, tf.xyzrpy_to_matrix([0.5, 0.2, 0.4, 0, 0, math.pi / 4]), atol=1e-9)


def test_a_constraints_message_and_what_the_converter_refuses(caplog):
    box = moveit_tools.create_position_constraint("tool0", "world", [0.5, 0, 0.4], [0.2, 0.2, 0.2])
    joint = moveit_tools.create_path_joint_constraint("wrist_1_joint", 0.0, 1.0)
    orient = m.OrientationConstraint(header=Header("world"), link_name="tool0", absolute_x_axis_tolerance=0.1,
                                     absolute_y_axis_tolerance=0.1, absolute_z_axis_tolerance=0.1)
    both = m.Constraints(joint_constraints=[joint], position_constraints=[box], orientation_constraints=[orient])
    assert is_moveit_constraint(both) and not is_moveit_constraint([1, 2, 3])
    moveit_constraints._warned.clear()            # the Euler warning is logged once per process
    with caplog.at_level(logging.WARNING):
        kinds = [type(s).__name__ for s in specs_from_moveit(both)]
    assert kinds == ["JointConstraintSpec", "PositionConstraintSpec", "OrientationConstraintSpec"]
    assert "XYZ_EULER_ANGLES (MoveIt's default) is enforced as ROTATION_VECTOR" in caplog.text
    sphere = moveit_tools.create_position_constraint("tool0", "world", [0, 0, 0], [1, 1, 1])
    sphere.constraint_region.primitives[0].type = m.SolidPrimitive.SPHERE
    with pytest.raises(TargetError, match=r"primitive type 2 \(SPHERE\) is not supported"):
        specs_from_moveit(sphere)
    offset = moveit_tools.create_position_constraint("tool0", "world", [0, 0, 0], [1, 1, 1])
    offset.target_point_offset = m.Vector3(0, 0, 0.1)
    with pytest.raises(TargetError, match="target_point_offset"):
        specs_from_moveit(offset)
    with pytest.raises(TargetError, match="visibility_constraints"):
        specs_from_moveit(m.Constraints(visibility_constraints=[m.VisibilityConstraint()]))
    bad = m.JointConstraint("j", 0.0, tolerance_above=-0.1, tolerance_below=0.1)
    with pytest.raises(TargetError, match="tolerances must be >= 0"):
        specs_from_moveit(bad)


def test_code_maps_and_the_non_uppercase_variant():
    assert moveit_tools.MOVEIT_ERROR_CODE_MAP[-31] == "NO_IK_SOLUTION" and len(moveit_tools.MOVEIT_ERROR_CODE_MAP) == 30
    assert moveit_tools.GOAL_STATUS_MAP == {0: "PENDING", 1: "ACTIVE", 2: "PREEMPTED", 3: "SUCCEEDED", 4: "ABORTED",
                                           5: "REJECTED", 6: "PREEMPTING", 7: "RECALLING", 8: "RECALLED", 9: "LOST"}

    class Codes:
        OK = 0
        failed = 1
    assert moveit_tools.create_code_to_string_map(Codes) == {0: "OK"}
    assert moveit_tools.create_code_to_string_map(Codes, keep_full_uppercase=False) == {0: "OK", 1: "failed"}


# ------------------------------------------------------------------ pose_tools
def test_pose_conversions_round_trip():
    xyzrpy = [1.0, 2.0, 3.0, 3.14, 0.2, -3.5]
    pose = pose_tools.list_to_pose(xyzrpy)
    assert isinstance(pose, Pose)
    back = pose_tools.pose_to_xyzrpy(pose)
    assert pose_tools.same_pose_with_tolerence(back, xyzrpy, 1e-9)
    stamped = pose_tools.list_to_pose_stamped(xyzrpy, "world")
    assert stamped.header.frame_id == "world" and pose_tools.pose_to_xyzq(stamped) == pose_tools.pose_to_xyzq(pose)
    xyzq = pose_tools.list_to_xyzq(xyzrpy)
    assert len(xyzq) == 7 and pose_tools.list_to_xyzq(xyzq) == xyzq
    assert pose_tools.same_rpy_with_tolerence(pose_tools.list_to_xyzrpy(xyzq)[3:], xyzrpy[3:], 1e-9)
    assert pose_tools.list_to_xyzrpy(xyzrpy) == xyzrpy
    ts = pose_tools.pose_stamped_to_transform_stamped(stamped, "tool_frame")
    assert ts.header.frame_id == "world" and ts.child_frame_id == "tool_frame"
    assert pose_tools.same_pose_with_tolerence(pose_tools.transform_to_pose_stamped(ts).pose, pose, 1e-9)
    point = pose_tools.pose_stamped_to_point_stamped(stamped)
    assert (point.header.frame_id, point.point.x, point.point.z) == ("world", 1.0, 3.0)
    with pytest.raises(ValueError, match="6 .xyzrpy. or 7 .xyzq."):
        pose_tools.list_to_pose([1, 2, 3])
    with pytest.raises(AssertionError, match="frame must be a non-empty string"):
        pose_tools.list_to_pose_stamped(xyzrpy, None)


def test_comparisons_as_the_published_main_block_expects():
    a, b = [1.0, 2.0, 3.0, 3.14, 0.2, -3.5], [1.0, 2.0, 3.0, 3.14, 0.2, 2.783]   # -3.5 + 2 pi = 2.783
    assert pose_tools.same_rpy_with_tolerence(a[3:], b[3:], 0.001)
    assert pose_tools.same_xyz_with_tolerence(a[:3], b[:3], 0.001)
    assert pose_tools.same_pose_with_tolerence(a, b, 0.001)
    assert pose_tools.same_pose_with_tolerence(pose_tools.list_to_pose(a), pose_tools.list_to_pose(b), 0.001)
    c = [1.0, 2.02, 3.0, 3.14, 0.22, 2.783]
    assert not pose_tools.same_rpy_with_tolerence(a[3:], c[3:], 0.01)
    assert not pose_tools.same_xyz_with_tolerence(a[:3], c[:3], 0.01)
    assert not pose_tools.same_pose_with_tolerence(a, c, 0.01)
    assert not pose_tools.same_rpy_with_tolerence([0, 0], [0, 0, 0])
    assert pose_tools.same_rpy_with_tolerence([0, 0, math.pi], [0, 0, -math.pi], 1e-6)   # half turn, same
    assert pose_tools.same_joint_values_with_tolerence([0, 1, 2], [0.05, 1, 2])
    assert not pose_tools.same_joint_values_with_tolerence([0, 1, 2], [0.2, 1, 2])
    assert not pose_tools.same_joint_values_with_tolerence([0, 1], [0, 1, 2])
    with pytest.raises(AssertionError, match="PoseStamped is not compared"):
        pose_tools.same_pose_with_tolerence(pose_tools.list_to_pose_stamped(a, "world"), a)


def test_rotation_vector_kernel():
    for rpy in ([0.1, -0.2, 0.3], [0, 0, math.pi], [math.pi, 0, 0], [0, 0, 0]):
        R = tf.rpy_to_matrix(rpy)
        v = tf.rotation_vector(R)
        angle = float(np.linalg.norm(v))
        assert angle == pytest.approx(tf.rotation_angle(np.eye(3), R), abs=1e-9)
        if angle > 1e-12:
            K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / angle
            rebuilt = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
            assert np.allclose(rebuilt, R, atol=1e-9)


# ------------------------------------------------------------------ rospkg_tools
def test_package_file_resolves_file_package_and_relative_paths(tmp_path):
    pkg = tmp_path / "ws" / "src" / "folder_name"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>my_pkg</name></package>")
    mesh = pkg / "meshes" / "part.stl"
    mesh.write_text("solid x")
    (tmp_path / "ws" / "src" / "ignored").mkdir()
    (tmp_path / "ws" / "src" / "ignored" / "CATKIN_IGNORE").write_text("")
    path = [str(tmp_path / "ws")]
    assert PackageFile.resolve_to_path("package://my_pkg/meshes/part.stl", path) == str(mesh)
    assert PackageFile.resolve_to_path(f"file://{mesh}", path) == str(mesh)
    assert PackageFile.resolve_to_path(f"file://localhost{mesh}", path) == str(mesh)
    assert PackageFile.resolve_to_file_uri("src/folder_name/meshes/part.stl", path) == f"file://{mesh}"
    assert PackageFile.resolve_to_path("my_pkg/meshes/part.stl", path) == str(mesh)
    assert PackageFile.resolve_to_file_or_http_uri("https://x.org/a.stl") == "https://x.org/a.stl"
    for bad, needle in (("http://x.org/a.stl", "not supported"), ("ftp://a/b", "unsupported URI scheme"),
                        ("package://nope/a.stl", "package 'nope' not found"), ("file://", "empty path"),
                        ("package://my_pkg/meshes/none.stl", "no such file"), ("none/x.stl", "no file found")):
        with pytest.raises(ResourcePathError, match=needle):
            PackageFile.resolve_to_path(bad, path)
    with pytest.raises(ValueError, match="is None"):
        PackageFile.resolve_to_file_uri(None)


def test_package_file_finds_workspace_packages_on_ros_package_path():
    proc = subprocess.run([sys.executable, "-c", "from arm_commander.tools.rospkg_tools import PackageFile as P;"
                           "print(P.resolve_to_path('package://moveit_msgs/package.xml'))"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert pathlib.Path(proc.stdout.strip()) == ROOT / "src" / "moveit_msgs" / "package.xml"


def test_a_box_pose_is_checked_with_the_spec():
    from arm_commander.api.constraints import check_constraint
    good = PositionConstraintSpec((-0.1, -0.1, -0.1), (0.1, 0.1, 0.1), None, None, (0.5, 0, 0.4, 0, 0, 0.7))
    assert check_constraint(good) is good
    for bad, needle in (((0, 0, 0, 0, 0), "box_pose must be xyzrpy"), ((0, 0, 0, 0, 0, 0, 0), "zero norm"),
                        ((0, 0, float("nan"), 0, 0, 0), "finite")):
        with pytest.raises(TargetError, match=needle):
            check_constraint(PositionConstraintSpec((0, 0, 0), (1, 1, 1), None, None, bad))
