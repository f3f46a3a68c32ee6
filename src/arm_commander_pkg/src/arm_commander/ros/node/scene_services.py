"""Planning-scene services of the commander node: add / move / remove / list / get objects
(box, sphere, cylinder, mesh), attach / detach to a link, reset the world, workspace walls.

Each service is a thin translation to a MoveGroup call; the move group validates (names,
shapes, NaN, frames) and leaves the scene unchanged on error, and the answer carries the error
code and the message naming the value. After every change the node's ``changed`` callback
re-broadcasts /tf, the frame registry and the markers.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import rospy
from arm_commander_pkg.msg import SceneObject
from arm_commander_pkg.srv import (
    AddSceneObject,
    AddSceneObjectResponse,
    AttachSceneObject,
    AttachSceneObjectResponse,
    DetachSceneObject,
    DetachSceneObjectResponse,
    GetSceneObject,
    GetSceneObjectResponse,
    ListSceneObjects,
    ListSceneObjectsResponse,
    MoveSceneObject,
    MoveSceneObjectResponse,
    RemoveSceneObject,
    RemoveSceneObjectResponse,
    SetWorkspaceWalls,
    SetWorkspaceWallsResponse,
)
from std_srvs.srv import Trigger, TriggerResponse

from arm_commander.api.core import SceneObjectInfo
from arm_commander.moves.scene_colours import SceneColours
from arm_commander.planning.collision import Box, Cylinder, Mesh, Sphere
from arm_commander.planning.errors import InvalidInputError
from arm_commander.ros.action_util import guarded_service
from arm_commander.ros.convert import matrix_from_pose, pose_stamped
from arm_commander.ros.errors import service_handler
from arm_commander.ros.node.group_services import GroupServices
from arm_commander.ros.scene_convert import SHAPE_TYPES, TYPE_OF_SHAPE
from arm_commander.validation.package_paths import resolve_resource_path


def resolve_mesh_path(path: str) -> str:
    """A file path of a ``package://pkg/rel`` URL, a ``file://`` URL or a plain path."""
    return resolve_resource_path(path, "mesh path", error=InvalidInputError)


def shape_from_msg(obj: SceneObject):
    """The planning-library shape of a SceneObject message (InvalidInputError naming the object)."""
    name, dims = obj.name, [float(v) for v in obj.dimensions]
    try:
        if obj.type == SceneObject.BOX:
            if len(dims) != 3:
                raise InvalidInputError(f"box size: expected 3 edge lengths [x, y, z], got {dims}")
            return Box(tuple(dims))
        if obj.type == SceneObject.SPHERE:
            if len(dims) != 1:
                raise InvalidInputError(f"sphere: expected dimensions [radius], got {dims}")
            return Sphere(dims[0])
        if obj.type == SceneObject.CYLINDER:
            if len(dims) != 2:
                raise InvalidInputError(f"cylinder: expected dimensions [radius, length], got {dims}")
            return Cylinder(dims[0], dims[1])
        if obj.type == SceneObject.MESH:
            scale = tuple(float(v) for v in obj.mesh_scale) if len(obj.mesh_scale) else (1.0, 1.0, 1.0)
            return Mesh(resolve_mesh_path(obj.mesh_path), scale, bool(obj.convex))
    except InvalidInputError as exc:
        raise InvalidInputError(f"object {name!r}: {exc}") from None
    known = ", ".join(f"{k}={v}" for k, v in SHAPE_TYPES.items())
    raise InvalidInputError(f"object {name!r}: type {obj.type} is not a shape type ({known})")


def object_msg(info: SceneObjectInfo, pose: np.ndarray, frame: str, touch_links=(), rgba=None) -> SceneObject:
    """The SceneObject message of a move group's SceneObjectInfo, with ``pose`` in ``frame``."""
    msg = SceneObject(name=info.name, type=TYPE_OF_SHAPE.get(info.shape, 0), pose=pose_stamped(pose, frame),
                      attached_link=info.attached_to or "", touch_links=list(touch_links),
                      baseline=bool(info.baseline), rgba=list(rgba or ()))
    if info.shape == "mesh":
        msg.mesh_path = info.mesh_path or ""
        msg.mesh_scale = [float(v) for v in info.dimensions]
    else:
        msg.dimensions = [float(v) for v in info.dimensions]
    return msg


class SceneServices(GroupServices):
    """The scene services over one MoveGroup (see GroupServices for the arguments; ``colours``:
    the display colours the node's markers draw, shared with them)."""

    def __init__(self, *args, colours: Optional[SceneColours] = None) -> None:
        self.colours = colours if colours is not None else SceneColours()
        super().__init__(*args)

    def _advertise(self, names: dict) -> list:
        return [
            rospy.Service(names["add_object"], AddSceneObject, self.add_object),
            rospy.Service(names["move_object"], MoveSceneObject, self.move_object),
            rospy.Service(names["remove_object"], RemoveSceneObject, self.remove_object),
            rospy.Service(names["clear_objects"], Trigger, self.clear_objects),
            rospy.Service(names["list_objects"], ListSceneObjects, self.list_objects),
            rospy.Service(names["get_object"], GetSceneObject, self.get_object),
            rospy.Service(names["attach_object"], AttachSceneObject, self.attach_object),
            rospy.Service(names["detach_object"], DetachSceneObject, self.detach_object),
            rospy.Service(names["set_workspace_walls"], SetWorkspaceWalls, self.set_workspace_walls),
            rospy.Service(names["clear_workspace_walls"], Trigger, self.clear_workspace_walls),
        ]

    @service_handler(AddSceneObjectResponse, "add object")
    def add_object(self, req):
        obj = req.object
        shape = shape_from_msg(obj)
        pose = matrix_from_pose(obj.pose.pose, f"object {obj.name!r} pose")
        rgba = self.colours.check(list(obj.rgba) or None, f"object {obj.name!r} rgba", error=InvalidInputError)
        q = self.current_q()

        def add() -> None:   # the colour only once the object is in (a refused add changes nothing)
            self.group.add_object(obj.name, shape, pose, obj.pose.header.frame_id or None, q)
            self.colours.set_object(obj.name, rgba)
        self._change(add)
        return {"message": f"added {SHAPE_TYPES[obj.type]} {obj.name!r}"}

    @service_handler(MoveSceneObjectResponse, "move object")
    def move_object(self, req):
        pose = matrix_from_pose(req.pose.pose, f"object {req.name!r} pose")
        self._change(self.group.move_object, req.name, pose, req.pose.header.frame_id or None, self.current_q())
        return {"message": f"moved {req.name!r}"}

    @service_handler(RemoveSceneObjectResponse, "remove object")
    def remove_object(self, req):
        self._change(self.group.remove_object, req.name)
        return {"message": f"removed {req.name!r}"}

    @guarded_service(TriggerResponse, "commander: reset world")
    def clear_objects(self, _req) -> TriggerResponse:
        try:
            with self.lock:
                names = self.group.object_names()
                self.group.clear_objects()
        except Exception as exc:  # answer, never raise into rospy
            return TriggerResponse(success=False, message=f"reset world: {exc}")
        self.changed()
        return TriggerResponse(success=True, message=f"removed {len(names)} object(s): {names}")

    @service_handler(ListSceneObjectsResponse, "list objects")
    def list_objects(self, _req):
        q = self.current_q()
        frame = self.group.planning_frame
        objects = []
        with self.lock:
            attached = self.group.scene.attached_objects
            names = self.group.baseline_object_names() + self.group.object_names()
            for name in names:
                info = self.group.get_object(name, q)
                touch = attached[name].allowed_links if name in attached else ()
                objects.append(object_msg(info, info.pose, frame, touch, self.colours.object(name)))
            walls = self.group.workspace_walls()
        out = {"frame": frame, "objects": objects, "has_workspace_walls": walls is not None}
        if walls is not None:
            out["walls_minimum"], out["walls_maximum"] = list(walls[0]), list(walls[1])
        return out

    @service_handler(GetSceneObjectResponse, "get object")
    def get_object(self, req):
        q = self.current_q()
        with self.lock:
            info = self.group.get_object(req.name, q)
            frame = req.frame or self.group.planning_frame
            pose = info.pose if frame == self.group.planning_frame else \
                np.linalg.inv(self.group.frame_pose(frame, None, q)) @ info.pose
            attached = self.group.scene.attached_objects
            touch = attached[req.name].allowed_links if req.name in attached else ()
        return {"object": object_msg(info, pose, frame, touch, self.colours.object(req.name))}

    @service_handler(AttachSceneObjectResponse, "attach object")
    def attach_object(self, req):
        self._change(self.group.attach_object, req.name, req.link or None, tuple(req.touch_links), self.current_q())
        return {"message": f"attached {req.name!r} to {req.link or self.group.end_effector_link!r}"}

    @service_handler(DetachSceneObjectResponse, "detach object")
    def detach_object(self, req):
        self._change(self.group.detach_object, req.name, self.current_q())
        return {"message": f"detached {req.name!r}"}

    @service_handler(SetWorkspaceWallsResponse, "set workspace walls")
    def set_workspace_walls(self, req):
        rgba = self.colours.check(list(req.rgba) or None, "workspace walls rgba", error=InvalidInputError)

        def set_walls() -> None:
            self.group.set_workspace_walls(list(req.minimum), list(req.maximum))
            self.colours.set_walls(rgba)
        self._change(set_walls)
        return {"message": f"workspace walls [{list(req.minimum)}, {list(req.maximum)}]"}

    @guarded_service(TriggerResponse, "commander: clear workspace walls")
    def clear_workspace_walls(self, _req) -> TriggerResponse:
        try:
            with self.lock:
                self.group.clear_workspace_walls()
        except Exception as exc:
            return TriggerResponse(success=False, message=f"clear workspace walls: {exc}")
        self.changed()
        return TriggerResponse(success=True, message="workspace walls removed")
