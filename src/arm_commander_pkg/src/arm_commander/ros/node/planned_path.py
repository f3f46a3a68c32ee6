"""The planned path of each move, for RViz, published when the trajectory goes to the driver.

Two latched topics, names from the node's interface names (``~names``):

* ``display_planned_path`` (moveit_msgs/DisplayTrajectory), as MoveIt's move_group publishes it:
  MoveIt's RViz plug-in (``moveit_rviz_plugin/Trajectory``) animates it where MoveIt is installed;
* ``planned_path_marker`` (visualization_msgs/Marker, a LINE_STRIP of the end-effector link's
  positions in the scene frame): plain RViz (a Marker display) shows it, with no MoveIt at all.

:class:`PathShowingExecutor` wraps the node's trajectory executor: the move pipeline stays as it
is and every trajectory it executes is shown, whatever the move kind. The messages are built
and published in the publisher's own thread once the driver reports the motion's progress, so
that the display never delays the trajectory on its way to the driver.
"""
from __future__ import annotations

import threading
from typing import Optional

import numpy as np
import rospy
from geometry_msgs.msg import Point
from moveit_msgs.msg import DisplayTrajectory, RobotState, RobotTrajectory
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

from arm_commander.moves.execution import TrajectoryExecutor
from arm_commander.ros.convert import trajectory_to_msg

__all__ = ["PlannedPathPublisher", "PathShowingExecutor", "PATH_COLOUR", "MAX_PATH_POINTS"]

PATH_COLOUR = (0.1, 0.8, 0.2, 1.0)
#: the marker line keeps at most this many points (RViz draws a long line strip slowly)
MAX_PATH_POINTS = 200
PATH_WIDTH = 0.01   # m


class PlannedPathPublisher:
    """Publishes a trajectory of the move group's robot as a DisplayTrajectory and a path marker."""

    def __init__(self, display_topic: str, marker_topic: str, robot, frame: str, model_id: str,
                 link: Optional[str] = None):
        """``robot``: the group's RobotModel (forward kinematics of ``link``, default its end-effector
        link); ``frame``: the scene frame the link poses are in; ``model_id``: the robot's name."""
        self._robot = robot
        self._frame = frame
        self._model_id = model_id
        self._link = link or robot.end_effector_link
        self._lock = threading.Lock()
        self._display = rospy.Publisher(display_topic, DisplayTrajectory, queue_size=2, latch=True)
        self._marker = rospy.Publisher(marker_topic, Marker, queue_size=2, latch=True)
        self._pending = None                 # the trajectory to show next (the newest wins)
        self._wanted = threading.Condition()
        self._worker: Optional[threading.Thread] = None

    def publish_soon(self, trajectory) -> None:
        """Show ``trajectory`` from the publisher's thread (at once; never blocks; a newer one
        replaces one not shown yet)."""
        with self._wanted:
            self._pending = trajectory
            if self._worker is None:
                self._worker = threading.Thread(target=self._show_pending, name="planned_path", daemon=True)
                self._worker.start()
            self._wanted.notify()

    def _show_pending(self) -> None:
        while not rospy.is_shutdown():
            with self._wanted:
                while self._pending is None:
                    if not self._wanted.wait(1.0) and rospy.is_shutdown():
                        return
                trajectory, self._pending = self._pending, None
            self.publish(trajectory)

    def publish(self, trajectory) -> None:
        """Show ``trajectory`` (a planning-library Trajectory); never raises (a display only)."""
        try:
            display = self.display_msg(trajectory)
            marker = self.marker_msg(trajectory, rospy.Time.now())
        except Exception as exc:  # noqa: BLE001 - a failed display must not fail the move
            rospy.logerr_throttle(10.0, f"commander: cannot build the planned-path display: {exc}")
            return
        with self._lock:
            self._display.publish(display)
            self._marker.publish(marker)

    def display_msg(self, trajectory) -> DisplayTrajectory:
        """MoveIt's DisplayTrajectory of ``trajectory``, starting at its first point."""
        start = RobotState(joint_state=JointState(name=list(trajectory.joint_names),
                                                  position=[float(v) for v in trajectory.positions[0]]))
        start.joint_state.header.frame_id = self._frame
        return DisplayTrajectory(model_id=self._model_id, trajectory_start=start,
                                 trajectory=[RobotTrajectory(joint_trajectory=trajectory_to_msg(trajectory))])

    def marker_msg(self, trajectory, stamp) -> Marker:
        """A LINE_STRIP through the link's positions along ``trajectory`` (at most MAX_PATH_POINTS)."""
        positions = np.asarray(trajectory.positions, dtype=float)
        rows = np.unique(np.linspace(0, len(positions) - 1, min(len(positions), MAX_PATH_POINTS)).round().astype(int))
        m = Marker(ns="planned_path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
        m.header.frame_id = self._frame
        m.header.stamp = stamp
        m.pose.orientation.w = 1.0
        m.scale.x = PATH_WIDTH
        m.color = ColorRGBA(*PATH_COLOUR)
        for row in rows:
            x, y, z = self._robot.frame_pose(positions[row], self._link)[:3, 3]
            m.points.append(Point(float(x), float(y), float(z)))
        return m


class PathShowingExecutor:
    """A TrajectoryExecutor that shows each trajectory (PlannedPathPublisher) before running it
    on the executor it wraps."""

    def __init__(self, executor: TrajectoryExecutor, path: PlannedPathPublisher):
        self._executor = executor
        self._path = path

    @property
    def name(self) -> str:
        return self._executor.name

    def available(self) -> bool:
        return self._executor.available()

    def execute(self, trajectory, cancel, *, goal_joint_tolerance: float = 0.0, on_progress=None,
                on_started=None):
        """Run ``trajectory`` (see TrajectoryExecutor.execute) and show it once the driver has
        it (accepted, or its first progress report): building the display then costs it no time."""
        shown = False

        def show() -> None:
            nonlocal shown
            if not shown:
                shown = True
                self._path.publish_soon(trajectory)

        def started() -> None:
            if on_started is not None:
                on_started()
            show()

        def progress(fraction: float, scaling: float) -> None:
            show()
            if on_progress is not None:
                on_progress(fraction, scaling)

        result = self._executor.execute(trajectory, cancel, goal_joint_tolerance=goal_joint_tolerance,
                                        on_progress=progress, on_started=started)
        if not shown and result.execution_time > 0:   # it ran, shorter than a progress period
            self._path.publish_soon(trajectory)
        return result
