"""The pick-and-place behaviours (report section 2.1's conveyor task, section 5.4's patterns).

Every behaviour is a conditional behaviour of task_trees and never blocks a tick:

* `SelectTarget` - sensing: waits (RUNNING) until an object is detected and reachable in time,
  skips and records the objects that can no longer be reached;
* `DoHunt` - a ConditionalCommanderBehaviour: starts the commander's tracking of the hunting
  pose above the target, in the target's moving frame; SUCCESS once converged, the tracking going
  on for the behaviours after it (the behaviour exception pattern in ``check_when_busy``: the
  target lost, or leaving the pick region before the arm converged);
* `TrackingStep` and its subclasses `SenseTarget`, `HoldTracking`, `DoTrackTo` - steps on the
  running tracking session: the sense-and-move cycle of "follow", "descend", "back to
  hunting", "lift"; each fails with the reason when the session ends (frame disappeared, out of
  reach) or the target is lost - the behaviour exception of a lost object - and stops the arm
  when interrupted (a cancel);
* `DoSuction`, `WaitVacuum` - the end-effector command and its sensor;
* `DoStopTracking`, `DoAttachHeld`, `DoRelease`, `MarkHeld`, `RecordMiss`, `StartRun`.
"""
from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, Callable, Optional, Sequence, Union

from py_trees.common import Status

from pickplace.context import Candidate, PickContext
from task_trees.behaviours.base import ConditionalBehaviour, ConditionalCommanderBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm

__all__ = ["StartRun", "SelectTarget", "DoHunt", "TrackingStep", "SenseTarget", "HoldTracking", "DoTrackTo",
           "DoSuction", "WaitVacuum", "MarkHeld", "DoStopTracking", "DoAttachHeld", "DoRelease", "RecordMiss",
           "CheckPlaced"]

Form = Union[ConditionForm, Condition]
Offset = Union[Sequence[float], Callable[[], Sequence[float]]]


def _offset(value: Offset) -> list:
    return list(value() if callable(value) else value)


class _ContextBehaviour(ConditionalBehaviour):
    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 context: PickContext, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.context = context

    def now(self) -> float:
        return self.context.clock()


class StartRun(_ContextBehaviour):
    """Reads the task's parameters into the context (count, time limit, object, release on cancel)."""

    def update_when_satisfied(self) -> Status:
        task = self.current_task()
        p = dict(task.parameters) if task is not None else {}
        self.context.start_run(count=p.get("count"), time_limit=p.get("time_limit"),
                               only_object=p.get("object_id"), release_on_cancel=bool(p.get("release_on_cancel")))
        self.feedback_message = f"run started: {p}"
        return Status.SUCCESS


class SelectTarget(_ContextBehaviour):
    """Sensing (report 2.1 "when an object is detected and reachable in time").

    Each tick: classify the open targets (see `PickContext.classify`); the ones that can no
    longer be reached are skipped and recorded with the reason; the pickable one that leaves the
    pick region first becomes the target (SUCCESS). RUNNING while none is pickable, FAILURE after
    ``timing.wait_for_objects`` s (robot time) or once the run is over (time limit).
    """

    def initialise(self) -> None:
        super().initialise()
        self._since: Optional[float] = None

    def update_when_satisfied(self) -> Status:
        c = self.context
        now = self.now()
        if self._since is None:
            self._since = now
        c.target_id = None
        if c.run_done():
            return self.fail("the run is over (time limit or count reached) before another object came")
        candidates = []
        for target in c.book.open_targets():
            if c.only_object is not None and target.id != c.only_object:
                continue
            verdict, reason = c.classify(target)
            if verdict == "skip":
                c.book.skip(target.id, reason)
            elif verdict == "pick":
                window = c.window(target)
                if window is not None:
                    candidates.append(Candidate(target, *window))
        chosen = c.choose(candidates)
        if chosen is not None:
            c.target_id = chosen.target.id
            self.feedback_message = f"target: object {chosen.target.id} (in the region for {chosen.t_exit:.2f} s)"
            return Status.SUCCESS
        if c.only_object is not None:
            only = c.book.get(c.only_object)
            if only is not None and only.record.handled:
                return self.fail(f"object {c.only_object}: {only.record.missed or 'handled already'}")
        waited = now - self._since
        if waited > c.settings.timing.wait_for_objects:
            return self.fail(f"no reachable object for {waited:.1f} s")
        self.feedback_message = f"waiting for a reachable object ({len(c.book.open_targets())} on the belt)"
        return Status.RUNNING


class DoHunt(ConditionalCommanderBehaviour):
    """Start tracking the hunting pose above the target in its frame; SUCCESS once the tip has been
    within ``tracking.follow_tolerance`` of it for ``timing.follow_settle`` s (the tracking goes on;
    the descent converges to ``position_tolerance``).

    Busy checks (the behaviour exception pattern): the target lost, the target leaving the pick
    region before the pick could be done, no convergence within ``timing.converge_timeout``."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 context: PickContext, offset: Offset, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=context.arm_commander, **kwargs)
        self.context = context
        self.offset = offset
        self.add_busy_check(self._target_still_pickable)

    def initialise(self) -> None:
        super().initialise()
        self._started = 0.0
        self._within_since: Optional[float] = None

    def update_when_ready(self) -> Status:
        c = self.context
        target = c.target()
        if target is None or not c.target_framed():
            return self.fail(f"no target to hunt (object {c.target_id} has no frame)")
        self._started = c.clock()
        c.session.start(target.frame, _offset(self.offset), c.settings.tracking)
        self.feedback_message = f"hunting object {target.id} in frame '{target.frame}'"
        return Status.RUNNING

    def _target_still_pickable(self) -> Optional[str]:
        c = self.context
        if not c.target_framed():
            target = c.target()
            reason = target.record.missed if target is not None else ""
            return f"object {c.target_id} lost while hunting{': ' + reason if reason else ''}"
        if c.time_left() < c.settings.timing.pick_time / 2:
            return f"object {c.target_id} leaves the pick region in {c.time_left():.2f} s: too late to pick"
        if c.clock() - self._started > c.settings.timing.converge_timeout:
            return f"not converged above object {c.target_id} within {c.settings.timing.converge_timeout:g} s"
        return None

    def update_when_busy(self) -> Status:
        status = super().update_when_busy()
        if status != Status.RUNNING:
            return status
        c = self.context
        if self.command_id is not None:
            c.session.adopt(self.command_id)
        now = c.clock()
        if c.within_tolerance(_offset(self.offset), c.settings.tracking.follow_tolerance):
            self._within_since = now if self._within_since is None else self._within_since
            if now - self._within_since >= c.settings.timing.follow_settle:
                self.feedback_message = f"converged above object {c.target_id}"
                return Status.SUCCESS
        else:
            self._within_since = None
        return Status.RUNNING


class TrackingStep(_ContextBehaviour):
    """A step on the running tracking session. Every tick, first: FAILURE naming the reason if
    the session ended (frame disappeared or stale, out of reach, ...) or the target is lost;
    then `step()`. Interrupted (a cancel, a guard): the arm is stopped at once."""

    def update_when_satisfied(self) -> Status:
        c = self.context
        ended = c.session.ended_reason()
        if ended is not None:
            return self.fail(f"object {c.target_id}: {ended}")
        if not c.target_framed():
            target = c.target()
            return self.fail(f"object {c.target_id} lost: {target.record.missed if target else 'no record'}")
        return self.step()

    def step(self) -> Status:
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        # Interrupted while running (not reset after a SUCCESS by a restarting composite).
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.context.session.abort()


class SenseTarget(TrackingStep):
    """The sense step of "follow": the target still seen or predicted, and still in time."""

    def step(self) -> Status:
        c = self.context
        if c.time_left() < c.settings.timing.pick_time / 2:
            return self.fail(f"object {c.target_id} leaves the pick region in {c.time_left():.2f} s")
        return Status.SUCCESS


class HoldTracking(TrackingStep):
    """The move step of "follow": the commander holds the relative pose for `period` s."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 period: float = 0.05, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.period = float(period)

    def initialise(self) -> None:
        super().initialise()
        self._until: Optional[float] = None

    def step(self) -> Status:
        now = self.now()
        if self._until is None:
            self._until = now + self.period
        return Status.SUCCESS if now >= self._until else Status.RUNNING


class DoTrackTo(TrackingStep):
    """Change the tracked relative pose to `offset` (descend, back to hunting, lift); SUCCESS once
    within tolerance for `settle` s, FAILURE after ``timing.converge_timeout``."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 offset: Offset, settle: float = 0.0, check: bool = True, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.offset = offset
        self.settle = float(settle)
        self.check = check

    def initialise(self) -> None:
        super().initialise()
        self._issued: Optional[float] = None
        self._within_since: Optional[float] = None

    def step(self) -> Status:
        c = self.context
        now = self.now()
        offset = _offset(self.offset)
        if self._issued is None:
            c.session.update(offset)
            self._issued = now
        if not self.check or c.within_tolerance(offset):
            self._within_since = now if self._within_since is None else self._within_since
            if now - self._within_since >= self.settle:
                return Status.SUCCESS
        else:
            self._within_since = None
        if now - self._issued > c.settings.timing.converge_timeout:
            error = c.tracking_error(offset)
            return self.fail(f"not within tolerance of {offset} in object {c.target_id}'s frame after "
                             f"{c.settings.timing.converge_timeout:g} s (error {error})")
        return Status.RUNNING


class DoSuction(_ContextBehaviour):
    """Switch the end-effector command to `state` ('on' / 'off' from the scene) in a worker thread
    (on a ROS core it is a service call); SUCCESS when the commander reports it set, FAILURE with
    the reason otherwise. `count_attempt`: count a grasp attempt on the target."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 state: str, count_attempt: bool = False, timeout: float = 5.0, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.state = state
        self.count_attempt = count_attempt
        self.timeout = float(timeout)
        self._executor: Optional[ThreadPoolExecutor] = None

    def initialise(self) -> None:
        super().initialise()
        self._future: Optional[Future] = None
        self._started = 0.0

    def update_when_satisfied(self) -> Status:
        c = self.context
        ee = c.settings.end_effector
        state = ee.on if self.state == "on" else ee.off if self.state == "off" else self.state
        if self._future is None:
            if self.count_attempt and c.target_id is not None:
                n = c.book.count_attempt(c.target_id)
                self.feedback_message = f"grasp attempt {n} on object {c.target_id}"
            if self._executor is None:
                self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"pickplace_{self.name}")
            self._future = self._executor.submit(c.arm_commander.set_end_effector, ee.command, state)
            self._started = time.monotonic()
            return Status.RUNNING
        if not self._future.done():
            if time.monotonic() - self._started > self.timeout:
                return self.fail(f"set_end_effector({ee.command!r}, {state!r}) did not return "
                                 f"within {self.timeout:g} s")
            return Status.RUNNING
        try:
            ok = self._future.result()
        except Exception as exc:  # noqa: BLE001
            return self.fail(f"set_end_effector({ee.command!r}, {state!r}): {type(exc).__name__}: {exc}")
        if not ok:
            _, message = c.arm_commander.get_end_effector_result()
            return self.fail(f"set_end_effector({ee.command!r}, {state!r}) refused: {message}")
        return Status.SUCCESS

    def shutdown(self) -> None:
        super().shutdown()
        if self._executor is not None:
            self._executor.shutdown(wait=False)
            self._executor = None


class WaitVacuum(_ContextBehaviour):
    """SUCCESS once the vacuum sensor reads `held` (True: an object is held; False: released),
    FAILURE after `timeout` s of robot time."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 held: bool, timeout: Callable[[], float], **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.held = held
        self.timeout = timeout

    def initialise(self) -> None:
        super().initialise()
        self._since: Optional[float] = None

    def update_when_satisfied(self) -> Status:
        now = self.now()
        self._since = now if self._since is None else self._since
        if self.context.holding() == self.held:
            return Status.SUCCESS
        if now - self._since > self.timeout():
            what = "no object held (the grasp missed)" if self.held else "the object is still held"
            return self.fail(f"{what} {self.timeout():g} s after switching the suction")
        return Status.RUNNING


class MarkHeld(_ContextBehaviour):
    """Record the grasp: the target is held, with the tracking error at the grasp."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 offset: Offset, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.offset = offset

    def update_when_satisfied(self) -> Status:
        c = self.context
        if c.target_id is None:
            return self.fail("no target to mark held")
        error = c.tracking_error(_offset(self.offset))
        c.book.mark_held(c.target_id, None if error is None else error[0])
        for observer in list(c.grasp_observers):
            try:
                observer(c.target_id, c.tip_matrix())
            except Exception as exc:  # noqa: BLE001 - an observer's fault is not the pick's
                self.logger.warning(f"grasp observer failed: {type(exc).__name__}: {exc}")
        self.feedback_message = f"holding object {c.target_id}"
        return Status.SUCCESS


class DoStopTracking(_ContextBehaviour):
    """Stop the tracking session (if any) and wait, bounded, until it has ended; the commander is
    left READY. The target's frame is then released (the book's feeder removes it)."""

    def __init__(self, name: str, condition_fn: Form = True, policy: Optional[Policy] = None, *,
                 timeout: float = 5.0, **kwargs: Any) -> None:
        super().__init__(name, condition_fn, policy, **kwargs)
        self.timeout = float(timeout)

    def initialise(self) -> None:
        super().initialise()
        self._started: Optional[float] = None

    def update_when_satisfied(self) -> Status:
        c = self.context
        session = c.session
        if self._started is None:
            self._started = time.monotonic()
            session.stop()
        if session.active:
            if time.monotonic() - self._started > self.timeout:
                session.abort()
                return self.fail(f"the tracking did not stop within {self.timeout:g} s (aborted)")
            return Status.RUNNING
        session.forget()
        if c.arm_commander.get_commander_state().is_final:
            c.arm_commander.reset_state()
        if c.target_id is not None:
            c.book.drop_frame(c.target_id)
        return Status.SUCCESS


def held_object_name(object_id: Optional[int]) -> str:
    return f"held_object_{object_id}"


class DoAttachHeld(_ContextBehaviour):
    """The held object into the planning scene, attached to the end-effector: a box of its size
    (a cylinder's bounding box) just under the tip, attached through ``set_end_effector(...,
    attach_object=)``, so the moves to the bin plan around it."""

    def update_when_satisfied(self) -> Status:
        c = self.context
        target = c.target()
        if target is None:
            return self.fail("no target held")
        import numpy as np

        from arm_commander.geometry import transforms as tf
        tip = c.tip_matrix()
        below = tip @ tf.xyzrpy_to_matrix([0.0, 0.0, target.size[2] / 2 + 0.001, 0.0, 0.0, 0.0])
        xyzrpy = tf.matrix_to_xyzrpy(below)
        name = held_object_name(target.id)
        size = [max(float(s), 0.005) for s in target.size]
        c.arm_commander.add_box_to_scene(name, size, list(np.asarray(xyzrpy[:3])), list(np.asarray(xyzrpy[3:])))
        ee = c.settings.end_effector
        if not c.arm_commander.set_end_effector(ee.command, ee.on, attach_object=name, touch_links=ee.touch_links):
            _, message = c.arm_commander.get_end_effector_result()
            c.arm_commander.remove_object(name)
            return self.fail(f"could not attach '{name}' to the end-effector: {message}")
        return Status.SUCCESS


class DoRelease(_ContextBehaviour):
    """After the suction went off over the bin: the object leaves the planning scene and is
    recorded placed."""

    def update_when_satisfied(self) -> Status:
        c = self.context
        name = held_object_name(c.target_id)
        if name in c.arm_commander.list_attached_object_names():
            c.arm_commander.detach_object_from_end_effector(name)
        if name in c.arm_commander.list_object_names():
            c.arm_commander.remove_object(name)
        if c.target_id is not None:
            c.book.finish(c.target_id, placed=True)
        self.feedback_message = f"object {c.target_id} placed"
        c.target_id = None
        return Status.SUCCESS


class RecordMiss(_ContextBehaviour):
    """The failure handler of one pick: records the target as missed with the reason of the
    failure (the task's latest error) unless it is held; SUCCESS, so the run goes on."""

    def update_when_satisfied(self) -> Status:
        c = self.context
        target = c.target()
        if target is not None and not target.record.placed:
            task = self.current_task()
            reason = getattr(task, "last_error", "") or "pick failed"
            if target.record.picked and not c.holding():
                reason = f"dropped after the grasp ({reason})"
                c.book.finish(target.id, placed=False, reason=reason)
                c.target_id = None
            elif not target.record.picked:
                c.book.skip(target.id, reason)
            self.feedback_message = f"object {target.id} missed: {reason}"
        return Status.SUCCESS


class CheckPlaced(_ContextBehaviour):
    """PickObjectTask's verdict: SUCCESS if its object was placed, else FAILURE with why not."""

    def update_when_satisfied(self) -> Status:
        c = self.context
        target = c.book.get(c.only_object) if c.only_object is not None else None
        if target is not None and target.record.placed:
            return Status.SUCCESS
        why = target.record.missed if target is not None else "never seen"
        return self.fail(f"object {c.only_object} not placed: {why or 'unknown'}")
