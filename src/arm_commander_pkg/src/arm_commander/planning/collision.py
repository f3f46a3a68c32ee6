"""Collision geometry and the collision backends that check a robot configuration against it.

What lives here:

* the shape descriptions of scene objects (:class:`Box`, :class:`Sphere`, :class:`Cylinder`,
  :class:`Mesh`): small frozen dataclasses, picklable, validated on construction;
* the body descriptions a backend is built from (:class:`WorldBody`, :class:`AttachedBody`);
* the query results (:class:`Contact`, :class:`DistanceResult`);
* two backends with one interface, :class:`CollisionBackend`:
  :class:`CoalBackend` (coal through a Pinocchio ``GeometryModel``, the default) and
  :class:`PyBulletBackend` (a private PyBullet DIRECT client). ``bench/planning.py`` measures
  both on the UR10 in the CGRAS cell; the figures and the reason for the default are in
  ``bench/results/planning.json`` and the module docstring of :mod:`.scene`.

Which pairs are checked (both backends): a pair of bodies is checked only if the two bodies can
move relative to each other (they hang on different joints of the reduced model; a pair fixed to
one another can never change its collision state, so checking it would only make every state
invalid or none), and the allowed-collision matrix does not allow it. World objects and
workspace-bound walls are never checked against each other or against robot links that no
planning joint moves (the pedestal).

A backend is a mutable workspace (it owns Pinocchio ``Data``/``GeometryData`` or a PyBullet
client): one per thread or process. The planning scene owns one and rebuilds it on each change.
"""
from __future__ import annotations

import abc
import dataclasses
import math
import os
from typing import Mapping, Sequence, Tuple, Union

import numpy as np

from arm_commander.planning.errors import InvalidInputError, ModelError, UnknownNameError

__all__ = [
    "Box", "Sphere", "Cylinder", "Mesh", "Shape", "validate_shape",
    "WorldBody", "AttachedBody", "WorkspaceBounds", "Contact", "DistanceResult",
    "CollisionBackend", "CoalBackend", "PyBulletBackend", "BACKENDS", "make_backend",
    "bound_body_names",
]


# ----------------------------------------------------------------------------------------------
# Shapes
# ----------------------------------------------------------------------------------------------

def _positive(value: object, what: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what}: {value!r} is not a number") from None
    if not math.isfinite(number) or number <= 0.0:
        raise InvalidInputError(f"{what}: {value!r} must be a positive finite number")
    return number


@dataclasses.dataclass(frozen=True)
class Box:
    """A box centred on its frame; ``size`` is the full edge lengths (x, y, z) in metres."""

    size: Tuple[float, float, float]

    def __post_init__(self) -> None:
        size = tuple(self.size) if isinstance(self.size, (list, tuple, np.ndarray)) else None
        if size is None or len(size) != 3:
            raise InvalidInputError(f"box size: {self.size!r} must be 3 edge lengths (x, y, z)")
        object.__setattr__(self, "size", tuple(_positive(s, f"box size {list(size)!r}") for s in size))


@dataclasses.dataclass(frozen=True)
class Sphere:
    """A sphere centred on its frame."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "sphere radius"))


@dataclasses.dataclass(frozen=True)
class Cylinder:
    """A cylinder centred on its frame, axis along the frame's z (the URDF convention)."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _positive(self.radius, "cylinder radius"))
        object.__setattr__(self, "length", _positive(self.length, "cylinder length"))


@dataclasses.dataclass(frozen=True)
class Mesh:
    """A triangle mesh file (STL, OBJ, DAE: whatever coal's assimp loader reads).

    ``convex=True`` checks the mesh's convex hull instead of its triangles: conservative, and
    an order of magnitude faster for distance queries. The file is read again wherever the
    scene is rebuilt (worker processes), so ``path`` is stored absolute.
    """

    path: str
    scale: Tuple[float, float, float] = (1.0, 1.0, 1.0)
    convex: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.path, (str, os.PathLike)) or not str(self.path):
            raise InvalidInputError(f"mesh path: {self.path!r} is not a file name")
        path = os.path.abspath(os.fspath(self.path))
        if not os.path.isfile(path):
            raise InvalidInputError(f"mesh path: {path!r} does not exist")
        scale = tuple(self.scale) if isinstance(self.scale, (list, tuple, np.ndarray)) else None
        if scale is None or len(scale) != 3:
            raise InvalidInputError(f"mesh scale: {self.scale!r} must be 3 factors (x, y, z)")
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "scale", tuple(_positive(s, f"mesh scale {list(scale)!r}") for s in scale))
        object.__setattr__(self, "convex", bool(self.convex))


Shape = Union[Box, Sphere, Cylinder, Mesh]
_SHAPE_TYPES = (Box, Sphere, Cylinder, Mesh)


def validate_shape(shape: object, what: str = "shape") -> Shape:
    """Return ``shape`` if it is one of the shape dataclasses, else raise naming it."""
    if not isinstance(shape, _SHAPE_TYPES):
        raise InvalidInputError(f"{what}: {shape!r} is not a Box, Sphere, Cylinder or Mesh")
    return shape  # the dataclasses validated their fields on construction


def _shape_bounding_radius(shape: Shape) -> float:
    """Radius of a sphere about the shape's frame origin that contains the shape."""
    if isinstance(shape, Box):
        return 0.5 * float(np.linalg.norm(shape.size))
    if isinstance(shape, Sphere):
        return shape.radius
    if isinstance(shape, Cylinder):
        return math.hypot(shape.radius, 0.5 * shape.length)
    geometry = _coal_geometry(shape)
    geometry.computeLocalAABB()
    aabb = geometry.aabb_local
    corners = np.array([aabb.min_, aabb.max_])
    return float(np.max(np.linalg.norm(corners, axis=1)))


def _coal_geometry(shape: Shape):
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


# ----------------------------------------------------------------------------------------------
# Bodies and results
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class WorldBody:
    """A scene object fixed in the scene frame: name, shape and 4x4 pose."""

    name: str
    shape: Shape
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class AttachedBody:
    """An object carried by a robot link.

    ``link_pose`` is the object's pose in the link frame; ``allowed_links`` are the links it may
    touch (its parent link and the touch links).
    """

    name: str
    shape: Shape
    link: str
    link_pose: np.ndarray
    allowed_links: Tuple[str, ...]


@dataclasses.dataclass(frozen=True)
class WorkspaceBounds:
    """An axis-aligned box of the scene frame that every moving body has to stay inside."""

    minimum: Tuple[float, float, float]
    maximum: Tuple[float, float, float]

    def __post_init__(self) -> None:
        lo = np.asarray(self.minimum, dtype=float).reshape(-1)
        hi = np.asarray(self.maximum, dtype=float).reshape(-1)
        if lo.shape != (3,) or hi.shape != (3,):
            raise InvalidInputError(
                f"workspace bounds: minimum {self.minimum!r} and maximum {self.maximum!r} must be 3 values each")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise InvalidInputError(
                f"workspace bounds: minimum {lo.tolist()} / maximum {hi.tolist()} must be finite")
        bad = [axis for axis, a, b in zip("xyz", lo, hi, strict=False) if a >= b]
        if bad:
            raise InvalidInputError(
                f"workspace bounds: minimum {lo.tolist()} is not below maximum {hi.tolist()} on axis {', '.join(bad)}")
        object.__setattr__(self, "minimum", tuple(float(v) for v in lo))
        object.__setattr__(self, "maximum", tuple(float(v) for v in hi))

    def contains(self, point: Sequence[float]) -> bool:
        """Whether a point of the scene frame is inside (or on) the box."""
        p = np.asarray(point, dtype=float)
        return bool(np.all(p >= self.minimum) and np.all(p <= self.maximum))


def bound_body_names() -> Tuple[str, ...]:
    """Names under which the six walls of the workspace bounds appear in collision pairs."""
    return tuple(f"workspace_bounds[{side}]" for side in ("x_min", "x_max", "y_min", "y_max", "z_min", "z_max"))


@dataclasses.dataclass(frozen=True)
class Contact:
    """One contact of a colliding pair (``depth`` > 0 is the penetration depth in metres)."""

    body_a: str
    body_b: str
    position: Tuple[float, float, float]
    normal: Tuple[float, float, float]
    depth: float


@dataclasses.dataclass(frozen=True)
class DistanceResult:
    """Signed distance between the robot (with attached objects) and the nearest world body.

    ``distance`` < 0 means penetration (for shapes where the backend computes it; meshes report
    0 when in contact). ``body_a`` is the robot link or attached object, ``body_b`` the world
    object. ``inf`` with empty names when the scene holds nothing to measure against.
    """

    distance: float
    body_a: str = ""
    body_b: str = ""
    point_a: Tuple[float, float, float] = (math.nan, math.nan, math.nan)
    point_b: Tuple[float, float, float] = (math.nan, math.nan, math.nan)


# ----------------------------------------------------------------------------------------------
# Backend interface
# ----------------------------------------------------------------------------------------------

def _allowed(acm, a: str, b: str) -> bool:
    return acm is not None and acm.is_allowed(a, b)


class CollisionBackend(abc.ABC):
    """Collision checking of one robot model against a set of bodies.

    Construct with the robot model (``RobotModel`` of :mod:`.robot_model`) and the
    allowed-collision matrix; call :meth:`rebuild` with the scene's bodies whenever they change.
    ``q`` arguments are planning-joint vectors (``robot.joint_names`` order), already validated
    by the caller (the scene).
    """

    #: registry name, e.g. "coal"
    name: str = ""

    def __init__(self, robot, acm=None) -> None:
        self.robot = robot
        self.acm = acm

    @property
    @abc.abstractmethod
    def robot_links(self) -> Tuple[str, ...]:
        """Names of the robot links that carry collision geometry."""

    @property
    @abc.abstractmethod
    def moving_links(self) -> Tuple[str, ...]:
        """Robot links with geometry that some planning joint moves."""

    @abc.abstractmethod
    def rebuild(self, world: Sequence[WorldBody], attached: Sequence[AttachedBody],
                bounds: WorkspaceBounds | None, acm=None) -> None:
        """Replace every non-robot body (and the ACM) by the given ones."""

    @abc.abstractmethod
    def in_collision(self, q: np.ndarray) -> bool:
        """Whether any checked pair collides at ``q`` (stops at the first collision)."""

    def first_collision(self, states: np.ndarray) -> int:
        """Index of the first of ``states`` (N x nq, in order) that collides, or -1.

        The dense path checks' primitive; backends override it with a batched version.
        """
        for k, q in enumerate(states):
            if self.in_collision(q):
                return k
        return -1

    @abc.abstractmethod
    def colliding_pairs(self, q: np.ndarray) -> list[Tuple[str, str]]:
        """Every checked pair that collides at ``q``, as (robot-side body, other body) names."""

    @abc.abstractmethod
    def contacts(self, q: np.ndarray, max_per_pair: int = 4) -> list[Contact]:
        """Contact points of the colliding pairs at ``q``."""

    @abc.abstractmethod
    def distance_to_world(self, q: np.ndarray) -> DistanceResult:
        """Signed distance from the robot and its attached objects to the nearest world body."""

    @abc.abstractmethod
    def self_collision_link_pairs(self, q: np.ndarray) -> set[frozenset]:
        """Pairs of robot links (any two with geometry, ACM ignored) colliding at ``q``.

        The ACM sampler's primitive: it needs every pair's status, not only the checked ones.
        """

    def link_pair_candidates(self) -> list[Tuple[str, str]]:
        """Every unordered pair of distinct robot links with geometry (the ACM's domain)."""
        links = self.robot_links
        return [(a, b) for i, a in enumerate(links) for b in links[i + 1:]]


# ----------------------------------------------------------------------------------------------
# coal through Pinocchio
# ----------------------------------------------------------------------------------------------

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


def _configure_requests(geometry_data) -> None:
    """Collision requests of the boolean checks.

    ``enable_contact`` stays on: with it off, coal's GJK can stop early and report "no
    collision" for degenerate configurations (two coaxial cylinders of equal radius overlapping
    by 5 cm did, test_planning_scene.py); with it on, EPA confirms each collision, which costs
    only for colliding pairs. One contact is enough to say "in collision".
    """
    for request in geometry_data.collisionRequests:
        request.enable_contact = True
        request.num_max_contacts = 1


def _se3_from_matrix(pose: np.ndarray):
    import pinocchio as pin

    return pin.SE3(np.ascontiguousarray(pose[:3, :3]), np.ascontiguousarray(pose[:3, 3]))


class CoalBackend(CollisionBackend):
    """coal narrow-phase checks through a Pinocchio ``GeometryModel`` built on the reduced model.

    The robot's collision geometry comes from the URDF (``pin.buildGeomFromUrdf`` on
    ``robot.model``); world objects hang on the universe joint, attached objects on the joint
    of their link. Robot meshes are replaced by their convex hulls when ``convex_robot_meshes``
    (conservative; makes distance queries on mesh robots such as the Panda ~100x faster).
    """

    name = "coal"

    def __init__(self, robot, acm=None, *, convex_robot_meshes: bool = True,
                 use_broadphase: bool = True) -> None:
        super().__init__(robot, acm)
        self.use_broadphase = use_broadphase
        import pinocchio as pin

        self._pin = pin
        model = robot.model
        try:
            robot_geometry = pin.buildGeomFromUrdf(model, robot.urdf_path, pin.GeometryType.COLLISION,
                                                   package_dirs=_package_dirs(robot.urdf_path))
        except Exception as exc:
            raise ModelError(f"{robot.urdf_path}: cannot build the collision geometry: {exc}") from exc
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
            return _coal_geometry(shape)
        if shape not in cache:
            cache[shape] = _coal_geometry(shape)
        return cache[shape]

    def rebuild(self, world: Sequence[WorldBody], attached: Sequence[AttachedBody],
                bounds: WorkspaceBounds | None, acm=None) -> None:
        pin = self._pin
        import coal

        if acm is not None:
            self.acm = acm
        model = self.robot.model
        gm = pin.GeometryModel()
        owners: list[str] = []      # body name of each geometry object (link or object name)
        kinds: list[str] = []       # "robot" | "world" | "attached" | "bound"
        allowed_of: list[Tuple[str, ...]] = []
        for link, obj in self._robot_objects:
            gm.addGeometryObject(obj.copy())
            owners.append(link)
            kinds.append("robot")
            allowed_of.append(())
        for body in world:
            go = pin.GeometryObject(body.name, 0, 0, _se3_from_matrix(body.pose), self._geometry(body.shape))
            gm.addGeometryObject(go)
            owners.append(body.name)
            kinds.append("world")
            allowed_of.append(())
        for body in attached:
            frame_id = self._frame_ids.get(body.link)
            if frame_id is None:
                raise UnknownNameError("link", body.link, tuple(self._frame_ids))
            frame = model.frames[frame_id]
            placement = frame.placement * _se3_from_matrix(body.link_pose)
            go = pin.GeometryObject(body.name, frame.parentJoint, frame_id, placement, self._geometry(body.shape))
            gm.addGeometryObject(go)
            owners.append(body.name)
            kinds.append("attached")
            allowed_of.append(tuple(body.allowed_links))
        if bounds is not None:
            lo, hi = bounds.minimum, bounds.maximum
            # Each wall is the solid half space beyond one face of the box (coal's Halfspace is
            # {x : n.x <= d}), so any part of a moving body outside the box collides with it.
            walls = []
            for axis in range(3):
                n = np.zeros(3)
                n[axis] = 1.0
                walls.append((coal.Halfspace(n, lo[axis])))        # x_axis <= min
                walls.append((coal.Halfspace(-n, -hi[axis])))      # x_axis >= max
            for name, geometry in zip(bound_body_names(), walls, strict=False):
                gm.addGeometryObject(pin.GeometryObject(name, 0, 0, pin.SE3.Identity(), geometry))
                owners.append(name)
                kinds.append("bound")
                allowed_of.append(())

        joints = [obj.parentJoint for obj in gm.geometryObjects]
        pairs: list[Tuple[int, int]] = []
        world_pairs: list[int] = []
        for i in range(len(owners)):
            for j in range(i + 1, len(owners)):
                if joints[i] == joints[j] or owners[i] == owners[j]:
                    continue  # rigidly fixed to each other: their collision state never changes
                ki, kj = kinds[i], kinds[j]
                if {ki, kj} <= {"world", "bound"}:
                    continue
                if ki == "attached" and owners[j] in allowed_of[i]:
                    continue
                if kj == "attached" and owners[i] in allowed_of[j]:
                    continue
                if "bound" not in (ki, kj) and _allowed(self.acm, owners[i], owners[j]):
                    continue
                # Keep the robot-side body first so reports read (link, object).
                if ki in ("world", "bound") or (ki == "attached" and kj == "robot"):
                    i_, j_ = j, i
                else:
                    i_, j_ = i, j
                if kinds[j_] == "world":
                    world_pairs.append(len(pairs))
                pairs.append((i_, j_))
        for i, j in pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        self._gm = gm
        self._owners = owners
        self._kinds = kinds
        self._pairs = pairs
        self._world_pair_indices = world_pairs
        self._gd = pin.GeometryData(gm)
        _configure_requests(self._gd)
        # A second workspace for distance queries, with only the robot-world pairs active.
        self._gd_distance = pin.GeometryData(gm)
        self._gd_distance.deactivateAllCollisionPairs()
        for k in world_pairs:
            self._gd_distance.activateCollisionPair(k)
        self._gd_contacts = pin.GeometryData(gm)
        # The boolean check goes through coal's dynamic AABB tree: it culls the pairs whose
        # bounding boxes are apart before any narrow phase (4x faster than checking every
        # pair on the UR10 in the CGRAS cell; bench/planning.py) and honours the pair list.
        self._gd_broadphase = pin.GeometryData(gm)
        _configure_requests(self._gd_broadphase)
        self._broadphase = (pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(model, gm, self._gd_broadphase)
                            if self.use_broadphase and pairs else None)
        self._pool = None  # batch checker, built on first use (it copies the geometry model)

    # -- queries -------------------------------------------------------------------------------

    def in_collision(self, q: np.ndarray) -> bool:
        if not self._pairs:
            return False
        if self._broadphase is not None:
            return bool(self._pin.computeCollisions(self.robot.model, self._data, self._broadphase, q, True))
        return bool(self._pin.computeCollisions(self.robot.model, self._data, self._gm, self._gd, q, True))

    def first_collision(self, states: np.ndarray) -> int:
        states = np.asarray(states, dtype=float).reshape(-1, self.robot.nq)
        if not self._pairs or len(states) == 0:
            return -1
        if len(states) < 4 or not self.use_broadphase:
            return super().first_collision(states)
        pin = self._pin
        if self._pool is None:
            self._pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(self.robot.model, self._gm, 1)
            for geometry_data in self._pool.getGeometryDatas():  # references into the pool
                _configure_requests(geometry_data)
        # One thread: the batch is then checked in order and stops at the first collision, so
        # the first True is the first colliding state. The loop runs in C++ (no Python call
        # per state): 8 us instead of 12.5 us per free state of the UR10 in the CGRAS cell.
        hits = pin.computeCollisionsInParallel(1, self._pool, np.asfortranarray(states.T), True, True)
        index = np.flatnonzero(np.asarray(hits, dtype=bool))
        return int(index[0]) if len(index) else -1

    def colliding_pairs(self, q: np.ndarray) -> list[Tuple[str, str]]:
        if not self._pairs or not self.in_collision(q):
            return []  # the broad-phase answer is 50x cheaper than reading every pair's result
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
        best = None
        for k in self._world_pair_indices:
            result = self._gd_distance.distanceResults[k]
            if best is None or result.min_distance < best[1].min_distance:
                best = (k, result)
        k, result = best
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
        self._moving = tuple(l for l in geometry_links if moved(self._link_index[l]))
        self._rigid_body = {l: body(self._link_index[l]) for l in geometry_links}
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
        from scipy.spatial.transform import Rotation

        return list(pose[:3, 3]), list(Rotation.from_matrix(pose[:3, :3]).as_quat())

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
                skip = self._rigid_body[a] == self._rigid_body[b] or _allowed(self.acm, a, b)
                pb.setCollisionFilterPair(rid, rid, self._link_index[a], self._link_index[b], int(not skip),
                                          physicsClientId=cid)
        static_links = [l for l in self._links if l not in self._moving]
        for w in world:
            pos, quat = self._pos_quat(w.pose)
            uid = pb.createMultiBody(0, self._shape(w.shape), basePosition=pos, baseOrientation=quat,
                                     physicsClientId=cid)
            self._objects[w.name] = uid
            for link in self._links:
                skip = link in static_links or _allowed(self.acm, link, w.name)
                pb.setCollisionFilterPair(rid, uid, self._link_index[link], -1, int(not skip), physicsClientId=cid)
        for a in attached:
            frame_id = self.robot.model.getFrameId(a.link)
            if frame_id >= len(self.robot.model.frames):
                raise UnknownNameError("link", a.link, tuple(self._link_index))
            uid = pb.createMultiBody(0, self._shape(a.shape), physicsClientId=cid)
            self._attached.append((a, uid, frame_id))
            for link in self._links:
                skip = link in a.allowed_links or _allowed(self.acm, link, a.name)
                pb.setCollisionFilterPair(rid, uid, self._link_index[link], -1, int(not skip), physicsClientId=cid)
            for name, wid in self._objects.items():
                pb.setCollisionFilterPair(uid, wid, -1, -1, int(not _allowed(self.acm, a.name, name)),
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
        items = [(l, self._robot_id, self._link_index[l]) for l in self._moving]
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
        out, per_pair = [], {}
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
        movers = [(self._robot_id, self._link_index[l]) for l in self._moving]
        movers += [(uid, -1) for _, uid, _ in self._attached]
        for uid, link in movers:
            for name, wid in self._objects.items():
                if uid == self._robot_id and _allowed(self.acm, self._index_link[link], name):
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


BACKENDS: Mapping[str, type] = {"coal": CoalBackend, "pybullet": PyBulletBackend}


def make_backend(name: str, robot, acm=None) -> CollisionBackend:
    """Instantiate the backend registered under ``name`` ("coal" or "pybullet")."""
    try:
        cls = BACKENDS[name]
    except (KeyError, TypeError):
        raise UnknownNameError("collision backend", name, tuple(BACKENDS)) from None
    return cls(robot, acm)
