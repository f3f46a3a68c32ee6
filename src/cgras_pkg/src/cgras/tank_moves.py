"""The CGRAS moves at the tank (report section 5.4, table of behaviour classes, and appendix A.2).

Moves at the tank (ConditionalCommanderBehaviour subclasses; each issues one command with
``wait=False`` and returns RUNNING, or FAILURE with the reason when the target cannot be formed;
the base class follows the command to SUCCESS / FAILURE):

* `DoMoveUpDown(z_level_pose)`: straight up or down (cartesian) to a z-level, x, y and
  orientation kept.
* `DoMovePoseAtTank(logical_pose, z_level_pose)`: to a tile's (or an [x, y]) position at a
  z-level with the tile's rotation (planned path).
* `DoMoveXYAtTankFixedYOrientation(logical_pose, z_level_pose)`: to x, y at a z-level keeping the
  current orientation (cartesian).
* `DoRotateAtTankFixedPosition(rotation_pose)`: to a rotation (name, list or function; null =
  current value) keeping the position.

Targets are computed in the tank frame with the scene's current tank pose and sent as complete
world poses, so the moves follow a calibration even before /tf does. Every tank move carries
range-finder collision detection (the behaviour exception pattern, report A.2): while the arm
goes down or moves below the rim, a reading under ``range_finder.min_distance`` plus the stopping
allowance (capped speed x reaction time), or a descent whose planned end would bring the lens
within ``min_distance`` of the surface the beam sees, aborts the command and fails the behaviour
(and the task) with the distance in the message. Moves into and in the tank are capped at
``water_motion.max_cartesian_speed``. The reading comes from the blackboard, never from ROS.
"""
from __future__ import annotations

import math
from typing import Any, Optional, Union

import numpy as np
from py_trees.common import Status

from arm_commander.geometry import transforms as tf
from cgras.conditions import CGRASConditions, TaskContext
from cgras.scene import CGRASSceneModel, TileSpec
from task_trees.behaviours import binding
from task_trees.behaviours.base import ConditionalCommanderBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm

#: [s] robot time: a joint state this close to a range reading's stamp shows the arm at the reading
STAMP_TOLERANCE = 0.01

__all__ = ["TankMoveBehaviour", "DoMoveUpDown", "DoMovePoseAtTank", "DoMoveXYAtTankFixedYOrientation",
           "DoRotateAtTankFixedPosition"]

Form = Union[ConditionForm, Condition]


def _value(value: Any) -> Any:
    return binding.evaluate(value)


class TankMoveBehaviour(ConditionalCommanderBehaviour):
    """Common parts of the moves at the tank: current pose in the tank frame, sending a target
    given in the tank frame, and the range-finder check while BUSY."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, range_check: bool = True,
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, **kwargs)
        self.conditions = conditions
        self.tank_scene: CGRASSceneModel = conditions.scene
        self.context: TaskContext = conditions.context
        self.range_check = range_check
        self._parameters: dict[str, Any] = {}
        self._descending = False
        self._target_z: Optional[float] = None
        self.range_alert: Optional[float] = None

    def describe_parameters(self) -> dict[str, str]:
        return {k: binding.describe(v) for k, v in self._parameters.items()}

    def initialise(self) -> None:
        super().initialise()
        self._descending = False
        self._target_z = None
        self.range_alert = None

    def current_in_tank(self) -> list:
        return self.conditions.ee_xyzrpy_in_tank()

    def send(self, pose_in_tank: list, cartesian: bool) -> Status:
        """Issue the move to `pose_in_tank` (complete xyzrpy, tank frame) as a world pose.

        A move that ends below the rim, or starts below it without going up, is capped at the
        scene's ``water_motion.max_cartesian_speed``: the range check's stopping allowance is
        computed with that speed. Going up out of the tank is not capped (it is the way out)."""
        current = self.current_in_tank()
        self._descending = pose_in_tank[2] < current[2] - 1e-3
        self._target_z = float(pose_in_tank[2])
        rim = self.tank_scene.cell.tank.wall_height
        capped = pose_in_tank[2] < rim or (current[2] < rim and pose_in_tank[2] <= current[2] + 1e-3)
        world = tf.matrix_to_xyzrpy(self.tank_scene.tank_to_world(pose_in_tank)).tolist()
        if capped:
            self._move_with_speed_cap(world, cartesian, self.tank_scene.water_max_speed)
        else:
            self.arm_commander.move_to_pose(world, cartesian=cartesian, wait=False)
        self.feedback_message = (f"moving to {np.round(pose_in_tank, 4).tolist()} (tank frame"
                                 f"{', straight line' if cartesian else ''}"
                                 f"{f', <= {self.tank_scene.water_max_speed:g} m/s' if capped else ''})")
        return Status.RUNNING

    def _move_with_speed_cap(self, world_pose: list, cartesian: bool, cap: float) -> None:
        # The commander copies its settings into the request when the command is issued (inside
        # move_to_pose), so the cap applies to this command only; the previous cap is restored.
        previous = self.arm_commander.get_max_cartesian_speed()
        self.arm_commander.set_max_cartesian_speed(cap if previous is None else min(cap, previous))
        try:
            self.arm_commander.move_to_pose(world_pose, cartesian=cartesian, wait=False)
        finally:
            self.arm_commander.set_max_cartesian_speed(previous)

    def _in_tank(self) -> bool:
        return self.current_in_tank()[2] < self.tank_scene.cell.tank.wall_height

    def range_error(self, moving: bool = True) -> Optional[str]:
        """The behaviour exception of report A.2: too close to a surface below while moving down
        or inside the tank. Moving up is never stopped (it is the way out).

        Two tests on the latest reading d (metres along the beam), either aborts:

        * reactive: d < min_distance + stopping allowance (while moving: the arm still closes in
          at up to the capped speed for the reaction time before it is at rest);
        * predictive, while descending: d - (remaining descent along the beam) < min_distance:
          a flat surface the beam sees now would end closer than min_distance at the planned
          end of the descent, so the descent stops as soon as the beam sees the obstacle.
        """
        if not self.range_check:
            return None
        distance, stamp = self.context.range_sample()
        if distance is None or not self.range_applies():
            return None
        limit = self.tank_scene.range_min_distance
        allowance = self.tank_scene.range_stop_allowance if moving else 0.0
        if distance < limit + allowance:   # -inf (closer than the sensor's minimum range) included
            self.range_alert = distance
            return (f"INTERRUPTED BY RANGE-FINDER COLLISION DETECTION: distance to the surface below "
                    f"{distance:.3f} m is less than {limit:.3f} m"
                    + (f" + {allowance:.3f} m stopping allowance" if allowance else ""))
        predicted = self.predicted_end_distance(distance, stamp)
        if moving and predicted is not None and predicted < limit:
            self.range_alert = distance
            return (f"INTERRUPTED BY RANGE-FINDER COLLISION DETECTION: distance to the surface below "
                    f"{distance:.3f} m; the remaining descent would end {predicted:.3f} m from it, "
                    f"less than {limit:.3f} m")
        return None

    def predicted_end_distance(self, distance: float, stamp: Optional[float] = None) -> Optional[float]:
        """The reading expected at the end of the descent in progress if the beam keeps hitting
        the same (flat, level) surface: `distance` minus the remaining drop measured along the
        beam, from where the arm was when the reading was taken (robot time `stamp`; None: the
        latest pose). None when not descending, for a beam near horizontal, without a finite
        reading, or while no joint state of the reading's time has come in yet (a stalled graph
        delivers readings ahead of the joint states: comparing a new reading with an old pose
        would see the surface closer by the distance moved in between; the reactive test stays)."""
        if not self._descending or self._target_z is None or not math.isfinite(distance):
            return None
        T = self.conditions.ee_in_tank() if stamp is None else self._ee_in_tank_at(stamp)
        if T is None:
            return None
        down = -float(T[2, 2])          # the beam is the tip's z axis: its downward component
        if down < 0.2:
            return None
        remaining = max(0.0, float(T[2, 3]) - self._target_z)
        return distance - remaining / down

    def _ee_in_tank_at(self, stamp: float) -> Optional[np.ndarray]:
        """T_tank_ee at the joint state nearest robot time `stamp`, or None while the latest joint
        state is older than `stamp` by more than STAMP_TOLERANCE."""
        core: Any = getattr(self.arm_commander, "core", None)
        history = getattr(core, "joint_state_history", None)
        if history is None:
            return self.conditions.ee_in_tank()
        latest = core.robot_time()
        if latest < stamp - STAMP_TOLERANCE:   # the newest joint state is older than the reading
            return None
        if latest <= stamp + STAMP_TOLERANCE:  # the usual case: the current pose is the reading's
            return self.conditions.ee_in_tank()
        samples = history(stamp - STAMP_TOLERANCE)   # a reading older than the pose: look it up
        if not samples:   # the newest joint state is older than the reading
            return None
        nearest = min(samples, key=lambda s: abs(s.time - stamp))
        world = core.forward_kinematics(list(nearest.position), self.arm_commander.get_end_effector_link())
        return self.tank_scene.world_to_tank(world)

    def range_applies(self) -> bool:
        """Whether the check is on: going down, or moving with the tip below the rim."""
        return self._descending or self._in_tank()

    def check_when_busy(self) -> Optional[str]:
        return super().check_when_busy() or self.range_error()

    def update_when_satisfied(self) -> Status:
        status = super().update_when_satisfied()
        if status == Status.SUCCESS and self._descending:
            # A reading that came in after the last busy tick still counts: the arm stopped too close.
            error = self.range_error(moving=False)
            if error:
                return self.fail(error)
        return status


def _xy_of(target: Any, what: str) -> tuple:
    if isinstance(target, TileSpec):
        return tuple(target.origin_position)
    values = binding.float_list(target, (2, 3), what, allow_none=False)
    return values[0], values[1]


class DoMoveUpDown(TankMoveBehaviour):
    """Straight up or down to the z-level `z_level_pose` (a name or a function), keeping x, y and
    the orientation. RUNNING / SUCCESS / FAILURE as the base class; FAILURE for an unknown level."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, z_level_pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        if isinstance(z_level_pose, str):
            conditions.scene.lookup_z_level_pose(z_level_pose)   # a typo fails when the tree is built
        self.z_level_pose = z_level_pose
        self._parameters["z_level_pose"] = z_level_pose

    def update_when_ready(self) -> Status:
        level = _value(self.z_level_pose)
        z = self.tank_scene.lookup_z_level_pose(level)
        current = self.current_in_tank()
        return self.send(current[:2] + [z] + current[3:], cartesian=True)

    def range_applies(self) -> bool:
        return self._descending


class DoMovePoseAtTank(TankMoveBehaviour):
    """To the position of `logical_pose` (a TileSpec, [x, y] in the tank frame, or a function
    returning one) at the z-level `z_level_pose`, with `rotation_pose` (default: the tile's
    rotation; required for an [x, y]). A planned (collision-checked) path."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, logical_pose: Any, z_level_pose: Any = "hover",
                 rotation_pose: Any = None, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        self.logical_pose, self.z_level_pose, self.rotation_pose = logical_pose, z_level_pose, rotation_pose
        self._parameters.update(logical_pose=logical_pose, z_level_pose=z_level_pose)
        if rotation_pose is not None:
            self._parameters["rotation_pose"] = rotation_pose

    def update_when_ready(self) -> Status:
        target = _value(self.logical_pose)
        x, y = _xy_of(target, "logical_pose")
        z = self.tank_scene.lookup_z_level_pose(_value(self.z_level_pose))
        rotation = _value(self.rotation_pose)
        if rotation is None:
            if not isinstance(target, TileSpec):
                return self.fail(f"logical_pose {target!r} has no rotation: give rotation_pose")
            rotation = target.ee_rotation
        current = self.current_in_tank()
        if isinstance(rotation, str):
            rpy = self.tank_scene.lookup_rotation(rotation, current[3:])
        else:
            rpy = binding.fill_none(binding.float_list(rotation, (3,), "rotation_pose"), current[3:], "rotation_pose")
        return self.send([x, y, z] + list(rpy), cartesian=False)


class DoMoveXYAtTankFixedYOrientation(TankMoveBehaviour):
    """To the x, y of `logical_pose` (TileSpec, [x, y], or a function) at the z-level
    `z_level_pose`, keeping the current orientation (the yaw of the tile and the tilt): a
    straight line."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, logical_pose: Any, z_level_pose: Any = "hover",
                 **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        self.logical_pose, self.z_level_pose = logical_pose, z_level_pose
        self._parameters.update(logical_pose=logical_pose, z_level_pose=z_level_pose)

    def update_when_ready(self) -> Status:
        x, y = _xy_of(_value(self.logical_pose), "logical_pose")
        z = self.tank_scene.lookup_z_level_pose(_value(self.z_level_pose))
        current = self.current_in_tank()
        return self.send([x, y, z] + current[3:], cartesian=True)


class DoRotateAtTankFixedPosition(TankMoveBehaviour):
    """To the rotation `rotation_pose` (a rotation name, [roll, pitch, yaw] with None, or a
    function returning either; None/null components keep their current values), in the tank
    frame, keeping the tip where it is."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 arm_commander: Any, conditions: CGRASConditions, rotation_pose: Any, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, conditions=conditions, **kwargs)
        if isinstance(rotation_pose, str):
            conditions.scene.lookup_rotation(rotation_pose)
        self.rotation_pose = rotation_pose
        self._parameters["rotation_pose"] = rotation_pose

    def update_when_ready(self) -> Status:
        rotation = _value(self.rotation_pose)
        current = self.current_in_tank()
        if isinstance(rotation, str):
            rpy = self.tank_scene.lookup_rotation(rotation, current[3:])
        else:
            rpy = binding.fill_none(binding.float_list(rotation, (3,), "rotation_pose"), current[3:], "rotation_pose")
        return self.send(current[:3] + list(rpy), cartesian=False)
