"""The interface every core of the GeneralCommander implements (ROS core, in-process core).

A core is the GeneralCommander's only view of the robot platform. It knows the robot state,
frames, the planning scene, named poses and custom frames, and executes a
:class:`~.targets.MoveRequest` or a :class:`~.targets.ServoRequest` asynchronously, returning a
:class:`MoveHandle`. It holds no commander state (READY/BUSY/...): several GeneralCommanders
may share one core, each tracking its own handles.

Conventions (identical across cores, so the contract suite runs unchanged against both):

* Poses are 4x4 numpy arrays; positions 3-vectors; joint values float lists in
  :meth:`CommanderCore.joint_names` order or dicts name -> value.
* ``reference_frame=None`` means the planning frame (:meth:`CommanderCore.planning_frame`).
  A frame is any robot link, scene object (world or attached), custom frame or the planning
  frame itself.
* Bad input raises ``ValueError`` (the planning library's InvalidInputError/UnknownNameError
  or :class:`~.targets.TargetError`) naming the value; nothing changes.
* Every blocking method takes a timeout; methods that queue work never block.
* Times of joint-state samples are robot (simulated) time in seconds.

Implementations: :class:`~.inprocess_core.InProcessCore` (planning library + PyBullet
SimDriver in this process) and the ROS core (client of the commander node).
"""
from __future__ import annotations

import abc
import collections
import enum
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.targets import MoveRequest, ServoRequest

__all__ = ["MovePhase", "MoveResult", "MoveHandle", "JointStateSample", "JointStateBuffer",
           "JointStateRecording", "SceneObjectInfo", "CommanderCore"]


class MovePhase(enum.Enum):
    """Where a move stands."""

    PENDING = "PENDING"        # accepted, not started
    PLANNING = "PLANNING"      # resolving and planning
    EXECUTING = "EXECUTING"    # the trajectory (or servo stream) runs on the robot
    STOPPING = "STOPPING"      # cancelled: braking to rest
    DONE = "DONE"


@dataclass(frozen=True)
class MoveResult:
    """How a move ended.

    state: SUCCEEDED, ABORTED (cancelled, preempted, stopped by the robot) or ERROR (invalid,
        unreachable, in collision, no plan).
    error_code: why (CommanderErrorCode.SUCCESS when it succeeded).
    message: human-readable detail naming the offending value / object / constraint.
    planning_time: wall time spent resolving + planning [s].
    execution_time: robot time the execution took [s] (0 if it never started).
    moved: whether a trajectory was sent to the robot.
    final_positions: measured joint positions at the end (None if unknown).
    """

    state: GeneralCommanderStates
    error_code: CommanderErrorCode
    message: str = ""
    planning_time: float = 0.0
    execution_time: float = 0.0
    moved: bool = False
    final_positions: Optional[Tuple[float, ...]] = None

    def __post_init__(self) -> None:
        if not self.state.is_final:
            raise ValueError(f"MoveResult: state {self.state.name} is not a final state")


class MoveHandle:
    """Handle of one asynchronous move (or servo session) of a core. Thread-safe.

    The core calls :meth:`_set_phase` and :meth:`_finish`; clients call :meth:`cancel`,
    :meth:`wait`, :meth:`result`, :meth:`add_done_callback` (and :meth:`update_twist` for a
    servo session). Done callbacks run once, in the thread that finishes the move (or at once
    in the caller's thread if it is already done); they must return quickly and not raise.
    """

    def __init__(self, request_id: str, request: Any,
                 cancel_fn: Optional[Callable[[], None]] = None,
                 twist_fn: Optional[Callable[[Sequence[float]], None]] = None) -> None:
        self.request_id = request_id
        self.request = request
        self._cancel_fn = cancel_fn
        self._twist_fn = twist_fn
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._phase = MovePhase.PENDING
        self._result: Optional[MoveResult] = None
        self._callbacks: List[Callable[[MoveResult], None]] = []
        self._cancel_requested = False

    # -------------------------------------------------------------- client side
    @property
    def phase(self) -> MovePhase:
        return self._phase

    @property
    def cancel_requested(self) -> bool:
        return self._cancel_requested

    def done(self) -> bool:
        return self._done.is_set()

    def result(self) -> Optional[MoveResult]:
        """The result, or None while the move runs."""
        return self._result

    def wait(self, timeout: float) -> Optional[MoveResult]:
        """Block until done or ``timeout`` seconds passed; the result or None."""
        self._done.wait(max(0.0, float(timeout)))
        return self._result

    def cancel(self) -> None:
        """Request cancellation (of the planning or of the motion); returns at once. The move
        then ends ABORTED/CANCELLED once the arm is at rest (or with its own result if it
        finished first)."""
        with self._lock:
            if self._done.is_set() or self._cancel_requested:
                return
            self._cancel_requested = True
            fn = self._cancel_fn
        if fn is not None:
            fn()

    def update_twist(self, twist: Sequence[float]) -> None:
        """Servo sessions: a new twist (6 numbers); refreshes the deadman. ValueError for other moves."""
        if self._twist_fn is None:
            raise ValueError(f"move {self.request_id}: update_twist is only for servo sessions")
        self._twist_fn(twist)

    def add_done_callback(self, fn: Callable[[MoveResult], None]) -> None:
        """Call ``fn(result)`` once the move is done (at once if it already is)."""
        with self._lock:
            if not self._done.is_set():
                self._callbacks.append(fn)
                return
            result = self._result
        fn(result)  # type: ignore[arg-type]

    # -------------------------------------------------------------- core side
    def _set_phase(self, phase: MovePhase) -> None:
        with self._lock:
            if not self._done.is_set():
                self._phase = phase

    def _finish(self, result: MoveResult) -> bool:
        """Record the result (first call wins) and run the callbacks; False if already done."""
        with self._lock:
            if self._done.is_set():
                return False
            self._result = result
            self._phase = MovePhase.DONE
            callbacks, self._callbacks = self._callbacks, []
            self._done.set()
        for fn in callbacks:
            try:
                fn(result)
            except Exception:  # a client's callback must not break the core's thread
                import logging
                logging.getLogger(__name__).exception("move %s: done callback failed", self.request_id)
        return True

    def __repr__(self) -> str:
        return f"MoveHandle({self.request_id}, {self._phase.name})"


@dataclass(frozen=True)
class JointStateSample:
    """One measured joint state (robot time [s], joint order of ``names``)."""

    time: float
    names: Tuple[str, ...]
    position: Tuple[float, ...]
    velocity: Tuple[float, ...]


class JointStateRecording:
    """Joint states recorded between :meth:`CommanderCore.record_joint_states` and :meth:`stop`."""

    def __init__(self, remove: Callable[[], None]) -> None:
        self._samples: List[JointStateSample] = []
        self._lock = threading.Lock()
        self._remove = remove
        self._active = True

    def _add(self, sample: JointStateSample) -> None:
        with self._lock:
            if self._active:
                self._samples.append(sample)

    def stop(self) -> List[JointStateSample]:
        """Stop recording; the samples (also available from :meth:`samples`)."""
        with self._lock:
            self._active = False
        self._remove()
        return self.samples()

    def samples(self) -> List[JointStateSample]:
        with self._lock:
            return list(self._samples)

    def positions(self) -> np.ndarray:
        """(N, n) positions of the samples so far."""
        s = self.samples()
        return np.array([x.position for x in s]).reshape(len(s), -1)

    def velocities(self) -> np.ndarray:
        s = self.samples()
        return np.array([x.velocity for x in s]).reshape(len(s), -1)

    def __enter__(self) -> "JointStateRecording":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stop()


class JointStateBuffer:
    """Thread-safe ring buffer of the latest joint states plus fan-out to recordings and
    listeners. Cores feed it with :meth:`push`."""

    def __init__(self, capacity: int = 2000) -> None:
        self._lock = threading.Lock()
        self._buffer: "collections.deque[JointStateSample]" = collections.deque(maxlen=capacity)
        self._listeners: Dict[int, Callable[[JointStateSample], None]] = {}
        self._next = 0
        self._new = threading.Condition(self._lock)

    def push(self, sample: JointStateSample) -> None:
        with self._lock:
            self._buffer.append(sample)
            listeners = list(self._listeners.values())
            self._new.notify_all()
        for fn in listeners:
            fn(sample)

    def latest(self) -> Optional[JointStateSample]:
        with self._lock:
            return self._buffer[-1] if self._buffer else None

    def history(self, since: Optional[float] = None) -> List[JointStateSample]:
        """Buffered samples (the last ``capacity``), those at or after robot time ``since``."""
        with self._lock:
            items = list(self._buffer)
        return items if since is None else [s for s in items if s.time >= since]

    def wait_for_sample(self, after_time: float, timeout: float) -> Optional[JointStateSample]:
        """Block until a sample newer than ``after_time`` arrives (or timeout); it or None."""
        deadline = time.monotonic() + max(0.0, timeout)
        with self._lock:
            while True:
                if self._buffer and self._buffer[-1].time > after_time:
                    return self._buffer[-1]
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._new.wait(remaining)

    def add_listener(self, fn: Callable[[JointStateSample], None]) -> Callable[[], None]:
        """Call ``fn(sample)`` for every new sample (from the feeding thread); returns a remover."""
        with self._lock:
            key = self._next
            self._next += 1
            self._listeners[key] = fn

        def remove() -> None:
            with self._lock:
                self._listeners.pop(key, None)
        return remove


@dataclass(frozen=True)
class SceneObjectInfo:
    """A scene object as the core reports it (pose in the planning frame)."""

    name: str
    shape: str                       # "box" | "sphere" | "cylinder" | "mesh"
    dimensions: Tuple[float, ...]    # box size; (radius,); (radius, length); mesh scale
    pose: np.ndarray = field(compare=False)   # 4x4 in the planning frame (current, if attached)
    attached_to: Optional[str] = None
    mesh_path: Optional[str] = None
    baseline: bool = False           # part of the cell (not removed by reset_world)


class CommanderCore(abc.ABC):
    """Abstract core; see the module docstring for the conventions.

    Subclasses feed :attr:`joint_states` with every measured joint state; the joint-state
    history, recordings and the at-rest check come from there, identically for every core.
    """

    def __init__(self) -> None:
        self.joint_states = JointStateBuffer()

    # -------------------------------------------------------------- lifecycle
    @abc.abstractmethod
    def wait_until_ready(self, timeout: float) -> bool:
        """Block until the core has a robot state and can plan (or timeout); whether it is ready."""

    @abc.abstractmethod
    def is_ready(self) -> bool:
        """Whether the core can accept moves now (non-blocking)."""

    @abc.abstractmethod
    def shutdown(self, timeout: float = 5.0) -> None:
        """Stop threads/processes and release resources (idempotent)."""

    # -------------------------------------------------------------- description
    @abc.abstractmethod
    def joint_names(self) -> Tuple[str, ...]:
        """The planning group's joints, in configuration order."""

    @abc.abstractmethod
    def planning_frame(self) -> str:
        """The frame poses default to (the robot model's root, e.g. ``world``)."""

    @abc.abstractmethod
    def end_effector_link(self) -> str:
        """The default end-effector link of moves."""

    @abc.abstractmethod
    def set_end_effector_link(self, link: str) -> None:
        """Change the default end-effector link (UnknownNameError for a link not in the model)."""

    @abc.abstractmethod
    def link_names(self) -> Tuple[str, ...]:
        """Links of the robot model."""

    @abc.abstractmethod
    def info(self) -> Dict[str, Any]:
        """Key facts (robot, frames, planner, scene) as plain data."""

    # -------------------------------------------------------------- state and frames
    def current_joint_positions(self) -> Dict[str, float]:
        """Latest measured joint positions by name (ValueError before the first state)."""
        s = self.joint_states.latest()
        if s is None:
            raise ValueError("no joint state received yet")
        return dict(zip(s.names, s.position, strict=False))

    def joint_state_history(self, since: Optional[float] = None) -> List[JointStateSample]:
        """The buffered recent joint states (robot time >= ``since``)."""
        return self.joint_states.history(since)

    def record_joint_states(self) -> JointStateRecording:
        """Start recording every joint state from now on (``with`` or ``.stop()``)."""
        holder: Dict[str, Callable[[], None]] = {}
        rec = JointStateRecording(lambda: holder["remove"]())
        holder["remove"] = self.joint_states.add_listener(rec._add)
        return rec

    def robot_time(self) -> float:
        """Robot time of the latest joint state [s] (0 before the first)."""
        s = self.joint_states.latest()
        return 0.0 if s is None else s.time

    def arm_at_rest(self, threshold: float = 1e-3) -> bool:
        """Whether the latest measured joint velocities are all below ``threshold`` [rad/s]."""
        s = self.joint_states.latest()
        return s is not None and max(abs(v) for v in s.velocity) < threshold

    def wait_until_at_rest(self, timeout: float, threshold: float = 1e-3) -> bool:
        """Block until a fresh joint state shows the arm at rest (or timeout)."""
        deadline = time.monotonic() + max(0.0, timeout)
        last = self.robot_time()
        while True:
            remaining = deadline - time.monotonic()
            s = self.joint_states.wait_for_sample(last, max(0.0, min(remaining, 0.5)))
            if s is not None:
                last = s.time
                if max(abs(v) for v in s.velocity) < threshold:
                    return True
            if time.monotonic() >= deadline:
                return False

    @abc.abstractmethod
    def frame_pose(self, frame: str, reference_frame: Optional[str] = None,
                   joint_positions: Optional[Sequence[float]] = None) -> np.ndarray:
        """Pose (4x4) of ``frame`` in ``reference_frame`` at the current state (or at the given
        joint positions, group order). UnknownNameError naming an unknown frame."""

    @abc.abstractmethod
    def has_frame(self, frame: str) -> bool:
        """Whether ``frame`` is known (link, object, custom frame, planning frame)."""

    @abc.abstractmethod
    def frame_names(self) -> Tuple[str, ...]:
        """Every known frame name."""

    def transform_pose(self, pose: np.ndarray, from_frame: Optional[str], to_frame: Optional[str]) -> np.ndarray:
        """``pose`` (4x4 in ``from_frame``) expressed in ``to_frame``."""
        src = np.eye(4) if from_frame is None else self.frame_pose(from_frame)
        dst = np.eye(4) if to_frame is None else self.frame_pose(to_frame)
        return np.linalg.inv(dst) @ src @ np.asarray(pose, dtype=float)

    @abc.abstractmethod
    def forward_kinematics(self, joint_positions: Sequence[float], link: Optional[str] = None,
                           reference_frame: Optional[str] = None) -> np.ndarray:
        """Pose (4x4) of ``link`` (default: end-effector) at ``joint_positions`` (group order),
        in ``reference_frame`` (default: planning frame), with the current scene."""

    # -------------------------------------------------------------- scene
    @abc.abstractmethod
    def add_box(self, name: str, size: Sequence[float], pose: np.ndarray,
                reference_frame: Optional[str] = None) -> None:
        """Add a box (full edge lengths) centred at ``pose`` in ``reference_frame``."""

    @abc.abstractmethod
    def add_sphere(self, name: str, radius: float, pose: np.ndarray,
                   reference_frame: Optional[str] = None) -> None:
        """Add a sphere centred at ``pose`` (its position) in ``reference_frame``."""

    @abc.abstractmethod
    def add_cylinder(self, name: str, radius: float, length: float, pose: np.ndarray,
                     reference_frame: Optional[str] = None) -> None:
        """Add a cylinder (axis along the pose's z) centred at ``pose``."""

    @abc.abstractmethod
    def add_mesh(self, name: str, path: str, pose: np.ndarray, scale: Sequence[float] = (1.0, 1.0, 1.0),
                 reference_frame: Optional[str] = None) -> None:
        """Add a mesh file (STL/OBJ/DAE) at ``pose``."""

    @abc.abstractmethod
    def remove_object(self, name: str) -> None:
        """Remove a world or attached object (UnknownNameError if there is none)."""

    @abc.abstractmethod
    def clear_objects(self) -> None:
        """Remove every object added through the commander (attached ones included). The cell's
        baseline objects stay; the workspace walls are cleared by clear_workspace_walls()."""

    @abc.abstractmethod
    def object_names(self) -> List[str]:
        """Names of the objects added through the commander (world and attached)."""

    @abc.abstractmethod
    def get_object(self, name: str) -> SceneObjectInfo:
        """An object's description and current pose (UnknownNameError if there is none)."""

    @abc.abstractmethod
    def attach_object(self, name: str, link: Optional[str] = None, touch_links: Sequence[str] = ()) -> None:
        """Attach the world object to ``link`` (default: end-effector) at its current relative pose."""

    @abc.abstractmethod
    def detach_object(self, name: str) -> None:
        """Detach an attached object; it stays in the world where it is now."""

    @abc.abstractmethod
    def attached_object_names(self) -> List[str]:
        """Names of the attached objects."""

    @abc.abstractmethod
    def set_workspace_walls(self, minimum: Sequence[float], maximum: Sequence[float]) -> None:
        """Every moving link must stay inside the box [minimum, maximum] (planning frame)."""

    @abc.abstractmethod
    def clear_workspace_walls(self) -> None:
        """Remove the workspace walls."""

    @abc.abstractmethod
    def workspace_walls(self) -> Optional[Tuple[Tuple[float, float, float], Tuple[float, float, float]]]:
        """(minimum, maximum) of the walls, or None."""

    # -------------------------------------------------------------- custom frames
    @abc.abstractmethod
    def add_custom_frame(self, name: str, pose: np.ndarray, parent_frame: Optional[str] = None) -> None:
        """A named frame at ``pose`` relative to ``parent_frame`` (default: planning frame)."""

    @abc.abstractmethod
    def update_custom_frame(self, name: str, pose: Optional[np.ndarray] = None,
                            parent_frame: Optional[str] = None) -> None:
        """Change a custom frame's pose and/or parent (None: unchanged)."""

    @abc.abstractmethod
    def remove_custom_frame(self, name: str) -> None:
        """Remove a custom frame (UnknownNameError if there is none)."""

    @abc.abstractmethod
    def custom_frame_names(self) -> List[str]:
        """Names of the custom frames."""

    @abc.abstractmethod
    def custom_frame(self, name: str) -> Tuple[str, np.ndarray]:
        """(parent frame, 4x4 pose relative to it) of a custom frame (UnknownNameError if none)."""

    @abc.abstractmethod
    def cell_frame_names(self) -> List[str]:
        """Names of the cell's frames (e.g. ``tank``), which are not custom frames."""

    @abc.abstractmethod
    def set_cell_frame_pose(self, name: str, pose: np.ndarray, reference_frame: Optional[str] = None) -> None:
        """Move a cell frame (e.g. ``tank`` after a calibration) to ``pose`` (4x4) in
        ``reference_frame`` (default: planning frame), with the cell objects that belong to it;
        UnknownNameError / InvalidInputError on bad input, nothing changed then."""

    # -------------------------------------------------------------- named poses
    @abc.abstractmethod
    def named_pose_names(self) -> List[str]:
        """Names of the named joint-space poses."""

    @abc.abstractmethod
    def named_pose(self, name: str) -> Dict[str, float]:
        """Joint values of a named pose (UnknownNameError if there is none)."""

    @abc.abstractmethod
    def add_named_pose(self, name: str, joint_values: Sequence[float]) -> None:
        """Add or replace a named pose (group order; validated against the joint limits)."""

    @abc.abstractmethod
    def remove_named_pose(self, name: str) -> None:
        """Forget a named pose (UnknownNameError if there is none)."""

    @abc.abstractmethod
    def save_named_poses(self, path: str) -> None:
        """Write every named pose to a YAML file."""

    @abc.abstractmethod
    def load_named_poses(self, path: str, replace: bool = False) -> List[str]:
        """Read named poses from a YAML file (all or nothing); the names loaded."""

    # -------------------------------------------------------------- motion
    @abc.abstractmethod
    def execute(self, request: MoveRequest) -> MoveHandle:
        """Start a move asynchronously (never blocks on planning or motion). Invalid requests
        are reported through the handle (ERROR), not raised, so every accepted call yields a
        handle and a result."""

    @abc.abstractmethod
    def servo(self, request: ServoRequest) -> MoveHandle:
        """Start a servo session asynchronously; it ends after ``duration``, on cancel, on the
        deadman timeout, or (ABORTED) near a singularity or a collision."""
