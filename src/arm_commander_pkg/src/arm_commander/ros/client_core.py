"""The ROS core of the GeneralCommander: a client of the commander node.

``GeneralCommander(RosCore())`` behaves like ``GeneralCommander(InProcessCore())``: the same
contract suite (``test/commander_contract.py``) passes on both. Where the data comes from:

* moves and servo sessions: the node's ``move`` / ``servo`` actions through actionlib's
  ActionClient: every move has its own goal handle and its result comes from that handle only
  (matched by goal id), so another client's goals never end or change this core's moves;
* the robot state: /joint_states (the driver's topic), into the core's JointStateBuffer;
* frames: poses of robot links are computed here from the latest joint state with the robot
  model of the node's robot config (what MoveIt's move_group_interface does with its
  RobotState); poses of scene objects, attached objects and custom frames come from tf2 (the
  node broadcasts them); which of those exist right now comes from the node's latched frame
  registry (tf2 keeps removed frames cached), and after a change made through this core a
  lookup waits until /tf carries it (the registry's stamp). Without tf data in time, and for
  configurations other than the current one, the node's ``frames/get_pose`` service answers;
* scene, custom frames, named poses, workspace walls: the node's services. Their errors come
  back as the exception classes the in-process core raises (UnknownNameError, InvalidInputError,
  ... all ValueErrors), with the node's message naming the value.

The default end-effector link is a setting of this core (``set_end_effector_link`` changes the
``link`` of this core's requests and queries, not the node's default for other clients).

The process must have called ``rospy.init_node`` before creating a RosCore. Every call that
waits has a timeout (``service_timeout``; moves end through their handle).
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import itertools
import json
import os
import threading
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import actionlib
import numpy as np
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from arm_commander_pkg.msg import (
    CustomFrame,
    FrameRegistry,
    MoveAction,
    MoveFeedback,
    NamedPose,
    SceneObject,
    ServoAction,
    ServoTwist,
)
from arm_commander_pkg.srv import (
    AddCustomFrame,
    AddNamedPose,
    AddSceneObject,
    AttachSceneObject,
    ComputeFK,
    DetachSceneObject,
    GetFramePose,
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
    UpdateCustomFrame,
)
from geometry_msgs.msg import Pose as PoseMsg
from geometry_msgs.msg import PoseStamped as PoseStampedMsg
from std_srvs.srv import Trigger

from arm_commander.api.core import CommanderCore, MoveHandle, MovePhase, MoveResult, SceneObjectInfo
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.targets import MoveRequest, ServoRequest, TargetError, parse_twist
from arm_commander.planning.collision import Box, Cylinder, Mesh, Sphere
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.robot_model import check_pose
from arm_commander.planning.scene import pose_matrix
from arm_commander.ros.convert import matrix_from_pose, matrix_from_transform, pose_from_matrix
from arm_commander.ros.errors import CommanderNodeError, raise_for
from arm_commander.ros.joint_states import JointStateMonitor
from arm_commander.ros.move_convert import goal_from_request
from arm_commander.ros.names import merged, under
from arm_commander.ros.node.scene_services import SHAPE_TYPES
from arm_commander.ros.node.servo_action import servo_goal_from_request
from arm_commander.ros.trajectory_client import action_server_connected, wait_for_action_server

__all__ = ["RosCore"]

S, C = GeneralCommanderStates, CommanderErrorCode

_FRAME_REGISTRY_WAIT = 5.0   # wall s: a change made through this core shows in the registry


class RosCore(CommanderCore):
    """CommanderCore over the commander node's actions, services and topics."""

    _ids = itertools.count(1)

    def __init__(self, commander_ns: str = "commander", *, joint_states_topic: str = "joint_states",
                 names: Optional[Dict[str, str]] = None, connect_timeout: float = 60.0,
                 service_timeout: float = 30.0, tf_timeout: float = 1.0,
                 lost_node_timeout: float = 10.0, state_sync_timeout: float = 5.0) -> None:
        """Connect to the commander node.

        Args:
            commander_ns: the node's namespace (its name, e.g. ``commander`` or ``/arm1/commander``;
                relative names resolve in this process's namespace).
            joint_states_topic: the driver's joint states (resolved in this process's namespace).
            names: overrides of the node's interface names (same keys as the node's ``~names``).
            connect_timeout: wait for the node's services and actions [wall s].
            service_timeout: longest wait for a service answer [wall s].
            tf_timeout: wait for tf data of a frame before asking the node [wall s].
            lost_node_timeout: a move whose action server has been gone this long ends ABORTED.
            state_sync_timeout: after a move, wait at most this long for the joint state of
                its end to arrive here [wall s].
        """
        super().__init__()
        self.core_id = f"ros{next(self._ids)}"
        self.ns = rospy.resolve_name(commander_ns)
        self.names = under(self.ns, merged(names, "RosCore names"))
        self.service_timeout = float(service_timeout)
        self.tf_timeout = float(tf_timeout)
        self.lost_node_timeout = float(lost_node_timeout)
        self.state_sync_timeout = float(state_sync_timeout)
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=8, thread_name_prefix=f"{self.core_id}-srv")
        self._closed = False
        self._lock = threading.Lock()
        self._handles: Dict[str, Tuple[MoveHandle, Any]] = {}
        self._moves = itertools.count(1)
        self._registry: Optional[FrameRegistry] = None
        self._registry_cond = threading.Condition()
        self._fence = rospy.Time(0)
        self._proxies: Dict[str, rospy.ServiceProxy] = {}

        deadline = time.monotonic() + connect_timeout
        try:
            rospy.wait_for_service(self.names["get_robot_info"], timeout=max(0.1, connect_timeout))
        except rospy.ROSException:
            raise CommanderNodeError(f"no commander node at {self.ns}: service {self.names['get_robot_info']} "
                                     f"not available within {connect_timeout:g} s") from None
        info = self._call("get_robot_info", GetRobotInfo, "robot info")
        self._joint_names = tuple(info.joint_names)
        self._planning_frame = info.planning_frame
        self._node_ee = info.end_effector_link
        self._ee = info.end_effector_link
        self._links = tuple(info.link_names)
        self._robot_name = info.robot_name
        self.robot = self._load_robot_model()

        self.state = JointStateMonitor(joint_states_topic, self._joint_names, self.joint_states)
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self._registry_sub = rospy.Subscriber(self.names["frame_registry"], FrameRegistry, self._on_registry,
                                              queue_size=10)
        self._move_client = actionlib.ActionClient(self.names["move"], MoveAction)
        self._servo_client = actionlib.ActionClient(self.names["servo"], ServoAction)
        self._twist_pub = rospy.Publisher(self.names["servo_twist"], ServoTwist, queue_size=10)
        remaining = max(0.1, deadline - time.monotonic())
        if not wait_for_action_server(self._move_client, remaining):
            raise CommanderNodeError(f"the move action {self.names['move']} is not available")
        wait_for_action_server(self._servo_client, max(0.1, deadline - time.monotonic()))
        self._watchdog = threading.Thread(target=self._watch_moves, name=f"{self.core_id}-watchdog", daemon=True)
        self._watchdog.start()

    def _load_robot_model(self):
        """The robot model of the node's robot config (None when not readable here: then robot
        frames come from tf2 and FK from the node)."""
        path = rospy.get_param(self.ns + "/robot_config", "")
        if not path or not os.path.isfile(path):
            rospy.logwarn(f"RosCore: robot config {path!r} of {self.ns} not readable here; using tf2 and the node for FK")
            return None
        from arm_commander.planning.setup_assistant import RobotConfig

        robot = RobotConfig.load(path).robot_model()
        if tuple(robot.joint_names) != self._joint_names:
            raise CommanderNodeError(f"robot config {path}: joints {robot.joint_names} differ from the node's "
                                     f"{self._joint_names}")
        return robot

    # ================================================================== plumbing
    def _call(self, key: str, srv_type, what: str, **fields):
        """Call the node's service ``key`` (bounded by service_timeout); errors of the answer are
        raised as the exception class of their error code."""
        name = self.names[key]
        proxy = self._proxies.get(key)
        if proxy is None:
            proxy = self._proxies[key] = rospy.ServiceProxy(name, srv_type)
        future = self._pool.submit(proxy.call, srv_type._request_class(**fields))
        try:
            response = future.result(timeout=self.service_timeout)
        except concurrent.futures.TimeoutError:
            raise CommanderNodeError(f"{what}: no answer from {name} within {self.service_timeout:g} s") from None
        except (rospy.ServiceException, rospy.ROSException) as exc:
            raise CommanderNodeError(f"{what}: service {name} failed: {exc}") from None
        if hasattr(response, "error_code"):
            if not getattr(response, "success", True):
                raise_for(response.error_code or int(C.INTERNAL), response.message)
        elif hasattr(response, "success") and not response.success:
            raise CommanderNodeError(f"{what}: {response.message}")
        return response

    def _changing_call(self, key: str, srv_type, what: str, **fields):
        """A call that changes frames: afterwards wait until the registry shows a newer version,
        and make later tf lookups of registry frames wait for the broadcast that carries it."""
        with self._registry_cond:
            before = self._registry.version if self._registry is not None else 0
        response = self._call(key, srv_type, what, **fields)
        deadline = time.monotonic() + _FRAME_REGISTRY_WAIT
        with self._registry_cond:
            while self._registry is None or self._registry.version <= before:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    rospy.logwarn_throttle(10.0, f"RosCore: the frame registry did not update after {what}")
                    break
                self._registry_cond.wait(remaining)
            if self._registry is not None and self._registry.stamp > self._fence:
                self._fence = self._registry.stamp
        return response

    def _on_registry(self, msg: FrameRegistry) -> None:
        with self._registry_cond:
            if self._registry is None or msg.version >= self._registry.version:
                self._registry = msg
            self._registry_cond.notify_all()

    def _registry_frames(self) -> Dict[str, str]:
        """Registry frame -> its parent frame (objects: the planning frame; attached objects: their
        link; custom frames: their parent)."""
        with self._registry_cond:
            reg = self._registry
        if reg is None:
            return {}
        out = {n: reg.planning_frame for n in reg.objects}
        out.update(zip(reg.attached_objects, reg.attached_links, strict=False))
        out.update(zip(reg.custom_frames, reg.custom_parents, strict=False))
        return out

    def _q(self) -> np.ndarray:
        s = self.joint_states.latest()
        if s is None:
            raise ValueError("no joint state received yet")
        return np.asarray(s.position, dtype=float)

    # ================================================================== lifecycle
    def wait_until_ready(self, timeout: float) -> bool:
        deadline = time.monotonic() + max(0.0, float(timeout))
        while time.monotonic() < deadline and not self.is_ready() and not rospy.is_shutdown():
            self.joint_states.wait_for_sample(-float("inf"), min(0.1, max(0.0, deadline - time.monotonic())))
            with self._registry_cond:
                if self._registry is None:
                    self._registry_cond.wait(0.05)
        return self.is_ready()

    def is_ready(self) -> bool:
        with self._registry_cond:
            have_registry = self._registry is not None
        return (not self._closed and self.joint_states.latest() is not None and have_registry
                and action_server_connected(self._move_client))

    def shutdown(self, timeout: float = 5.0) -> None:
        if self._closed:
            return
        self._closed = True
        with self._lock:
            handles = [h for h, _ in self._handles.values()]
        for h in handles:
            h.cancel()
        deadline = time.monotonic() + timeout
        for h in handles:
            h.wait(max(0.0, deadline - time.monotonic()))
        self.state.unregister()
        self._registry_sub.unregister()
        self._twist_pub.unregister()
        self._pool.shutdown(wait=False)

    # ================================================================== description
    def joint_names(self) -> Tuple[str, ...]:
        return self._joint_names

    def planning_frame(self) -> str:
        return self._planning_frame

    def end_effector_link(self) -> str:
        return self._ee

    def set_end_effector_link(self, link: str) -> None:
        if not isinstance(link, str) or link not in self._links:
            raise UnknownNameError("end-effector link", link, self._links)
        self._ee = link

    def link_names(self) -> Tuple[str, ...]:
        return self._links

    def info(self) -> Dict[str, Any]:
        info = self._call("get_robot_info", GetRobotInfo, "robot info")
        out = {"core": self.core_id, "commander": self.ns, "robot_time": round(self.robot_time(), 3),
               "end_effector_link": self._ee}
        node = json.loads(info.info_json or "{}")
        node["node_end_effector_link"] = node.pop("end_effector_link", self._node_ee)
        out.update(node)
        out["end_effector_link"] = self._ee
        return out

    # ================================================================== frames
    def _robot_frame(self, name: str) -> bool:
        if self.robot is not None:
            return self.robot.has_frame(name)
        return name in self._links

    def has_frame(self, frame: str) -> bool:
        if not isinstance(frame, str):
            return False
        return frame == self._planning_frame or frame in self._registry_frames() or self._robot_frame(frame)

    def frame_names(self) -> Tuple[str, ...]:
        robot = tuple(self.robot.frame_names) if self.robot is not None else self._links
        out = dict.fromkeys((self._planning_frame,) + robot)
        out.update(dict.fromkeys(self._registry_frames()))
        return tuple(out)

    def _node_frame_pose(self, frame: str, reference: Optional[str], q=None) -> np.ndarray:
        response = self._call("get_frame_pose", GetFramePose, "frame pose", frame=frame if isinstance(frame, str) else
                              repr(frame), reference_frame=reference or "",
                              joint_positions=[] if q is None else [float(v) for v in q])
        return matrix_from_pose(response.pose.pose)

    def _tf_transform(self, parent: str, child: str) -> Optional[np.ndarray]:
        """T_parent_child from tf2, at least as new as the changes made through this core; None
        when tf2 does not have it within tf_timeout."""
        fence = self._fence
        deadline = time.monotonic() + self.tf_timeout
        while True:
            try:
                t = self.tf_buffer.lookup_transform(parent, child, rospy.Time(0))
                if t.header.stamp >= fence:
                    return matrix_from_transform(t.transform)
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                pass
            if time.monotonic() >= deadline or rospy.is_shutdown():
                return None
            time.sleep(0.005)

    def _pose_in_planning(self, frame: str, q: np.ndarray) -> Optional[np.ndarray]:
        """Pose of ``frame`` in the planning frame at the current state; None: ask the node.

        Robot frames: FK of this core's latest joint state (the one current_joint_positions
        gives). Objects and custom frames hanging (through other such frames) from the planning
        frame: their transforms to their parents from tf2, composed. Frames carried by the robot
        (attached objects, custom frames on links) are computed by the node from its joint state,
        as it does when it detaches or plans, so both agree exactly."""
        if frame == self._planning_frame:
            return np.eye(4)
        registry = self._registry_frames()
        if frame not in registry:
            if self.robot is not None:
                return self.robot.frame_pose(q, frame) if self.robot.has_frame(frame) else None
            return self._tf_transform(self._planning_frame, frame) if frame in self._links else None
        chain = [frame]
        while chain[-1] in registry and len(chain) <= 64:
            chain.append(registry[chain[-1]])
        if chain[-1] != self._planning_frame:
            return None
        T = np.eye(4)
        for parent, child in reversed(list(zip(chain[1:], chain[:-1], strict=False))):
            T_rel = self._tf_transform(parent, child)
            if T_rel is None:
                return None
            T = T @ T_rel
        return T

    def frame_pose(self, frame: str, reference_frame: Optional[str] = None,
                   joint_positions: Optional[Sequence[float]] = None) -> np.ndarray:
        if joint_positions is not None:
            return self._node_frame_pose(frame, reference_frame, joint_positions)
        q = self._q()
        T = self._pose_in_planning(frame, q) if isinstance(frame, str) else None
        R = np.eye(4) if reference_frame in (None, self._planning_frame) else (
            self._pose_in_planning(reference_frame, q) if isinstance(reference_frame, str) else None)
        if T is None or R is None:
            return self._node_frame_pose(frame, reference_frame)
        return np.linalg.inv(R) @ T

    def forward_kinematics(self, joint_positions, link=None, reference_frame=None) -> np.ndarray:
        link = link or self._ee
        local_reference = reference_frame in (None, self._planning_frame) or (
            self.robot is not None and reference_frame not in self._registry_frames()
            and isinstance(reference_frame, str) and self.robot.has_frame(reference_frame))
        if self.robot is not None and local_reference:
            q = self.robot.check_configuration(joint_positions, "joint_positions")
            T = self.robot.frame_pose(q, link)
            if reference_frame in (None, self._planning_frame):
                return T
            return np.linalg.inv(self.robot.frame_pose(q, reference_frame)) @ T
        values = [float(v) for v in np.asarray(joint_positions, dtype=float).reshape(-1)]
        response = self._call("compute_fk", ComputeFK, "forward kinematics", positions=values, link=link,
                              frame=reference_frame or "")
        return matrix_from_pose(response.pose.pose)

    # ================================================================== scene
    def _add(self, name: str, shape, pose, reference_frame: Optional[str]) -> None:
        T = pose_matrix(pose, f"object {name!r} pose")
        obj = SceneObject(name=name if isinstance(name, str) else repr(name))
        if isinstance(shape, Box):
            obj.type, obj.dimensions = SceneObject.BOX, list(shape.size)
        elif isinstance(shape, Sphere):
            obj.type, obj.dimensions = SceneObject.SPHERE, [shape.radius]
        elif isinstance(shape, Cylinder):
            obj.type, obj.dimensions = SceneObject.CYLINDER, [shape.radius, shape.length]
        else:
            obj.type, obj.mesh_path, obj.mesh_scale, obj.convex = SceneObject.MESH, shape.path, list(shape.scale), shape.convex
        obj.pose = PoseStampedMsg(pose=pose_from_matrix(T))
        obj.pose.header.frame_id = reference_frame or ""
        if not isinstance(name, str):
            raise InvalidInputError(f"object name: {name!r} must be a non-empty string")
        self._changing_call("add_object", AddSceneObject, "add object", object=obj)

    def add_box(self, name, size, pose, reference_frame=None) -> None:
        self._add(name, _shape(name, Box, tuple(size)), pose, reference_frame)

    def add_sphere(self, name, radius, pose, reference_frame=None) -> None:
        self._add(name, _shape(name, Sphere, radius), pose, reference_frame)

    def add_cylinder(self, name, radius, length, pose, reference_frame=None) -> None:
        self._add(name, _shape(name, Cylinder, radius, length), pose, reference_frame)

    def add_mesh(self, name, path, pose, scale=(1.0, 1.0, 1.0), reference_frame=None) -> None:
        self._add(name, _shape(name, Mesh, path, tuple(scale)), pose, reference_frame)

    def remove_object(self, name) -> None:
        self._changing_call("remove_object", RemoveSceneObject, "remove object", name=_name(name))

    def clear_objects(self) -> None:
        self._changing_call("clear_objects", Trigger, "reset world")

    def _objects(self):
        return self._call("list_objects", ListSceneObjects, "list objects")

    def object_names(self) -> List[str]:
        return [o.name for o in self._objects().objects if not o.baseline]

    def get_object(self, name) -> SceneObjectInfo:
        o = self._call("get_object", GetSceneObject, "get object", name=_name(name)).object
        shape = SHAPE_TYPES.get(o.type, "unknown")
        dims = tuple(o.mesh_scale) if shape == "mesh" else tuple(o.dimensions)
        return SceneObjectInfo(o.name, shape, dims, matrix_from_pose(o.pose.pose), o.attached_link or None,
                               o.mesh_path or None, bool(o.baseline))

    def attach_object(self, name, link=None, touch_links=()) -> None:
        self._changing_call("attach_object", AttachSceneObject, "attach object", name=_name(name),
                            link=link or self._ee, touch_links=list(touch_links))

    def detach_object(self, name) -> None:
        self._changing_call("detach_object", DetachSceneObject, "detach object", name=_name(name))

    def attached_object_names(self) -> List[str]:
        return [o.name for o in self._objects().objects if o.attached_link]

    def set_workspace_walls(self, minimum, maximum) -> None:
        self._call("set_workspace_walls", SetWorkspaceWalls, "set workspace walls",
                   minimum=_floats(minimum, "workspace walls minimum"), maximum=_floats(maximum, "workspace walls maximum"))

    def clear_workspace_walls(self) -> None:
        self._call("clear_workspace_walls", Trigger, "clear workspace walls")

    def workspace_walls(self):
        r = self._objects()
        if not r.has_workspace_walls:
            return None
        return tuple(float(v) for v in r.walls_minimum), tuple(float(v) for v in r.walls_maximum)

    # ================================================================== custom frames
    def add_custom_frame(self, name, pose, parent_frame=None) -> None:
        T = check_pose(pose, f"custom frame {name!r} pose")
        msg = CustomFrame(name=_name(name), pose=PoseStampedMsg(pose=pose_from_matrix(T)))
        msg.pose.header.frame_id = parent_frame or ""
        self._changing_call("add_frame", AddCustomFrame, "add custom frame", frame=msg)

    def update_custom_frame(self, name, pose=None, parent_frame=None) -> None:
        T = None if pose is None else check_pose(pose, f"custom frame {name!r} pose")
        self._changing_call("update_frame", UpdateCustomFrame, "update custom frame", name=_name(name),
                            set_pose=T is not None, pose=pose_from_matrix(T) if T is not None else PoseMsg(),
                            parent_frame=parent_frame or "")

    def remove_custom_frame(self, name) -> None:
        self._changing_call("remove_frame", RemoveCustomFrame, "remove custom frame", name=_name(name))

    def _frames(self):
        return self._call("list_frames", ListCustomFrames, "list custom frames")

    def custom_frame_names(self) -> List[str]:
        r = self._frames()
        cell = set(r.cell_frames)
        return [f.name for f in r.frames if f.name not in cell]

    def custom_frame(self, name) -> Tuple[str, np.ndarray]:
        r = self._frames()
        for f in r.frames:
            if f.name == name:
                return f.pose.header.frame_id, matrix_from_pose(f.pose.pose)
        raise UnknownNameError("custom frame", name, tuple(f.name for f in r.frames))

    def cell_frame_names(self) -> List[str]:
        return list(self._frames().cell_frames)

    def set_cell_frame_pose(self, name, pose, reference_frame=None) -> None:
        T = check_pose(pose, f"cell frame {name!r} pose")
        msg = PoseStampedMsg(pose=pose_from_matrix(T))
        msg.header.frame_id = reference_frame or ""
        self._changing_call("set_cell_frame", SetCellFramePose, "set cell frame pose", name=_name(name), pose=msg)

    # ================================================================== named poses
    def _named(self) -> Dict[str, Dict[str, float]]:
        poses = self._call("list_named_poses", ListNamedPoses, "list named poses").poses
        return {p.name: dict(zip(p.joint_names, (float(v) for v in p.positions), strict=False)) for p in poses}

    def named_pose_names(self) -> List[str]:
        return list(self._named())

    def named_pose(self, name) -> Dict[str, float]:
        poses = self._named()
        try:
            return poses[name]
        except (KeyError, TypeError):
            raise UnknownNameError("named pose", name, tuple(poses)) from None

    def add_named_pose(self, name, joint_values) -> None:
        if isinstance(joint_values, dict):
            names, values = list(joint_values), list(joint_values.values())
        else:
            names, values = [], list(joint_values)
        try:
            values = [float(v) for v in values]
        except (TypeError, ValueError):
            raise InvalidInputError(f"named pose {name!r}: joint values {joint_values!r} are not numbers") from None
        if not values:
            raise InvalidInputError(f"named pose {name!r}: no joint values given")
        self._call("add_named_pose", AddNamedPose, "add named pose", overwrite=True,
                   pose=NamedPose(name=_name(name), joint_names=names, positions=values))

    def remove_named_pose(self, name) -> None:
        self._call("remove_named_pose", RemoveNamedPose, "remove named pose", name=_name(name))

    def save_named_poses(self, path) -> None:
        self._call("save_named_poses", SaveNamedPoses, "save named poses", path=_path(path))

    def load_named_poses(self, path, replace=False) -> List[str]:
        return list(self._call("load_named_poses", LoadNamedPoses, "load named poses", path=_path(path),
                               replace=bool(replace)).names)

    # ================================================================== motion
    def execute(self, request: MoveRequest) -> MoveHandle:
        rid = f"{self.core_id}-move{next(self._moves)}"
        if isinstance(request, MoveRequest) and request.link is None and self._ee != self._node_ee:
            request = dataclasses.replace(request, link=self._ee)
        return self._start(rid, request, MoveRequest, self._move_client, goal_from_request)

    def servo(self, request: ServoRequest) -> MoveHandle:
        rid = f"{self.core_id}-servo{next(self._moves)}"
        if isinstance(request, ServoRequest) and request.link is None and self._ee != self._node_ee:
            request = dataclasses.replace(request, link=self._ee)
        return self._start(rid, request, ServoRequest, self._servo_client, servo_goal_from_request, servo=True)

    def _start(self, rid: str, request, request_type, client, to_goal, servo: bool = False) -> MoveHandle:
        state: Dict[str, Any] = {"gh": None, "cancel": False}
        lock = threading.Lock()

        def cancel() -> None:
            with lock:
                state["cancel"] = True
                gh = state["gh"]
            if gh is not None:
                gh.cancel()

        def twist(values) -> None:
            tw, _ = parse_twist(values)
            with lock:
                gh = state["gh"]
            if gh is None:
                raise ValueError(f"servo {rid}: not started")
            self._twist_pub.publish(ServoTwist(goal_id=gh.comm_state_machine.action_goal.goal_id.id,
                                               twist=[float(v) for v in tw]))

        handle = MoveHandle(rid, request, cancel_fn=cancel, twist_fn=twist if servo else None)
        try:
            if not isinstance(request, request_type):
                raise TargetError(f"{'servo' if servo else 'execute'}: expected a {request_type.__name__}, "
                                  f"got {type(request).__name__}")
            goal = to_goal(request.validated())
        except (TargetError, ValueError) as exc:
            handle._finish(self._result(S.ERROR, C.INVALID_INPUT, str(exc)))
            return handle
        if self._closed or not action_server_connected(client):
            handle._finish(self._result(S.ERROR, C.NOT_READY, f"the commander node's action at {self.ns} is not available"))
            return handle
        handle._set_phase(MovePhase.PLANNING if not servo else MovePhase.EXECUTING)

        def on_transition(gh) -> None:
            # DONE = the result has arrived (a terminal status alone may precede it).
            if gh.get_comm_state() == actionlib.CommState.DONE:
                self._finish(rid, handle, gh)

        def on_feedback(_gh, feedback) -> None:
            phase = getattr(feedback, "phase", None)
            if isinstance(phase, str):
                handle._set_phase(MovePhase.STOPPING if phase == "STOPPING" else MovePhase.EXECUTING)
            elif phase == MoveFeedback.EXECUTING:
                handle._set_phase(MovePhase.EXECUTING)
            elif phase == MoveFeedback.PLANNING:
                handle._set_phase(MovePhase.PLANNING)

        with lock:
            gh = client.send_goal(goal, transition_cb=on_transition, feedback_cb=on_feedback)
            state["gh"] = gh
            cancelled = state["cancel"]
        with self._lock:
            self._handles[rid] = (handle, gh)
        if cancelled:
            gh.cancel()
        if gh.get_comm_state() == actionlib.CommState.DONE:  # the result may have arrived before registration
            self._finish(rid, handle, gh)
        return handle

    def _result(self, state, code, message: str, moved: bool = False, planning_time: float = 0.0,
                execution_time: float = 0.0, final=None) -> MoveResult:
        if final is None:
            s = self.joint_states.latest()
            final = None if s is None else tuple(s.position)
        return MoveResult(state, code, message, planning_time, execution_time, moved, final)

    def _finish(self, rid: str, handle: MoveHandle, gh) -> None:
        """Turn the terminal status and result of goal ``gh`` into the handle's MoveResult, once
        this core's joint state is as new as the node's final one (so that what the caller reads
        right after a move is the state the move ended in). Runs off the actionlib thread."""
        with self._lock:
            if self._handles.pop(rid, None) is None and handle.done():
                return
        result = gh.get_result()
        final_time = float(getattr(result, "final_time", 0.0) or 0.0) if result is not None else 0.0

        def finish() -> None:
            if final_time > 0.0:
                if self.joint_states.wait_for_sample(final_time - 1e-6, self.state_sync_timeout) is None:
                    latest = self.joint_states.latest()
                    rospy.logwarn(f"RosCore: joint state still at t = {latest.time if latest else None} "
                                  f"after the move ended at t = {final_time:.3f}")
            handle._finish(self._move_result(gh, result))

        threading.Thread(target=finish, name=f"{rid}-finish", daemon=True).start()

    def _move_result(self, gh, result) -> MoveResult:
        status = gh.get_goal_status()
        text = gh.get_goal_status_text()
        if result is not None and result.state in ("SUCCEEDED", "ABORTED", "ERROR"):
            return self._result(S[result.state], C(int(result.error_code)), result.message, bool(result.moved),
                                float(getattr(result, "planning_time", 0.0)),
                                float(getattr(result, "execution_time", 0.0)),
                                tuple(result.final_joint_positions) or None)
        if status == GoalStatus.RECALLED:
            return self._result(S.ABORTED, C.CANCELLED, "cancelled before the node started it")
        if status == GoalStatus.REJECTED:
            return self._result(S.ERROR, C.INVALID_INPUT, text or "rejected by the commander node")
        return self._result(S.ABORTED, C.INTERNAL,
                            f"the commander node ended the goal (status {status}) without a result: {text}")

    def _watch_moves(self) -> None:
        """End moves whose node has gone away (their result can never arrive)."""
        lost_since: Optional[float] = None
        while not self._closed and not rospy.is_shutdown():
            time.sleep(0.5)
            with self._lock:
                active = list(self._handles.items())
            if not active:
                lost_since = None
                continue
            if action_server_connected(self._move_client):
                lost_since = None
                continue
            lost_since = lost_since or time.monotonic()
            if time.monotonic() - lost_since < self.lost_node_timeout:
                continue
            for rid, (handle, _gh) in active:
                with self._lock:
                    self._handles.pop(rid, None)
                handle._finish(self._result(S.ABORTED, C.EXECUTION_FAILED,
                                            f"lost the commander node {self.ns} for {self.lost_node_timeout:g} s"))


def _shape(name: str, cls, *args):
    try:
        return cls(*args)
    except InvalidInputError as exc:
        raise InvalidInputError(f"object {name!r}: {exc}") from None
    except TypeError as exc:
        raise InvalidInputError(f"object {name!r}: {exc}") from None


def _name(name) -> str:
    return name if isinstance(name, str) else repr(name)


def _floats(values, what: str) -> List[float]:
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what}: {values!r} is not a list of numbers") from None


def _path(path) -> str:
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InvalidInputError(f"named poses file: {path!r} is not a path")
    # The node may run in another directory: a relative path means relative to this process.
    return os.path.abspath(os.fspath(path))
