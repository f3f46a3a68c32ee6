"""Named-pose services of the commander node: list, add (or replace), remove, save to and load
from YAML. The default file is the node's ``named_poses_file`` parameter (loaded at start).

Save and load take a path from the caller, so both confine it to the node's allowed directories
(``~named_poses_dirs``; symlinks and ``..`` resolved first; a relative path lands in the first
directory) plus the ``named_poses_file`` itself. Save writes atomically, leaves no temporary file
on failure and replaces only an existing named-pose file (never a robot config or any other
file: remove it or choose another name). Load reads regular, size-bounded files only (a FIFO or
``/dev/null`` is refused without blocking), validates every entry before applying any, and
refuses ``replace`` from a file without poses.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np
import rospy
from arm_commander_pkg.msg import NamedPose
from arm_commander_pkg.srv import (
    AddNamedPose,
    AddNamedPoseResponse,
    ListNamedPoses,
    ListNamedPosesResponse,
    LoadNamedPoses,
    LoadNamedPosesResponse,
    RemoveNamedPose,
    RemoveNamedPoseResponse,
    SaveNamedPoses,
    SaveNamedPosesResponse,
)

from arm_commander.planning.errors import InvalidInputError
from arm_commander.ros.convert import joint_vector
from arm_commander.ros.errors import service_handler
from arm_commander.validation.safe_files import AllowedDirs


class NamedPoseServices:
    """The named-pose services over a MoveGroup's NamedPoses."""

    def __init__(self, names: dict, group, current_q: Callable[[], np.ndarray], default_file: Optional[str],
                 allowed: AllowedDirs):
        self.poses = group.named_poses
        self.joint_names = tuple(group.robot.joint_names)
        self.current_q = current_q
        self.default_file = default_file or None
        self.allowed = allowed
        self.services = [
            rospy.Service(names["list_named_poses"], ListNamedPoses, self.list_poses),
            rospy.Service(names["add_named_pose"], AddNamedPose, self.add_pose),
            rospy.Service(names["remove_named_pose"], RemoveNamedPose, self.remove_pose),
            rospy.Service(names["save_named_poses"], SaveNamedPoses, self.save),
            rospy.Service(names["load_named_poses"], LoadNamedPoses, self.load),
        ]

    def _path(self, path: str) -> str:
        path = path or self.default_file
        if not path:
            raise InvalidInputError("no file given and the node has no named_poses_file parameter")
        return path

    @service_handler(ListNamedPosesResponse, "list named poses")
    def list_poses(self, _req):
        out = []
        for name, values in self.poses.as_dict().items():
            out.append(NamedPose(name=name, joint_names=list(values), positions=[float(v) for v in values.values()]))
        return {"poses": out}

    @service_handler(AddNamedPoseResponse, "add named pose")
    def add_pose(self, req):
        p = req.pose
        if len(p.positions) == 0:
            values = self.current_q()
        elif len(p.joint_names) == 0:
            values = [float(v) for v in p.positions]
        else:
            # Refuses unknown, repeated and missing joints, naming them.
            values = joint_vector(p.joint_names, p.positions, self.joint_names, f"named pose {p.name!r}")
        if not req.overwrite and p.name in self.poses:
            raise InvalidInputError(f"named pose {p.name!r} already exists (set overwrite to replace it)")
        self.poses.add(p.name, list(values))
        return {"message": f"named pose {p.name!r} = {np.round(self.poses.values(p.name), 6).tolist()}"}

    @service_handler(RemoveNamedPoseResponse, "remove named pose")
    def remove_pose(self, req):
        self.poses.remove(req.name)
        return {"message": f"named pose {req.name!r} removed"}

    @service_handler(SaveNamedPosesResponse, "save named poses")
    def save(self, req):
        path = self.poses.save(self._path(req.path), allowed=self.allowed)
        return {"path": path, "message": f"{len(self.poses.names())} named pose(s) written to {path}"}

    @service_handler(LoadNamedPosesResponse, "load named poses")
    def load(self, req):
        path = self.allowed.resolve(self._path(req.path), what="named poses file", error=InvalidInputError)
        names = self.poses.load(path, bool(req.replace), allowed=self.allowed)
        return {"names": names, "message": f"{len(names)} named pose(s) loaded from {path}"}
