"""Pick-and-place's part of a multi-arm mission: `PickPlaceArmRole` (a `task_trees.ros.arm_roles.ArmRole`).

For its arm: the observer of the arm, the cell's conveyor and ground truth and the arm's
perception and tree report; the belt held still (conveyor set_speed 0) from the launch until the
arm's first task, then at the mission's belt speed, and still again once PickAllTask ends; the
throughput; after the run the per-object records and totals (`pickplace.ros.mission.score_objects`:
fewer than the objects placed, or one rejected or dropped, fails the mission) and the arm's tree
picture. Used by `mixed_cell.ros.mission` (a pick-and-place arm beside a CGRAS arm).

The conveyor is the cell's (its services and topics are absolute names, ``conveyor_ns``); the
perception and the tree report are the arm's (relative names under its namespace).
"""
from __future__ import annotations

from typing import Any

from arm_commander.ros.arm_observer import wait_for
from pickplace.ros.mission import (
    CONVEYOR_NS,
    OBJECTS_TOPIC,
    REPORT_TOPIC,
    TRUTH_TOPIC,
    PickPlaceObserver,
    score_objects,
    set_belt_speed,
)
from task_trees.ros.arm_roles import ArmRole
from task_trees.ros.mission_runner import ARM_BAG_TOPICS, MissionError

__all__ = ["PickPlaceArmRole"]


class PickPlaceArmRole(ArmRole):
    """A pick-and-place arm (see the module docstring): ``objects`` to place, ``belt_speed`` [m/s]."""

    report_plugins = ("pickplace.report:plugin",)

    def __init__(self, objects: int, belt_speed: float, *, conveyor_ns: str = f"/{CONVEYOR_NS}",
                 truth_topic: str = f"/{TRUTH_TOPIC}") -> None:
        if int(objects) < 1:
            raise ValueError(f"PickPlaceArmRole: objects must be >= 1, got {objects!r}")
        if not 0.0 < float(belt_speed) <= 0.3:
            raise ValueError(f"PickPlaceArmRole: belt_speed must be within (0, 0.3] m/s, got {belt_speed!r}")
        self.objects, self.belt_speed = int(objects), float(belt_speed)
        self.conveyor_ns, self.truth_topic = "/" + conveyor_ns.strip("/"), "/" + truth_topic.strip("/")
        self.bag_topics = ARM_BAG_TOPICS + ("ur_hardware_interface/io_states", OBJECTS_TOPIC, REPORT_TOPIC,
                                            f"{self.conveyor_ns}/state", self.truth_topic)

    def make_observer(self, runner: Any, arm: str) -> PickPlaceObserver:
        return PickPlaceObserver(objects=f"/{arm}/{OBJECTS_TOPIC}", conveyor_state=f"{self.conveyor_ns}/state",
                                 truth=self.truth_topic, report=f"/{arm}/{REPORT_TOPIC}",
                                 joint_states=f"/{arm}/joint_states",
                                 safety_mode=f"/{arm}/ur_hardware_interface/safety_mode",
                                 trajectory_action=f"/{arm}/scaled_pos_joint_traj_controller/follow_joint_trajectory")

    def _belt(self, runner: Any, speed: float, timeout: float) -> None:
        response, problem = set_belt_speed(speed, timeout, f"{self.conveyor_ns}/set_speed")
        if response is None or not response.success:
            raise MissionError(problem or f"the conveyor refused speed {speed:g}: {response.message}")
        runner.log(f"belt at {speed:g} m/s")

    def after_launch(self, runner: Any, arm: str) -> None:
        # Still until the arm's first task: the spawner puts one object at the belt's upstream end
        # and waits for room, so nothing falls off however long the other arms take.
        self._belt(runner, 0.0, runner.startup_timeout)

    def before_tasks(self, runner: Any, arm: str) -> None:
        self._belt(runner, self.belt_speed, 30.0)

    def after_task(self, runner: Any, arm: str, entry: dict, goal: Any) -> None:
        if entry["name"] != "PickAllTask":
            return
        self._belt(runner, 0.0, 30.0)     # no more objects towards the belt's end
        observer, part = runner.observers[arm], runner.summary["arms"][arm]
        if entry["sim_duration"]:
            wait_for(lambda: (observer.report or {}).get("placed", 0) >= self.objects, 5.0)
            part["throughput_picks_per_min"] = 60.0 * (observer.report or {}).get("placed", 0) / entry["sim_duration"]

    def finish(self, runner: Any, arm: str, tasks_ok: bool) -> None:
        section, errors = score_objects(runner.observers[arm], self.objects, tasks_ok)
        runner.summary["arms"][arm].update(section)
        for error in errors:
            runner.arm_error(arm, error)
        runner.log(f"{arm}: {section['totals']['placed']} of {self.objects} objects placed; "
                   f"conveyor {section['conveyor']}")

    def collect_outputs(self, runner: Any, arm: str) -> None:
        tree = runner.run_dir / arm / "tree"
        runner.summary["arms"][arm]["tree_picture"] = sorted(
            p.relative_to(runner.run_dir).as_posix() for p in tree.rglob("*") if p.is_file()) if tree.exists() else []
