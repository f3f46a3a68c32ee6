"""The PyBullet backend: a private PyBullet DIRECT client holds the robot and the world."""
from __future__ import annotations

import math
from typing import Sequence, Tuple

import numpy as np

from arm_commander.geometry import transforms as tf
from arm_commander.planning.collision.base import CollisionBackend, allowed
from arm_commander.planning.collision.shapes import (
    AttachedBody,
    Box,
    Contact,
    Cylinder,
    DistanceResult,
    Shape,
    Sphere,
    WorkspaceBounds,
    WorldBody,
    bound_body_names,
)
from arm_commander.planning.errors import ModelError, UnknownNameError

__all__ = ["PyBulletBackend"]


# ----------------------------------------------------------------------------------------------
# PyBullet DIRECT
# ----------------------------------------------------------------------------------------------

class PyBulletBackend(CollisionBackend):
    """The same checks in a private PyBullet DIRECT client (Bullet's narrow phase).

    Kept so the choice of coal stays measurable (``bench/planning.py``); it implements every
    query. Joints outside the planning group stay at 0. Attached objects are separate bodies
    moved to their link's pose (from Pinocchio FK) before each check. Workspace bounds are
    checked on the Bullet AABBs of the moving links and attached bodies (conservative).
    """

    name = "pybullet"

    def __init__(self, robot, acm=None) -> None:
        super().__init__(robot, acm)
        import pybullet as pb

        self._pb = pb
        self._client = pb.connect(pb.DIRECT)
        cid = self._client
        try:
            self._robot_id = pb.loadURDF(robot.urdf_path, useFixedBase=True,
                                         flags=pb.URDF_USE_SELF_COLLISION, physicsClientId=cid)
        except Exception as exc:
            pb.disconnect(cid)
            raise ModelError(f"{robot.urdf_path}: PyBullet cannot load it: {exc}") from exc
        # Bullet reports contact points up to its contact-breaking threshold (positive
        # distances too); queries keep the overlapping ones. (Setting the threshold to 0 makes
        # Bullet miss deep penetrations, so it stays at its default.)
        n_joints = pb.getNumJoints(self._robot_id, physicsClientId=cid)
        info = [pb.getJointInfo(self._robot_id, j, physicsClientId=cid) for j in range(n_joints)]
        joint_index = {i[1].decode(): i[0] for i in info}
        self._link_index = {pb.getBodyInfo(self._robot_id, physicsClientId=cid)[0].decode(): -1}
        self._link_index.update({i[12].decode(): i[0] for i in info})
        self._index_link = {v: k for k, v in self._link_index.items()}
        parent = {i[0]: i[16] for i in info}
        missing = [n for n in robot.joint_names if n not in joint_index]
        if missing:
            raise ModelError(f"{robot.urdf_path}: PyBullet model lacks joints {missing}")
        self._joints = [joint_index[n] for n in robot.joint_names]
        moving_joints = set(self._joints)

        def moved(link: int) -> bool:  # does a planning joint lie between the root and this link?
            while link != -1:
                if link in moving_joints:
                    return True
                link = parent[link]
            return False

        def body(link: int) -> int:  # the nearest link at or above whose joint moves (the rigid body)
            while link != -1 and info[link][2] == pb.JOINT_FIXED:
                link = parent[link]
            return link

        geometry_links = []
        for link_name, idx in self._link_index.items():
            if pb.getCollisionShapeData(self._robot_id, idx, physicsClientId=cid):
                geometry_links.append(link_name)
        self._links = tuple(geometry_links)
        self._moving = tuple(name for name in geometry_links if moved(self._link_index[name]))
        self._rigid_body = {name: body(self._link_index[name]) for name in geometry_links}
        # Self-collision filter: Bullet checks every link pair of a multibody with the
        # self-collision flag; turn off the pairs we do not check (rigid together or ACM-allowed).
        self._self_filter_applied: set[frozenset] = set()
        self._objects: dict[str, int] = {}
        self._attached: list[Tuple[AttachedBody, int, int]] = []   # (body, multibody id, frame id)
        self._bounds: WorkspaceBounds | None = None
        self._pin_data = robot.model.createData()
        self.rebuild((), (), None, acm)

    def __del__(self) -> None:  # a DIRECT client is a whole physics world: free it
        try:
            self._pb.disconnect(self._client)
        except Exception:
            pass

    @property
    def robot_links(self) -> Tuple[str, ...]:
        return self._links

    @property
    def moving_links(self) -> Tuple[str, ...]:
        return self._moving

    def _shape(self, shape: Shape) -> int:
        pb, cid = self._pb, self._client
        if isinstance(shape, Box):
            return pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in shape.size], physicsClientId=cid)
        if isinstance(shape, Sphere):
            return pb.createCollisionShape(pb.GEOM_SPHERE, radius=shape.radius, physicsClientId=cid)
        if isinstance(shape, Cylinder):
            return pb.createCollisionShape(pb.GEOM_CYLINDER, radius=shape.radius, height=shape.length,
                                           physicsClientId=cid)
        flags = 0 if shape.convex else pb.GEOM_FORCE_CONCAVE_TRIMESH
        return pb.createCollisionShape(pb.GEOM_MESH, fileName=shape.path, meshScale=list(shape.scale),
                                       flags=flags, physicsClientId=cid)

    @staticmethod
    def _pos_quat(pose: np.ndarray):
        return list(pose[:3, 3]), list(tf.matrix_to_quaternion(pose[:3, :3]))

    def rebuild(self, world: Sequence[WorldBody], attached: Sequence[AttachedBody],
                bounds: WorkspaceBounds | None, acm=None) -> None:
        pb, cid, rid = self._pb, self._client, self._robot_id
        if acm is not None:
            self.acm = acm
        for uid in list(self._objects.values()) + [a[1] for a in self._attached]:
            pb.removeBody(uid, physicsClientId=cid)
        self._objects, self._attached, self._bounds = {}, [], bounds
        # Robot self pairs.
        for i, a in enumerate(self._links):
            for b in self._links[i + 1:]:
                skip = self._rigid_body[a] == self._rigid_body[b] or allowed(self.acm, a, b)
                pb.setCollisionFilterPair(rid, rid, self._link_index[a], self._link_index[b], int(not skip),
                                          physicsClientId=cid)
        static_links = [name for name in self._links if name not in self._moving]
        for w in world:
            pos, quat = self._pos_quat(w.pose)
            uid = pb.createMultiBody(0, self._shape(w.shape), basePosition=pos, baseOrientation=quat,
                                     physicsClientId=cid)
            self._objects[w.name] = uid
            for link in self._links:
                skip = link in static_links or allowed(self.acm, link, w.name)
                pb.setCollisionFilterPair(rid, uid, self._link_index[link], -1, int(not skip), physicsClientId=cid)
        for a in attached:
            frame_id = self.robot.model.getFrameId(a.link)
            if frame_id >= len(self.robot.model.frames):
                raise UnknownNameError("link", a.link, tuple(self._link_index))
            uid = pb.createMultiBody(0, self._shape(a.shape), physicsClientId=cid)
            self._attached.append((a, uid, frame_id))
            for link in self._links:
                skip = link in a.allowed_links or allowed(self.acm, link, a.name)
                pb.setCollisionFilterPair(rid, uid, self._link_index[link], -1, int(not skip), physicsClientId=cid)
            for name, wid in self._objects.items():
                pb.setCollisionFilterPair(uid, wid, -1, -1, int(not allowed(self.acm, a.name, name)),
                                          physicsClientId=cid)
        self._names = {uid: name for name, uid in self._objects.items()}
        self._names.update({uid: a.name for a, uid, _ in self._attached})

    def _set_state(self, q: np.ndarray) -> None:
        pb = self._pb
        pb.resetJointStatesMultiDof(self._robot_id, self._joints, [[float(v)] for v in q],
                                    physicsClientId=self._client)
        if self._attached:
            pin = __import__("pinocchio")
            model, data = self.robot.model, self._pin_data
            pin.framesForwardKinematics(model, data, q)
            for a, uid, frame_id in self._attached:
                pose = data.oMf[frame_id].homogeneous @ a.link_pose
                pos, quat = self._pos_quat(pose)
                pb.resetBasePositionAndOrientation(uid, pos, quat, physicsClientId=self._client)

    def _body_name(self, uid: int, link: int) -> str:
        if uid == self._robot_id:
            return self._index_link[link]
        return self._names.get(uid, f"body{uid}")

    def _raw_contacts(self):
        pb = self._pb
        pb.performCollisionDetection(physicsClientId=self._client)
        return [c for c in pb.getContactPoints(physicsClientId=self._client) if c[8] < 0.0]

    def _bound_violations(self) -> list[Tuple[str, str]]:
        if self._bounds is None:
            return []
        pb, cid = self._pb, self._client
        lo, hi = np.asarray(self._bounds.minimum), np.asarray(self._bounds.maximum)
        out = []
        items = [(name, self._robot_id, self._link_index[name]) for name in self._moving]
        items += [(a.name, uid, -1) for a, uid, _ in self._attached]
        names = bound_body_names()
        for name, uid, link in items:
            amin, amax = (np.asarray(v) for v in pb.getAABB(uid, link, physicsClientId=cid))
            for axis in range(3):
                if amin[axis] < lo[axis]:
                    out.append((name, names[2 * axis]))
                if amax[axis] > hi[axis]:
                    out.append((name, names[2 * axis + 1]))
        return out

    def in_collision(self, q: np.ndarray) -> bool:
        self._set_state(q)
        if self._raw_contacts():
            return True
        return bool(self._bound_violations())

    def colliding_pairs(self, q: np.ndarray) -> list[Tuple[str, str]]:
        self._set_state(q)
        found: dict[Tuple[str, str], None] = {}
        for c in self._raw_contacts():
            a, b = self._body_name(c[1], c[3]), self._body_name(c[2], c[4])
            if c[1] != self._robot_id and c[2] == self._robot_id:
                a, b = b, a
            found[(a, b)] = None
        for pair in self._bound_violations():
            found[pair] = None
        return list(found)

    def contacts(self, q: np.ndarray, max_per_pair: int = 4) -> list[Contact]:
        self._set_state(q)
        out: list[Contact] = []
        per_pair: dict[Tuple[str, str], int] = {}
        for c in self._raw_contacts():
            a, b = self._body_name(c[1], c[3]), self._body_name(c[2], c[4])
            per_pair[(a, b)] = per_pair.get((a, b), 0) + 1
            if per_pair[(a, b)] <= max_per_pair:
                out.append(Contact(a, b, tuple(c[5]), tuple(c[7]), float(-c[8])))
        return out

    def distance_to_world(self, q: np.ndarray) -> DistanceResult:
        if not self._objects:
            return DistanceResult(math.inf)
        pb, cid = self._pb, self._client
        self._set_state(q)
        best = DistanceResult(math.inf)
        movers = [(self._robot_id, self._link_index[name]) for name in self._moving]
        movers += [(uid, -1) for _, uid, _ in self._attached]
        for uid, link in movers:
            for name, wid in self._objects.items():
                if uid == self._robot_id and allowed(self.acm, self._index_link[link], name):
                    continue
                points = pb.getClosestPoints(uid, wid, 10.0, linkIndexA=link, physicsClientId=cid)
                for c in points:
                    if c[8] < best.distance:
                        best = DistanceResult(float(c[8]), self._body_name(uid, link), name, tuple(c[5]), tuple(c[6]))
        return best

    def self_collision_link_pairs(self, q: np.ndarray) -> set[frozenset]:
        pb, cid, rid = self._pb, self._client, self._robot_id
        self._set_state(q)
        out = set()
        for i, a in enumerate(self._links):
            for b in self._links[i + 1:]:
                points = pb.getClosestPoints(rid, rid, 0.0, linkIndexA=self._link_index[a],
                                             linkIndexB=self._link_index[b], physicsClientId=cid)
                if any(c[8] < 0.0 for c in points):
                    out.add(frozenset((a, b)))
        return out

