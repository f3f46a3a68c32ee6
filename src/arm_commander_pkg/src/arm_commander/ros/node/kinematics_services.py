"""Kinematics services of the commander node: forward and inverse kinematics, state validity
in the planning scene, and the robot description (planning group, frames, limits).

The IK is the planning library's (closed form for UR arms, numerical otherwise), optionally
restricted to states valid in the current planning scene. Each call is short (milliseconds) and
runs in the service thread; long plans run in the worker process and never block these.
"""
from __future__ import annotations

import json
from typing import Callable

import numpy as np
import rospy
from arm_commander_pkg.srv import (
    CheckStateValidity,
    CheckStateValidityResponse,
    ComputeFK,
    ComputeFKResponse,
    ComputeIK,
    ComputeIKResponse,
    GetRobotInfo,
    GetRobotInfoResponse,
)

from arm_commander.planning.errors import InvalidInputError
from arm_commander.planning.kinematics import solve_ik
from arm_commander.ros.convert import joint_vector, matrix_from_pose, pose_stamped
from arm_commander.ros.errors import service_handler
from arm_commander.validation.checks import finite_vector


class KinematicsServices:
    """FK / IK / validity / robot-info services over one MoveGroup."""

    def __init__(self, names: dict, group, current_q: Callable[[], np.ndarray], lock, extra_info: Callable[[], dict]):
        self.group = group
        self.robot = group.robot
        self.current_q = current_q
        self.lock = lock
        self.extra_info = extra_info
        self.services = [
            rospy.Service(names["compute_fk"], ComputeFK, self.compute_fk),
            rospy.Service(names["compute_ik"], ComputeIK, self.compute_ik),
            rospy.Service(names["check_state_validity"], CheckStateValidity, self.check_state_validity),
            rospy.Service(names["get_robot_info"], GetRobotInfo, self.get_robot_info),
        ]

    def _configuration(self, joint_names, positions) -> np.ndarray:
        if len(positions) == 0:
            return self.current_q()
        if len(joint_names) == 0:
            return finite_vector(list(positions), self.robot.nq, "positions", error=InvalidInputError,
                                 what=f"joint values {list(self.robot.joint_names)}")
        # Refuses unknown, repeated and missing joints, naming them.
        return joint_vector(joint_names, positions, self.robot.joint_names, "positions")

    @service_handler(ComputeFKResponse, "forward kinematics")
    def compute_fk(self, req):
        q = self._configuration(req.joint_names, req.positions)
        T = self.group.forward_kinematics(q, req.link or None, req.frame or None, self.current_q())
        return {"pose": pose_stamped(T, req.frame or self.group.planning_frame, rospy.Time.now())}

    @service_handler(ComputeIKResponse, "inverse kinematics")
    def compute_ik(self, req):
        link = req.link or self.group.end_effector_link
        T_in = matrix_from_pose(req.pose.pose, "pose")
        frame = req.pose.header.frame_id or None
        q_now = self.current_q()
        seed = (finite_vector(list(req.seed), self.robot.nq, "seed", error=InvalidInputError)
                if len(req.seed) else q_now)
        with self.lock:
            T = self.group.frames.to_planning(T_in, frame, q_now) if frame else T_in
            scene = self.group.scene.copy() if req.avoid_collisions else None
        validity = scene.is_state_valid if scene is not None else None
        result = solve_ik(self.robot, T, link, seed, validity)
        q = result.raise_for_status()
        return {"joint_names": list(self.robot.joint_names), "positions": [float(v) for v in q],
                "message": f"{result.solver} solution for {link}"}

    @service_handler(CheckStateValidityResponse, "state validity")
    def check_state_validity(self, req):
        q = self._configuration(req.joint_names, req.positions)
        validity = self.group.state_validity(q)
        return {"valid": bool(validity.valid), "message": validity.describe(),
                "colliding_pairs": [f"{a}|{b}" for a, b in validity.colliding_pairs],
                "limit_violations": list(validity.limit_violations)}

    @service_handler(GetRobotInfoResponse, "robot info")
    def get_robot_info(self, _req):
        info = dict(self.group.info())
        info.update(self.extra_info())
        return {"robot_name": self.robot.model.name, "planning_frame": self.group.planning_frame,
                "end_effector_link": self.group.end_effector_link,
                "joint_names": list(self.robot.joint_names),
                "lower_limits": [float(v) for v in self.robot.lower],
                "upper_limits": [float(v) for v in self.robot.upper],
                "link_names": list(self.robot.link_names),
                "info_json": json.dumps(info, default=str)}
