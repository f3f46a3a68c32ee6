"""The full CGRAS behaviour tree on the task manager (report appendix A.3) and its factory.

`build_cgras_manager(arm_commander, camera, scene, output_dir, ...)` returns an unstarted
`TaskManager` whose tree (task_trees.manager.tree_skeleton) has:

* ``init_once``: the arm converges to the initial named pose (stow by default) from anywhere;
* ``do_work``: one branch per task (CalibrateTask, MoveNamedPoseTask, CaptureTask, CaptureAllTask),
  each with its parameter validator; CaptureTask / CaptureAllTask validators are the trap that
  refuses image capture before calibration (INVALID, nothing moves), the skeleton's
  ``unknown_task`` and ``task_failed`` handlers complete the selector;
* ``idle_timeout`` (optional): back to home after `idle_timeout` s without a task.

The generic task server node calls it as ``factory(arm_commander, **factory_args)``; every other
argument therefore has a default or can be given as a plain value (paths, numbers).
"""
from __future__ import annotations

import os
import tempfile
from typing import Any, Optional, Union

import py_trees

from cgras.behaviours import (
    BroadcastAbort,
    DoCalibrate,
    DoCapture,
    DoMovePoseAtTank,
    DoMoveUpDown,
    DoMoveXYAtTankFixedYOrientation,
    DoRotateAtTankFixedPosition,
    apply_tank_pose,
)
from cgras.conditions import CGRASConditions, TaskContext
from cgras.scene import DEFAULT_SCENE_PATH, CGRASSceneModel
from cgras.tasks import TASK_NAMES, validator_for
from task_trees.behaviours.move import DoMoveNamedPose
from task_trees.behaviours.patterns import Step, convergence
from task_trees.manager.task_manager import TaskManager

__all__ = ["CGRASTreeBuilder", "build_cgras_manager"]


class CGRASTreeBuilder:
    """Builds the CGRAS subtrees over one commander, scene, task context and camera."""

    def __init__(self, arm_commander: Any, scene: CGRASSceneModel, context: TaskContext, camera: Any,
                 output_dir: str) -> None:
        self.arm_commander = arm_commander
        self.scene = scene
        self.context = context
        self.camera = camera
        self.output_dir = output_dir
        self.c = CGRASConditions(arm_commander, scene, context)

    # -- shorthands -------------------------------------------------------------------------
    def _tank(self, cls, name, condition=True, **kwargs):
        behaviour = cls(name, condition, arm_commander=self.arm_commander, conditions=self.c, **kwargs)
        # Its targets and conditions are pure reads (the tile cursor, the scene, the arm's pose):
        # it may be planned while the move before it executes (task_trees.behaviours.plan_ahead).
        behaviour.plan_ahead = True
        return behaviour

    def _named(self, name, condition=True, named_pose: Any = "home"):
        return DoMoveNamedPose(name, condition, arm_commander=self.arm_commander, named_pose=named_pose,
                               plan_ahead=True)

    def _in_work(self, negate: bool = False) -> dict:
        return {"_not_fn" if negate else "_fn": self.c.in_a_region, "logical_region": "work"}

    def _target_tile(self):
        return self.context.target_tile_spec()

    def _target_rotation(self) -> str:
        return self.context.target_tile_spec().ee_rotation

    # -- subtrees ---------------------------------------------------------------------------
    def reset_to_named_pose(self, prefix: str, named_pose: Any) -> py_trees.behaviour.Behaviour:
        """From anywhere to a named pose (report 2.1 "restore to the pose for stowage"): out of the
        water first, back to the alpha rotation and home, then the pose."""
        c = self.c
        return py_trees.composites.Sequence(f"{prefix}_reset", memory=True, children=[
            self._tank(DoMoveUpDown, f"{prefix}_move_up_if_in_water", [self._in_work(), c.below_hover_level],
                       z_level_pose="hover"),
            self._tank(DoRotateAtTankFixedPosition, f"{prefix}_untilt_at_hover",
                       [self._in_work(), c.at_hover_level, {"_not_fn": c.at_angle, "rotation_pose": "alpha"}],
                       rotation_pose="alpha"),
            self._named(f"{prefix}_move_home_first", [self._in_work(), c.at_hover_level], "home"),
            self._named(f"{prefix}_move_task_pose", {"_not_fn": c.at_a_named_pose, "named_pose": named_pose}
                        if isinstance(named_pose, str) else True, named_pose),
        ])

    def move_named_pose_task(self) -> py_trees.behaviour.Behaviour:
        return self.reset_to_named_pose("mnp", self.context.named_pose_of_task)

    def calibrate_task(self) -> py_trees.behaviour.Behaviour:
        """Report 2.1 "move and calibrate": out of the water, home, calibrate; on failure broadcast
        the abort signal (and fail with the reason)."""
        c = self.c
        calibrate = DoCalibrate("calibrate", True, camera=self.camera, context=self.context,
                                arm_commander=self.arm_commander, output_dir=self.output_dir)
        return py_trees.composites.Sequence("calibrate_sequence", memory=True, children=[
            self._tank(DoMoveUpDown, "cal_move_up_if_in_water", [self._in_work(), c.below_hover_level],
                       z_level_pose="hover"),
            self._named("cal_move_home", {"_not_fn": c.at_a_named_pose, "named_pose": "home"}, "home"),
            py_trees.composites.Selector("calibrate_or_abort", memory=True, children=[
                calibrate, BroadcastAbort("broadcast_abort", True, context=self.context)]),
        ])

    def capture_convergence(self, prefix: str) -> py_trees.behaviour.Behaviour:
        """Report 2.1 "move and capture underwater images" with the convergence pattern: from
        stow, home, hovering or submerged anywhere, to a tilted, submerged camera over the target
        tile, then capture."""
        c = self.c
        in_work, not_in_work = self._in_work(), self._in_work(negate=True)
        steps: list[Step] = [
            ([in_work, c.below_hover_level],
             self._tank(DoMoveUpDown, f"{prefix}_move_up_if_in_water", z_level_pose="hover")),
            ([not_in_work, {"_not_fn": c.at_a_named_pose, "named_pose": "home"}],
             self._named(f"{prefix}_move_home_if_outside")),
            ([not_in_work],
             self._tank(DoMovePoseAtTank, f"{prefix}_move_over_tile_from_home", logical_pose=self._target_tile,
                        z_level_pose="hover")),
            ([in_work, c.at_hover_level, c.wrong_orientation],
             self._tank(DoMoveXYAtTankFixedYOrientation, f"{prefix}_move_to_middle",
                        logical_pose=lambda: list(self.scene.middle_xy), z_level_pose="hover")),
            ([in_work, c.at_hover_level, c.wrong_orientation],
             self._tank(DoRotateAtTankFixedPosition, f"{prefix}_rotate_at_middle",
                        rotation_pose=self._target_rotation)),
            ([in_work, c.at_hover_level, c.wrong_xy_at_tank],
             self._tank(DoMoveXYAtTankFixedYOrientation, f"{prefix}_move_over_tile", logical_pose=self._target_tile,
                        z_level_pose="hover")),
            ([in_work, c.at_hover_level, {"_not_fn": c.is_tilted}],
             self._tank(DoRotateAtTankFixedPosition, f"{prefix}_tilt", rotation_pose=self.scene.tilt_rotation)),
            ([in_work, c.at_hover_level],
             self._tank(DoMoveUpDown, f"{prefix}_submerge", z_level_pose="submerged")),
        ]
        capture = DoCapture(f"{prefix}_capture", True, camera=self.camera, context=self.context, conditions=c,
                            output_dir=self.output_dir)
        return convergence(f"{prefix}_converge_and_capture", steps, capture)

    def capture_task(self) -> py_trees.behaviour.Behaviour:
        return self.capture_convergence("cap")

    def capture_all_task(self) -> py_trees.behaviour.Behaviour:
        """Every tile in the scene's capture order: reset the cursor, then [converge and capture,
        advance, report "tile k/n"] until all tiles are done (the task's progress: tile 0/n at
        the start, k/n once k tiles are captured)."""
        from task_trees.behaviours.flow import CycleUntil
        from task_trees.behaviours.progress import ReportProgress
        context = self.context

        def tiles() -> int:
            return len(context.capture_order())

        class _ResetCursor(py_trees.behaviour.Behaviour):
            def update(self) -> py_trees.common.Status:
                context.reset_cursor()
                return py_trees.common.Status.SUCCESS

        class _AdvanceCursor(py_trees.behaviour.Behaviour):
            # It changes only the cursor: the look-ahead passes over it (a move planned ahead
            # from the old cursor is dropped at its tick if its target changed).
            plan_ahead_transparent = True

            def update(self) -> py_trees.common.Status:
                self.feedback_message = f"tile {context.advance_cursor()} done"
                return py_trees.common.Status.SUCCESS

        one_tile = py_trees.composites.Sequence("all_one_tile", memory=True, children=[
            self.capture_convergence("all"), _AdvanceCursor("all_next_tile"),
            ReportProgress("all_report_tiles_done", done=context.cursor, total=tiles, unit="tile")])
        return py_trees.composites.Sequence("capture_all_sequence", memory=True, children=[
            _ResetCursor("all_start_at_first_tile"),
            ReportProgress("all_report_no_tile_yet", done=context.cursor, total=tiles, unit="tile"),
            CycleUntil("all_until_every_tile", one_tile, self.c.all_tiles_done),
        ])


class CGRASTaskManager(TaskManager):
    """The generic TaskManager with a handle on its CGRAS tree builder (`cgras`: the context,
    the conditions and the subtree factories, for tests, tools and the ROS edge)."""

    cgras: "CGRASTreeBuilder"


def build_cgras_manager(arm_commander: Any, camera: Any = None,
                        scene: Union[CGRASSceneModel, str, None] = None, output_dir: Optional[str] = None, *,
                        name: str = "cgras", tick_rate_hz: float = 50.0, initial_pose: Optional[str] = "stow",
                        idle_timeout: Optional[float] = None, require_calibration: bool = True,
                        estop: Any = None) -> "CGRASTaskManager":
    """The CGRAS TaskManager (unstarted): see the module docstring.

    arm_commander: a GeneralCommander (in-process or ROS core).
    camera: a `cgras.sensors.Camera` (None: calibration and capture fail with a clear reason).
    scene: a CGRASSceneModel, the path of a scene file, or None for config/cgras_scene.yaml.
    output_dir: where DoCapture writes images (default: <tmp>/cgras_images).
    initial_pose: named pose the init branch converges to ('stow', 'home' or None for none).
    idle_timeout: seconds without a task after which the arm returns home (None: never).
    require_calibration: refuse capture tasks until a calibration succeeded.
    The range finder is read from the blackboard key '/<name>/range_finder'.
    """
    if scene is None or isinstance(scene, str):
        scene = CGRASSceneModel.load(scene or DEFAULT_SCENE_PATH)
    if not isinstance(scene, CGRASSceneModel):
        raise TypeError(f"build_cgras_manager: scene must be a CGRASSceneModel or a path, got {scene!r}")
    if initial_pose is not None and not scene.has_named_pose(initial_pose):
        raise ValueError(f"build_cgras_manager: initial_pose {initial_pose!r} is not a named pose of "
                         f"{scene.source} (known: {', '.join(scene.named_poses)})")
    output_dir = output_dir or os.path.join(tempfile.gettempdir(), "cgras_images")
    manager = CGRASTaskManager(name, tick_rate_hz=tick_rate_hz, arm_commander=arm_commander, scene=scene,
                               estop=estop)
    context = TaskContext(manager.namespace, scene)
    builder = CGRASTreeBuilder(arm_commander, scene, context, camera, output_dir)
    apply_tank_pose(arm_commander, scene)
    arm_commander.set_scaling(*scene.arm_speed)   # config/cgras_scene.yaml arm_speed (commanders start at 0.1)
    subtrees = {"CalibrateTask": builder.calibrate_task, "MoveNamedPoseTask": builder.move_named_pose_task,
                "CaptureTask": builder.capture_task, "CaptureAllTask": builder.capture_all_task}
    for task_name in TASK_NAMES:
        manager.register_task(task_name, subtrees[task_name],
                              validator_for(task_name, scene, require_calibration=require_calibration))
    if initial_pose is not None:
        manager.set_init_branch(lambda: builder.reset_to_named_pose("init", initial_pose))
    if idle_timeout is not None:
        manager.set_idle_timeout(idle_timeout, lambda: builder.reset_to_named_pose("idle", "home"))
    manager.cgras = builder          # handles for tests, tools and the ROS edge
    return manager
