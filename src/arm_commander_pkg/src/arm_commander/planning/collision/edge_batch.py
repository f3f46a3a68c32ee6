"""The compiled batch check of the coal backend: all states of a motion in one C call.

:meth:`CoalBackend.first_collision` (the motion checks of the search and the dense re-check of
a path) otherwise makes one Python call per state, each a forward kinematics, a bounding-box
update of every geometry object, coal's naive broad phase and the narrow phase (6.8 us per path
state on the UR10 of the benchmark cell, 4.6 of them with no pair left to the narrow phase).
``libarm_commander_edge_batch.so`` (``csrc/edge_batch.cpp``, built by catkin when coal's
headers are found) does the same per state in C++: forward kinematics of the one-dof joints,
the placement of every primitive, then per checked pair (the same pairs, margins and coal
requests as the Python check, so the same answers) cheap proofs that the pair is farther apart
than its margin (bounding spheres, oriented bounding boxes with the separating axis test, the
distance of two cylinders' axis segments) and coal's narrow phase, warm-started from the pair's
last separating direction, on the pairs they leave: about 2.3 of 207 per path state there,
3.5 us per state in all (bench/planning.py). :meth:`EdgeBatch.first_collision_on_segment`
also interpolates the motion's states in C++ (the values numpy gives).

Used when the library is found (``ARM_COMMANDER_EDGE_BATCH_LIB`` names it, else the
``LD_LIBRARY_PATH`` directories, where catkin's devel/lib is) and the model qualifies: one-dof
revolute / prismatic joints and primitive geometry only (boxes, cylinders, spheres, capsules,
half spaces; a mesh robot such as the Panda, or a mesh in the scene, keeps the Python path).
``ARM_COMMANDER_EDGE_BATCH=0`` turns it off. Calls hold the GIL, as the Pinocchio calls do.
"""
from __future__ import annotations

import ctypes
import os
import weakref
from typing import Optional, Sequence, Tuple

import numpy as np

from arm_commander.planning.errors import InvalidInputError

__all__ = ["EdgeBatch", "library_path", "LIBRARY"]

#: File name of the compiled library (catkin puts it in devel/lib).
LIBRARY = "libarm_commander_edge_batch.so"

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_LIB: list = []  # [ctypes library or None], loaded once


def library_path() -> Optional[str]:
    """Path of the compiled library, or None (not built, or turned off)."""
    if os.environ.get("ARM_COMMANDER_EDGE_BATCH", "1") == "0":
        return None
    explicit = os.environ.get("ARM_COMMANDER_EDGE_BATCH_LIB")
    if explicit:
        return explicit if os.path.isfile(explicit) else None
    for directory in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep):
        candidate = os.path.join(directory, LIBRARY)
        if directory and os.path.isfile(candidate):
            return candidate
    return None


def _library():
    if not _LIB:
        path = library_path()
        lib = None
        if path is not None:
            try:
                # PyDLL holds the GIL during a call, as the Pinocchio calls it replaces do: a
                # backend's buffers are not safe for two threads at once.
                lib = ctypes.PyDLL(path)
            except OSError:
                lib = None  # built against another coal: the Python path runs
        if lib is not None:
            p, i = ctypes.c_void_p, ctypes.c_int
            lib.eb_create.restype = p
            lib.eb_create.argtypes = [i, i, p, p, p, p, p, i, p, p, p, p, i, p, p, p]
            lib.eb_destroy.argtypes = [p]
            lib.eb_first_collision.restype = i
            lib.eb_first_collision.argtypes = [p, p, i]
            lib.eb_first_collision_on_segment.restype = i
            lib.eb_first_collision_on_segment.argtypes = [p, p, p, i]
            lib.eb_narrow_calls.restype = ctypes.c_long
            lib.eb_narrow_calls.argtypes = [p]
        _LIB.append(lib)
    return _LIB[0]


def _pose(placement) -> np.ndarray:
    return np.concatenate([np.asarray(placement.rotation, dtype=float).reshape(9),
                           np.asarray(placement.translation, dtype=float).reshape(3)])


def _joint(model, j: int) -> Optional[Tuple[int, Tuple[float, float, float]]]:
    """(type 1 revolute / 2 prismatic, axis) of joint ``j``, or None if not a one-dof one."""
    joint = model.joints[j]
    name = joint.shortname()
    if joint.nq != 1 or joint.nv != 1:
        return None
    for prefix, kind in (("JointModelR", 1), ("JointModelP", 2)):
        if name in (prefix + "X", prefix + "Y", prefix + "Z"):
            return kind, _AXES[name[-1]]
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, dtype=float)
        return (1 if "Revolute" in name else 2), (float(axis[0]), float(axis[1]), float(axis[2]))
    return None


def _shape(geometry) -> Optional[Tuple[int, Tuple[float, ...]]]:
    """(type code, 4 parameters) of a primitive coal geometry (see csrc/edge_batch.cpp), or None."""
    import coal

    if isinstance(geometry, coal.Box):
        x, y, z = (2.0 * float(v) for v in geometry.halfSide)
        return 0, (x, y, z, 0.0)
    if isinstance(geometry, coal.Cylinder):
        return 1, (float(geometry.radius), 2.0 * float(geometry.halfLength), 0.0, 0.0)
    if isinstance(geometry, coal.Sphere):
        return 2, (float(geometry.radius), 0.0, 0.0, 0.0)
    if isinstance(geometry, coal.Capsule):
        return 3, (float(geometry.radius), 2.0 * float(geometry.halfLength), 0.0, 0.0)
    if isinstance(geometry, coal.Halfspace):
        n = np.asarray(geometry.n, dtype=float)
        return 4, (float(n[0]), float(n[1]), float(n[2]), float(geometry.d))
    return None


class EdgeBatch:
    """A compiled checker of one backend's geometry and pairs (rebuilt with the backend's scene)."""

    def __init__(self, lib, handle: int, nq: int) -> None:
        self._lib = lib
        self._handle = ctypes.c_void_p(handle)
        self.nq = nq
        weakref.finalize(self, lib.eb_destroy, self._handle)

    @classmethod
    def build(cls, model, geometry_model, pairs: Sequence[Tuple[int, int]],
              margins: Sequence[float]) -> Optional["EdgeBatch"]:
        """The batch checker of ``pairs`` (geometry indices of ``geometry_model``, with their security
        margins), or None when the library is missing or the model does not qualify."""
        lib = _library()
        if lib is None or not pairs:
            return None
        njoints = model.njoints
        parent = np.zeros(njoints, dtype=np.int32)
        kind = np.zeros(njoints, dtype=np.int32)
        iq = np.zeros(njoints, dtype=np.int32)
        axis = np.zeros((njoints, 3))
        pose = np.zeros((njoints, 12))
        pose[0, [0, 4, 8]] = 1.0
        for j in range(1, njoints):
            joint = _joint(model, j)
            if joint is None:
                return None
            kind[j], axis[j] = joint[0], joint[1]
            parent[j], iq[j] = int(model.parents[j]), int(model.joints[j].idx_q)
            pose[j] = _pose(model.jointPlacements[j])
        objects = geometry_model.geometryObjects
        gjoint = np.zeros(len(objects), dtype=np.int32)
        gtype = np.zeros(len(objects), dtype=np.int32)
        params = np.zeros((len(objects), 4))
        gpose = np.zeros((len(objects), 12))
        for g, obj in enumerate(objects):
            shape = _shape(obj.geometry)
            if shape is None:
                return None
            gtype[g], params[g] = shape
            gjoint[g] = int(obj.parentJoint)
            gpose[g] = _pose(obj.placement)
        a = np.array([i for i, _ in pairs], dtype=np.int32)
        b = np.array([j for _, j in pairs], dtype=np.int32)
        m = np.asarray(margins, dtype=float)
        arrays = [parent, kind, iq, axis, pose, gjoint, gtype, params, gpose, a, b, m]
        ptr = [np.ascontiguousarray(x).ctypes.data for x in arrays]
        handle = lib.eb_create(int(model.nq), njoints, ptr[0], ptr[1], ptr[2], ptr[3], ptr[4], len(objects),
                               ptr[5], ptr[6], ptr[7], ptr[8], len(a), ptr[9], ptr[10], ptr[11])
        return None if not handle else cls(lib, handle, int(model.nq))

    def first_collision(self, states: np.ndarray) -> int:
        """Index of the first of ``states`` (N x nq, or one state) at which a checked pair collides,
        or -1."""
        states = np.ascontiguousarray(states, dtype=float)
        if states.size % self.nq:
            raise InvalidInputError(f"states: {states.shape} is not a sequence of {self.nq}-vectors")
        return int(self._lib.eb_first_collision(self._handle, states.ctypes.data, states.size // self.nq))

    def first_collision_on_segment(self, a: np.ndarray, b: np.ndarray, n: int) -> int:
        """:meth:`first_collision` of the states ``a + (k / n) (b - a)``, k = 1 .. n, interpolated in
        C++ (the same values as numpy's): one call per motion, no state array."""
        a = np.ascontiguousarray(a, dtype=float)
        b = np.ascontiguousarray(b, dtype=float)
        if a.size != self.nq or b.size != self.nq or n < 1:
            raise InvalidInputError(f"segment: ends of {a.size} and {b.size} values and {n} states; "
                                    f"want {self.nq} values and >= 1 state")
        return int(self._lib.eb_first_collision_on_segment(self._handle, a.ctypes.data, b.ctypes.data, int(n)))

    @property
    def narrow_calls(self) -> int:
        """Narrow-phase calls made so far (pairs the sphere test could not rule out)."""
        return int(self._lib.eb_narrow_calls(self._handle))
