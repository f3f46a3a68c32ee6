"""The MoveIt-like planning half of the move pipeline, shared by the in-process core and the ROS
commander node (ROS-free; execution and outcomes: :mod:`.pipeline`).

A :class:`MoveGroup` holds the robot model, the planning scene (the cell's baseline objects plus
the objects clients add), the frame tree (links, objects, custom frames) and the named poses,
and turns a :class:`~arm_commander.api.requests.MoveRequest` into a time-parameterized
:class:`~arm_commander.planning.time_parameterization.Trajectory`:

1. resolve (:mod:`.resolve`): partial targets and reference frames at the current state ->
   a planning problem in the planning frame (unknown names / bad values -> MoveError);
2. check the target against the workspace walls (an out-of-workspace target is named) and the
   request's size against its bounds (:mod:`.bounds`: reach, path length, interpolation steps);
3. plan: the OMPL planner for planned moves, the cartesian path for straight-line moves (the
   path constraints apply to both), in the planning backend (a worker process by default) on a
   snapshot of the scene, cancellable; failures keep the planner's reason (what collides, which
   constraint, unreachable) -- nothing is re-planned behind the caller's back;
4. time-parameterize (:mod:`.timing`) with the request's scaling (TOPP-RA), cap the end-effector speed, and
   check the *timed* samples against the scene and the constraints (the spline through the
   waypoints must not cut a corner into an obstacle); if it does, the straight-segment timing
   (which follows the validated path exactly) is used instead and the plan says so.

Every public method is thread-safe (one lock around the scene, frames and named poses; the
long planning call runs outside it on a snapshot).
"""
from __future__ import annotations

import dataclasses
import threading
import time
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from arm_commander.api.core import SceneObjectInfo
from arm_commander.api.requests import MoveRequest
from arm_commander.api.states import CommanderErrorCode
from arm_commander.geometry.poses import check_transform, pose_matrix
from arm_commander.moves.backends import CancelToken, LocalBackend, PlanningBackend, WorkerBackend
from arm_commander.moves.bounds import check_problem_bounds
from arm_commander.moves.frames import FrameTree
from arm_commander.moves.move_plan import MovePlan
from arm_commander.moves.named_poses import NamedPoses
from arm_commander.moves.outcomes import cartesian_code, plan_code
from arm_commander.moves.resolve import MoveError, PlanningProblem, error_from_exception, resolve_request
from arm_commander.moves.start_state import start_within_limits
from arm_commander.moves.timing import first_invalid_sample, time_path
from arm_commander.planning import time_parameterization
from arm_commander.planning.cartesian import CartesianStatus
from arm_commander.planning.collision import Box, Cylinder, Mesh, Sphere
from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.planning.planner import PlanStatus
from arm_commander.planning.scene import PlanningScene, with_obstacles
from arm_commander.planning.time_parameterization import Trajectory
from arm_commander.planning.trajectory_decimation import decimate
from arm_commander.planning.workspace_bound import WorkspaceBound, default_bound

__all__ = ["MoveGroup", "MovePlan", "MoveError"]

C = CommanderErrorCode


def _shape_info(shape) -> Tuple[str, Tuple[float, ...], Optional[str]]:
    if isinstance(shape, Box):
        return "box", tuple(shape.size), None
    if isinstance(shape, Sphere):
        return "sphere", (shape.radius,), None
    if isinstance(shape, Cylinder):
        return "cylinder", (shape.radius, shape.length), None
    if isinstance(shape, Mesh):
        return "mesh", tuple(shape.scale), shape.path
    return type(shape).__name__.lower(), (), None


class MoveGroup:
    """Scene, frames, named poses and the planning pipeline of one planning group."""

    def __init__(self, robot, scene: PlanningScene, named_poses: NamedPoses,
                 backend: Optional[PlanningBackend] = None, *, baseline_objects: Iterable[str] = (),
                 baseline_frames: Optional[Dict[str, Tuple[str, np.ndarray]]] = None,
                 baseline_frame_objects: Optional[Mapping[str, Sequence[str]]] = None,
                 workspace_bound: Optional[WorkspaceBound] = None) -> None:
        """Args:
            robot: the RobotModel. scene: its PlanningScene (owned from now on).
            named_poses: the group's named poses.
            backend: where plans run (default: a LocalBackend in the calling thread).
            baseline_objects: objects of the cell (not listed, not removed by clear_objects).
            baseline_frames: custom frames of the cell, name -> (parent, pose) (e.g. ``fixture``).
            baseline_frame_objects: baseline objects that belong to a cell frame, frame -> names
                (they move with it in :meth:`set_cell_frame_pose`).
            workspace_bound: where frames and objects may be placed (default: from the arm's
                reach, :func:`~arm_commander.planning.workspace_bound.default_bound`).
        """
        self.robot = robot
        self.scene = scene
        self.named_poses = named_poses
        self.frames = FrameTree(robot, scene)
        self.bound = workspace_bound if workspace_bound is not None else default_bound(robot)
        self._lock = threading.RLock()
        self._baseline = set(baseline_objects)
        unknown = [n for n in self._baseline if not scene.has_object(n)]
        if unknown:
            raise InvalidInputError(f"baseline objects {unknown} are not in the scene")
        for name, (parent, pose) in (baseline_frames or {}).items():
            self.frames.add_custom(name, pose, parent)
        self._baseline_frames = set(baseline_frames or {})
        self._frame_objects: Dict[str, Tuple[str, ...]] = {}
        for frame, members in (baseline_frame_objects or {}).items():
            if frame not in self._baseline_frames:
                raise InvalidInputError(f"baseline frame objects: {frame!r} is not a baseline frame "
                                        f"(known: {sorted(self._baseline_frames)})")
            stray = [n for n in members if n not in self._baseline]
            if stray:
                raise InvalidInputError(f"baseline frame {frame!r}: objects {stray} are not baseline objects")
            self._frame_objects[frame] = tuple(members)
        self.backend = backend if backend is not None else LocalBackend(robot)
        self._ee = robot.end_effector_link

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_robot_config(cls, config, cell=None, *, backend: str = "worker", worker_options: Optional[dict] = None,
                          planner_options=None) -> "MoveGroup":
        """A move group of a robot config (path or RobotConfig), with the cell's collision
        objects as baseline (``cell``: a CellDescription, a cell YAML path or ``module:function``
        factory, or None), planning in a worker process
        (``backend="worker"``) or in the calling thread (``"local"``)."""
        from arm_commander.cell.planning_scene import add_cell_to_scene
        from arm_commander.planning.setup_assistant import RobotConfig

        if not isinstance(config, RobotConfig):
            config = RobotConfig.load(config)
        robot = config.robot_model()
        scene = config.planning_scene(robot)
        named = NamedPoses(robot.joint_names, robot.lower, robot.upper, dict(config.named_poses), config.source)
        baseline: Tuple[str, ...] = ()
        frames: Dict[str, Tuple[str, np.ndarray]] = {}
        members: Dict[str, Tuple[str, ...]] = {}
        if isinstance(cell, str):
            from arm_commander.cell import resolve_cell
            cell = resolve_cell(cell)
        if cell is not None:
            baseline, frames, members = add_cell_to_scene(scene, cell)
        # The first move's timing must not wait for TOPP-RA's import (seconds, not cancellable).
        threading.Thread(target=time_parameterization.preload, name="preload-toppra", daemon=True).start()
        if backend == "worker":
            back: PlanningBackend = WorkerBackend(robot, scene.snapshot(), planner_options, **(worker_options or {}))
        elif backend == "local":
            back = LocalBackend(robot, planner_options)
        else:
            raise InvalidInputError(f"backend: {backend!r} (use 'worker' or 'local')")
        return cls(robot, scene, named, back, baseline_objects=baseline, baseline_frames=frames,
                   baseline_frame_objects=members, workspace_bound=config.bound(robot))

    def close(self) -> None:
        self.backend.close()

    # ------------------------------------------------------------------ description
    @property
    def planning_frame(self) -> str:
        return self.robot.base_frame

    @property
    def end_effector_link(self) -> str:
        return self._ee

    def set_end_effector_link(self, link: str) -> None:
        if not isinstance(link, str) or link not in self.robot.link_names:
            raise UnknownNameError("end-effector link", link, self.robot.link_names)
        self._ee = link

    def _request_link(self, request: MoveRequest) -> MoveRequest:
        return request if request.link is not None else dataclasses.replace(request, link=self._ee)

    # ------------------------------------------------------------------ frames
    def frame_pose(self, frame: str, reference: Optional[str], q) -> np.ndarray:
        with self._lock:
            return self.frames.relative(frame, reference, q)

    def has_frame(self, frame: str) -> bool:
        with self._lock:
            return self.frames.has(frame)

    def frame_names(self) -> Tuple[str, ...]:
        with self._lock:
            return self.frames.names()

    def forward_kinematics(self, q, link: Optional[str], reference: Optional[str], current_q) -> np.ndarray:
        """Pose of ``link`` at ``q`` in ``reference`` (frames other than links use ``current_q``:
        an object does not move with a hypothetical configuration, an attached one does)."""
        with self._lock:
            q = self.robot.check_configuration(q, "joint_positions")
            T = self.robot.frame_pose(q, link or self._ee)
            if reference is None or reference == self.planning_frame:
                return T
            kind = self.frames.kind(reference)
            ref_q = q if kind in ("robot", "attached") else current_q
            return np.linalg.inv(self.frames.pose(reference, ref_q)) @ T

    def add_custom_frame(self, name: str, pose, parent: Optional[str], q=None, **motion) -> None:
        """Add a custom frame (``motion``: velocity=, stamp= of a moving one, FrameTree.add_custom); refused
        (nothing added) outside the workspace bound at ``q`` (None: zero clipped to the limits)."""
        with self._lock:
            self.frames.add_custom(name, pose, parent, **motion)
            try:
                self._check_frame_in_bound(name, q)
            except Exception:
                self.frames.remove_custom(name)
                raise

    def update_custom_frame(self, name: str, pose, parent: Optional[str], q=None, **motion) -> None:
        """New pose and/or parent (and velocity=, stamp=) of a custom frame; refused (unchanged) outside the bound."""
        with self._lock:
            self._check_not_baseline_frame(name)
            saved = self.frames.saved(name)
            self.frames.update_custom(name, pose, parent, **motion)
            try:
                self._check_frame_in_bound(name, q)
            except Exception:
                self.frames.restore(name, saved)
                raise

    def _check_frame_in_bound(self, name: str, q) -> None:
        q = np.clip(np.zeros(len(self.robot.joint_names)), self.robot.lower, self.robot.upper) if q is None else q
        self.bound.check_pose(self.frames.pose(name, q), f"custom frame {name!r}")

    def remove_custom_frame(self, name: str) -> None:
        with self._lock:
            self._check_not_baseline_frame(name)
            self.frames.remove_custom(name)

    def custom_frame(self, name: str) -> Tuple[str, np.ndarray]:
        with self._lock:
            return self.frames.custom(name)

    def custom_frame_names(self) -> List[str]:
        with self._lock:
            return [n for n in self.frames.custom_names() if n not in self._baseline_frames]

    def cell_frame_names(self) -> List[str]:
        """The cell's frames (e.g. ``fixture``): not listed as custom frames, moved only by
        :meth:`set_cell_frame_pose`."""
        return sorted(self._baseline_frames)

    def set_cell_frame_pose(self, name: str, pose, reference: Optional[str], q) -> None:
        """Move cell frame ``name`` to ``pose`` (4x4) in ``reference`` (None: the planning frame)
        and the cell objects that belong to it rigidly with it (e.g. a fixture's walls, floor and
        tag plates after a calibration). Bad input (an unknown frame, a non-rigid or non-finite
        pose) raises naming the value and changes nothing."""
        with self._lock:
            if not isinstance(name, str) or name not in self._baseline_frames:
                raise UnknownNameError("cell frame", name, tuple(sorted(self._baseline_frames)))
            T = check_transform(pose, f"cell frame {name!r} pose", error=InvalidInputError)
            if reference is not None and not self.frames.has(reference):
                raise self.frames._unknown(reference, f"reference frame of cell frame {name!r}")
            target = self.frames.to_planning(T, reference, q)
            parent, _ = self.frames.custom(name)
            old = self.frames.pose(name, q)
            relative = np.linalg.inv(self.frames.pose(parent, q)) @ target
            delta = target @ np.linalg.inv(old)
            members = self._frame_objects.get(name, ())
            new_poses = {n: delta @ np.asarray(self.scene.objects[n].pose, dtype=float) for n in members}
            self.bound.check_pose(target, f"cell frame {name!r}")
            for n, P in new_poses.items():
                self.bound.check_pose(P, f"cell object {n!r} (moving with cell frame {name!r})")
            self.frames.update_custom(name, relative)
            for n, P in new_poses.items():
                self.scene.move_object(n, P)

    def _check_not_baseline_frame(self, name: str) -> None:
        if name in self._baseline_frames:
            raise InvalidInputError(f"custom frame {name!r} is part of the cell configuration; it cannot be "
                                    "changed or removed through the commander")

    # ------------------------------------------------------------------ scene
    def _object_pose(self, name: str, pose, frame: Optional[str], q) -> np.ndarray:
        T = pose_matrix(pose, f"object {name!r} pose", error=InvalidInputError)
        if frame is not None and not self.frames.has(frame):
            raise self.frames._unknown(frame, f"reference frame of object {name!r}")
        T = self.frames.to_planning(T, frame, q)
        self.bound.check_pose(T, f"object {name!r}")
        return T

    def add_object(self, name: str, shape, pose, frame: Optional[str], q) -> None:
        """Add a world object (Box/Sphere/Cylinder/Mesh) at ``pose`` in ``frame``."""
        with self._lock:
            self.frames.check_name_free(name, "object")
            self.scene.add_object(name, shape, self._object_pose(name, pose, frame, q))

    def move_object(self, name: str, pose, frame: Optional[str], q) -> None:
        """Give a world object (cell objects included) a new pose."""
        with self._lock:
            self.scene.move_object(name, self._object_pose(name, pose, frame, q))

    def remove_object(self, name: str) -> None:
        with self._lock:
            if name in self._baseline:
                raise InvalidInputError(f"object {name!r} is part of the cell; it cannot be removed through "
                                        "the commander")
            self.scene.remove_object(name)

    def clear_objects(self) -> None:
        with self._lock:
            for name in self.object_names():
                self.scene.remove_object(name)

    def object_names(self) -> List[str]:
        """Objects added through the commander (world and attached)."""
        with self._lock:
            return [n for n in self.scene.object_names() if n not in self._baseline]

    def baseline_object_names(self) -> List[str]:
        return sorted(self._baseline)

    def attached_object_names(self) -> List[str]:
        with self._lock:
            return list(self.scene.attached_objects)

    def get_object(self, name: str, q) -> SceneObjectInfo:
        with self._lock:
            if name in self.scene.objects:
                body = self.scene.objects[name]
                shape, dims, path = _shape_info(body.shape)
                return SceneObjectInfo(name, shape, dims, np.array(body.pose), None, path, name in self._baseline)
            if name in self.scene.attached_objects:
                attached = self.scene.attached_objects[name]
                shape, dims, path = _shape_info(attached.shape)
                return SceneObjectInfo(name, shape, dims, self.scene.attached_object_pose(name, q), attached.link, path)
            raise UnknownNameError("object", name, tuple(self.scene.object_names()))

    def attach_object(self, name: str, link: Optional[str], touch_links: Sequence[str], q) -> None:
        with self._lock:
            if name in self._baseline:
                raise InvalidInputError(f"object {name!r} is part of the cell; it cannot be attached")
            if name not in self.scene.objects:
                if name in self.scene.attached_objects:
                    raise InvalidInputError(f"object {name!r} is already attached to "
                                            f"{self.scene.attached_objects[name].link!r}")
                raise UnknownNameError("world object", name, tuple(self.object_names()))
            self.scene.attach_object(name, q, link or self._ee, touch_links)

    def detach_object(self, name: str, q) -> None:
        with self._lock:
            self.scene.detach_object(name, q)

    def set_workspace_walls(self, minimum, maximum) -> None:
        with self._lock:
            self.scene.set_workspace_bounds(minimum, maximum)

    def clear_workspace_walls(self) -> None:
        with self._lock:
            self.scene.clear_workspace_bounds()

    def workspace_walls(self):
        b = self.scene.workspace_bounds
        return None if b is None else (tuple(b.minimum), tuple(b.maximum))

    def locked(self):
        """The move group's lock (a context manager) for callers that read ``scene`` or
        ``frames`` directly: the planning scene itself is not thread-safe."""
        return self._lock

    def scene_copy(self) -> PlanningScene:
        """An independent copy of the planning scene (e.g. for an IK query with collisions)."""
        with self._lock:
            return self.scene.copy()

    def state_validity(self, q):
        """The planning scene's verdict on configuration ``q`` (colliding pairs named)."""
        with self._lock:
            return self.scene.is_state_valid(q)

    # ------------------------------------------------------------------ planning
    def resolve(self, request: MoveRequest, q) -> PlanningProblem:
        """Step 1 and 2 of the pipeline (under the lock): the planning problem, workspace- and
        bounds-checked."""
        with self._lock:
            request = self._request_link(request)
            problem = resolve_request(request, q, self.frames, self.named_poses)
            self._check_workspace(problem)
            check_problem_bounds(self.robot, problem, request)
            return problem

    def _check_workspace(self, problem: PlanningProblem) -> None:
        bounds = self.scene.workspace_bounds
        if bounds is None:
            return
        targets = list(problem.waypoints) or ([problem.target] if problem.target is not None and
                                              problem.check_position else [])
        for i, T in enumerate(targets):
            p = np.asarray(T)[:3, 3]
            if not bounds.contains(p.tolist()):
                what = f"waypoint {i}" if len(problem.waypoints) > 1 else "target"
                raise MoveError(C.UNREACHABLE, f"{what} position {np.round(p, 4).tolist()} of {problem.link} is "
                                f"outside the workspace walls [{list(bounds.minimum)}, {list(bounds.maximum)}]")

    def plan_move(self, request: MoveRequest, q, token: Optional[CancelToken] = None, obstacles=()) -> MovePlan:
        """The whole pipeline for ``request`` from configuration ``q``; MoveError on failure
        (code CANCELLED when ``token`` was set); ``q`` a hair past a limit counts as on it; ``obstacles``:
        WorldBodies for this plan only (the other arms of a shared workspace)."""
        t0 = time.perf_counter()
        token = token or CancelToken()
        q = start_within_limits(self.robot, q)
        request = self._request_link(request)
        problem = self.resolve(request, q)
        with self._lock:
            snapshot = with_obstacles(self.scene.snapshot(), obstacles)
        if token.is_set():
            raise MoveError(C.CANCELLED, "cancelled before planning")
        message, fraction = "", 1.0
        try:
            if problem.cartesian:
                result = self.backend.cartesian_path(
                    snapshot, problem.start, list(problem.waypoints), token, link=problem.link,
                    eef_step=request.cartesian_step, constraints=problem.constraints,
                    timeout=max(30.0, 4 * request.planning_time))
                path, method, fraction = result.path, "cartesian", result.fraction
                if result.status is CartesianStatus.CANCELLED or token.is_set():
                    raise MoveError(C.CANCELLED, "cancelled while computing the cartesian path")
                if not result.success:
                    if fraction < request.accept_fraction or len(path) < 2:
                        raise MoveError(cartesian_code(result.status),
                                        f"cartesian path only {fraction:.1%} achievable: {result.stop_reason}")
                    message = f"partial cartesian path ({fraction:.1%}, accept_fraction " \
                              f"{request.accept_fraction}): {result.stop_reason}"
            else:
                overrides: Dict[str, Any] = {"time_limit": float(request.planning_time)}
                if request.planner is not None:
                    overrides["planner"] = request.planner
                result = self.backend.plan(snapshot, problem.start, problem.goal, problem.constraints, token,
                                           **overrides)
                if result.status is PlanStatus.CANCELLED or token.is_set():
                    raise MoveError(C.CANCELLED, "cancelled while planning")
                if not result.success:
                    raise MoveError(plan_code(result.status, result.reason), f"planning failed: {result.reason}")
                path, method = result.path, result.method or "planner"
        except MoveError:
            raise
        except Exception as exc:
            raise error_from_exception(exc, "planning") from None
        trajectory, note = self._time(path, request, problem, token)
        if note:
            message = f"{message}; {note}" if message else note
        if token.is_set():
            raise MoveError(C.CANCELLED, "cancelled after planning")
        # Made here, with the plan (often ahead of its move), not when the move starts.
        execution = decimate(trajectory)
        return MovePlan(trajectory, problem, method, time.perf_counter() - t0, message, fraction, execution)

    # ------------------------------------------------------------------ timing
    def _time(self, path: np.ndarray, request: MoveRequest, problem: PlanningProblem,
              token: CancelToken) -> Tuple[Trajectory, str]:
        return time_path(self.robot, path, request, problem.link,
                         lambda traj: self._first_invalid_sample(traj, problem, token), cancelled=token.is_set)

    def _first_invalid_sample(self, traj: Trajectory, problem: PlanningProblem, token: CancelToken) -> Optional[str]:
        with self._lock:
            return first_invalid_sample(self.robot, self.scene, traj, problem.constraints, cancelled=token.is_set)

    # ------------------------------------------------------------------ after execution
    def goal_error(self, plan: MovePlan, request: MoveRequest, q_final) -> Optional[str]:
        """Why the executed end state misses the target by more than the goal tolerances (None: ok)."""
        problem = plan.problem
        if problem.target is None or plan.fraction < 1.0:
            return None
        T = self.robot.frame_pose(q_final, problem.link)
        if request.goal_position_tolerance is not None and problem.check_position:
            err = float(np.linalg.norm(T[:3, 3] - problem.target[:3, 3]))
            if err > request.goal_position_tolerance:
                return (f"{problem.link} ended {err * 1000:.1f} mm from the target position "
                        f"(goal position tolerance {request.goal_position_tolerance * 1000:.1f} mm)")
        if request.goal_orientation_tolerance is not None and problem.check_orientation:
            from arm_commander.geometry.transforms import rotation_angle

            err = rotation_angle(T[:3, :3], problem.target[:3, :3])
            if err > request.goal_orientation_tolerance:
                return (f"{problem.link} ended {err:.4f} rad from the target orientation "
                        f"(goal orientation tolerance {request.goal_orientation_tolerance} rad)")
        return None

    def info(self) -> Dict[str, Any]:
        with self._lock:
            return {"robot": repr(self.robot), "planning_frame": self.planning_frame,
                    "end_effector_link": self._ee, "objects": self.object_names(),
                    "cell_objects": self.baseline_object_names(),
                    "attached_objects": self.attached_object_names(),
                    "custom_frames": self.frames.parents(), "named_poses": self.named_poses.names(),
                    "workspace_walls": self.workspace_walls(), "workspace_bound": self.bound.as_dict(),
                    "planning_backend": type(self.backend).__name__}
