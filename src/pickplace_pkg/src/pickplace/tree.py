"""The pick-and-place behaviour tree on the task manager, and its builder (the factory's core).

``build_pickplace_manager(arm_commander, objects, belt, scene=None, *, clock, ...)`` returns an
unstarted `TaskManager` whose tree (task_trees.manager.tree_skeleton) has:

* ``init_once``: the convergence to the ready pose from anywhere (below: `converge_to_ready`);
* ``do_work``: PickAllTask and PickObjectTask, each validated before anything moves.

One pick (report 2.1's list, each a conditional behaviour)::

    pick_one  Selector(memory)
    ├── pick_and_place  Sequence(memory)
    │   ├── <prefix>_converge_to_ready   convergence pattern: suction off if idle, rise if low,
    │   │                                drop a held object in the bin, then the ready pose
    │   ├── select_target                an object detected and reachable in time (others skipped)
    │   ├── hunt                         track the hunting pose above it, in its frame: converged
    │   ├── follow                       sense-and-move cycle: [sense, hold] until settled
    │   ├── grasp_attempts               CycleUntil(held, max_attempts):
    │   │     descend -> suction on -> Selector[vacuum held, (suction off -> back to hunting)]
    │   ├── mark_held, lift (still following), stop_tracking, attach_held
    │   ├── carry_to_bin -> suction off -> vacuum off -> release -> back_to_ready
    └── recover                          record the miss, stop tracking, suction off if idle, rise

PickAllTask repeats pick_one until the run is done (count handled or time limit). Cancel: the
task guard interrupts the subtree; the running behaviour stops the arm (`abort_move`, no wait),
and `StopArmOnInterrupt` around the task's subtree stops a tracking session whatever runs;
nothing is released unless the task asked (``release_on_cancel``).

The generic task server calls ``factory(arm_commander, **factory_args)`` through a module of the
ROS edge (pickplace.ros.task_factory) that builds the two sources and the clock, then this.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable, Optional, Union

import py_trees
from py_trees.common import Status

from pickplace.behaviours import (
    CheckPlaced,
    DoAttachHeld,
    DoHunt,
    DoRelease,
    DoStopTracking,
    DoSuction,
    DoTrackTo,
    HoldTracking,
    MarkHeld,
    RecordMiss,
    SelectTarget,
    SenseTarget,
    StartRun,
    WaitVacuum,
)
from pickplace.context import PickContext
from pickplace.scene import DEFAULT_SCENE_PATH, PickPlaceScene
from pickplace.targets import BeltSource, FrameFeeder, ObjectSource, TargetBook
from pickplace.tasks import TASK_NAMES, validator_for
from task_trees.behaviours.flow import ConditionCheck, CycleUntil
from task_trees.behaviours.move import DoMoveDisplaceXYZ, DoMoveJointPose, DoMovePose
from task_trees.behaviours.patterns import Step, convergence, sense_and_move_cycle
from task_trees.behaviours.progress import ReportProgress
from task_trees.manager.task_manager import TaskManager

__all__ = ["PickPlaceTreeBuilder", "PickPlaceTaskManager", "build_pickplace_manager", "StopArmOnInterrupt",
           "Settled"]


class Settled:
    """A stateful condition: the tip within ``tracking.follow_tolerance`` of `offset` in the
    target's frame for `seconds` s of robot time (reset whenever it is not)."""

    def __init__(self, context: PickContext, offset: Any, seconds: float) -> None:
        self.context, self.offset, self.seconds = context, offset, float(seconds)
        self._since: Optional[float] = None

    def __call__(self) -> bool:
        now = self.context.clock()
        offset = self.offset() if callable(self.offset) else self.offset
        if not self.context.within_tolerance(list(offset), self.context.settings.tracking.follow_tolerance):
            self._since = None
            return False
        self._since = now if self._since is None else self._since
        return now - self._since >= self.seconds


class StopArmOnInterrupt(py_trees.decorators.Decorator):
    """Passes the child's status through; when interrupted (a cancel, the e-stop, a priority
    branch) it stops a running tracking session at once and, if the run asked for it, switches
    the suction off (in a worker thread: never in the tick)."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, context: PickContext) -> None:
        super().__init__(name=name, child=child)
        self.context = context
        self._executor: Optional[ThreadPoolExecutor] = None

    def update(self) -> Status:
        return self.decorated.status

    def terminate(self, new_status: Status) -> None:
        if new_status != Status.INVALID:
            return
        c = self.context
        try:
            c.session.abort()
            if c.release_on_cancel:
                ee = c.settings.end_effector
                if self._executor is None:
                    self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pickplace_release")
                self._executor.submit(c.arm_commander.set_end_effector, ee.command, ee.off)
        except Exception as exc:  # noqa: BLE001 - terminate must not raise into the tree
            self.feedback_message = f"stopping on interrupt failed: {type(exc).__name__}: {exc}"


class PickPlaceTreeBuilder:
    """Builds the pick-and-place subtrees over one commander and pick context."""

    def __init__(self, arm_commander: Any, context: PickContext) -> None:
        self.arm_commander = arm_commander
        self.context = context
        self.c = context
        self.s = context.settings

    # -- shorthands -------------------------------------------------------------------------
    def _move(self, name: str, pose: Any, condition: Any = True) -> DoMovePose:
        return DoMovePose(name, condition, arm_commander=self.arm_commander, pose=list(pose),
                          reference_frame=self.s.belt.frame)

    def _ready(self, name: str, condition: Any = True) -> py_trees.behaviour.Behaviour:
        """To the ready pose: the scene's ready joints if it gives them (the arm then always
        starts the hunt from the same configuration), else the ready pose."""
        if self.s.ready_joints is not None:
            return DoMoveJointPose(name, condition, arm_commander=self.arm_commander,
                                   joint_pose=list(self.s.ready_joints))
        return self._move(name, self.s.ready_pose, condition)

    def _rise(self, name: str, condition: Any = True) -> DoMoveDisplaceXYZ:
        def dz() -> float:
            return max(0.0, self.s.safe_height + 0.02 - float(self.c.tip_matrix()[2, 3]))
        return DoMoveDisplaceXYZ(name, condition, arm_commander=self.arm_commander, dz=dz,
                                 reference_frame=self.s.belt.frame)

    def _suction(self, name: str, state: str, condition: Any = True, **kwargs: Any) -> DoSuction:
        return DoSuction(name, condition, context=self.c, state=state, **kwargs)

    def _vacuum(self, name: str, held: bool) -> WaitVacuum:
        timing = self.s.timing
        return WaitVacuum(name, context=self.c, held=held,
                          timeout=(lambda: timing.grasp_timeout) if held else (lambda: timing.release_timeout))

    def _idle_suction(self) -> list:
        return [self.c.suction_on, {"_not_fn": self.c.holding}]

    # -- subtrees ---------------------------------------------------------------------------
    def drop_in_bin(self, prefix: str) -> py_trees.behaviour.Behaviour:
        """Over the bin: still held? (else it fell during the carry: a miss), suction off, wait for
        the vacuum to go, the object out of the scene."""
        return py_trees.composites.Sequence(f"{prefix}_drop", memory=True, children=[
            ConditionCheck(f"{prefix}_still_held", self.c.holding),
            self._suction(f"{prefix}_suction_off", "off"),
            self._vacuum(f"{prefix}_vacuum_off", held=False),
            DoRelease(f"{prefix}_release", context=self.c),
        ])

    def converge_to_ready(self, prefix: str) -> py_trees.behaviour.Behaviour:
        """The convergence pattern: from anywhere (low over the belt, holding an object, suction
        left on, at the bin) to the ready pose; a held object goes to the bin first."""
        c = self.c
        steps: list[Step] = [
            (self._idle_suction(), self._suction(f"{prefix}_idle_suction_off", "off")),
            ([c.below_safe_height], self._rise(f"{prefix}_rise_if_low")),
            ([c.holding, {"_not_fn": c.at_ready}, {"_not_fn": c.over_bin}],
             self._ready(f"{prefix}_ready_with_object")),
            ([c.holding, {"_not_fn": c.over_bin}], self._move(f"{prefix}_to_bin", self.s.dispose_pose)),
            ([c.holding], self.drop_in_bin(prefix)),
        ]
        target = self._ready(f"{prefix}_move_ready", {"_not_fn": c.at_ready})
        return convergence(f"{prefix}_converge_to_ready", steps, target)

    def follow(self) -> py_trees.behaviour.Behaviour:
        """Report Figure 15: while the object is sighted, [sense it, hold the tracking] until the
        tip has stayed within tolerance above it for the settle time."""
        c, s = self.c, self.s
        return sense_and_move_cycle(
            "follow", SenseTarget("follow_sense", context=c), HoldTracking("follow_hold", context=c),
            Settled(c, c.offset_fn("hunting"), s.timing.follow_settle), precondition_fn=c.target_framed,
            max_cycles=max(1, int(s.timing.converge_timeout / 0.05)))

    def grasp_attempts(self) -> py_trees.behaviour.Behaviour:
        """Descend, suction on, held? Else suction off, back to hunting, again (bounded)."""
        c, s = self.c, self.s
        retry = py_trees.composites.Sequence("grasp_missed", memory=True, children=[
            self._suction("retry_suction_off", "off"),
            DoTrackTo("back_to_hunting", context=c, offset=c.offset_fn("hunting")),
        ])
        attempt = py_trees.composites.Sequence("grasp_attempt", memory=True, children=[
            DoTrackTo("descend", context=c, offset=c.offset_fn("grasp")),
            self._suction("suction_on", "on", count_attempt=True),
            py_trees.composites.Selector("held_or_retry", memory=True, children=[
                self._vacuum("vacuum_held", held=True), retry]),
        ])
        return CycleUntil("grasp_attempts", attempt, c.holding, max_cycles=s.grasp.max_attempts)

    def pick_and_place(self) -> py_trees.behaviour.Behaviour:
        c, s = self.c, self.s
        children = [
            self.converge_to_ready("cycle"),
            SelectTarget("select_target", context=c),
            DoHunt("hunt", context=c, offset=c.offset_fn("hunting")),
            self.follow(),
            self.grasp_attempts(),
            MarkHeld("mark_held", context=c, offset=c.offset_fn("grasp")),
            DoTrackTo("lift", context=c, offset=c.offset_fn("lift")),
            DoStopTracking("stop_tracking", context=c),
        ]
        if s.grasp.attach_held:
            children.append(DoAttachHeld("attach_held", context=c))
        # Lifted, the arm goes straight to the bin (one planned move around the belt; no stop
        # at the ready pose on the way), then back to the ready pose for the next object.
        children += [
            self._move("carry_to_bin", s.dispose_pose),
            self.drop_in_bin("bin"),
            self._ready("back_to_ready"),
        ]
        return py_trees.composites.Sequence("pick_and_place", memory=True, children=children)

    def recover(self) -> py_trees.behaviour.Behaviour:
        """After a failed pick: record it, stop tracking, switch an idle suction off, rise."""
        c = self.c
        return py_trees.composites.Sequence("recover", memory=True, children=[
            RecordMiss("record_miss", context=c),
            DoStopTracking("recover_stop_tracking", context=c),
            self._suction("recover_suction_off", "off", self._idle_suction()),
            self._rise("recover_rise", [c.below_safe_height]),
        ])

    def pick_one(self) -> py_trees.behaviour.Behaviour:
        return py_trees.composites.Selector("pick_one", memory=True, children=[self.pick_and_place(), self.recover()])

    def handled_count(self) -> int:
        """Objects of the run handled (placed or given up), at most the run's count."""
        c = self.c
        handled = c.handled()
        return min(handled, c.task_count) if c.task_count is not None else handled

    def run_count(self) -> int:
        """The objects the run is to handle (0: a run with a time limit only)."""
        return int(self.c.task_count or 0)

    def _report(self, name: str) -> ReportProgress:
        """PickAllTask's progress: "object k/n" (k handled of the n asked for), or "k objects
        handled" for a run with a time limit only."""
        def text() -> str:
            return "" if self.c.task_count is not None else f"{self.handled_count()} objects handled"
        return ReportProgress(name, done=self.handled_count, total=self.run_count, unit="object", text=text)

    def task_subtree(self, name: str) -> py_trees.behaviour.Behaviour:
        """The subtree of PickAllTask / PickObjectTask: start the run, pick until done, ready
        (PickAllTask reports its progress after each pick, see `_report`)."""
        one = self.pick_one()
        if name == "PickAllTask":
            one = py_trees.composites.Sequence(f"{name}_pick_and_report", memory=True,
                                               children=[one, self._report(f"{name}_report_handled")])
        children = [
            StartRun(f"{name}_start", context=self.c),
            CycleUntil(f"{name}_until_done", one, self.c.run_done),
            self.converge_to_ready(f"{name}_end"),
        ]
        if name == "PickAllTask":
            children.insert(1, self._report(f"{name}_report_start"))
        if name == "PickObjectTask":
            children.append(CheckPlaced(f"{name}_placed", context=self.c))
        run = py_trees.composites.Sequence(f"{name}_run", memory=True, children=children)
        return StopArmOnInterrupt(f"{name}_stop_arm_on_interrupt", run, self.c)


class PickPlaceTaskManager(TaskManager):
    """The generic TaskManager with its pick-and-place parts (`pickplace`: the builder, the
    context, the target book and the frame feeder, for tests, tools and the ROS edge)."""

    pickplace: PickPlaceTreeBuilder
    book: TargetBook
    feeder: Optional[FrameFeeder] = None

    def start(self) -> None:
        """Start the frame feeder (if any), then the tree."""
        if self.feeder is not None:
            self.feeder.start()
        super().start()

    def shutdown(self, timeout: float = 5.0) -> bool:
        """Stop the tree (aborting a running command), then the feeder; the frames are removed."""
        ok = super().shutdown(timeout)
        if self.feeder is not None:
            self.feeder.stop()
            self.feeder.remove_all()
        return ok


def build_pickplace_manager(arm_commander: Any, objects: ObjectSource, belt: Optional[BeltSource],
                            scene: Union[PickPlaceScene, str, None] = None, *, clock: Callable[[], float],
                            robot: Optional[str] = None, name: str = "pickplace", tick_rate_hz: float = 50.0,
                            frame_period: float = 0.03, start_feeder: bool = True,
                            estop: Any = None) -> PickPlaceTaskManager:
    """The pick-and-place TaskManager (unstarted) over a commander and its two sensors.

    objects: the perception output (`ObjectSource.latest()`); belt: the conveyor state
    (`BeltSource.belt_speed()`, None: the objects' own velocities). scene: a PickPlaceScene, a
    path or None (config/pickplace_scene.yaml), with the overrides of `robot`. clock: robot time
    [s] (in-process: the core's; ROS: rospy.get_time). The frame feeder (the objects' moving
    frames in the commander) starts with the manager unless `start_feeder` is False; it stops
    when the manager shuts down (`start_feeder=False`: the caller keeps the frames, e.g. a node
    that feeds them elsewhere).
    """
    if scene is None or isinstance(scene, str):
        scene = PickPlaceScene.load(scene or DEFAULT_SCENE_PATH, robot=robot)
    if not isinstance(scene, PickPlaceScene):
        raise TypeError(f"build_pickplace_manager: scene must be a PickPlaceScene or a path, got {scene!r}")
    if not callable(clock):
        raise TypeError(f"build_pickplace_manager: clock must be a function returning robot time, got {clock!r}")
    book = TargetBook(scene, objects, belt, clock)
    context = PickContext(arm_commander, scene, book, clock)
    manager = PickPlaceTaskManager(name, tick_rate_hz=tick_rate_hz, arm_commander=arm_commander, scene=scene,
                                   estop=estop)
    builder = PickPlaceTreeBuilder(arm_commander, context)
    speed = scene.settings.arm_speed
    arm_commander.set_scaling(speed.velocity_scaling, speed.acceleration_scaling)
    for task_name in TASK_NAMES:
        manager.register_task(task_name, _subtree_source(builder, task_name), validator_for(task_name, book))
    manager.set_init_branch(lambda: builder.converge_to_ready("init"))
    manager.pickplace, manager.book = builder, book
    manager.feeder = FrameFeeder(book, arm_commander, period=frame_period) if start_feeder else None
    return manager


def _subtree_source(builder: PickPlaceTreeBuilder, task_name: str) -> Callable[[], py_trees.behaviour.Behaviour]:
    return lambda: builder.task_subtree(task_name)
