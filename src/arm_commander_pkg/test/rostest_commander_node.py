#!/usr/bin/env python3
"""Tests of the commander node's own ROS interface (run by commander_ros_node.test, which
launches the sim driver, robot_state_publisher and the commander node with sim time, 4x real
time): the scene, frame, named-pose and kinematics services, the /tf frames of scene objects,
the scene markers, the move action's goal handling (malformed goals, busy, cancel while planning
and while executing, goals of other clients) and that the node answers services while it plans.

Clients are plain rospy/actionlib clients (no GeneralCommander) except where a GeneralCommander
over the ROS core is the subject. Every wait is bounded in wall time; no assertion is about
how long something took.
"""
import os
import sys
import threading
import time

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import actionlib  # noqa: E402
import rospy  # noqa: E402
import tf2_ros  # noqa: E402
import yaml  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from arm_commander_pkg.msg import (  # noqa: E402
    CustomFrame,
    FrameRegistry,
    MoveAction,
    MoveActionGoal,
    MoveActionResult,
    MoveFeedback,
    MoveGoal,
    NamedPose,
    SceneObject,
)
from arm_commander_pkg.srv import (  # noqa: E402
    AddCustomFrame,
    AddNamedPose,
    AddSceneObject,
    AttachSceneObject,
    CheckStateValidity,
    ComputeFK,
    ComputeIK,
    DetachSceneObject,
    GetRobotInfo,
    GetSceneObject,
    ListCustomFrames,
    ListNamedPoses,
    ListSceneObjects,
    LoadNamedPoses,
    RemoveCustomFrame,
    RemoveNamedPose,
    RemoveSceneObject,
    SaveNamedPoses,
    SetCellFramePose,
    SetWorkspaceWalls,
)
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode as C  # noqa: E402
from arm_commander.api.states import GeneralCommanderStates as S  # noqa: E402
from arm_commander.geometry import transforms as tf  # noqa: E402
from arm_commander.ros.move_convert import goal_from_request  # noqa: E402

WALL = 60.0                      # s: bound of every wait (a loaded machine; never asserted on)
START = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
FAR = [-1.0, -1.3, 1.3, -1.5708, -1.5708, 0.0]
P = "node_test_"
NS = "/commander"
CONFIG_TEXT = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "config", "robots",
                                "ur10_camera.yaml")).read()


def srv(name, srv_type):
    rospy.wait_for_service(f"{NS}/{name}", timeout=WALL)
    return rospy.ServiceProxy(f"{NS}/{name}", srv_type)


def wait_for(predicate, what, timeout=WALL):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"timed out after {timeout} s (wall) waiting for {what}")


def pose_msg(xyz, rpy=(0.0, 0.0, 0.0)):
    q = tf.rpy_to_quaternion(rpy)
    return Pose(position=Point(*xyz), orientation=Quaternion(*q))


def stamped(xyz, rpy=(0.0, 0.0, 0.0), frame=""):
    msg = PoseStamped(pose=pose_msg(xyz, rpy))
    msg.header.frame_id = frame
    return msg


def matrix(pose):
    p, o = pose.position, pose.orientation
    return tf.pose_to_matrix([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])


class Joints:
    """The latest /joint_states message."""

    def __init__(self):
        self.lock = threading.Lock()
        self.msg = None
        self.sub = rospy.Subscriber("/joint_states", JointState, self._on, queue_size=50)

    def _on(self, msg):
        with self.lock:
            self.msg = msg

    def latest(self):
        wait_for(lambda: self.msg is not None, "a joint state")
        with self.lock:
            return self.msg

    def positions(self):
        return np.array(self.latest().position)

    def speed(self):
        return float(np.max(np.abs(self.latest().velocity)))

    def at_or_after(self, stamp):
        """The first joint state this test received stamped at or after robot time ``stamp``
        (under load this process may still hold older messages when a result arrives)."""
        def newer():
            with self.lock:
                return self.msg if self.msg is not None and self.msg.header.stamp.to_sec() >= stamp - 1e-9 else None
        return wait_for(newer, f"a joint state stamped at or after t = {stamp:.3f} s")


class Goal:
    """One move goal sent through an actionlib ActionClient: its feedback, status and result."""

    def __init__(self, client, goal):
        self.feedback = []
        self.done = threading.Event()
        self.handle = client.send_goal(goal, transition_cb=self._on_transition, feedback_cb=self._on_feedback)

    def _on_transition(self, gh):
        if gh.get_comm_state() == actionlib.CommState.DONE:
            self.done.set()

    def _on_feedback(self, _gh, fb):
        self.feedback.append(fb)

    def phases(self):
        return [f.phase for f in list(self.feedback)]

    def wait(self, timeout=WALL):
        assert self.done.wait(timeout), f"no result within {timeout} s; feedback {self.phases()[-3:]}"
        return self.handle.get_goal_status(), self.handle.get_result()


@pytest.fixture(scope="module")
def joints():
    return Joints()


@pytest.fixture(scope="module")
def mover():
    client = actionlib.ActionClient(f"{NS}/move", MoveAction)
    assert client.wait_for_server(rospy.Duration(WALL))
    return client


@pytest.fixture(scope="module")
def tf_buffer():
    buf = tf2_ros.Buffer()
    listener = tf2_ros.TransformListener(buf)
    yield buf
    del listener


def move(mover, request, timeout=WALL):
    return Goal(mover, goal_from_request(request)).wait(timeout)


@pytest.fixture
def at_start(mover, joints):
    status, result = move(mover, MoveRequest.joint(START))
    assert status == GoalStatus.SUCCEEDED, result
    yield
    srv("scene/clear", Trigger)()
    for f in srv("frames/list", ListCustomFrames)().frames:
        if f.name.startswith(P):
            srv("frames/remove", RemoveCustomFrame)(name=f.name)


def box(name, size, xyz, rpy=(0.0, 0.0, 0.0), frame=""):
    return SceneObject(name=name, type=SceneObject.BOX, dimensions=list(size), pose=stamped(xyz, rpy, frame))


# ================================================================================== scene services
def test_scene_services_add_list_get_attach_remove(at_start, tmp_path):
    add = srv("scene/add_object", AddSceneObject)
    listing = srv("scene/list_objects", ListSceneObjects)
    baseline = {o.name for o in listing().objects if o.baseline}
    assert {"tank_floor", "tank_wall_x_pos", "floor"} <= baseline
    mesh_file = tmp_path / "tetra.obj"
    mesh_file.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    objects = [
        box(P + "box", [0.1, 0.2, 0.3], [0.0, 0.1, 0.4], [0.0, 0.0, 0.3], frame="tank"),
        SceneObject(name=P + "ball", type=SceneObject.SPHERE, dimensions=[0.05], pose=stamped([0.3, -0.5, 1.0])),
        SceneObject(name=P + "can", type=SceneObject.CYLINDER, dimensions=[0.04, 0.2], pose=stamped([0.3, 0.5, 1.0])),
        SceneObject(name=P + "mesh", type=SceneObject.MESH, mesh_path=str(mesh_file), mesh_scale=[1.0, 1.0, 1.0],
                    pose=stamped([-0.4, 0.4, 1.0])),
    ]
    for obj in objects:
        r = add(object=obj)
        assert r.success, r.message
    listed = {o.name: o for o in listing().objects if not o.baseline}
    assert set(listed) == {o.name for o in objects}
    assert list(listed[P + "box"].dimensions) == [0.1, 0.2, 0.3] and listed[P + "box"].type == SceneObject.BOX
    assert listed[P + "mesh"].mesh_path == str(mesh_file)
    # Given in the tank frame, listed in the planning frame: tank at (0.75, 0, 0.5).
    assert listed[P + "box"].pose.header.frame_id == "world"
    assert np.allclose(matrix(listed[P + "box"].pose.pose)[:3, 3], [0.75, 0.1, 0.9], atol=1e-9)
    got = srv("scene/get_object", GetSceneObject)(name=P + "box", frame="tank")
    assert got.success and got.object.pose.header.frame_id == "tank"
    assert np.allclose(matrix(got.object.pose.pose), tf.xyzrpy_to_matrix([0.0, 0.1, 0.4, 0.0, 0.0, 0.3]), atol=1e-9)

    # A name already used: an error naming it; the scene is unchanged.
    r = add(object=box(P + "box", [0.5, 0.5, 0.5], [0.0, 0.0, 2.0]))
    assert not r.success and r.error_code == C.INVALID_INPUT and P + "box" in r.message
    r = add(object=box(P + "nan", [0.1, 0.1, 0.1], [0.0, float("nan"), 1.0]))
    assert not r.success and "nan" in r.message.lower()
    r = add(object=box(P + "short", [0.1, 0.1], [0.0, 0.0, 1.0]))
    assert not r.success and r.error_code == C.INVALID_INPUT and "box size" in r.message
    r = add(object=box(P + "far", [0.1, 0.1, 0.1], [0.0, 0.0, 0.0], frame="no_such_frame"))
    assert not r.success and r.error_code == C.UNKNOWN_NAME and "no_such_frame" in r.message
    r = add(object=SceneObject(name=P + "odd", type=9, dimensions=[1.0], pose=stamped([0, 0, 1])))
    assert not r.success and "type 9" in r.message
    after = {o.name: o for o in listing().objects if not o.baseline}
    assert set(after) == set(listed) and after[P + "box"].pose == listed[P + "box"].pose

    # Attach to the end-effector, detach, remove, reset.
    r = srv("scene/attach_object", AttachSceneObject)(name=P + "ball", link="", touch_links=[])
    assert r.success, r.message
    attached = {o.name: o for o in listing().objects}[P + "ball"]
    assert attached.attached_link == "ee_tip" and "ee_tip" in attached.touch_links
    r = srv("scene/attach_object", AttachSceneObject)(name="tank_floor", link="", touch_links=[])
    assert not r.success and "tank_floor" in r.message
    assert srv("scene/detach_object", DetachSceneObject)(name=P + "ball").success
    assert {o.name: o for o in listing().objects}[P + "ball"].attached_link == ""
    r = srv("scene/remove_object", RemoveSceneObject)(name="no_such_object")
    assert not r.success and r.error_code == C.UNKNOWN_NAME and "no_such_object" in r.message
    assert srv("scene/remove_object", RemoveSceneObject)(name=P + "can").success
    assert P + "can" not in {o.name for o in listing().objects}
    assert srv("scene/clear", Trigger)().success
    remaining = listing().objects
    assert all(o.baseline for o in remaining) and {o.name for o in remaining} == baseline


def test_scene_objects_and_custom_frames_on_tf_and_registry(at_start, tf_buffer):
    registry = []
    sub = rospy.Subscriber(f"{NS}/frames/registry", FrameRegistry, registry.append, queue_size=20)
    try:
        assert srv("scene/add_object", AddSceneObject)(
            object=box(P + "tf_box", [0.1, 0.1, 0.1], [0.1, -0.2, 0.3], [0.0, 0.0, 0.4], frame="tank")).success
        r = srv("frames/add", AddCustomFrame)(frame=CustomFrame(name=P + "probe",
                                                                pose=stamped([0.0, 0.0, 0.2], frame=P + "tf_box")))
        assert r.success, r.message

        def lookup(parent, child):
            try:
                return tf_buffer.lookup_transform(parent, child, rospy.Time(0))
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                return None

        t = wait_for(lambda: lookup("tank", P + "probe"), "the custom frame on /tf")
        T = tf.pose_to_matrix([t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
                              [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                               t.transform.rotation.w])
        expected = tf.xyzrpy_to_matrix([0.1, -0.2, 0.3, 0.0, 0.0, 0.4]) @ tf.xyzrpy_to_matrix([0, 0, 0.2, 0, 0, 0])
        assert np.allclose(T, expected, atol=1e-6)
        tank = wait_for(lambda: lookup("world", "tank"), "the tank frame on /tf")
        assert np.allclose([tank.transform.translation.x, tank.transform.translation.y,
                            tank.transform.translation.z], [0.75, 0.0, 0.5], atol=1e-9)
        latest = wait_for(lambda: registry and P + "probe" in registry[-1].custom_frames and registry[-1],
                          "the registry listing the custom frame")
        assert P + "tf_box" in latest.objects and "tank" in latest.custom_frames
        assert latest.custom_parents[latest.custom_frames.index(P + "probe")] == P + "tf_box"
        version = latest.version
        assert srv("frames/remove", RemoveCustomFrame)(name=P + "probe").success
        wait_for(lambda: registry[-1].version > version and P + "probe" not in registry[-1].custom_frames,
                 "the registry without the removed frame")
        r = srv("frames/remove", RemoveCustomFrame)(name="tank")
        assert not r.success and "tank" in r.message
    finally:
        sub.unregister()


def test_moving_the_cell_tank_frame_moves_its_objects_and_tf(at_start, tf_buffer):
    move = srv("frames/set_cell_frame", SetCellFramePose)
    get = srv("scene/get_object", GetSceneObject)
    floor_before = matrix(get(name="tank_floor", frame="").object.pose.pose)
    calibrated = [0.78, -0.01, 0.5]

    def tank_on_tf():
        try:
            t = tf_buffer.lookup_transform("world", "tank", rospy.Time(0)).transform.translation
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
            return None
        return np.allclose([t.x, t.y, t.z], calibrated, atol=1e-6) or None

    try:
        r = move(name="tank", pose=stamped(calibrated, (0.0, 0.0, 0.035)))
        assert r.success, r.message
        wait_for(tank_on_tf, "the moved tank frame on /tf")
        floor = matrix(get(name="tank_floor", frame="tank").object.pose.pose)
        nominal = tf.xyzrpy_to_matrix([0.75, 0.0, 0.5, 0, 0, 0])
        assert np.allclose(floor, np.linalg.inv(nominal) @ floor_before, atol=1e-6)   # rigidly with the tank
        floor_world = matrix(get(name="tank_floor", frame="").object.pose.pose)
        assert not np.allclose(floor_world, floor_before, atol=1e-4)
        assert np.allclose(floor_world[:3, 3] - floor_before[:3, 3], [0.03, -0.01, 0.0], atol=1e-6)
        r = move(name="tonk", pose=stamped(calibrated))
        assert not r.success and "tonk" in r.message
    finally:
        assert move(name="tank", pose=stamped([0.75, 0.0, 0.5])).success
    assert np.allclose(matrix(get(name="tank_floor", frame="").object.pose.pose), floor_before, atol=1e-9)


def test_scene_markers(at_start):
    arrays = []
    sub = rospy.Subscriber(f"{NS}/scene_markers", MarkerArray, arrays.append, queue_size=10)
    try:
        marked = box(P + "marked", [0.1, 0.2, 0.3], [0.3, -0.5, 1.0])
        marked.rgba = [1.0, 0.0, 0.0, 0.5]   # the published rgba=: drawn in it, reported back
        assert srv("scene/add_object", AddSceneObject)(object=marked).success
        plain = box(P + "plain", [0.1, 0.1, 0.1], [0.3, 0.5, 1.0])
        plain.rgba = [1.0, 0.0, 0.0, 2.0]   # out of [0, 1]: refused, nothing added
        bad = srv("scene/add_object", AddSceneObject)(object=plain)
        assert not bad.success and "rgba" in bad.message
        assert list(srv("scene/get_object", GetSceneObject)(name=P + "marked", frame="").object.rgba) == marked.rgba

        def marker_of(name):
            if not arrays:
                return None
            return next((m for m in arrays[-1].markers if m.ns == f"scene/{name}"), None)

        m = wait_for(lambda: marker_of(P + "marked"), "a marker of the new object")
        assert m.type == Marker.CUBE and (m.scale.x, m.scale.y, m.scale.z) == (0.1, 0.2, 0.3)
        assert m.header.frame_id == "world" and np.allclose([m.pose.position.x, m.pose.position.y], [0.3, -0.5])
        assert arrays[-1].markers[0].action == Marker.DELETEALL
        assert marker_of("tank_wall_x_pos") is not None
        assert (m.color.r, m.color.g, m.color.b, m.color.a) == (1.0, 0.0, 0.0, 0.5)
        walls = srv("scene/set_workspace_walls", SetWorkspaceWalls)
        assert walls(minimum=[-2.0, -2.0, -0.5], maximum=[2.0, 2.0, 2.5], rgba=[0.0, 0.0, 1.0, 0.1]).success
        w = wait_for(lambda: marker_of("workspace_walls"), "a marker of the workspace walls")
        assert w.type == Marker.CUBE and np.allclose([w.scale.x, w.scale.z, w.color.b, w.color.a], [4.0, 3.0, 1.0, 0.1])
        assert srv("scene/clear_workspace_walls", Trigger)().success
        wait_for(lambda: arrays and marker_of("workspace_walls") is None, "markers without the walls")
        srv("scene/remove_object", RemoveSceneObject)(name=P + "marked")
        wait_for(lambda: arrays and marker_of(P + "marked") is None and marker_of("tank_floor") is not None,
                 "markers without the removed object")
    finally:
        sub.unregister()


# ============================================================================== named poses, FK/IK
@pytest.fixture
def pose_dir():
    """A fresh directory inside the node's first allowed named-pose directory (~named_poses_dirs:
    the services refuse every other place), removed afterwards."""
    import shutil
    import tempfile

    from arm_commander.validation.safe_files import split_dirs

    dirs = split_dirs(rospy.get_param(f"{NS}/named_poses_dirs"))
    os.makedirs(dirs[0], exist_ok=True)
    path = os.path.realpath(tempfile.mkdtemp(prefix="rostest_", dir=dirs[0]))
    yield __import__("pathlib").Path(path)
    shutil.rmtree(path, ignore_errors=True)


def test_named_poses_save_and_load_yaml(at_start, pose_dir):
    tmp_path = pose_dir                    # the services write only inside the allowed directories
    add = srv("named_poses/add", AddNamedPose)
    names = lambda: [p.name for p in srv("named_poses/list", ListNamedPoses)().poses]  # noqa: E731
    r = add(pose=NamedPose(name=P + "far", joint_names=[], positions=FAR), overwrite=False)
    assert r.success, r.message
    r = add(pose=NamedPose(name=P + "here", joint_names=[], positions=[]), overwrite=False)
    assert r.success, r.message                                   # empty positions = the current ones
    r = add(pose=NamedPose(name=P + "far", joint_names=[], positions=START), overwrite=False)
    assert not r.success and P + "far" in r.message                # no silent overwrite
    r = add(pose=NamedPose(name=P + "bad", joint_names=[], positions=[0.0, 0.0, 9.0, 0.0, 0.0, 0.0]), overwrite=True)
    assert not r.success and "elbow_joint" in r.message
    r = add(pose=NamedPose(name=P + "short", joint_names=[], positions=[0.0] * 5), overwrite=True)
    assert not r.success and "6" in r.message
    path = tmp_path / "poses.yaml"
    r = srv("named_poses/save", SaveNamedPoses)(path=str(path))
    assert r.success and r.path == str(path), r.message
    doc = yaml.safe_load(path.read_text())
    assert np.allclose([doc["named_poses"][P + "far"][j] for j in doc["joint_names"]], FAR)
    assert np.allclose(list(doc["named_poses"][P + "here"].values()), START, atol=2e-3)
    for name in (P + "far", P + "here"):
        assert srv("named_poses/remove", RemoveNamedPose)(name=name).success
    assert P + "far" not in names()
    r = srv("named_poses/load", LoadNamedPoses)(path=str(path), replace=False)
    assert r.success and {P + "far", P + "here"} <= set(r.names), r.message
    assert {P + "far", "home"} <= set(names())
    bad = tmp_path / "bad.yaml"
    bad.write_text("named_poses:\n  " + P + "x: {shoulder_pan_joint: 1.0}\n")
    before = names()
    r = srv("named_poses/load", LoadNamedPoses)(path=str(bad), replace=True)
    assert not r.success and P + "x" in r.message and names() == before
    for name in (P + "far", P + "here"):
        srv("named_poses/remove", RemoveNamedPose)(name=name)


def answered(proxy, what, **request):
    """The answer of a service call, made in a thread: a call that blocks (e.g. on a FIFO) fails
    the test after WALL seconds instead of hanging it."""
    from concurrent.futures import ThreadPoolExecutor
    from concurrent.futures import TimeoutError as FutureTimeout

    pool = ThreadPoolExecutor(max_workers=1)
    try:
        return pool.submit(proxy, **request).result(timeout=WALL)
    except FutureTimeout:
        raise AssertionError(f"no answer to {what} within {WALL} s (wall)") from None
    finally:
        pool.shutdown(wait=False)


def _files(directory):
    """path -> bytes (or the file type) of everything under ``directory``."""
    out = {}
    for root, dirs, files in os.walk(directory):
        for name in files + dirs:
            path = os.path.join(root, name)
            out[path] = open(path, "rb").read() if os.path.isfile(path) and not os.path.islink(path) else \
                os.readlink(path) if os.path.islink(path) else "dir" if os.path.isdir(path) else "special"
    return out


def test_named_pose_files_stay_in_the_allowed_dirs(at_start, pose_dir, tmp_path):
    """Save and load with hostile paths: outside the allowed directory, '..', symlinks out, a
    FIFO, /dev/null, a directory, a foreign file inside; each is refused with the reason, nothing
    outside the allowed directory changes, no temp file is left, the poses stay."""
    save, load = srv("named_poses/save", SaveNamedPoses), srv("named_poses/load", LoadNamedPoses)
    names = lambda: sorted(p.name for p in srv("named_poses/list", ListNamedPoses)().poses)  # noqa: E731
    outside = tmp_path / "outside"                     # pytest's tmp: not an allowed directory
    outside.mkdir()
    (outside / "robot.yaml").write_text(CONFIG_TEXT)
    (outside / "poses.yaml").write_text("named_poses:\n  " + P + "evil: [0, 0, 0, 0, 0, 0]\n")
    os.symlink(outside / "robot.yaml", pose_dir / "link.yaml")
    os.symlink(outside, pose_dir / "dirlink")
    os.mkfifo(pose_dir / "fifo.yaml")
    (pose_dir / "sub").mkdir()
    (pose_dir / "foreign.yaml").write_text(CONFIG_TEXT)
    (pose_dir / "empty.yaml").write_text("")
    rel = os.path.relpath(outside / "robot.yaml", pose_dir)
    before_out, before_in, poses_before = _files(outside), _files(pose_dir), names()
    bad_saves = [(str(outside / "robot.yaml"), "outside"), (str(outside / "new.yaml"), "outside"),
                 (str(pose_dir / ".." / ".." / "x.yaml"), "outside"), ("/dev/null", "outside"),
                 (str(pose_dir / "link.yaml"), "outside"), (str(pose_dir / "dirlink" / "n.yaml"), "outside"),
                 (str(pose_dir / rel), "outside"), (str(pose_dir / "fifo.yaml"), "FIFO"),
                 (str(pose_dir / "sub"), "directory"), (str(pose_dir / "foreign.yaml"), "may replace"),
                 (str(pose_dir / "empty.yaml"), "may replace"), ("/", "outside"), ("/tmp", "outside")]
    for path, needle in bad_saves:
        r = answered(save, f"save {path}", path=path)
        assert not r.success and needle in r.message and r.error_code != C.SUCCESS, (path, r.message)
    bad_loads = bad_saves[:8] + [(str(pose_dir / "sub"), "directory"), (str(pose_dir / "empty.yaml"), "no named pose"),
                                 (str(outside / "poses.yaml"), "outside")]
    for path, needle in bad_loads:
        r = answered(load, f"load {path}", path=path, replace=True)
        assert not r.success and needle in r.message, (path, r.message)
    assert _files(outside) == before_out and _files(pose_dir) == before_in and names() == poses_before
    # A relative path lands in the first allowed directory; saving again replaces our own file.
    rel_name = os.path.join(pose_dir.name, "mine.yaml")
    r = save(path=rel_name)
    assert r.success and r.path == str(pose_dir / "mine.yaml"), r.message
    assert save(path=str(pose_dir / "mine.yaml")).success
    r = load(path=rel_name, replace=True)
    assert r.success and sorted(r.names) == poses_before, r.message
    assert not [n for n in os.listdir(pose_dir) if n.endswith(".tmp")] and _files(outside) == before_out


def test_cell_frame_and_objects_outside_the_workspace_bound_are_refused(at_start):
    move = srv("frames/set_cell_frame", SetCellFramePose)
    get = srv("scene/get_object", GetSceneObject)
    floor_before = matrix(get(name="tank_floor", frame="").object.pose.pose)
    r = move(name="tank", pose=stamped([1e6, 0.0, 0.5]))
    assert not r.success and "workspace bound" in r.message and "1e+06" in r.message, r.message
    r = srv("frames/add", AddCustomFrame)(frame=CustomFrame(name=P + "far", pose=stamped([0.0, 0.0, 1e5])))
    assert not r.success and "workspace bound" in r.message, r.message
    box = SceneObject(name=P + "far_box", type=SceneObject.BOX, dimensions=[0.1, 0.1, 0.1],
                      pose=stamped([0.0, -1e6, 0.0]))
    r = srv("scene/add_object", AddSceneObject)(object=box)
    assert not r.success and "workspace bound" in r.message, r.message
    assert np.allclose(matrix(get(name="tank_floor", frame="").object.pose.pose), floor_before, atol=1e-12)
    listed = srv("frames/list", ListCustomFrames)()
    assert P + "far" not in [f.name for f in listed.frames]
    assert P + "far_box" not in [o.name for o in srv("scene/list_objects", ListSceneObjects)().objects]


def test_the_state_publishers_tf_is_the_commanders_fk(at_start, tf_buffer, joints):
    """robot_state_publisher's /tf (its joint transforms composed down the tree) puts every
    link where the commander's FK does, at the joint state the arm rests in."""
    fk = srv("kinematics/compute_fk", ComputeFK)
    state = joints.latest()
    for link in ("shoulder_link", "forearm_link", "wrist_3_link", "ee_tip"):
        expected = fk(joint_names=list(state.name), positions=list(state.position), link=link, frame="world")
        assert expected.success, expected.message

        def looked_up(link=link):
            try:
                return tf_buffer.lookup_transform("world", link, state.header.stamp)
            except tf2_ros.TransformException:
                return None
        t = wait_for(looked_up, f"world -> {link} on tf at t = {state.header.stamp.to_sec():.3f}").transform
        xyz, q = t.translation, t.rotation
        got = tf.pose_to_matrix([xyz.x, xyz.y, xyz.z], [q.x, q.y, q.z, q.w])
        assert np.allclose(got, matrix(expected.pose.pose), atol=1e-6), (link, got, matrix(expected.pose.pose))


def test_fk_ik_and_state_validity(at_start):
    fk = srv("kinematics/compute_fk", ComputeFK)
    ik = srv("kinematics/compute_ik", ComputeIK)
    r = fk(joint_names=[], positions=FAR, link="", frame="")
    assert r.success and r.pose.header.frame_id == "world", r.message
    target = r.pose
    sol = ik(pose=target, link="", seed=START, avoid_collisions=True)
    assert sol.success, sol.message
    back = fk(joint_names=[], positions=list(sol.positions), link="", frame="")
    assert np.allclose(matrix(back.pose.pose), matrix(target.pose), atol=1e-6)
    in_tank = fk(joint_names=[], positions=FAR, link="", frame="tank")
    assert np.allclose(matrix(in_tank.pose.pose)[:3, 3], matrix(target.pose)[:3, 3] - [0.75, 0.0, 0.5], atol=1e-9)
    r = fk(joint_names=["no_such_joint"], positions=[0.0], link="", frame="")
    assert not r.success and "no_such_joint" in r.message
    r = fk(joint_names=[], positions=FAR, link="no_such_link", frame="")
    assert not r.success and r.error_code == C.UNKNOWN_NAME and "no_such_link" in r.message
    r = ik(pose=stamped([3.0, 0.0, 1.0]), link="", seed=[], avoid_collisions=False)
    assert not r.success and r.error_code == C.UNREACHABLE, r.message
    validity = srv("kinematics/check_state_validity", CheckStateValidity)
    ok = validity(joint_names=[], positions=[])
    assert ok.success and ok.valid, ok.message
    # Shoulder lift down: the arm goes through the floor / pedestal.
    bad = validity(joint_names=[], positions=[0.0, 1.2, 0.0, 0.0, 0.0, 0.0])
    assert bad.success and not bad.valid and bad.colliding_pairs and "collision" in bad.message
    r = validity(joint_names=[], positions=[0.0, float("nan"), 0.0, 0.0, 0.0, 0.0])
    assert not r.success and r.error_code == C.INVALID_INPUT and "nan" in r.message.lower()
    info = srv("get_robot_info", GetRobotInfo)()
    assert info.end_effector_link == "ee_tip" and len(info.joint_names) == 6 and info.planning_frame == "world"


# ================================================================================== the move action
def test_malformed_goals_are_rejected_with_the_reason(at_start, mover, joints):
    before = joints.positions()
    cases = [(MoveGoal(), "kind"),
             (MoveGoal(kind=MoveGoal.MULTI_POSE), "no waypoints"),
             (MoveGoal(kind=MoveGoal.JOINT, joint_positions=[0.0, float("nan"), 0.0, 0.0, 0.0, 0.0]), "nan"),
             (MoveGoal(kind=MoveGoal.JOINT, joint_positions=[0.0] * 6, joint_given=[True] * 5), "joint_given"),
             (MoveGoal(kind=MoveGoal.DISPLACEMENT, displacement=[0.0, 0.1]), "displacement"),
             (MoveGoal(kind=MoveGoal.NAMED, named_pose="home", velocity_scaling=2.0), "velocity_scaling")]
    for goal, needle in cases:
        status, result = Goal(mover, goal).wait()
        assert status == GoalStatus.REJECTED, (goal.kind, needle, status)
        assert result.error_code == C.INVALID_INPUT and needle in result.message.lower(), result.message
    status, result = move(mover, MoveRequest.named("no_such_pose"))
    assert status == GoalStatus.ABORTED and result.state == "ABORTED" and result.error_code == C.UNKNOWN_NAME
    assert "no_such_pose" in result.message and not result.moved
    assert np.max(np.abs(joints.positions() - before)) < 1e-3


def _long_planning_request(mover, joints):
    """A move whose planning takes its whole (long) budget: the straight joint path to FAR is
    blocked by a box at the midpoint of the free path, and RRTstar optimises until the limit."""
    fk = srv("kinematics/compute_fk", ComputeFK)
    mid = [(a + b) / 2 for a, b in zip(START, FAR, strict=False)]
    centre = matrix(fk(joint_names=[], positions=mid, link="", frame="").pose.pose)[:3, 3]
    assert srv("scene/add_object", AddSceneObject)(object=box(P + "wall", [0.14] * 3, list(centre))).success
    return MoveRequest.joint(FAR, planner="RRTstar", planning_time=60.0)


def test_services_are_answered_while_planning_and_cancel_stops_the_plan(at_start, mover, joints):
    request = _long_planning_request(mover, joints)
    before = joints.positions()
    goal = Goal(mover, goal_from_request(request))
    wait_for(lambda: MoveFeedback.PLANNING in goal.phases(), "the PLANNING feedback")
    # While the worker plans, the node answers a service (and a scene query) at once.
    info = srv("get_robot_info", GetRobotInfo)()
    listing = srv("scene/list_objects", ListSceneObjects)()
    assert info.end_effector_link == "ee_tip" and any(o.name == P + "wall" for o in listing.objects)
    assert not goal.done.is_set() and MoveFeedback.EXECUTING not in goal.phases(), \
        "the plan ended before the service answers arrived: this test needs a longer plan"
    goal.handle.cancel()
    status, result = goal.wait()
    assert status == GoalStatus.PREEMPTED, (status, result)
    assert result.state == "ABORTED" and result.error_code == C.CANCELLED and not result.moved, result
    assert MoveFeedback.EXECUTING not in goal.phases()
    assert np.max(np.abs(joints.positions() - before)) < 1e-3


def test_cancelled_long_plans_end_preempted_and_the_next_goal_succeeds(at_start, mover, joints):
    """Issue 10 (4a): a cancelled long plan ends PREEMPTED at once (it never stays PREEMPTING),
    the commander takes the next goal, and requests beyond the planning bounds end at once,
    naming the bound. The cancel latencies (cancel sent -> result received) are printed."""
    request = _long_planning_request(mover, joints)
    before = joints.positions()
    latencies = []
    for _ in range(5):
        goal = Goal(mover, goal_from_request(request))
        wait_for(lambda goal=goal: MoveFeedback.PLANNING in goal.phases(), "the PLANNING feedback")
        time.sleep(0.3)  # well into the search
        assert not goal.done.is_set(), "the plan ended before the cancel: this test needs a longer plan"
        t0 = time.monotonic()
        goal.handle.cancel()
        status, result = goal.wait(timeout=10.0)
        latencies.append(time.monotonic() - t0)
        assert status == GoalStatus.PREEMPTED, (status, result)
        assert result.error_code == C.CANCELLED and not result.moved, result
    print(f"\n[latency] commander node: cancel of a 60 s plan -> PREEMPTED: median "
          f"{sorted(latencies)[len(latencies) // 2] * 1000:.0f} ms, max {max(latencies) * 1000:.0f} ms "
          f"({', '.join(f'{x * 1000:.0f}' for x in latencies)} ms)")
    rejected = [(MoveGoal(kind=MoveGoal.NAMED, named_pose="home", planning_time=1e9), ["planning_time", "60"]),
                (MoveGoal(kind=MoveGoal.DISPLACEMENT, displacement=[0.0, 0.0, -0.1], cartesian_step=1e-9),
                 ["cartesian_step", "0.0001"])]
    for goal, needles in rejected:
        status, result = Goal(mover, goal).wait(timeout=10.0)
        assert status == GoalStatus.REJECTED and result.error_code == C.INVALID_INPUT, (status, result)
        assert all(n in result.message for n in needles), result.message
    for far in (MoveRequest.displacement_of(dx=1e6), MoveRequest.multi_positions([[1e6, 0.0, 1.0]])):
        status, result = move(mover, far, timeout=10.0)
        assert status == GoalStatus.ABORTED and result.error_code == C.UNREACHABLE, (status, result)
        assert "reach" in result.message and not result.moved, result.message
    assert np.max(np.abs(joints.positions() - before)) < 1e-3
    srv("scene/clear", Trigger)()
    status, result = move(mover, MoveRequest.joint(FAR))
    assert status == GoalStatus.SUCCEEDED, result


def test_cancel_during_execution_stops_the_arm(at_start, mover, joints):
    # Slow (several sim seconds, so still running when this process gets to cancel it under load).
    goal = Goal(mover, goal_from_request(MoveRequest.joint(FAR, velocity_scaling=0.1)))
    wait_for(lambda: goal.done.is_set() or (MoveFeedback.EXECUTING in goal.phases() and joints.speed() > 0.05),
             "the arm moving")
    assert not goal.done.is_set(), f"the move ended before it could be cancelled: {goal.handle.get_result()}"
    goal.handle.cancel()
    status, result = goal.wait()
    assert status == GoalStatus.PREEMPTED, (status, result)
    assert result.state == "ABORTED" and result.error_code == C.CANCELLED and result.moved, result
    assert len(result.trajectory.points) > 1
    # The result comes once the driver has stopped the arm: the state the result was measured
    # in (final_time), and every one after it, is at rest.
    assert result.final_time > 0.0, result
    after = joints.at_or_after(result.final_time)
    assert float(np.max(np.abs(after.velocity))) < 1e-3, (after.header.stamp.to_sec(), after.velocity)
    assert not np.allclose(after.position, FAR, atol=0.01)


def test_a_result_leaves_its_trajectory_out_when_the_goal_asks(at_start, mover, joints):
    """omit_trajectory: the same result without the points; without it (MoveIt's way) the
    result carries the trajectory the driver was sent."""
    goal = goal_from_request(MoveRequest.joint(FAR))
    goal.omit_trajectory = True
    status, result = Goal(mover, goal).wait(WALL)
    assert status == GoalStatus.SUCCEEDED and result.moved and result.execution_time > 0.0, (status, result)
    assert result.final_time > 0.0 and np.allclose(result.final_joint_positions, FAR, atol=0.01), result
    assert result.trajectory.points == [] and result.trajectory.joint_names == [], result.trajectory
    status, result = move(mover, MoveRequest.joint(START))
    assert status == GoalStatus.SUCCEEDED and len(result.trajectory.points) > 1, (status, result)
    assert np.allclose(result.trajectory.points[-1].positions, START, atol=1e-6)


def test_a_second_goal_while_one_runs_is_rejected_as_busy(at_start, mover, joints):
    first = Goal(mover, goal_from_request(MoveRequest.joint(FAR)))
    wait_for(lambda: MoveFeedback.EXECUTING in first.phases(), "the first goal executing")
    status, result = Goal(mover, goal_from_request(MoveRequest.named("home"))).wait()
    assert status == GoalStatus.REJECTED and result.error_code == C.NOT_READY and "busy" in result.message
    status, result = first.wait()
    assert status == GoalStatus.SUCCEEDED and result.state == "SUCCEEDED", result
    assert np.allclose(joints.at_or_after(result.final_time).position, FAR, atol=0.01)


def test_another_clients_goals_do_not_change_this_commanders_state(at_start, mover, joints):
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.ros.client_core import RosCore

    core = RosCore("commander")
    try:
        mine = GeneralCommander(core, name="mine")
        assert mine.get_scaling() == (0.1, 0.1)             # the node's robot config's default_*_scaling
        mine.set_scaling(1.0, 1.0)  # tests run at full speed; commanders start at the robot config's 0.1
        assert mine.wait_for_ready_to_move(WALL)
        # Another client's goal runs and succeeds; this commander stays READY with no outcome.
        other = Goal(mover, goal_from_request(MoveRequest.joint(FAR)))
        wait_for(lambda: MoveFeedback.EXECUTING in other.phases(), "the other client's goal executing")
        assert mine.get_commander_state() is S.READY
        # Meanwhile this commander's own move is refused by the node (busy): its own outcome.
        refused = mine.move_to_named_pose("home")
        assert refused.state is S.ERROR and refused.error_code is C.NOT_READY and "busy" in refused.message
        mine.reset_state()
        status, result = other.wait()
        assert status == GoalStatus.SUCCEEDED, result
        assert mine.get_commander_state() is S.READY
        assert mine.get_latest_outcome().command_id == refused.command_id
        assert mine.get_latest_outcome().state is S.ERROR
        # And this commander's own move still works, with its own result.
        done = mine.move_to_joint_pose(START)
        assert done.state is S.SUCCEEDED and done.command_id != refused.command_id
    finally:
        core.shutdown()


def test_servo_twist_updates_keep_the_session_alive_and_cancel_stops_it(at_start, joints):
    from arm_commander_pkg.msg import ServoAction, ServoGoal

    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.ros.client_core import RosCore

    core = RosCore("commander")
    try:
        gc = GeneralCommander(core, name="servo")
        gc.set_scaling(1.0, 1.0)  # tests run at full speed; commanders start at the robot config's 0.1
        assert gc.wait_for_ready_to_move(WALL)
        z0 = gc.pose_in_frame_as_xyzrpy()[2]
        outcome = gc.servo_robot([0.0, 0.0, 0.02, 0.0, 0.0, 0.0], wait=False, deadman_timeout=0.5)
        assert outcome.state is S.BUSY
        # Updates more often than the deadman keep it running well past the deadman timeout.
        deadline = time.monotonic() + 1.5
        while time.monotonic() < deadline:
            gc.servo_update([0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
            time.sleep(0.1)
        assert gc.get_commander_state() is S.BUSY, gc.get_latest_outcome()
        with pytest.raises(ValueError, match="twist"):
            gc.servo_update([0.0, 0.0])
        assert gc.abort_move(wait=True, timeout=WALL) is True
        latest = gc.get_latest_outcome()
        assert latest.state is S.ABORTED and latest.error_code is C.CANCELLED, latest
        assert gc.pose_in_frame_as_xyzrpy()[2] > z0 + 0.005
        # This test's own subscriber may lag the commander's: compare states of the same time.
        rest = joints.at_or_after(core.robot_time())
        assert float(np.max(np.abs(rest.velocity))) < 1e-3, rest.velocity
    finally:
        core.shutdown()
    # A malformed servo goal from another client is rejected with the reason.
    client = actionlib.ActionClient(f"{NS}/servo", ServoAction)
    assert client.wait_for_server(rospy.Duration(WALL))
    status, result = Goal(client, ServoGoal(twist=[0.0, 0.0, 0.1])).wait()
    assert status == GoalStatus.REJECTED and "twist" in result.message and result.error_code == C.INVALID_INPUT


if __name__ == "__main__":
    from rostest_commander_runner import run_pytest_node

    sys.exit(run_pytest_node(__file__, "rostest_commander_node", sys.argv[1:]))


def test_a_move_planned_ahead_over_ros_is_executed_from_its_plan(at_start, joints):
    """MoveIt's plan_only + start_state over the Move action: planned while another move executes,
    from where that move ends; the next move of the same request executes that plan (its result
    names it). The client learns from the node's params that it plans ahead."""
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.ros.client_core import RosCore

    goals, results = [], []
    subs = [rospy.Subscriber(f"{NS}/move/goal", MoveActionGoal, goals.append),
            rospy.Subscriber(f"{NS}/move/result", MoveActionResult, results.append)]
    wait_for(lambda: all(sub.get_num_connections() > 0 for sub in subs), "the move goal and result topics")
    core = RosCore("commander")
    try:
        gc = GeneralCommander(core, name="ahead")
        gc.set_scaling(1.0, 1.0)
        assert core.plans_ahead() is True and gc.plan_ahead_enabled is True   # the node's default
        assert gc.wait_for_ready_to_move(WALL)
        going = gc.move_to_joint_pose(FAR, wait=False)
        assert going.state is S.BUSY, going
        wait_for(lambda: gc.trajectory_end() is not None, "the trajectory's end in the move's feedback")
        end = list(gc.trajectory_end())
        assert np.allclose(end, FAR, atol=1e-3), end
        ahead = gc.plan_ahead(MoveRequest.joint(START), start_state=end)
        planned = ahead.wait(WALL)
        assert planned is not None and planned.state is S.SUCCEEDED and not planned.moved, planned
        assert planned.plan_id, planned
        # Where the plan ends comes with its result (a tree plans the move after it from there).
        assert np.allclose(planned.trajectory_end, START, atol=1e-6), planned
        assert ahead.trajectory_end == planned.trajectory_end
        again = gc.plan_ahead(MoveRequest.joint(START), start_state=end).wait(WALL)
        assert again is not None and again.plan_id == planned.plan_id, (again, planned)   # the plan it has
        wait_for(lambda: gc.get_commander_state() is not S.BUSY, "the first move's end")
        assert gc.get_latest_outcome().state is S.SUCCEEDED, gc.get_latest_outcome()
        back = core.execute(MoveRequest.joint(START)).wait(WALL)
        assert back is not None and back.state is S.SUCCEEDED and back.plan_id == planned.plan_id, (back, planned)
        gc.plan_ahead_enabled = False
        assert gc.plan_ahead_enabled is False   # switched off here, whatever the core says
        # A core never reads a result's points: its goals (move, plan-ahead) leave them out.
        wait_for(lambda: len(results) >= 4, "the four results on the topic")
        assert len(goals) == 4 and all(g.goal.omit_trajectory for g in goals), [g.goal for g in goals]
        assert goals[1].goal.plan_only and all(not r.result.trajectory.points for r in results), results
        assert np.allclose(back.trajectory_end, START, atol=1e-6), back   # a move's result says it too
    finally:
        for sub in subs:
            sub.unregister()
        core.shutdown()
