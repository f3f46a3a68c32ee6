"""The published arm_commander's calls on our GeneralCommander (issue 11, part cmd-aliases),
with the in-process core on the UR10 built from a robot name as the published construction line.

Covers: every published method signature (names, positional order, keyword names, defaults),
keyword aliases, the published attributes, construction by name, ``rgba``, orientation
tolerances up to 2*pi (free axes, honoured by the planner), ``print=`` flags on stdout,
``file://`` / ``package://`` mesh paths, ``controller_select``, ``invoke_service``,
``remove_object`` of a list / None and ``set_workspace_walls(None)``.
"""
from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from arm_commander.api.constraints import OrientationConstraintSpec
from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.published_names import ControllerState, GeneralCommanderFactory, published_keywords
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.geometry import transforms as tf
from arm_commander.planning.constraints import orientation_deviation
from arm_commander.planning.errors import UnknownNameError
from arm_commander.planning.robot_registry import find_robot_config

S = GeneralCommanderStates
REQ = object()   # a published parameter without a default

#: The published GeneralCommander's public methods: (name, [(parameter, default), ...]) in order
#: (read from its commander_moveit.py). ``**kwargs`` of invoke_service is checked apart.
PUBLISHED = [
    ("wait_for_ready_to_move", [("timeout", 10.0)]),
    ("info", [("print", False)]),
    ("get_end_effector_link", []),
    ("get_world_reference_frame", []),
    ("get_commander_state", [("print", False)]),
    ("get_latest_moveit_feedback", []),
    ("get_error_code", [("print", False)]),
    ("current_joint_positions", [("print", False)]),
    ("current_joint_positons_as_list", [("print", False)]),
    ("pose_in_frame_as_xyzq", [("query_link", None), ("reference_frame", None), ("ros_time", None), ("print", False)]),
    ("pose_in_frame_as_xyzrpy", [("query_link", None), ("reference_frame", None), ("ros_time", None),
                                 ("print", False)]),
    ("pose_in_frame", [("query_link", None), ("reference_frame", None), ("ros_time", None), ("print", False)]),
    ("pose_of_robot_link", [("robot_link_name", None), ("print", False)]),
    ("rpy_of_robot_link", [("robot_link_name", None), ("print", False)]),
    ("xyzrpy_of_robot_link", [("robot_link", None), ("print", False)]),
    ("transform_pose", [("the_pose", REQ), ("to_frame", REQ)]),
    ("spin", [("spin_in_thread", True)]),
    ("reset_state", []),
    ("abort_move", [("wait", True)]),
    ("wait_for_busy_end", []),
    ("set_max_cartesian_speed", [("max_speed", None)]),
    ("set_planning_time", [("planning_time", REQ)]),
    ("set_goal_tolerance", [("tol_list", REQ)]),
    ("set_end_effector_link", [("new_link", None)]),
    ("get_goal_tolerance", []),
    ("add_named_pose", [("name", REQ), ("joint_values", REQ)]),
    ("forget_named_pose", [("name", REQ)]),
    ("invoke_service", [("ns", REQ), ("cls", REQ)]),
    ("controller_select", [("controller_type", ControllerState.TRAJECTORY)]),
    ("move_to_named_pose", [("named_pose", REQ), ("wait", True)]),
    ("move_displacement", [("dx", 0.0), ("dy", 0.0), ("dz", 0.0), ("accept_fraction", 0.9999), ("wait", True)]),
    ("move_to_position", [("x", None), ("y", None), ("z", None), ("accept_fraction", 0.9999), ("cartesian", False),
                          ("reference_frame", None), ("wait", True)]),
    ("move_to_multi_positions", [("xyz_list", REQ), ("reference_frame", None), ("wait", True)]),
    ("rotate_to_orientation", [("roll", None), ("pitch", None), ("yaw", None), ("reference_frame", None),
                               ("wait", True)]),
    ("move_and_rotate", [("x", None), ("y", None), ("z", None), ("roll", None), ("pitch", None), ("yaw", None),
                         ("reference_frame", None), ("wait", True)]),
    ("move_to_pose", [("target_pose", REQ), ("reference_frame", None), ("wait", True)]),
    ("move_to_multi_poses", [("waypoints_list", REQ), ("reference_frame", None), ("wait", True)]),
    ("move_to_joint_pose", [("joint_pose", REQ), ("wait", True)]),
    ("servo_robot", [("twist", REQ), ("frame", ""), ("time", 0)]),
    ("reset_world", []),
    ("add_object_to_scene", [("object_name", REQ), ("model_file", REQ), ("object_scale", REQ), ("xyz", REQ),
                             ("rpy", REQ), ("reference_frame", None), ("rgba", None)]),
    ("add_sphere_to_scene", [("object_name", REQ), ("radius", REQ), ("xyz", REQ), ("reference_frame", None),
                             ("rgba", None)]),
    ("add_box_to_scene", [("object_name", REQ), ("dimensions", REQ), ("xyz", REQ), ("rpy", [0, 0, 0]),
                          ("reference_frame", None), ("rgba", None)]),
    ("list_object_names", []),
    ("remove_object", [("object_name", REQ)]),
    ("attach_object_to_end_effector", [("object_name", REQ)]),
    ("detach_object_from_end_effector", [("object_name", REQ)]),
    ("detach_all_from_end_effector", []),
    ("get_object_pose", [("object_name", REQ), ("print", False)]),
    ("get_object_pose_as_xyzrpy", [("object_name", REQ), ("print", False)]),
    ("set_workspace_walls", [("min_x", REQ), ("min_y", REQ), ("min_z", REQ), ("max_x", REQ), ("max_y", REQ),
                             ("max_z", REQ), ("rgba", [0.6, 0.0, 0.6, 0.05])]),
    ("add_custom_transform", [("name", REQ), ("xyz", REQ), ("rpy", REQ), ("parent_frame", None)]),
    ("update_custom_transform_pose", [("name", REQ), ("xyz", None), ("rpy", None), ("parent_frame", None)]),
    ("remove_custom_transform", [("name", None)]),
    ("add_path_constraints", [("constraint", REQ)]),
    ("clear_path_constraints", []),
    ("disable_path_constraints", []),
    ("enable_path_constraints", []),
]

#: Published defaults we differ from on purpose: (method, parameter) -> why.
DEFAULT_DIFFERENCES = {
    ("servo_robot", "frame"): "None and '' both mean the planning frame",
    ("servo_robot", "time"): "time=0 published ran nothing; ours is a clear error (cmd-semantics)",
    ("remove_custom_transform", "name"): "None removes every custom frame: the cmd-semantics part",
}


def _same_default(ours, published) -> bool:
    if isinstance(published, list):
        return isinstance(ours, (list, tuple)) and list(ours) == published
    return ours == published and type(ours) is type(published)


def test_every_published_signature_is_accepted():
    problems = []
    for method, params in PUBLISHED:
        fn = getattr(GeneralCommander, method, None)
        if fn is None:
            problems.append(f"{method}: missing")
            continue
        aliases = getattr(fn, "published_keywords", {})
        sig = inspect.signature(fn)
        ours = [p for p in sig.parameters.values()
                if p.name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.POSITIONAL_ONLY)]
        for i, (name, default) in enumerate(params):
            mapped = aliases.get(name, name)
            if i >= len(ours) or ours[i].name != mapped:
                got = ours[i].name if i < len(ours) else None
                problems.append(f"{method}: published parameter {i} {name!r} is ours {got!r}")
                continue
            if default is not REQ and (method, name) not in DEFAULT_DIFFERENCES \
                    and not _same_default(ours[i].default, default):
                problems.append(f"{method}({name}): default {ours[i].default!r}, published {default!r}")
            if name != mapped and name not in sig.parameters:
                problems.append(f"{method}: the published keyword {name!r} is not in the signature")
    assert any(p.kind is p.VAR_KEYWORD for p in inspect.signature(GeneralCommander.invoke_service).parameters.values())
    assert not problems, "\n".join(problems)


def test_the_alias_decorator_refuses_both_names():
    @published_keywords(old="new")
    def f(new=None):
        return new

    assert f(old=3) == 3 and f(new=4) == 4 and f(5) == 5
    with pytest.raises(TypeError, match="'old'.*'new'"):
        f(old=1, new=2)
    with pytest.raises(TypeError, match="cannot alias"):
        published_keywords(old="missing")(f.__wrapped__)


def test_orientation_deviation_leaves_free_axes_free():
    tilt, turn = tf.rpy_to_matrix([0.2, 0.0, 0.0]), tf.rpy_to_matrix([0.0, 0.0, 2.5])
    free_z = (False, False, True)
    assert np.allclose(orientation_deviation(turn, free_z), 0.0, atol=1e-12)
    dev = orientation_deviation(turn @ tilt, free_z)
    assert abs(np.linalg.norm(dev) - 0.2) < 1e-9 and abs(dev[2]) < 1e-12
    only_x = (False, True, True)
    assert abs(orientation_deviation(turn @ tilt, only_x)[0] - 0.2) < 1e-9
    assert np.allclose(orientation_deviation(turn, (True, True, True)), 0.0)
    assert np.allclose(orientation_deviation(tilt, (False, False, False)), [0.2, 0, 0])


# ============================================================================ the UR10 by name
@pytest.fixture(scope="module")
def gc():
    commander = GeneralCommander("manipulator", core_kind="inprocess", core_options=dict(
        cell=None, real_time_factor=5.0, planning_backend="local"))
    assert commander.wait_for_ready_to_move(30.0)
    yield commander
    commander.core.shutdown()


@pytest.fixture
def commander(gc):
    gc.reset_state()
    yield gc
    gc.abort_move(wait=True)
    gc.reset_state()
    gc.clear_path_constraints()
    gc.reset_world()
    for name in gc.list_custom_transforms():
        gc.remove_custom_transform(name)


def test_construction_by_name(gc):
    assert gc.name == "manipulator" and gc.GROUP_NAME == "manipulator"
    assert find_robot_config("ur10") == find_robot_config("manipulator") == gc.core.robot_config.source
    with pytest.raises(UnknownNameError, match=r"'kuka_arm'.*known: .*manipulator.*ur10_camera"):
        GeneralCommander("kuka_arm", core_kind="inprocess")
    with pytest.raises(ValueError, match="'moveit'.*inprocess, ros"):
        GeneralCommander("ur10", core_kind="moveit")
    with pytest.raises(ValueError, match="fixed_frame 'base_link'.*reference_frame='base_link'"):
        GeneralCommander(gc.core, "base_link")
    assert GeneralCommander(gc.core, "world").get_world_reference_frame() == "world"
    with pytest.raises(TypeError, match="CommanderCore or a robot name"):
        GeneralCommander(42)
    GeneralCommanderFactory.object_store["manipulator"] = gc
    assert GeneralCommanderFactory.get_object("manipulator") is gc


def test_published_attributes_and_end_effector_keywords(commander):
    assert commander.WORLD_REFERENCE_LINK == "world" and commander.END_EFFECTOR_LINK == "ee_tip"
    with pytest.raises(AttributeError):
        commander.END_EFFECTOR_LINK = "wrist_3_link"
    try:
        commander.set_end_effector_link(new_link="wrist_3_link")
        assert commander.END_EFFECTOR_LINK == "wrist_3_link"
        commander.set_end_effector_link()   # None: unchanged, as published
        assert commander.END_EFFECTOR_LINK == "wrist_3_link"
        with pytest.raises(TypeError, match="'new_link'.*'link'"):
            commander.set_end_effector_link(new_link="ee_tip", link="ee_tip")
    finally:
        commander.set_end_effector_link("ee_tip")


def test_query_link_and_name_keywords(commander):
    a = commander.pose_in_frame_as_xyzrpy(query_link="wrist_3_link")
    assert np.allclose(a, commander.pose_in_frame_as_xyzrpy("wrist_3_link"))
    assert np.allclose(commander.pose_in_frame_as_xyzq(query_link="wrist_3_link", reference_frame="world"),
                       commander.pose_in_frame_as_xyzq(link_name="wrist_3_link"))
    assert commander.pose_in_frame(query_link="wrist_3_link").header.frame_id == "world"
    with pytest.raises(TypeError, match="'query_link'.*'link_name'"):
        commander.pose_in_frame(query_link="wrist_3_link", link_name="ee_tip")
    commander.add_custom_transform(name="published_frame", xyz=[0.5, 0.0, 0.5], rpy=[0, 0, 0])
    commander.update_custom_transform_pose(name="published_frame", xyz=[0.6, 0.0, 0.5])
    assert np.allclose(commander.pose_in_frame_as_xyzrpy(query_link="published_frame")[:3], [0.6, 0.0, 0.5])
    commander.remove_custom_transform(name="published_frame")
    assert "published_frame" not in commander.list_custom_transforms()


def test_rgba_is_stored_and_validated(commander):
    core = commander.core
    commander.add_box_to_scene("red_box", [0.1, 0.1, 0.1], [0.8, 0.4, 0.3], rgba=[1.0, 0.0, 0.0, 1.0])
    commander.add_sphere_to_scene("ball", 0.05, [0.8, -0.4, 0.3], rgba=(0.0, 1.0, 0.0, 0.5))
    commander.add_cylinder_to_scene("can", 0.05, 0.2, [0.6, -0.6, 0.3], rgba=[0, 0, 1, 1])
    commander.add_box_to_scene("plain", [0.1, 0.1, 0.1], [0.6, 0.6, 0.3])
    assert core.get_object("red_box").rgba == (1.0, 0.0, 0.0, 1.0)
    assert core.get_object("ball").rgba == (0.0, 1.0, 0.0, 0.5)
    assert core.get_object("can").rgba == (0.0, 0.0, 1.0, 1.0)
    assert core.get_object("plain").rgba is None
    for bad, needle in (([1, 0, 0], "4"), ([1.5, 0, 0, 1], r"\[0, 1\]"), ([math.nan, 0, 0, 1], "finite"),
                        ("red", "rgba")):
        with pytest.raises(ValueError, match=needle):
            commander.add_box_to_scene("bad_box", [0.1] * 3, [0.8, 0.0, 0.3], rgba=bad)
        assert "bad_box" not in commander.list_object_names()
    commander.set_workspace_walls(-1.5, -1.5, -0.1, 1.5, 1.5, 1.8, rgba=[0.1, 0.2, 0.3, 0.4])
    assert core.colours.walls() == (0.1, 0.2, 0.3, 0.4) and core.workspace_walls() is not None
    with pytest.raises(ValueError, match="rgba"):
        commander.set_workspace_walls(-1.5, -1.5, -0.1, 1.5, 1.5, 1.8, rgba=[0, 0, 0, 2])
    commander.set_workspace_walls(None)   # published: removes the walls
    assert core.workspace_walls() is None


def test_remove_object_of_a_list_and_of_none(commander):
    for i in range(3):
        commander.add_box_to_scene(f"b{i}", [0.05] * 3, [0.7, -0.3 + 0.3 * i, 0.2])
    with pytest.raises(ValueError, match="nothing removed"):
        commander.remove_object(["b0", "nope"])
    assert set(commander.list_object_names()) >= {"b0", "b1", "b2"}
    commander.remove_object(["b0", "b1"])
    assert "b0" not in commander.list_object_names() and "b2" in commander.list_object_names()
    commander.remove_object(None)
    assert commander.list_object_names() == []


def _stl(path):
    """A small tetrahedron as an ASCII STL file."""
    v = [(0, 0, 0), (0.05, 0, 0), (0, 0.05, 0), (0, 0, 0.05)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    lines = ["solid tet"]
    for a, b, c in faces:
        lines += ["facet normal 0 0 0", "outer loop"] + [f"vertex {x} {y} {z}" for x, y, z in (v[a], v[b], v[c])]
        lines += ["endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid tet"]) + "\n")
    return path


def test_mesh_paths_file_and_package_urls(commander, tmp_path, monkeypatch):
    pkg = tmp_path / "src" / "alias_mesh_pkg"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package format='2'><name>alias_mesh_pkg</name></package>")
    mesh = _stl(pkg / "meshes" / "tet.stl")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "src"))
    commander.add_object_to_scene("by_file_url", f"file://{mesh}", [1, 1, 1], [0.8, 0.3, 0.2], [0, 0, 0],
                                  rgba=[0.5, 0.5, 0.5, 1.0])
    commander.add_object_to_scene("by_package", "package://alias_mesh_pkg/meshes/tet.stl", [1, 1, 1],
                                  [0.8, -0.3, 0.2], [0, 0, 0])
    assert commander.core.get_object("by_package").mesh_path == str(mesh)
    assert commander.core.get_object("by_file_url").mesh_path == str(mesh)
    for url, needle in (("package://no_such_pkg_xyz/m.stl", "unknown ROS package 'no_such_pkg_xyz'"),
                        ("package://alias_mesh_pkg/../../../etc/passwd", "leaves the package"),
                        ("package://alias_mesh_pkg/meshes/none.stl", "does not exist"),
                        ("http://example.com/m.stl", "unsupported URL scheme"),
                        ("file://relative/m.stl", "absolute path")):
        with pytest.raises(ValueError, match=needle):
            commander.add_object_to_scene("bad_mesh", url, [1, 1, 1], [0.8, 0, 0.2], [0, 0, 0])
    assert "bad_mesh" not in commander.list_object_names()


def test_orientation_tolerance_up_to_two_pi(commander):
    for tol, needle in (((0.1, 0.1, math.nan), "finite"), ((0.1, -0.1, 0.1), r"\(0, 2\*pi\]"),
                        ((0.1, 0.1, 90.0), "degrees")):
        with pytest.raises(ValueError, match=needle):
            commander.add_path_constraints(OrientationConstraintSpec(None, tol))
    assert commander.get_path_constraints() == []
    start = commander.pose_in_frame_as_xyzrpy()
    target_yaw = start[5] + 1.0
    # Free about z (the published 6.28): a yaw change is allowed, roll and pitch stay within 0.05 rad.
    commander.add_path_constraints(OrientationConstraintSpec(tuple(tf.rpy_to_quaternion(start[3:])),
                                                             (0.05, 0.05, 6.28)))
    outcome = commander.rotate_to_orientation(yaw=target_yaw)
    assert outcome.state is S.SUCCEEDED, outcome
    end = commander.pose_in_frame_as_xyzrpy()
    R = tf.rpy_to_matrix(start[3:]).T @ tf.rpy_to_matrix(end[3:])
    assert np.all(np.abs(orientation_deviation(R, (False, False, True))) <= 0.05 + 1e-3)
    assert abs(math.remainder(end[5] - target_yaw, 2 * math.pi)) < 0.02
    # Constrained about z as well: the same kind of turn violates the constraint at its goal.
    commander.reset_state()
    commander.clear_path_constraints()
    commander.add_path_constraints(OrientationConstraintSpec(tuple(tf.rpy_to_quaternion(end[3:])),
                                                             (0.05, 0.05, 0.05)))
    outcome = commander.rotate_to_orientation(yaw=end[5] - 1.0)
    assert outcome.state is not S.SUCCEEDED and "constraint" in outcome.message, outcome


def test_print_flags_write_to_stdout(commander, capsys):
    commander.add_box_to_scene("shown", [0.05] * 3, [0.8, 0.0, 0.2])
    calls = {
        "info": lambda: commander.info(print=True),
        "get_commander_state": lambda: commander.get_commander_state(print=True),
        "get_error_code": lambda: commander.get_error_code(print=True),
        "current_joint_positions": lambda: commander.current_joint_positions(print=True),
        "current_joint_positions_as_list": lambda: commander.current_joint_positions_as_list(print=True),
        "current_joint_positons_as_list": lambda: commander.current_joint_positons_as_list(print=True),
        "pose_in_frame": lambda: commander.pose_in_frame(print=True),
        "pose_in_frame_as_xyzq": lambda: commander.pose_in_frame_as_xyzq(print=True),
        "pose_in_frame_as_xyzrpy": lambda: commander.pose_in_frame_as_xyzrpy(print=True),
        "pose_of_robot_link": lambda: commander.pose_of_robot_link(print=True),
        "rpy_of_robot_link": lambda: commander.rpy_of_robot_link(print=True),
        "xyzrpy_of_robot_link": lambda: commander.xyzrpy_of_robot_link(print=True),
        "get_object_pose": lambda: commander.get_object_pose("shown", print=True),
        "get_object_pose_as_xyzrpy": lambda: commander.get_object_pose_as_xyzrpy("shown", print=True),
    }
    with_print = {name for name in dir(GeneralCommander) if not name.startswith("_")
                  and callable(getattr(GeneralCommander, name))
                  and "print" in inspect.signature(getattr(GeneralCommander, name)).parameters}
    assert with_print == set(calls), with_print ^ set(calls)
    capsys.readouterr()
    for name, call in calls.items():
        call()
        out = capsys.readouterr().out
        assert out.strip(), f"{name}(print=True) printed nothing"
    commander.info()
    assert capsys.readouterr().out == ""
    assert "end-effector: ee_tip" in commander.info()


def test_controller_select_and_invoke_service(commander):
    with pytest.raises(ValueError, match="ControllerState"):
        commander.controller_select(1)
    assert commander.controller_select(ControllerState.SERVO)
    running = {c.name for c in commander.core.driver.list_controllers() if c.state == "running"}
    assert commander.core.driver.controllers.velocity in running
    assert commander.controller_select(controller_type=ControllerState.TRAJECTORY)
    outcome = commander.move_displacement(dz=0.02)
    assert outcome.state is S.SUCCEEDED, outcome
    with pytest.raises(RuntimeError, match="ROS core"):
        commander.invoke_service("/controller_manager/switch_controller", object, strictness=1)


def test_panda_arm_by_its_moveit_group_name(tmp_path, monkeypatch):
    """``GeneralCommander('panda_arm')``: a config written by the setup assistant with
    --group-names, found through ARM_COMMANDER_ROBOT_CONFIGS."""
    import pybullet_data

    from arm_commander.planning.robot_registry import ROBOT_CONFIGS_ENV
    from arm_commander.planning.setup_assistant import main

    urdf = f"{pybullet_data.getDataPath()}/franka_panda/panda.urdf"
    out = tmp_path / "robots" / "panda.yaml"
    assert main(["--urdf", urdf, "--samples", "300", "--accel-limits", "10", "--group-names", "panda_arm",
                 "--output", str(out)]) == 0
    monkeypatch.setenv(ROBOT_CONFIGS_ENV, str(out.parent))
    assert find_robot_config("panda_arm") == str(out)
    panda = GeneralCommander("panda_arm", core_kind="inprocess", core_options=dict(
        cell=None, real_time_factor=5.0, planning_backend="local"))
    try:
        assert panda.name == "panda_arm" and panda.END_EFFECTOR_LINK == panda.core.robot_config.end_effector_link
        assert panda.core.joint_names()[0] == "panda_joint1"
        panda.add_box_to_scene("panda_box", [0.1] * 3, [0.5, 0.4, 0.3], rgba=[0, 1, 0, 1])
        assert panda.core.get_object("panda_box").rgba == (0.0, 1.0, 0.0, 1.0)
        assert np.allclose(panda.pose_in_frame_as_xyzq(query_link="panda_link7"),
                           panda.pose_in_frame_as_xyzq("panda_link7"))
    finally:
        panda.core.shutdown()
