"""Spheres covering a robot's collision geometry, for cheap arm-to-arm distance checks.

:class:`SphereModel` turns every collision primitive of a robot's URDF into a few spheres fixed
to the primitive's joint: a sphere is itself; a cylinder becomes a chain of spheres along its
axis (radius sqrt(r^2 + (h/2)^2) per segment of length h <= r); a box (and anything else: a mesh,
a capsule, by its local bounding box) becomes a grid of cells, each covered by the sphere through
the cell's corners. Every radius then grows by ``margin``. The cover is conservative: every point
of the collision geometry lies inside a sphere.

The centres come out in the robot model's base frame (``world`` for the prefixed robots of a
shared cell, where the base pose is in the URDF), or in a further frame given by ``base_pose``
(a plain robot placed by hand). ROS-free; the model is immutable and thread-safe (FK uses the
robot model's per-thread data).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from arm_commander.planning.errors import InvalidInputError, ModelError
from arm_commander.validation.checks import finite_float

__all__ = ["SphereModel"]

#: A box is never split into more cells than this (a large flat plate stays a handful of spheres).
MAX_CELLS_PER_BOX = 64


@dataclass(frozen=True)
class _Primitive:
    joint: int             # Pinocchio joint index the geometry moves with (0: fixed to the base)
    link: str
    placement: np.ndarray  # 4x4 pose of the geometry in the joint frame


def _box_cells(size: np.ndarray) -> Tuple[np.ndarray, float]:
    """Centres (k, 3) of a grid over a box of ``size`` centred at the origin, and the radius
    of the sphere through a cell's corners."""
    size = np.maximum(np.asarray(size, dtype=float), 1e-6)
    ordered = np.sort(size)
    edge = max(ordered[0], ordered[1] / 2.0, ordered[2] / 8.0)
    n = np.maximum(1, np.ceil(size / edge - 1e-9)).astype(int)
    while int(np.prod(n)) > MAX_CELLS_PER_BOX:
        n = np.maximum(1, np.ceil(n / 2)).astype(int)
    cell = size / n
    axes = [(np.arange(k) + 0.5) * c - s / 2 for k, c, s in zip(n, cell, size, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid, float(np.linalg.norm(cell) / 2.0)


def _primitive_spheres(geometry) -> List[Tuple[np.ndarray, float]]:
    """(centre in the geometry frame, radius) covering one coal geometry."""
    import coal

    if isinstance(geometry, coal.Sphere):
        return [(np.zeros(3), float(geometry.radius))]
    if isinstance(geometry, coal.Cylinder):
        r, length = float(geometry.radius), 2.0 * float(geometry.halfLength)
        n = max(1, math.ceil(length / max(r, 1e-6) - 1e-9))
        h = length / n
        radius = math.hypot(r, h / 2.0)
        return [(np.array([0.0, 0.0, (i + 0.5) * h - length / 2.0]), radius) for i in range(n)]
    if isinstance(geometry, coal.Box):
        centres, radius = _box_cells(2.0 * np.asarray(geometry.halfSide, dtype=float))
        return [(c, radius) for c in centres]
    geometry.computeLocalAABB()
    lo, hi = np.asarray(geometry.aabb_local.min_, dtype=float), np.asarray(geometry.aabb_local.max_, dtype=float)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ModelError(f"collision geometry {type(geometry).__name__}: no finite bounding box")
    centres, radius = _box_cells(hi - lo)
    mid = (lo + hi) / 2.0
    return [(c + mid, radius) for c in centres]


class SphereModel:
    """Spheres covering a robot's collision geometry (see the module docstring).

    Attributes: ``robot`` (the RobotModel), ``links`` (link name per sphere), ``radii`` (n,),
    ``margin``, ``base_pose`` (4x4 placing the robot's base frame in the world frame).
    """

    def __init__(self, robot, joints: np.ndarray, local: np.ndarray, radii: np.ndarray,
                 links: Tuple[str, ...], margin: float, base_pose: np.ndarray) -> None:
        """Use :meth:`from_robot`; this constructor trusts its arguments."""
        self.robot = robot
        self._joints = joints
        self._local = local            # (n, 4) homogeneous centres in their joint frames
        self.radii = radii
        self.radii.setflags(write=False)
        self.links = links
        self.margin = margin
        self.base_pose = base_pose
        self.base_pose.setflags(write=False)
        self._groups = [(j, np.flatnonzero(joints == j)) for j in np.unique(joints)]
        self.labels = tuple(f"{link}/{k}" for k, link in enumerate(links))

    @classmethod
    def from_robot(cls, robot_model, margin: float = 0.02, base_pose: Optional[np.ndarray] = None) -> "SphereModel":
        """The sphere cover of ``robot_model``'s URDF collision geometry, radii + ``margin`` [m].

        ``base_pose``: 4x4 pose of the robot's base frame in the world frame (default identity:
        prefixed robots carry their base pose in the URDF). Raises ModelError when the URDF has
        no collision geometry, InvalidInputError on a bad margin or pose.
        """

        from arm_commander.planning.collision.coal_backend import collision_geometry

        margin = finite_float(margin, "sphere model margin", error=InvalidInputError, non_negative=True)
        T = np.eye(4) if base_pose is None else np.array(base_pose, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidInputError(f"sphere model base_pose: expected a finite 4x4 matrix, got shape {T.shape}")
        model = robot_model.model
        geometry = collision_geometry(robot_model)
        joints: List[int] = []
        local: List[np.ndarray] = []
        radii: List[float] = []
        links: List[str] = []
        for obj in geometry.geometryObjects:
            prim = _Primitive(int(obj.parentJoint), model.frames[obj.parentFrame].name, obj.placement.homogeneous)
            for centre, radius in _primitive_spheres(obj.geometry):
                joints.append(prim.joint)
                local.append(prim.placement @ np.append(centre, 1.0))
                radii.append(radius + margin)
                links.append(prim.link)
        if not joints:
            raise ModelError(f"{robot_model.urdf_path}: no collision geometry to cover with spheres")
        return cls(robot_model, np.array(joints), np.array(local), np.array(radii), tuple(links), margin, T)

    def __len__(self) -> int:
        return len(self.radii)

    def __repr__(self) -> str:
        return f"SphereModel({len(self)} spheres over {len(set(self.links))} links, margin={self.margin})"

    def centres(self, q) -> np.ndarray:
        """Sphere centres (n, 3) in the world frame at configuration ``q``."""
        import pinocchio as pin

        q = self.robot.check_configuration(q)
        data = self.robot.workspace()
        pin.forwardKinematics(self.robot.model, data, q)
        out = np.empty((len(self.radii), 3))
        for joint, idx in self._groups:
            M = self.base_pose @ data.oMi[int(joint)].homogeneous
            out[idx] = (self._local[idx] @ M.T)[:, :3]
        return out

    def centres_many(self, Q) -> np.ndarray:
        """Sphere centres (m, n, 3) at each configuration of ``Q`` (m, nq)."""
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.robot.nq:
            raise InvalidInputError(f"centres_many: expected an (m, {self.robot.nq}) array, got shape {Q.shape}")
        return np.stack([self.centres(q) for q in Q]) if len(Q) else np.zeros((0, len(self.radii), 3))
