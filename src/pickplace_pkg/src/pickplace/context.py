"""The state one pick-and-place task run shares between its behaviours, and the condition units.

`PickContext` holds the commander, the scene, the target book, robot time, the current target and
the tracking session (the commander's ``track_pose`` command that follows it); its predicates
are the condition units of the tree (report 5.4: a few lines each over the commander and the
scene). Everything here runs in the tick thread and never waits.

The commander's moving-target API is used in one place, `TrackingSession`:
``track_pose(pose, reference_frame, position_tolerance=, orientation_tolerance=, stale_after=,
wait=False)`` starts it (one command with an outcome record, BUSY while it tracks),
``track_update(pose)`` changes the relative target (descend, back up, lift),
``stop_tracking(wait=False)`` ends it (SUCCEEDED once stopped by the caller after convergence).
"""
from __future__ import annotations

import math
from typing import Any, Callable, List, Optional, Sequence

import numpy as np

from arm_commander.geometry import transforms as tf
from pickplace.scene import PickPlaceScene
from pickplace.targets import Target, TargetBook, region_interval

__all__ = ["PickContext", "TrackingSession", "Candidate"]


class TrackingSession:
    """The commander's tracking command of the current target (at most one)."""

    def __init__(self, arm_commander: Any) -> None:
        self.arm_commander = arm_commander
        self.command_id: Optional[int] = None
        self.frame: Optional[str] = None
        self.offset: Optional[Sequence[float]] = None

    def start(self, frame: str, offset: Sequence[float], tracking: Any) -> None:
        """Issue track_pose (wait=False); the caller reads the new outcome's command id."""
        self.arm_commander.track_pose(list(offset), reference_frame=frame,
                                      position_tolerance=tracking.position_tolerance,
                                      orientation_tolerance=tracking.orientation_tolerance,
                                      stale_after=tracking.stale_after, wait=False)
        self.frame, self.offset = frame, list(offset)

    def adopt(self, command_id: int) -> None:
        self.command_id = command_id

    def update(self, offset: Sequence[float]) -> None:
        self.arm_commander.track_update(list(offset))
        self.offset = list(offset)

    def outcome(self) -> Any:
        return None if self.command_id is None else self.arm_commander.get_outcome(self.command_id)

    @property
    def active(self) -> bool:
        outcome = self.outcome()
        return outcome is not None and not outcome.state.is_final

    def ended_reason(self) -> Optional[str]:
        """None while it tracks; else how it ended ('ABORTED: target frame ... disappeared')."""
        outcome = self.outcome()
        if outcome is None:
            return "no tracking command"
        if not outcome.state.is_final:
            return None
        return f"tracking ended {outcome.state.name}: {outcome.message}"

    def stop(self) -> None:
        """Ask the tracking to stop (non-blocking)."""
        if self.active:
            self.arm_commander.stop_tracking(wait=False)

    def abort(self) -> None:
        """Stop the arm at once (cancel, e-stop, a failure elsewhere)."""
        if self.active:
            self.arm_commander.abort_move(wait=False)

    def forget(self) -> None:
        self.command_id = self.frame = self.offset = None


class Candidate:
    """A target that can be picked: its time window in the pick region, from now [s]."""

    def __init__(self, target: Target, t_enter: float, t_exit: float) -> None:
        self.target, self.t_enter, self.t_exit = target, t_enter, t_exit


class PickContext:
    """Shared state and condition units of one task manager's pick-and-place tree."""

    def __init__(self, arm_commander: Any, scene: PickPlaceScene, book: TargetBook,
                 clock: Callable[[], float]) -> None:
        self.arm_commander = arm_commander
        self.scene = scene
        self.settings = scene.settings
        self.book = book
        self.clock = clock
        self.session = TrackingSession(arm_commander)
        self._target_id: Optional[int] = None
        self.task_started: float = 0.0
        self.task_deadline: float = math.inf
        self.task_count: Optional[int] = None
        self.only_object: Optional[int] = None
        self.release_on_cancel = False
        # Called as observer(object_id, T_world_tip) when an object is held (e.g. scoring against truth).
        self.grasp_observers: List[Callable[[int, np.ndarray], None]] = []

    @property
    def target_id(self) -> Optional[int]:
        """The object being picked (the book treats it as engaged: the arm may hide it)."""
        return self._target_id

    @target_id.setter
    def target_id(self, value: Optional[int]) -> None:
        self._target_id = value
        self.book.engaged = value

    # -- the task run ----------------------------------------------------------------------
    def start_run(self, *, count: Optional[int], time_limit: Optional[float], only_object: Optional[int] = None,
                  release_on_cancel: bool = False) -> None:
        self.task_started = self.clock()
        self.task_deadline = math.inf if time_limit is None else self.task_started + float(time_limit)
        self.task_count, self.only_object, self.release_on_cancel = count, only_object, release_on_cancel
        self.target_id = None
        self.session.forget()

    def handled(self) -> int:
        return self.book.handled_since(self.task_started)

    def run_done(self) -> bool:
        """N objects handled (placed or given up), or the time limit passed."""
        if self.clock() >= self.task_deadline:
            return True
        if self.only_object is not None:
            target = self.book.get(self.only_object)
            return target is not None and target.record.handled
        return self.task_count is not None and self.handled() >= self.task_count

    def target(self) -> Optional[Target]:
        return None if self.target_id is None else self.book.get(self.target_id)

    # -- the arm ---------------------------------------------------------------------------
    def tip_matrix(self) -> np.ndarray:
        """T_world_tip from the commander (its end-effector link: the suction tip)."""
        frame = self.settings.belt.frame
        return tf.xyzrpy_to_matrix(self.arm_commander.pose_in_frame_as_xyzrpy(reference_frame=frame))

    def goal_matrix(self, offset: Sequence[float], t: Optional[float] = None) -> Optional[np.ndarray]:
        """T_world_goal: `offset` in the current target's frame at robot time t (default now)."""
        if self.target_id is None:
            return None
        state = self.book.state_at(self.target_id, t)
        if state is None:
            return None
        position, yaw = state
        return tf.xyzrpy_to_matrix(list(position) + [0.0, 0.0, yaw]) @ tf.xyzrpy_to_matrix(list(offset))

    def offset(self, name: str) -> List[float]:
        """The tip's pose in the target's frame for phase `name` (hunting, grasp, lift). With
        ``grasp.keep_tool_yaw`` the yaw is chosen so that the tool keeps the ready pose's yaw in
        the world: a suction cup does not care about the object's yaw, so the wrist does not turn."""
        base = list(getattr(self.settings, f"{name}_offset"))
        target = self.target()
        if self.settings.grasp.keep_tool_yaw and target is not None:
            base[5] = _wrap(self.settings.ready_pose[5] - target.frame_yaw)
        return base

    def offset_fn(self, name: str) -> Callable[[], List[float]]:
        return lambda: self.offset(name)

    def tracking_error(self, offset: Sequence[float]) -> Optional[tuple]:
        """(position error [m], orientation error [rad]) of the tip against `offset` in the
        target's frame now; None without a framed target."""
        goal = self.goal_matrix(offset)
        if goal is None:
            return None
        tip = self.tip_matrix()
        return float(np.linalg.norm(tip[:3, 3] - goal[:3, 3])), float(tf.rotation_angle(tip[:3, :3], goal[:3, :3]))

    def within_tolerance(self, offset: Sequence[float], position_tolerance: Optional[float] = None) -> bool:
        error = self.tracking_error(offset)
        tracking = self.settings.tracking
        limit = tracking.position_tolerance if position_tolerance is None else position_tolerance
        return error is not None and error[0] <= limit and error[1] <= tracking.orientation_tolerance

    # -- condition units -------------------------------------------------------------------
    def holding(self) -> bool:
        """The vacuum sensor says an object is held."""
        ee = self.settings.end_effector
        state = self.arm_commander.get_end_effector_state(ee.command)
        return bool(state.sensors.get(ee.held_sensor, False))

    def suction_on(self) -> bool:
        ee = self.settings.end_effector
        return self.arm_commander.get_end_effector_state(ee.command).state == ee.on

    def below_safe_height(self) -> bool:
        return float(self.tip_matrix()[2, 3]) < self.settings.safe_height

    def at_pose(self, pose: Sequence[float]) -> bool:
        tip = self.tip_matrix()
        return float(np.linalg.norm(tip[:3, 3] - np.asarray(pose[:3]))) <= self.settings.pose_tolerance

    def at_ready(self) -> bool:
        return self.at_pose(self.settings.ready_pose)

    def over_bin(self) -> bool:
        return self.at_pose(self.settings.dispose_pose)

    def target_framed(self) -> bool:
        return self.target_id is not None and self.book.is_trackable(self.target_id)

    # -- selection -------------------------------------------------------------------------
    def window(self, target: Target) -> Optional[tuple]:
        """(t_enter, t_exit) of the target in the pick region from now; None if never."""
        now = self.clock()
        return region_interval(target.predicted(now), target.velocity, self.settings.pick_region)

    def classify(self, target: Target) -> tuple:
        """('pick' | 'wait' | 'skip', reason) for a target, given the time the arm needs."""
        timing, tracking = self.settings.timing, self.settings.tracking
        if target.speed > tracking.max_target_speed:
            return "skip", (f"moves at {target.speed:.3f} m/s, faster than the arm follows "
                            f"({tracking.max_target_speed:g} m/s)")
        window = self.window(target)
        if window is None:
            if target.speed < 1e-6:
                return "wait", "stopped outside the pick region"
            if region_interval(target.predicted(self.clock() - 3600.0), target.velocity,
                               self.settings.pick_region) is not None:
                # Its path crosses the region, it is past it: it went by while the arm was busy.
                return "skip", "passed the pick region while the arm was busy with others"
            return "skip", "out of reach: its path on the belt never enters the pick region"
        t_enter, t_exit = window
        needed = timing.approach_time + timing.pick_time      # from the start of the hunt
        if t_exit - max(t_enter - timing.entry_lead, 0.0) < needed:
            if t_enter <= 0.0:
                return "skip", (f"unreachable in time: leaves the pick region in {t_exit:.2f} s, a pick needs "
                                f"{needed:g} s")
            return "skip", f"crosses the pick region in {t_exit - t_enter:.2f} s, less than a pick takes"
        if t_enter > timing.entry_lead:
            return "wait", f"enters the pick region in {t_enter:.2f} s"
        return "pick", f"in the pick region for {t_exit:.2f} s"

    def choose(self, candidates: List[Candidate]) -> Optional[Candidate]:
        """The pickable target that leaves the region first (first come, first served)."""
        return min(candidates, key=lambda c: c.t_exit) if candidates else None

    def time_left(self) -> float:
        """Seconds until the current target leaves the pick region (inf if it stays or stopped,
        0 if gone)."""
        target = self.target()
        if target is None:
            return 0.0
        window = self.window(target)
        if window is None:
            # Stopped (the belt stopped): no time pressure; whether the arm reaches it is the
            # commander's to say (a tracking move ends ABORTED out of reach).
            return math.inf if target.speed < 1e-6 else 0.0
        return max(0.0, window[1])


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
