"""The coal backend: coal (through a Pinocchio ``GeometryModel``) checks the robot's collision
geometry against the world, the default backend."""
from __future__ import annotations

import math
import os
from typing import Sequence, Tuple

import numpy as np

from arm_commander.planning.collision.base import CollisionBackend, allowed
from arm_commander.planning.collision.edge_batch import EdgeBatch
from arm_commander.planning.collision.shapes import (
    AttachedBody,
    Box,
    Contact,
    Cylinder,
    DistanceResult,
    Mesh,
    Shape,
    Sphere,
    WorkspaceBounds,
    WorldBody,
    bound_body_names,
)
from arm_commander.planning.errors import InvalidInputError, ModelError, UnknownNameError

__all__ = ["CoalBackend", "coal_geometry"]


def coal_geometry(shape: Shape):
    """Build the coal collision geometry of a shape (imports coal lazily)."""
    import coal

    if isinstance(shape, Box):
        return coal.Box(*shape.size)
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius)
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius, shape.length)
    loader = coal.MeshLoader()
    try:
        bvh = loader.load(shape.path, np.asarray(shape.scale, dtype=float))
    except Exception as exc:  # assimp's message says what is wrong with the file
        raise InvalidInputError(f"mesh path: cannot load {shape.path!r}: {exc}") from exc
    if shape.convex:
        bvh.buildConvexHull(True, "Qt")
        return bvh.convex
    return bvh



def collision_geometry(robot):
    """Pinocchio's collision GeometryModel of a RobotModel's URDF (meshes found through the
    package directories around it); ModelError naming the file when it cannot be built."""
    import pinocchio as pin

    try:
        return pin.buildGeomFromUrdf(robot.model, robot.urdf_path, pin.GeometryType.COLLISION,
                                     package_dirs=_package_dirs(robot.urdf_path))
    except Exception as exc:
        raise ModelError(f"{robot.urdf_path}: cannot build the collision geometry: {exc}") from exc


def _package_dirs(urdf_path: str) -> list[str]:
    """Where ``package://`` mesh URIs may resolve: next to the URDF, its parent, and the
    example-robot-data share directory (the fallback robot of the tests)."""
    here = os.path.dirname(os.path.abspath(urdf_path))
    dirs = [here, os.path.dirname(here)]
    try:
        import example_robot_data  # noqa: F401  (only to find the cmeel prefix)
    except ImportError:
        pass
    import sys

    for entry in sys.path:
        share = os.path.join(entry, "cmeel.prefix", "share")
        if os.path.isdir(share):
            dirs.append(share)
            break
    return dirs


#: [m] two robot links closer than this count as colliding. The simulator (PyBullet) loads the
#: same URDF collision meshes as convex hulls too, but its hulls and contact margins differ from
#: coal's by up to 2 mm (measured on the Panda: 28 of 3000 random states the planner called free
#: were in self-contact in the sim, at most 2.0 mm deep); this margin covers that, so a path the
#: planner accepts does not end in a self-contact protective stop (test_collision_geometry.py).
SELF_COLLISION_MARGIN = 0.005


def _configure_requests(geometry_data, margins: Sequence[float] = ()) -> None:
    """Collision requests of the boolean checks; ``margins``: the security margin per pair.

    ``enable_contact`` stays on: with it off, coal's GJK can stop early and report "no
    collision" for degenerate configurations (two coaxial cylinders of equal radius overlapping
    by 5 cm did, test_planning_scene.py); with it on, EPA confirms each collision, which costs
    only for colliding pairs. One contact is enough to say "in collision".
    """
    for k, request in enumerate(geometry_data.collisionRequests):
        request.enable_contact = True
        request.num_max_contacts = 1
        if k < len(margins):
            request.security_margin = margins[k]


def _se3_from_matrix(pose: np.ndarray):
    import pinocchio as pin

    return pin.SE3(np.ascontiguousarray(pose[:3, :3]), np.ascontiguousarray(pose[:3, 3]))


def _bound_walls(bounds: WorkspaceBounds) -> list:
    """The six walls of the workspace bounds, in :func:`bound_body_names` order. Each wall is the
    solid half space beyond one face of the box (coal's Halfspace is {x : n.x <= d}), so any part
    of a moving body outside the box collides with it."""
    import coal

    lo, hi = bounds.minimum, bounds.maximum
    walls = []
    for axis in range(3):
        n = np.zeros(3)
        n[axis] = 1.0
        walls.append(coal.Halfspace(n, lo[axis]))        # x_axis <= min
        walls.append(coal.Halfspace(-n, -hi[axis]))      # x_axis >= max
    return walls


class CoalBackend(CollisionBackend):
    """coal narrow-phase checks through a Pinocchio ``GeometryModel`` built on the reduced model.

    The robot's collision geometry comes from the URDF (``pin.buildGeomFromUrdf`` on
    ``robot.model``); world objects hang on the universe joint, attached objects on the joint
    of their link. Robot meshes are replaced by their convex hulls when ``convex_robot_meshes``
    (conservative; makes distance queries on mesh robots such as the Panda ~100x faster).
    ``edge_batch``: batched checks (:meth:`first_collision`) go through the compiled checker of
    :mod:`.edge_batch` when it is built and the geometry qualifies (same answers, one C call).
    """

    name = "coal"

    def __init__(self, robot, acm=None, *, convex_robot_meshes: bool = True,
                 use_broadphase: bool = True, edge_batch: bool = True) -> None:
        super().__init__(robot, acm)
        self.use_broadphase = use_broadphase
        self.use_edge_batch = edge_batch
        import pinocchio as pin

        self._pin = pin
        model = robot.model
        robot_geometry = collision_geometry(robot)
        self._robot_objects = []
        for obj in robot_geometry.geometryObjects:
            if convex_robot_meshes and hasattr(obj.geometry, "buildConvexHull"):
                obj.geometry.buildConvexHull(True, "Qt")
                obj.geometry = obj.geometry.convex
            link = model.frames[obj.parentFrame].name
            self._robot_objects.append((link, obj))
        self._links = tuple(dict.fromkeys(link for link, _ in self._robot_objects))
        self._moving = tuple(dict.fromkeys(link for link, obj in self._robot_objects if obj.parentJoint != 0))
        self._data = model.createData()
        self._frame_ids = {model.frames[i].name: i for i in range(len(model.frames))}
        self.rebuild((), (), None, acm)

    @property
    def robot_links(self) -> Tuple[str, ...]:
        return self._links

    @property
    def moving_links(self) -> Tuple[str, ...]:
        return self._moving

    # -- building ------------------------------------------------------------------------------

    def _geometry(self, shape: Shape):
        """coal geometry of a shape; meshes are loaded once per backend (rebuilds are frequent)."""
        cache = self.__dict__.setdefault("_geometry_cache", {})
        if not isinstance(shape, Mesh):
            return coal_geometry(shape)
        if shape not in cache:
            cache[shape] = coal_geometry(shape)
        return cache[shape]

    def rebuild(self, world: Sequence[WorldBody], attached: Sequence[AttachedBody],
                bounds: WorkspaceBounds | None, acm=None) -> None:
        pin = self._pin
        if acm is not None:
            self.acm = acm
        gm = pin.GeometryModel()
        # Per geometry object: its body name (link or object), its kind ("robot" | "world" |
        # "attached" | "bound") and the links an attached body may touch.
        owners: list[str] = []
        kinds: list[str] = []
        allowed_of: list[Tuple[str, ...]] = []

        def add(go, owner: str, kind: str, allowed_links: Tuple[str, ...] = ()) -> None:
            gm.addGeometryObject(go)
            owners.append(owner)
            kinds.append(kind)
            allowed_of.append(allowed_links)

        for link, obj in self._robot_objects:
            add(obj.copy(), link, "robot")
        for body in world:
            add(pin.GeometryObject(body.name, 0, 0, _se3_from_matrix(body.pose), self._geometry(body.shape)),
                body.name, "world")
        for held in attached:
            add(self._attached_object(held), held.name, "attached", tuple(held.allowed_links))
        if bounds is not None:
            for name, geometry in zip(bound_body_names(), _bound_walls(bounds), strict=True):
                add(pin.GeometryObject(name, 0, 0, pin.SE3.Identity(), geometry), name, "bound")
        joints = [obj.parentJoint for obj in gm.geometryObjects]
        pairs, world_pairs = self._collision_pairs(joints, owners, kinds, allowed_of)
        self._install(gm, owners, kinds, pairs, world_pairs)

    def _attached_object(self, body: AttachedBody):
        """The geometry object of a body attached to a link, placed on the link's joint."""
        frame_id = self._frame_ids.get(body.link)
        if frame_id is None:
            raise UnknownNameError("link", body.link, tuple(self._frame_ids))
        frame = self.robot.model.frames[frame_id]
        placement = frame.placement * _se3_from_matrix(body.link_pose)
        return self._pin.GeometryObject(body.name, frame.parentJoint, frame_id, placement, self._geometry(body.shape))

    def _collision_pairs(self, joints: list[int], owners: list[str], kinds: list[str],
                         allowed_of: list[Tuple[str, ...]]) -> Tuple[list[Tuple[int, int]], list[int]]:
        """(checked pairs of geometry indices, robot side first; indices of the robot-world pairs)."""
        pairs: list[Tuple[int, int]] = []
        world_pairs: list[int] = []
        for i in range(len(owners)):
            for j in range(i + 1, len(owners)):
                if not self._checked(i, j, joints, owners, kinds, allowed_of):
                    continue
                ki, kj = kinds[i], kinds[j]
                # Keep the robot-side body first so reports read (link, object).
                swap = ki in ("world", "bound") or (ki == "attached" and kj == "robot")
                pair = (j, i) if swap else (i, j)
                if kinds[pair[1]] == "world":
                    world_pairs.append(len(pairs))
                pairs.append(pair)
        return pairs, world_pairs

    def _checked(self, i: int, j: int, joints: list[int], owners: list[str], kinds: list[str],
                 allowed_of: list[Tuple[str, ...]]) -> bool:
        """Whether geometry objects i and j can change their collision state and are not allowed."""
        if joints[i] == joints[j] or owners[i] == owners[j]:
            return False  # rigidly fixed to each other: their collision state never changes
        ki, kj = kinds[i], kinds[j]
        if {ki, kj} <= {"world", "bound"}:
            return False
        if ki == "attached" and owners[j] in allowed_of[i]:
            return False
        if kj == "attached" and owners[i] in allowed_of[j]:
            return False
        return "bound" in (ki, kj) or not allowed(self.acm, owners[i], owners[j])

    def _install(self, gm, owners: list[str], kinds: list[str], pairs: list[Tuple[int, int]],
                 world_pairs: list[int]) -> None:
        """Make ``gm`` with ``pairs`` the checked model, with its query workspaces."""
        pin = self._pin
        model = self.robot.model
        for i, j in pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        self._gm = gm
        self._owners = owners
        self._kinds = kinds
        self._pairs = pairs
        self._world_pair_indices = world_pairs
        self._margins = [SELF_COLLISION_MARGIN if kinds[i] == kinds[j] == "robot" else 0.0 for i, j in pairs]
        self._gd = pin.GeometryData(gm)
        _configure_requests(self._gd, self._margins)
        # A second workspace for distance queries, with only the robot-world pairs active.
        self._gd_distance = pin.GeometryData(gm)
        self._gd_distance.deactivateAllCollisionPairs()
        for k in world_pairs:
            self._gd_distance.activateCollisionPair(k)
        self._gd_contacts = pin.GeometryData(gm)
        # The boolean check goes through a broad phase that culls the pairs whose bounding boxes
        # are apart before any narrow phase, and honours the pair list. The naive manager (every
        # pair's AABBs compared, no tree to update) beats coal's dynamic AABB tree on a robot of
        # a few dozen primitives: 6.8 instead of 15.5 us per state on path states of the UR10 in
        # the benchmark cell, and 10 instead of 20 us on random states (same answers on 15,000
        # states; bench/planning.py); both are far below checking every pair (43 us).
        self._gd_broadphase = pin.GeometryData(gm)
        _configure_requests(self._gd_broadphase, self._margins)
        self._broadphase = (pin.BroadPhaseManager_NaiveCollisionManager(model, gm, self._gd_broadphase)
                            if self.use_broadphase and pairs else None)
        self._margin_managers: dict = {}  # margin -> broad phase with inflated pairs (see clear_by)
        self.edge_batch = EdgeBatch.build(model, gm, pairs, self._margins) if self.use_edge_batch else None

    def checked_pairs(self) -> list[Tuple[str, str, str]]:
        """The checked pairs as (robot-side body, other body, kind of the other body), kinds
        "robot", "world", "attached" or "bound"; one entry per pair of bodies (the edge
        certifier of :mod:`..edge_certify` bounds exactly these pairs' distances)."""
        seen: dict[Tuple[str, str, str], None] = {}
        for i, j in self._pairs:
            seen[(self._owners[i], self._owners[j], self._kinds[j])] = None
        return list(seen)

    def clear_by(self, q: np.ndarray, margin: float, unbounded: Tuple[Tuple[str, str], ...] = ()) -> bool:
        """Whether at ``q`` every checked pair, except the robot-robot pairs of links named in
        ``unbounded``, is more than ``margin`` [m] farther apart than its own margin (the
        self-collision margin for robot-robot pairs): the boolean check of those pairs with their
        security margins grown by ``margin`` (one broad phase per ``(margin, unbounded)``, built on
        first use: use a few fixed values; the broad phase honours the margins). The edge
        certifier's primitive (:mod:`..edge_certify`)."""
        key = (float(margin), unbounded)
        manager = self._margin_managers.get(key)
        if key not in self._margin_managers:
            skip = {frozenset(pair) for pair in unbounded}
            manager = self._manager_of([k for k, (i, j) in enumerate(self._pairs)
                                        if frozenset((self._owners[i], self._owners[j])) not in skip], float(margin))
            self._margin_managers[key] = manager
        if manager is None:
            return True
        return not self._pin.computeCollisions(self.robot.model, self._data, manager[0], q, True)

    def first_collision_of(self, states: np.ndarray, pairs: Tuple[Tuple[str, str], ...]) -> int:
        """Index of the first of ``states`` at which one of the checked pairs of the bodies named
        in ``pairs`` collides (with its margin), or -1: :meth:`first_collision` restricted to those
        pairs (the edge certifier checks the pairs it does not bound this way)."""
        key = ("pairs", pairs)
        if key not in self._margin_managers:
            wanted = {frozenset(pair) for pair in pairs}
            self._margin_managers[key] = self._manager_of(
                [k for k, (i, j) in enumerate(self._pairs) if frozenset((self._owners[i], self._owners[j])) in wanted],
                0.0)
        manager = self._margin_managers[key]
        if manager is None:
            return -1
        compute, model, data = self._pin.computeCollisions, self.robot.model, self._data
        for k in range(len(states)):
            if compute(model, data, manager[0], states[k], True):
                return k
        return -1

    def self_pair_distances(self, q: np.ndarray) -> dict:
        """Distance [m] between the checked pairs of robot links at ``q``, by (link, link)."""
        if "self_distances" not in self._margin_managers:
            data = self._pin.GeometryData(self._gm)
            data.deactivateAllCollisionPairs()
            for k, (i, j) in enumerate(self._pairs):
                if self._kinds[i] == self._kinds[j] == "robot":
                    data.activateCollisionPair(k)
            self._margin_managers["self_distances"] = data
        data = self._margin_managers["self_distances"]
        self._pin.computeDistances(self.robot.model, self._data, self._gm, data, q)
        out: dict = {}
        for k, (i, j) in enumerate(self._pairs):
            if self._kinds[i] == self._kinds[j] == "robot":
                key = (self._owners[i], self._owners[j])
                out[key] = min(out.get(key, math.inf), float(data.distanceResults[k].min_distance))
        return out

    def _manager_of(self, active: list[int], margin: float):
        """(naive broad phase, its GeometryData) checking only the pairs ``active`` with their
        margins grown by ``margin``; None when ``active`` is empty."""
        if not active:
            return None
        pin = self._pin
        data = pin.GeometryData(self._gm)
        _configure_requests(data, [m + margin for m in self._margins])
        data.deactivateAllCollisionPairs()
        for k in active:
            data.activateCollisionPair(k)
        return pin.BroadPhaseManager_NaiveCollisionManager(self.robot.model, self._gm, data), data

    # -- queries -------------------------------------------------------------------------------

    def in_collision(self, q: np.ndarray) -> bool:
        if not self._pairs:
            return False
        if self.edge_batch is not None:
            return self.edge_batch.first_collision(q) >= 0
        return self._broadphase_collision(q)

    def _broadphase_collision(self, q: np.ndarray) -> bool:
        if self._broadphase is not None:
            return bool(self._pin.computeCollisions(self.robot.model, self._data, self._broadphase, q, True))
        return bool(self._pin.computeCollisions(self.robot.model, self._data, self._gm, self._gd, q, True))

    def first_collision(self, states: np.ndarray) -> int:
        states = np.asarray(states, dtype=float).reshape(-1, self.robot.nq)
        if not self._pairs or len(states) == 0:
            return -1
        if self.edge_batch is not None:
            return self.edge_batch.first_collision(states)
        if self._broadphase is None:
            return super().first_collision(states)
        # A Python loop over the naive broad phase: 6.8 us per path state, where the batched
        # call of the bindings (computeCollisionsInParallel, which only takes a dynamic-tree
        # pool) takes 9.5 us.
        compute, model, data, manager = self._pin.computeCollisions, self.robot.model, self._data, self._broadphase
        for k in range(len(states)):
            if compute(model, data, manager, states[k], True):
                return k
        return -1

    def first_collision_on_segment(self, a: np.ndarray, b: np.ndarray, n: int) -> int:
        if self.edge_batch is not None:
            return self.edge_batch.first_collision_on_segment(a, b, n)
        return super().first_collision_on_segment(a, b, n)

    def colliding_pairs(self, q: np.ndarray) -> list[Tuple[str, str]]:
        # The broad-phase answer is 50x cheaper than reading every pair's result. Not the batch
        # check's: this named check (is_state_valid, the benchmark's dense re-check) stays
        # independent of it.
        if not self._pairs or not self._broadphase_collision(q):
            return []
        self._pin.computeCollisions(self.robot.model, self._data, self._gm, self._gd, q, False)
        found: dict[Tuple[str, str], None] = {}
        for k, result in enumerate(self._gd.collisionResults):
            if result.isCollision():
                i, j = self._pairs[k]
                found[(self._owners[i], self._owners[j])] = None
        return list(found)

    def contacts(self, q: np.ndarray, max_per_pair: int = 4) -> list[Contact]:
        if not self._pairs:
            return []
        for request in self._gd_contacts.collisionRequests:
            request.enable_contact = True
            request.num_max_contacts = int(max_per_pair)
        self._pin.computeCollisions(self.robot.model, self._data, self._gm, self._gd_contacts, q, False)
        out = []
        for k, result in enumerate(self._gd_contacts.collisionResults):
            if not result.isCollision():
                continue
            i, j = self._pairs[k]
            for c in result.getContacts():
                normal = np.asarray(c.normal, dtype=float)
                # coal 3 stores the signed distance (negative inside) in penetration_depth.
                out.append(Contact(self._owners[i], self._owners[j], tuple(np.asarray(c.pos, dtype=float)),
                                   tuple(normal), float(-c.penetration_depth)))
        return out

    def distance_to_world(self, q: np.ndarray) -> DistanceResult:
        if not self._world_pair_indices:
            return DistanceResult(math.inf)
        pin = self._pin
        pin.computeDistances(self.robot.model, self._data, self._gm, self._gd_distance, q)
        results = self._gd_distance.distanceResults
        k = min(self._world_pair_indices, key=lambda idx: results[idx].min_distance)  # first of equals
        result = results[k]
        i, j = self._pairs[k]
        return DistanceResult(float(result.min_distance), self._owners[i], self._owners[j],
                              tuple(np.asarray(result.getNearestPoint1(), dtype=float)),
                              tuple(np.asarray(result.getNearestPoint2(), dtype=float)))

    def self_collision_link_pairs(self, q: np.ndarray) -> set[frozenset]:
        pin = self._pin
        if not hasattr(self, "_self_gm"):
            # Built once: all robot geometry pairs of different links, ACM and rigidity ignored.
            gm = pin.GeometryModel()
            for _, obj in self._robot_objects:
                gm.addGeometryObject(obj.copy())
            owners = [link for link, _ in self._robot_objects]
            index_pairs = [(i, j) for i in range(len(owners)) for j in range(i + 1, len(owners))
                           if owners[i] != owners[j]]
            for i, j in index_pairs:
                gm.addCollisionPair(pin.CollisionPair(i, j))
            gd = pin.GeometryData(gm)
            for request in gd.collisionRequests:
                request.enable_contact = False
            self._self_gm, self._self_gd, self._self_pairs = gm, gd, [
                frozenset((owners[i], owners[j])) for i, j in index_pairs]
        if not self._self_pairs:
            return set()
        pin.computeCollisions(self.robot.model, self._data, self._self_gm, self._self_gd, q, False)
        return {pair for pair, result in zip(self._self_pairs, self._self_gd.collisionResults, strict=False)
                if result.isCollision()}


