"""Custom-frame services of the commander node (add, update, remove, list) and the frame-pose
query (any frame in any reference frame, at the current joint state or at given joints).

Custom frames are broadcast on /tf by the node's FrameBroadcaster, so moves and other nodes can
use them; the cell's frames (e.g. ``fixture``) cannot be changed as custom frames: ``~frames/set_cell_frame``
moves one with the cell objects that belong to it (calibration). Every frame placement is
confined to the commander's workspace bound (``MoveGroup.bound``: the robot config's
``workspace_bound`` or the reach-based default); a frame outside it is refused naming the
position and the bound, and nothing changes. A frame added or updated with a ``velocity`` moves
(:mod:`arm_commander.moves.frame_motion`): from its pose at ``stamp`` (robot time; 0 = now) on.
"""
from __future__ import annotations

import rospy
from arm_commander_pkg.msg import CustomFrame
from arm_commander_pkg.srv import (
    AddCustomFrame,
    AddCustomFrameResponse,
    GetFramePose,
    GetFramePoseResponse,
    ListCustomFrames,
    ListCustomFramesResponse,
    RemoveCustomFrame,
    RemoveCustomFrameResponse,
    SetCellFramePose,
    SetCellFramePoseResponse,
    UpdateCustomFrame,
    UpdateCustomFrameResponse,
)

from arm_commander.planning.errors import InvalidInputError
from arm_commander.ros.convert import matrix_from_pose, pose_stamped
from arm_commander.ros.errors import service_handler
from arm_commander.ros.node.group_services import GroupServices
from arm_commander.validation.checks import finite_vector


class FrameServices(GroupServices):
    """The frame services over one MoveGroup (see GroupServices for the arguments)."""

    def _advertise(self, names: dict) -> list:
        return [
            rospy.Service(names["add_frame"], AddCustomFrame, self.add_frame),
            rospy.Service(names["update_frame"], UpdateCustomFrame, self.update_frame),
            rospy.Service(names["remove_frame"], RemoveCustomFrame, self.remove_frame),
            rospy.Service(names["list_frames"], ListCustomFrames, self.list_frames),
            rospy.Service(names["get_frame_pose"], GetFramePose, self.get_frame_pose),
            rospy.Service(names["set_cell_frame"], SetCellFramePose, self.set_cell_frame),
        ]

    @service_handler(AddCustomFrameResponse, "add custom frame")
    def add_frame(self, req):
        f = req.frame
        pose = matrix_from_pose(f.pose.pose, f"custom frame {f.name!r} pose")
        self._change(self.group.add_custom_frame, f.name, pose, f.pose.header.frame_id or None,
                     self.current_q_or_none(), **_motion(req))
        return {"message": f"custom frame {f.name!r} added"}

    @service_handler(UpdateCustomFrameResponse, "update custom frame")
    def update_frame(self, req):
        pose = matrix_from_pose(req.pose, f"custom frame {req.name!r} pose") if req.set_pose else None
        self._change(self.group.update_custom_frame, req.name, pose, req.parent_frame or None,
                     self.current_q_or_none(), **_motion(req))
        return {"message": f"custom frame {req.name!r} updated"}

    @service_handler(RemoveCustomFrameResponse, "remove custom frame")
    def remove_frame(self, req):
        self._change(self.group.remove_custom_frame, req.name)
        return {"message": f"custom frame {req.name!r} removed"}

    @service_handler(SetCellFramePoseResponse, "set cell frame pose")
    def set_cell_frame(self, req):
        pose = matrix_from_pose(req.pose.pose, f"cell frame {req.name!r} pose")
        self._change(self.group.set_cell_frame_pose, req.name, pose, req.pose.header.frame_id or None,
                     self.current_q())
        return {"message": f"cell frame {req.name!r} moved"}

    @service_handler(ListCustomFramesResponse, "list custom frames")
    def list_frames(self, _req):
        with self.lock:
            own = set(self.group.custom_frame_names())
            frames, cell = [], []
            for name in self.group.frames.custom_names():
                parent, pose = self.group.custom_frame(name)
                frames.append(CustomFrame(name=name, pose=pose_stamped(pose, parent)))
                if name not in own:
                    cell.append(name)
            everything = list(self.group.frame_names())
        return {"frames": frames, "cell_frames": cell, "all_frames": everything}

    @service_handler(GetFramePoseResponse, "frame pose")
    def get_frame_pose(self, req):
        # One value per planning joint: a short or long vector is refused even when the frame
        # does not depend on the joints (world), rather than answered as if it were right.
        names = list(self.group.robot.joint_names)
        q = (finite_vector(list(req.joint_positions), len(names), "joint_positions", error=InvalidInputError,
                           what=f"joint values {names}")
             if len(req.joint_positions) else self.current_q())
        reference = req.reference_frame or None
        T = self.group.frame_pose(req.frame, reference, q)
        return {"pose": pose_stamped(T, reference or self.group.planning_frame, rospy.Time.now()),
                "joint_positions": [float(v) for v in q]}


def _motion(req) -> dict:
    """velocity= and stamp= of an add/update request ([] velocity: none / unchanged; 0 stamp: now)."""
    return {"velocity": list(req.velocity) if len(req.velocity) else None,
            "stamp": float(req.stamp) if req.stamp != 0.0 else None}
