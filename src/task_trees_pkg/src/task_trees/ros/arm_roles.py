"""An arm's application part of a multi-arm mission: `ArmRole`.

A cell may hold arms of different applications (one imaging a fixture, one picking from a belt).
`task_trees.ros.multi_mission.MultiArmMissionRunner` runs them all; what is one application's,
for its arm, is that application's `ArmRole`: what watches the arm, what the arm needs before its
first task, what each task adds to the arm's summary, which checks make the mission fail, and
which files of the run are its outputs. The runner calls each hook for each arm that has a role
(``runner.summary["arms"][arm]`` is the arm's part of the summary); an arm without a role gets
the runner's defaults.
"""
from __future__ import annotations

from typing import Any, Sequence

from arm_commander.ros.arm_observer import ArmObserver
from task_trees.ros.mission_runner import ARM_BAG_TOPICS, MissionError

__all__ = ["ArmRole"]


class ArmRole:
    """The hooks of one arm's application (each default does what a plain arm needs)."""

    #: Topics to record: relative names are under the arm's namespace, absolute ones as they are.
    bag_topics: Sequence[str] = ARM_BAG_TOPICS
    #: The arm's run report plug-ins (``module:attr``, task_trees.report.plugins).
    report_plugins: Sequence[str] = ()

    def make_observer(self, runner: Any, arm: str) -> ArmObserver:
        """What watches the arm (after rospy.init_node); default: its driver's topics."""
        return ArmObserver(f"/{arm}/joint_states", f"/{arm}/ur_hardware_interface/safety_mode",
                           f"/{arm}/scaled_pos_joint_traj_controller/follow_joint_trajectory")

    def after_launch(self, runner: Any, arm: str) -> None:
        """As soon as the graph publishes joint states (e.g. hold a belt still)."""

    def wait_until_ready(self, runner: Any, arm: str) -> None:
        """After the arm's task server is up; raise MissionError if the arm does not get ready
        (default: at rest within the runner's startup timeout)."""
        if not runner.observers[arm].wait_at_rest(None, runner.startup_timeout):
            raise MissionError(f"{arm} did not come to rest within {runner.startup_timeout:g} s")

    def before_tasks(self, runner: Any, arm: str) -> None:
        """Right before the arm's first task, in the arm's thread (e.g. start the belt)."""

    def after_task(self, runner: Any, arm: str, entry: dict, goal: Any) -> None:
        """After each task of the arm (in the arm's thread: touch only the arm's summary)."""

    def finish(self, runner: Any, arm: str, tasks_ok: bool) -> None:
        """After every arm's tasks, still in the graph: the arm's sections of the summary and its
        errors (``runner.arm_error``; an error makes the mission fail)."""

    def collect_outputs(self, runner: Any, arm: str) -> None:
        """After the graph has stopped: list the arm's files in its summary."""
