"""The interface every core of the GeneralCommander implements (ROS core, in-process core).

A core is the GeneralCommander's only view of the robot platform. It knows the robot state,
frames, the planning scene, named poses and custom frames, and executes a
:class:`~.requests.MoveRequest` or a :class:`~.requests.ServoRequest` asynchronously, returning a
:class:`~.handles.MoveHandle`. It holds no commander state (READY/BUSY/...): several GeneralCommanders
may share one core, each tracking its own handles.

Conventions (identical across cores, so the contract suite runs unchanged against both):

* Poses are 4x4 numpy arrays; positions 3-vectors; joint values float lists in
  :meth:`CommanderCore.joint_names` order or dicts name -> value.
* ``reference_frame=None`` means the planning frame (:meth:`CommanderCore.planning_frame`).
  A frame is any robot link, scene object (world or attached), custom frame or the planning
  frame itself.
* Bad input raises ``ValueError`` (the planning library's InvalidInputError/UnknownNameError
  or :class:`~.poses.TargetError`) naming the value; nothing changes.
* Every blocking method takes a timeout; methods that queue work never block.
* Times of joint-state samples are robot (simulated) time in seconds.

Implementations: :class:`arm_commander.inprocess.core.InProcessCore` (planning library + PyBullet
SimDriver in this process) and the ROS core (client of the commander node).
"""
from __future__ import annotations

import abc
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

# The handle and joint-state types are part of this interface; they are re-exported here so
# that ``from arm_commander.api.core import MoveHandle`` keeps working.
from arm_commander.api.end_effector import EndEffectorState
from arm_commander.api.handles import MoveHandle, MovePhase, MoveResult
from arm_commander.api.joint_states import JointStateBuffer, JointStateRecording, JointStateSample
from arm_commander.api.requests import MoveRequest, ServoRequest
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.api.tracking import TrackHandle, TrackRequest
from arm_commander.validation.planning_limits import DEFAULT_SCALING

__all__ = ["MovePhase", "MoveResult", "MoveHandle", "JointStateSample", "JointStateBuffer",
           "JointStateRecording", "SceneObjectInfo", "CommanderCore"]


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
    rgba: Optional[Tuple[float, float, float, float]] = None   # display colour (None: the default)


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
    def default_scaling(self) -> Tuple[float, float]:
        """(velocity, acceleration) scaling a GeneralCommander starts with: the robot config's
        ``default_velocity_scaling`` / ``default_acceleration_scaling`` (default 0.1 each, as MoveIt)."""
        return DEFAULT_SCALING, DEFAULT_SCALING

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

    def reset_robot(self, timeout: float = 10.0) -> Tuple[bool, str]:
        """Leave a protective stop as the operator would (the UR dashboard's
        unlock_protective_stop, then play when the robot program stopped): (ok, what was done).
        ok once the robot reports no reason to hold a move back, within ``timeout`` [s]."""
        return False, f"{type(self).__name__} cannot reset the robot"

    def select_controller(self, servo: bool, timeout: float = 10.0) -> Tuple[bool, str]:
        """Make the driver's velocity (``servo``) or trajectory controller the running one
        (the other stopped): (ok, what was done or why not)."""
        return False, f"{type(self).__name__} has no controller switch"

    def invoke_service(self, name: str, service_class: Any, fields: Dict[str, Any], timeout: float) -> Any:
        """Call the ROS service ``name`` of type ``service_class`` with ``fields``, waiting at
        most ``timeout`` [s] in all; its response. Cores without ROS raise RuntimeError."""
        raise RuntimeError(f"invoke_service({name!r}): {type(self).__name__} has no ROS connection; "
                           "ROS services need the ROS core (GeneralCommander(RosCore()))")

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

    def joint_state_age(self) -> Optional[float]:
        """Wall seconds since the latest joint state arrived (None before the first)."""
        return self.joint_states.age()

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
                reference_frame: Optional[str] = None, rgba: Optional[Sequence[float]] = None) -> None:
        """Add a box (full edge lengths) centred at ``pose`` in ``reference_frame``. ``rgba``
        (every ``add_*``): the display colour [r, g, b, a] in [0, 1] (None: the default)."""

    @abc.abstractmethod
    def add_sphere(self, name: str, radius: float, pose: np.ndarray,
                   reference_frame: Optional[str] = None, rgba: Optional[Sequence[float]] = None) -> None:
        """Add a sphere centred at ``pose`` (its position) in ``reference_frame``."""

    @abc.abstractmethod
    def add_cylinder(self, name: str, radius: float, length: float, pose: np.ndarray,
                     reference_frame: Optional[str] = None, rgba: Optional[Sequence[float]] = None) -> None:
        """Add a cylinder (axis along the pose's z) centred at ``pose``."""

    @abc.abstractmethod
    def add_mesh(self, name: str, path: str, pose: np.ndarray, scale: Sequence[float] = (1.0, 1.0, 1.0),
                 reference_frame: Optional[str] = None, rgba: Optional[Sequence[float]] = None) -> None:
        """Add a mesh file (STL/OBJ/DAE; a path, ``file://`` URL or ``package://pkg/...``) at ``pose``."""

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
    def set_workspace_walls(self, minimum: Sequence[float], maximum: Sequence[float],
                            rgba: Optional[Sequence[float]] = None) -> None:
        """Every moving link must stay inside the box [minimum, maximum] (planning frame);
        ``rgba``: the walls' display colour (None: the default)."""

    @abc.abstractmethod
    def clear_workspace_walls(self) -> None:
        """Remove the workspace walls."""

    @abc.abstractmethod
    def workspace_walls(self) -> Optional[Tuple[Tuple[float, float, float], Tuple[float, float, float]]]:
        """(minimum, maximum) of the walls, or None."""

    # -------------------------------------------------------------- custom frames
    @abc.abstractmethod
    def add_custom_frame(self, name: str, pose: np.ndarray, parent_frame: Optional[str] = None,
                         velocity: Optional[Sequence[float]] = None, stamp: Optional[float] = None) -> None:
        """A named frame at ``pose`` relative to ``parent_frame`` (default: planning frame); with
        ``velocity`` [vx, vy, vz, wx, wy, wz] (parent axes) a moving frame whose pose was ``pose``
        at robot time ``stamp`` (None: now), see :mod:`arm_commander.moves.frame_motion`."""

    @abc.abstractmethod
    def update_custom_frame(self, name: str, pose: Optional[np.ndarray] = None,
                            parent_frame: Optional[str] = None, velocity: Optional[Sequence[float]] = None,
                            stamp: Optional[float] = None) -> None:
        """Change a custom frame's pose, parent and/or velocity (None: unchanged); the pose is the
        one at robot time ``stamp`` (None: now)."""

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
        """Names of the cell's frames (e.g. ``fixture``), which are not custom frames."""

    @abc.abstractmethod
    def set_cell_frame_pose(self, name: str, pose: np.ndarray, reference_frame: Optional[str] = None) -> None:
        """Move a cell frame (e.g. ``fixture`` after a calibration) to ``pose`` (4x4) in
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

    # -------------------------------------------------------------- end-effector
    def end_effector_commands(self) -> Dict[str, List[str]]:
        """The robot config's named end-effector commands: name -> state names (none by default)."""
        return {}

    def set_end_effector(self, command: str, state: str, attach_object: Optional[str] = None,
                         link: Optional[str] = None, touch_links: Sequence[str] = ()) -> Tuple[bool, str]:
        """Switch end-effector ``command`` to ``state`` through the driver's I/O; once switched, a
        detaching state detaches what the command attached and ``attach_object`` is attached to
        ``link`` (default: end-effector). (ok, what happened or the driver's refusal). ValueError
        naming an unknown command/state/object, nothing switched (arm_commander.moves.end_effector)."""
        raise ValueError(f"unknown end-effector command {command!r}: {type(self).__name__} has none")

    def end_effector_state(self, command: str) -> EndEffectorState:
        """The state and sensors of ``command`` as the driver's I/O shows them now."""
        raise ValueError(f"unknown end-effector command {command!r}: {type(self).__name__} has none")

    # -------------------------------------------------------------- motion
    @abc.abstractmethod
    def execute(self, request: MoveRequest) -> MoveHandle:
        """Start a move asynchronously (never blocks on planning or motion). Invalid requests
        are reported through the handle (ERROR), not raised, so every accepted call yields a
        handle and a result."""

    def plans_ahead(self) -> bool:
        """Whether :meth:`plan_ahead` can plan (False: it ends every handle NOT_READY, so a tree
        should not offer; e.g. the commander node's param ``plan_ahead`` false)."""
        return type(self).plan_ahead is not CommanderCore.plan_ahead

    def plan_ahead(self, request: MoveRequest, start_state: Optional[Sequence[float]] = None) -> MoveHandle:
        """Plan ``request`` from ``start_state`` (joint positions in :meth:`joint_names` order; None:
        the measured state) without executing it, asynchronously (MoveIt's ``plan_only`` with a
        ``start_state``; it may run while another move executes). The result (moved False) names
        the stored plan (``plan_id``); a later :meth:`execute` of the same request uses it if it
        still applies when it starts (the same request, the scene unchanged, the measured state
        within tolerance of the plan's start: :mod:`arm_commander.moves.plan_store`), else plans
        afresh. A core that cannot plan ahead ends the handle NOT_READY."""
        handle = MoveHandle(f"{type(self).__name__}-plan", request)
        handle._finish(MoveResult(GeneralCommanderStates.ERROR, CommanderErrorCode.NOT_READY,
                                  f"{type(self).__name__} cannot plan ahead"))
        return handle

    def track(self, request: TrackRequest) -> TrackHandle:
        """Start a tracking move asynchronously (:mod:`~.tracking`): a TrackHandle; a request
        that cannot be tracked ends it at once (nothing moves)."""
        handle = TrackHandle(f"{type(self).__name__}-track", request)
        handle._finish(MoveResult(GeneralCommanderStates.ERROR, CommanderErrorCode.NOT_READY,
                                  f"{type(self).__name__} cannot track moving targets"))
        return handle

    @abc.abstractmethod
    def servo(self, request: ServoRequest) -> MoveHandle:
        """Start a servo session asynchronously; it ends after ``duration``, on cancel, on the
        deadman timeout, or (ABORTED) near a singularity or a collision."""
