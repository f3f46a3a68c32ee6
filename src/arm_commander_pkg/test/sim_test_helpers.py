"""Shared by the sim driver's tests (pytest and rostest nodes): paths, a damped-least-squares IK
on Pinocchio (independent of PyBullet and of the planning library), and target poses over
the tank's tiles computed from the cell config."""
from __future__ import annotations

import pathlib
from typing import Optional, Sequence

import numpy as np
import pinocchio as pin

REPO = pathlib.Path(__file__).resolve().parents[3]
URDF = REPO / "urdf" / "ur10_camera.urdf"
CELL_CONFIG = REPO / "config" / "cgras_cell.yaml"
DRIVER_CONFIG = REPO / "config" / "sim_driver.yaml"
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint")
HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
# Camera looking straight down (optical z = -world z), image x along world -y: as at HOME.
LOOK_DOWN = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


class Kinematics:
    """Forward kinematics and DLS inverse kinematics of the URDF's frames with Pinocchio."""

    def __init__(self, urdf_text: Optional[str] = None):
        self.model = pin.buildModelFromXML(urdf_text or URDF.read_text())
        self.data = self.model.createData()
        self.joint_q_index = [self.model.joints[self.model.getJointId(n)].idx_q for n in JOINTS]

    def _q(self, joints: Sequence[float]) -> np.ndarray:
        q = pin.neutral(self.model)
        q[self.joint_q_index] = joints
        return q

    def frame_pose(self, joints: Sequence[float], frame: str) -> np.ndarray:
        """4x4 world pose of `frame` at the joint positions (in JOINTS order)."""
        fid = self.model.getFrameId(frame)
        pin.framesForwardKinematics(self.model, self.data, self._q(joints))
        return self.data.oMf[fid].homogeneous.copy()

    def ik(self, frame: str, target: np.ndarray, seed: Sequence[float], iterations: int = 500,
           damping: float = 1e-3, tolerance: float = 1e-6) -> np.ndarray:
        """Joint positions putting `frame` at the 4x4 `target`, from `seed`; raises if not converged."""
        fid = self.model.getFrameId(frame)
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        q = self._q(seed)
        for _ in range(iterations):
            pin.framesForwardKinematics(self.model, self.data, q)
            error = pin.log6(self.data.oMf[fid].actInv(goal)).vector
            if np.linalg.norm(error) < tolerance:
                return np.array([q[i] for i in self.joint_q_index])
            J = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.LOCAL)
            dq = J.T @ np.linalg.solve(J @ J.T + damping ** 2 * np.eye(6), error)
            dq *= min(1.0, 0.2 / np.max(np.abs(dq)))  # small steps stay on the seed's IK branch
            q = pin.integrate(self.model, q, dq)
        raise RuntimeError(f"IK for {frame} did not converge (error {np.linalg.norm(error):.2e})")


def pose(rotation: np.ndarray, position: Sequence[float]) -> np.ndarray:
    """4x4 transform."""
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = position
    return T


def camera_over_tile(cell, tile_x: int, tile_y: int, height: float) -> np.ndarray:
    """Camera pose `height` above the centre of a tile (true tank pose), looking straight down."""
    tile = cell.tile_centre_in_world(tile_x, tile_y, use_true_pose=True)
    return pose(LOOK_DOWN, tile[:3, 3] + np.array([0.0, 0.0, height]))


def travel_time(q0: Sequence[float], q1: Sequence[float], speed: float = 0.5) -> float:
    """Duration for a cubic move q0 -> q1 whose peak joint speed (1.5 x mean) is `speed` rad/s."""
    return max(0.5, 1.5 * float(np.max(np.abs(np.asarray(q1) - np.asarray(q0)))) / speed)
