"""Planning scene: the robot's world as the planner sees it.

A :class:`PlanningScene` holds

* world objects (box, sphere, cylinder, mesh) with a name and a pose in the scene frame (the
  robot model's ``base_frame``; poses as 4x4, ``pin.SE3``, ``[x, y, z, roll, pitch, yaw]`` or
  ``[x, y, z, qx, qy, qz, qw]``);
* objects attached to a robot link, which move with it (attaching keeps the object's pose
  relative to the link; the object may touch its link and the given touch links);
* the allowed-collision matrix (ACM) of the robot (see :mod:`.acm`) plus entries added by hand;
* optional workspace bounds (an axis-aligned box every moving link and attached object must
  stay inside);

and answers state queries: :meth:`PlanningScene.is_state_valid` (validity with the colliding
pairs named), :meth:`~PlanningScene.min_distance` (signed distance to the world) and
:meth:`~PlanningScene.contacts`.

Every mutation validates its input first and either applies completely or raises and leaves
the scene as it was. :meth:`PlanningScene.snapshot` returns a picklable
:class:`SceneSnapshot`, from which :meth:`PlanningScene.from_snapshot` rebuilds an equal scene
(in a planning worker process, for instance).

Collision backend: coal (through a Pinocchio GeometryModel, with coal's naive broad phase: every
pair of bounding boxes compared, see :mod:`.collision.coal_backend`) is the default; a private
PyBullet DIRECT client is available as ``backend="pybullet"``. The choice was made by
measurement (``bench/planning.py``, figures in ``bench/results/planning.json``): on the UR10 in
the benchmark cell, per boolean state check over 3,000 random configurations, coal took 15 us
(13 us free, 15 us colliding, 10 us per state batched) against PyBullet's 74 us (20 us free, 160
us colliding: Bullet collects every contact point before it can answer); the first 24 benchmark
plans took a median of 1.8 ms with coal and 3.2 ms with PyBullet. coal also keeps one kinematic
model: FK, IK and collision geometry all come from the same Pinocchio model, where PyBullet is a
second model that has to agree.
"""
from __future__ import annotations

import dataclasses
import itertools
import threading
from typing import Iterable, Sequence, Tuple

import numpy as np

from arm_commander.geometry.poses import pose_matrix as kernel_pose_matrix
from arm_commander.planning.acm import AllowedCollisionMatrix
from arm_commander.planning.collision import (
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
    make_backend,
    validate_shape,
)
from arm_commander.planning.errors import InvalidInputError, UnknownNameError

__all__ = ["PlanningScene", "SceneSnapshot", "StateValidity", "pose_matrix", "with_obstacles",
           "Box", "Sphere", "Cylinder", "Mesh", "WorkspaceBounds"]


# Scene versions are drawn from one process-wide counter, so two different scenes never share a
# version number: "same version" means "same content" (a snapshot and the scene rebuilt from it).
_VERSIONS = itertools.count(1)
_VERSIONS_LOCK = threading.Lock()


def _next_version() -> int:
    with _VERSIONS_LOCK:
        return next(_VERSIONS)


def pose_matrix(value, name: str = "pose") -> np.ndarray:
    """A pose given as 4x4 / ``pin.SE3`` / xyz+rpy (6) / xyz+quaternion xyzw (7) (or a Pose-like
    object) as a 4x4 array: the kernel's :func:`arm_commander.geometry.poses.pose_matrix`.

    Raises InvalidInputError naming ``name`` for any other shape, NaN/inf entries, a zero
    quaternion or a non-rotation 3x3 block.
    """
    return kernel_pose_matrix(value, name, error=InvalidInputError)


def _frozen(matrix: np.ndarray) -> np.ndarray:
    out = np.array(matrix, dtype=float)
    out.setflags(write=False)
    return out


@dataclasses.dataclass(frozen=True)
class StateValidity:
    """Result of :meth:`PlanningScene.is_state_valid`; truthy when the state is valid.

    Attributes:
        valid: no checked pair collides, every joint is within its limits, every moving body is
            inside the workspace bounds.
        colliding_pairs: (robot-side body, other body) names, e.g. ("forearm_link",
            "box_wall_east"); walls of the workspace bounds appear as "workspace_bounds[x_max]".
        limit_violations: joints outside their limits, e.g. "elbow_joint=3.5 outside [-3.14, 3.14]".
    """

    valid: bool
    colliding_pairs: Tuple[Tuple[str, str], ...] = ()
    limit_violations: Tuple[str, ...] = ()

    def __bool__(self) -> bool:
        return self.valid

    @property
    def colliding_objects(self) -> Tuple[str, ...]:
        """Every body named in a colliding pair (links and objects), first-seen order."""
        return tuple(dict.fromkeys(n for pair in self.colliding_pairs for n in pair))

    def describe(self) -> str:
        """One line for error messages: what makes the state invalid ("valid" if nothing)."""
        parts = []
        if self.limit_violations:
            parts.append("outside joint limits: " + ", ".join(self.limit_violations))
        if self.colliding_pairs:
            parts.append("in collision: " + ", ".join(f"{a} with {b}" for a, b in self.colliding_pairs))
        return "; ".join(parts) if parts else "valid"


@dataclasses.dataclass(frozen=True)
class SceneSnapshot:
    """Everything needed to rebuild a scene for the same robot model: plain picklable data."""

    frame: str
    objects: Tuple[WorldBody, ...]
    attached: Tuple[AttachedBody, ...]
    acm: Tuple[Tuple[str, str, str], ...]
    bounds: WorkspaceBounds | None
    backend: str
    version: int


class PlanningScene:
    """World objects, attached objects, ACM and workspace bounds around one robot model.

    Not thread-safe: the scene owns one collision backend (a mutable workspace). Give each
    planning thread its own :meth:`copy` and each process a scene rebuilt from a
    :meth:`snapshot`.
    """

    def __init__(self, robot, acm: AllowedCollisionMatrix | None = None, *, backend: str = "coal",
                 bounds: WorkspaceBounds | None = None) -> None:
        """Args:
            robot: the ``RobotModel``.
            acm: the robot's allowed-collision matrix (copied); default: an empty one, i.e.
                every pair of links that can move relative to each other is checked.
            backend: collision backend name, "coal" (default) or "pybullet".
            bounds: workspace bounds (default none).
        """
        if acm is not None and not isinstance(acm, AllowedCollisionMatrix):
            raise InvalidInputError(f"acm: {acm!r} is not an AllowedCollisionMatrix")
        if bounds is not None and not isinstance(bounds, WorkspaceBounds):
            raise InvalidInputError(f"bounds: {bounds!r} is not a WorkspaceBounds")
        self._robot = robot
        self._acm = acm.copy() if acm is not None else AllowedCollisionMatrix()
        self._backend_name = backend
        self._backend = make_backend(backend, robot, self._acm)
        self._objects: dict[str, WorldBody] = {}
        self._attached: dict[str, AttachedBody] = {}
        self._bounds = bounds
        self._version = _next_version()
        self._link_names = set(robot.link_names)
        if bounds is not None:
            self._backend.rebuild((), (), bounds, self._acm)

    # -- properties ----------------------------------------------------------------------------

    @property
    def robot(self):
        return self._robot

    @property
    def frame(self) -> str:
        """Name of the scene frame (the robot model's base frame); every pose is in it."""
        return self._robot.base_frame

    @property
    def backend(self):
        """The collision backend (for measurement; use the scene's methods to query)."""
        return self._backend

    @property
    def backend_name(self) -> str:
        return self._backend_name

    @property
    def acm(self) -> AllowedCollisionMatrix:
        """A copy of the allowed-collision matrix."""
        return self._acm.copy()

    @property
    def version(self) -> int:
        """Changes with every successful change; unique among the scenes of a process, and
        copied by snapshots (workers compare it to stay in sync)."""
        return self._version

    @property
    def workspace_bounds(self) -> WorkspaceBounds | None:
        return self._bounds

    @property
    def objects(self) -> dict[str, WorldBody]:
        """World objects by name (a copy)."""
        return dict(self._objects)

    @property
    def attached_objects(self) -> dict[str, AttachedBody]:
        """Attached objects by name (a copy)."""
        return dict(self._attached)

    def object_names(self) -> list[str]:
        """Names of the world objects and attached objects."""
        return list(self._objects) + list(self._attached)

    def has_object(self, name: str) -> bool:
        return name in self._objects or name in self._attached

    def get_object(self, name: str) -> WorldBody:
        """The world object ``name``."""
        try:
            return self._objects[name]
        except (KeyError, TypeError):
            raise UnknownNameError("world object", name, tuple(self._objects)) from None

    # -- mutation ------------------------------------------------------------------------------

    def _commit(self, objects: dict, attached: dict, bounds, acm) -> None:
        """Rebuild the backend with the new content; on failure restore the old one."""
        try:
            self._backend.rebuild(tuple(objects.values()), tuple(attached.values()), bounds, acm)
        except Exception:
            self._backend.rebuild(tuple(self._objects.values()), tuple(self._attached.values()),
                                  self._bounds, self._acm)
            raise
        self._objects, self._attached, self._bounds, self._acm = objects, attached, bounds, acm
        self._version = _next_version()

    def _check_new_name(self, name: object) -> str:
        if not isinstance(name, str) or not name.strip():
            raise InvalidInputError(f"object name: {name!r} must be a non-empty string")
        if name in self._objects or name in self._attached:
            raise InvalidInputError(f"object name: {name!r} is already in the scene (remove it first)")
        if name in self._link_names:
            raise InvalidInputError(f"object name: {name!r} is the name of a robot link")
        if name in bound_body_names():
            raise InvalidInputError(f"object name: {name!r} is reserved for the workspace bounds")
        return name

    def _check_link(self, link: object, what: str) -> str:
        if not isinstance(link, str) or link not in self._link_names:
            raise UnknownNameError(f"link ({what})", link, tuple(sorted(self._link_names)))
        return link

    def add_object(self, name: str, shape: Shape, pose) -> None:
        """Add a world object ``name`` of ``shape`` at ``pose`` (scene frame)."""
        name = self._check_new_name(name)
        shape = validate_shape(shape, f"object {name!r} shape")
        body = WorldBody(name, shape, _frozen(pose_matrix(pose, f"object {name!r} pose")))
        objects = dict(self._objects)
        objects[name] = body
        self._commit(objects, self._attached, self._bounds, self._acm)

    def add_box(self, name: str, size: Sequence[float], pose) -> None:
        """Add a box with full edge lengths ``size`` centred at ``pose``."""
        self._check_new_name(name)
        self.add_object(name, _shape_for(name, Box, size), pose)

    def add_sphere(self, name: str, radius: float, pose) -> None:
        """Add a sphere of ``radius`` centred at ``pose`` (a 3-vector position is accepted)."""
        self._check_new_name(name)
        self.add_object(name, _shape_for(name, Sphere, radius), _position_or_pose(pose, name))

    def add_cylinder(self, name: str, radius: float, length: float, pose) -> None:
        """Add a cylinder (axis along the pose's z) centred at ``pose``."""
        self._check_new_name(name)
        self.add_object(name, _shape_for(name, Cylinder, radius, length), pose)

    def add_mesh(self, name: str, path: str, pose, scale: Sequence[float] = (1.0, 1.0, 1.0),
                 convex: bool = False) -> None:
        """Add a mesh file (STL/OBJ/DAE) at ``pose``; ``convex`` checks its convex hull."""
        self._check_new_name(name)
        self.add_object(name, _shape_for(name, Mesh, path, scale, convex), pose)

    def move_object(self, name: str, pose) -> None:
        """Give the world object ``name`` a new pose."""
        body = self.get_object(name)
        objects = dict(self._objects)
        objects[name] = WorldBody(name, body.shape, _frozen(pose_matrix(pose, f"object {name!r} pose")))
        self._commit(objects, self._attached, self._bounds, self._acm)

    def remove_object(self, name: str) -> None:
        """Remove a world object or an attached object."""
        if name in self._objects:
            objects = dict(self._objects)
            del objects[name]
            self._commit(objects, self._attached, self._bounds, self._acm)
        elif name in self._attached:
            attached = dict(self._attached)
            del attached[name]
            self._commit(self._objects, attached, self._bounds, self._acm)
        else:
            raise UnknownNameError("object", name, tuple(self.object_names()))

    def clear(self) -> None:
        """Remove every world and attached object (the ACM and bounds stay)."""
        self._commit({}, {}, self._bounds, self._acm)

    def attach_object(self, name: str, q, link: str | None = None, touch_links: Iterable[str] = ()) -> None:
        """Attach the world object ``name`` to ``link`` (default: the end-effector link).

        The object keeps its current pose relative to the link at configuration ``q`` and
        then moves with the link. It is not checked against ``link`` and ``touch_links``.
        """
        body = self.get_object(name)
        link = self._check_link(self._robot.end_effector_link if link is None else link, "attach")
        touch = tuple(self._check_link(t, "touch_links") for t in touch_links)
        q = self._robot.check_configuration(q, "q (attach)")
        link_pose = self._robot.frame_pose(q, link)
        relative = np.linalg.inv(link_pose) @ body.pose
        objects = dict(self._objects)
        del objects[name]
        attached = dict(self._attached)
        attached[name] = AttachedBody(name, body.shape, link, _frozen(relative), tuple(dict.fromkeys((link,) + touch)))
        self._commit(objects, attached, self._bounds, self._acm)

    def add_attached_object(self, name: str, shape: Shape, link: str | None = None, pose=None,
                            touch_links: Iterable[str] = ()) -> None:
        """Add a new object already attached to ``link`` at ``pose`` in the link frame."""
        name = self._check_new_name(name)
        shape = validate_shape(shape, f"object {name!r} shape")
        link = self._check_link(self._robot.end_effector_link if link is None else link, "attach")
        touch = tuple(self._check_link(t, "touch_links") for t in touch_links)
        relative = np.eye(4) if pose is None else pose_matrix(pose, f"object {name!r} pose in {link}")
        attached = dict(self._attached)
        attached[name] = AttachedBody(name, shape, link, _frozen(relative), tuple(dict.fromkeys((link,) + touch)))
        self._commit(self._objects, attached, self._bounds, self._acm)

    def detach_object(self, name: str, q) -> None:
        """Put the attached object ``name`` back into the world where the link holds it at ``q``."""
        try:
            body = self._attached[name]
        except (KeyError, TypeError):
            raise UnknownNameError("attached object", name, tuple(self._attached)) from None
        q = self._robot.check_configuration(q, "q (detach)")
        pose = self._robot.frame_pose(q, body.link) @ body.link_pose
        attached = dict(self._attached)
        del attached[name]
        objects = dict(self._objects)
        objects[name] = WorldBody(name, body.shape, _frozen(pose))
        self._commit(objects, attached, self._bounds, self._acm)

    def attached_object_pose(self, name: str, q) -> np.ndarray:
        """Pose (scene frame) of the attached object ``name`` at configuration ``q``."""
        try:
            body = self._attached[name]
        except (KeyError, TypeError):
            raise UnknownNameError("attached object", name, tuple(self._attached)) from None
        return self._robot.frame_pose(self._robot.check_configuration(q), body.link) @ body.link_pose

    def allow_collision(self, a: str, b: str) -> None:
        """Stop checking the pair (robot links and/or object names)."""
        self._check_known_body(a)
        self._check_known_body(b)
        acm = self._acm.copy()
        acm.allow(a, b, "user")
        self._commit(self._objects, self._attached, self._bounds, acm)

    def disallow_collision(self, a: str, b: str) -> None:
        """Check the pair again (undo an ACM entry)."""
        self._check_known_body(a)
        self._check_known_body(b)
        acm = self._acm.copy()
        acm.disallow(a, b)
        self._commit(self._objects, self._attached, self._bounds, acm)

    def _check_known_body(self, name: str) -> None:
        if not (isinstance(name, str) and (name in self._link_names or self.has_object(name))):
            raise UnknownNameError("link or object", name, tuple(sorted(self._link_names)) + tuple(self.object_names()))

    def set_workspace_bounds(self, minimum: Sequence[float], maximum: Sequence[float]) -> None:
        """States where a moving link or attached object leaves this box become invalid."""
        try:
            bounds = WorkspaceBounds(tuple(minimum), tuple(maximum))  # type: ignore[arg-type]  # checked inside
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InvalidInputError):
                raise
            raise InvalidInputError(f"workspace bounds: minimum {minimum!r} / maximum {maximum!r}: {exc}") from None
        self._commit(self._objects, self._attached, bounds, self._acm)

    def clear_workspace_bounds(self) -> None:
        self._commit(self._objects, self._attached, None, self._acm)

    # -- queries -------------------------------------------------------------------------------

    def in_collision(self, q) -> bool:
        """Fast boolean check (collisions and bounds, not joint limits) for an already
        validated configuration array; the planner's inner loop."""
        return self._backend.in_collision(q)

    def first_collision(self, states) -> int:
        """Index of the first colliding configuration of ``states`` (N x nq, validated, in
        order), or -1; batched in the backend (dense path checks)."""
        return self._backend.first_collision(states)

    def first_collision_on_segment(self, a, b, n: int) -> int:
        """Index of the first colliding state of ``a + (k / n) (b - a)``, k = 1 .. n (validated ends,
        both within limits), or -1; interpolated in the backend."""
        return self._backend.first_collision_on_segment(a, b, n)

    def is_state_valid(self, q) -> StateValidity:
        """Validity of configuration ``q`` with every colliding pair and limit violation named."""
        q = self._robot.check_configuration(q)
        violations = tuple(str(v) for v in self._robot.limit_violations(q))
        pairs = tuple(self._backend.colliding_pairs(q))
        return StateValidity(not pairs and not violations, pairs, violations)

    def min_distance(self, q) -> DistanceResult:
        """Signed distance from the robot (and attached objects) to the nearest world object."""
        return self._backend.distance_to_world(self._robot.check_configuration(q))

    def contacts(self, q, max_per_pair: int = 4) -> list[Contact]:
        """Contact points (position, normal, depth) of every colliding pair at ``q``."""
        return self._backend.contacts(self._robot.check_configuration(q), max_per_pair)

    # -- copies --------------------------------------------------------------------------------

    def snapshot(self) -> SceneSnapshot:
        """A picklable description of the scene (objects, attached, ACM, bounds)."""
        return SceneSnapshot(self.frame, tuple(self._objects.values()), tuple(self._attached.values()),
                             tuple(self._acm.entries()), self._bounds, self._backend_name, self._version)

    @classmethod
    def from_snapshot(cls, robot, snapshot: SceneSnapshot, backend: str | None = None) -> "PlanningScene":
        """Rebuild a scene from :meth:`snapshot` for the same robot model."""
        scene = cls(robot, AllowedCollisionMatrix(snapshot.acm), backend=backend or snapshot.backend)
        scene.apply_snapshot(snapshot)
        return scene

    def apply_snapshot(self, snapshot: SceneSnapshot) -> None:
        """Replace this scene's content by the snapshot's (the backend stays)."""
        if not isinstance(snapshot, SceneSnapshot):
            raise InvalidInputError(f"snapshot: {snapshot!r} is not a SceneSnapshot")
        if snapshot.frame != self.frame:
            raise InvalidInputError(f"snapshot frame {snapshot.frame!r} differs from the scene frame {self.frame!r}")
        for body in snapshot.attached:
            self._check_link(body.link, f"attached object {body.name!r}")
        self._commit({b.name: b for b in snapshot.objects}, {b.name: b for b in snapshot.attached},
                     snapshot.bounds, AllowedCollisionMatrix(snapshot.acm))
        self._version = snapshot.version

    def copy(self) -> "PlanningScene":
        """An independent scene with the same content and its own backend workspace."""
        return PlanningScene.from_snapshot(self._robot, self.snapshot())

    def __repr__(self) -> str:
        return (f"PlanningScene(frame={self.frame!r}, objects={list(self._objects)}, "
                f"attached={list(self._attached)}, bounds={self._bounds}, backend={self._backend_name!r})")


def with_obstacles(snapshot: SceneSnapshot, obstacles: Sequence[WorldBody]) -> SceneSnapshot:
    """``snapshot`` with extra world bodies (a new version, so a worker rebuilds it); itself for none."""
    if not obstacles:
        return snapshot
    return dataclasses.replace(snapshot, objects=snapshot.objects + tuple(obstacles), version=_next_version())


def _is_seq(value) -> bool:
    return isinstance(value, (list, tuple, np.ndarray))


def _shape_for(name: str, cls, *args) -> Shape:
    try:
        return cls(*args)
    except InvalidInputError as exc:
        raise InvalidInputError(f"object {name!r}: {exc}") from None


def _position_or_pose(pose, name: str):
    """Spheres are orientation-free: accept a bare [x, y, z] position as well as a pose."""
    if _is_seq(pose) and np.asarray(pose).shape == (3,):
        arr = np.asarray(pose, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"object {name!r} position: contains NaN or inf: {arr.tolist()}")
        T = np.eye(4)
        T[:3, 3] = arr
        return T
    return pose
