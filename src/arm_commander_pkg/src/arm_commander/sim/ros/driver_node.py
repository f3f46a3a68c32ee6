"""The ROS wrapper of the simulated UR10 driver (`rosrun arm_commander_pkg sim_driver`).

It reads the private parameters (see config/sim_driver.yaml and `SimDriverConfig`), builds a
`SimDriver` and connects it to ROS; the simulation loop runs in the main thread and owns time.
With /use_sim_time true the node publishes /clock (it is the clock source) and stamps
everything with sim time; otherwise stamps are wall-clock ROS time.

Interfaces (names are parameters under ~topics, resolved in the node's namespace; the defaults
are ur_robot_driver's, so a client written for the real UR driver drives the sim):

  publishes   joint_states (sensor_msgs/JointState, 125 Hz sim time), /clock (rosgraph_msgs/Clock),
              speed_scaling_factor and ur_hardware_interface/... (see `hardware_interface.py`)
  action      scaled_pos_joint_traj_controller/follow_joint_trajectory (control_msgs/FollowJointTrajectory);
              a goal whose owner (the node that sent it) dies is stopped with the cancel ramp and
              ABORTED naming the owner (the ~watchdog, `validation/ros/goal_owners.py`)
  services    ur_hardware_interface/dashboard/..., set_speed_slider, set_io; controller_manager/...
              (see `hardware_interface.py`, `controller_manager.py`)
  subscribes  joint_group_vel_controller/command (std_msgs/Float64MultiArray)
  sim-only    sim/range_finder (sensor_msgs/Range, 20 Hz), sim/camera/capture (CaptureImage) +
              sim/camera/image_raw + camera_info, the cell's fixed cameras ({camera}/image_raw +
              camera_info at their rate, optical frames on /tf: `fixed_camera_publisher.py`), sim/estop (std_msgs/Bool),
              sim/trigger_protective_stop (std_srvs/Trigger), sim/set_digital_input (ur_msgs/SetIO)
  deprecated  sim-only too: sim/follow_joint_trajectory (arm_commander_pkg/FollowJointTrajectory),
              sim/robot_status (RobotStatus), sim/command (trajectory_msgs/JointTrajectory) +
              sim/command_status, sim/stop and sim/reset (std_srvs/Trigger): the earlier private
              interfaces; the commander uses none of them; "" disables each.

Plug-ins' ROS interfaces: each ``~ros_plugins`` entry (``module:attr``) is called with the
SimDriver and its loaded sim plug-ins once the node is up, in this process (e.g. a belt's
speed service); what it returns is kept, and its ``shutdown()`` (if any) called at the end.

ROS callbacks only queue requests for the simulation thread; the services that need an answer
(reset, capture) wait for it with a wall-clock timeout. The simulation thread's output (joint
states, /clock, feedback, results, status) is published from an output thread, in the order the
loop makes it (`output_thread.py`): the socket writes overlap the next physics steps; the loop
waits when the backlog is 200 calls or 5 ms of wall time old (no joint state is dropped). With sim
time, /clock goes out at most ``clock_max_wall_rate`` times a wall second and before every joint
state (`arm_commander.sim.pacing.ClockGate`); up to 2x real time that is every physics step.
"""
from __future__ import annotations

import concurrent.futures
import queue
import sys
import threading
from typing import Any, Dict, Optional, Set, Tuple

import actionlib
import arm_commander_pkg.msg as legacy_msgs
import control_msgs.msg as control_msgs
import rospkg
import rospy
from arm_commander_pkg.msg import RobotStatus
from arm_commander_pkg.srv import CaptureImage, CaptureImageResponse
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, Range
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger, TriggerResponse
from trajectory_msgs.msg import JointTrajectory
from ur_msgs.srv import SetIO, SetIOResponse

from arm_commander.cell import CellDescriptionError, resolve_cell
from arm_commander.sim.config import ConfigError, SimDriverConfig
from arm_commander.sim.driver import DriverListener, DriverStatus, Feedback, SimDriver
from arm_commander.sim.joint_limits import RobotDescriptionError
from arm_commander.sim.motion import GoalStatus, Outcome
from arm_commander.sim.plugins import PluginError
from arm_commander.sim.ros import convert
from arm_commander.sim.ros.controller_manager import ControllerManagerServer
from arm_commander.sim.ros.fixed_camera_publisher import FixedCameraPublisher
from arm_commander.sim.ros.hardware_interface import HardwareInterfaceServer
from arm_commander.sim.ros.output_thread import OutputThread, latency_bound
from arm_commander.sim.trajectory import ErrorCode, TrajectoryRejected
from arm_commander.sim.validation import MAX_TRAJECTORY_POINTS
from arm_commander.validation.checks import short_text
from arm_commander.validation.imports import import_spec
from arm_commander.validation.ros.callbacks import fail_goal, guarded_cancel, guarded_goal, guarded_service
from arm_commander.validation.ros.goal_owners import OrphanWatchdog, OwnerProbe, goal_owner

# Wall-clock time a service waits for the simulation thread (a capture renders 640x480).
SERVICE_TIMEOUT = 10.0


def _invalid_goal_result(reason: str):
    """The result of a trajectory goal whose callback failed (both action types share the fields)."""
    return control_msgs.FollowJointTrajectoryResult(error_code=int(ErrorCode.INVALID_GOAL), error_string=reason)


class SimDriverNode(DriverListener):
    """Publishers, subscribers, services and the action server around one SimDriver."""

    def __init__(self, hosted: Optional[SimDriverConfig] = None, publish_clock: bool = True,
                 output: Optional[OutputThread] = None):
        """Alone (`hosted` None): read the private parameters and build the driver. Hosted (one
        robot of a shared world, `multi_driver_node.py`): `hosted` is the robot's config (topic
        names already in its namespace); `attach(driver)` once the world is built. Only one
        robot of a world publishes /clock (`publish_clock`). The driver's output is published
        from `output`'s thread (`output_thread.py`; alone: one of its own); give the driver
        `self.driver_listener`."""
        if hosted is None:
            params = rospy.get_param("~", {})
            hosted = SimDriverConfig.from_mapping(params, f"{rospy.get_name()} private parameters")
            alone = True
        else:
            alone = False
        self.config = config = hosted
        self.use_sim_time = bool(rospy.get_param("/use_sim_time", False))
        self.publish_clock = self.use_sim_time and config.publish_clock and publish_clock
        self._lock = threading.Lock()
        # goal id -> (handle, message module: control_msgs or the deprecated arm_commander_pkg)
        self._handles: Dict[str, Tuple[actionlib.ServerGoalHandle, Any]] = {}
        # Goals waiting for or in the goal thread, and those of them cancelled meanwhile.
        self._goal_queue: "queue.SimpleQueue[Tuple[actionlib.ServerGoalHandle, Any]]" = queue.SimpleQueue()
        self._preparing: Set[str] = set()
        self._cancelled: Set[str] = set()
        self.output = output if output is not None else OutputThread(
            max_latency=latency_bound(config.real_time_factor, config.joint_state_rate))
        self.driver_listener = self.output.listener(self)
        if alone:
            urdf = self._robot_description(config.robot_description_param)
            cell = resolve_cell(config.cell_config, config.cell_arg)
            self.attach(SimDriver(config, urdf, self.driver_listener, cell=cell,
                                  package_resolver=rospkg.RosPack().get_path, urdf_dir=config.urdf_dir or None))

    def attach(self, driver: SimDriver) -> None:
        """Serve `driver`'s ROS interfaces (the names of ``config.topics``)."""
        # long: one line per interface of the driver (publishers, servers, watchdog, plug-ins).
        config = self.config
        self.driver = driver

        t = config.topics
        # The publishers of the simulation thread's 125 Hz outputs write synchronously with sim
        # time: a queued publisher hands each message to a writer thread per subscriber and
        # yields the GIL after each (time.sleep(0) in rospy), which costs more than the physics
        # step when the sim runs fast. A subscriber that stops reading would block the loop once
        # its socket buffer is full, as it would on /clock (which every sim-time node reads).
        hot_queue = None if self.use_sim_time else 20
        self.hardware = HardwareInterfaceServer(self.driver, t, speed_queue_size=hot_queue)
        self.controller_manager = ControllerManagerServer(self.driver, t)
        self.joint_pub = rospy.Publisher(t.joint_states, JointState, queue_size=hot_queue)
        self._joint_msg = JointState()
        self._joint_msg.name = list(config.joints.names)
        # /clock goes out synchronously, at most clock_max_wall_rate a wall second and before
        # every joint state (`arm_commander.sim.pacing.ClockGate`): one message object reused.
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=None) if self.publish_clock else None
        self._clock_msg = Clock()
        self.range_pub = rospy.Publisher(t.range, Range, queue_size=5)
        # latched: a viewer started later (RViz) still shows the last captured image
        self.image_pub = rospy.Publisher(t.image, Image, queue_size=2, latch=True)
        self.info_pub = rospy.Publisher(t.camera_info, CameraInfo, queue_size=2)
        threading.Thread(target=self._prepare_loop, name="trajectory-goals", daemon=True).start()
        self.servers = [self._action_server(t.trajectory_action, control_msgs)]
        w = config.watchdog
        # Orphaned goals (their owner node is gone) are stopped and aborted: see validation/ros/goal_owners.py.
        self.watchdog = OrphanWatchdog(OwnerProbe(self.servers[0].status_pub, w.probe_timeout),
                                       self.driver.abort_goal, rate=w.rate,
                                       unresponsive_timeout=w.unresponsive_timeout) if w.enabled else None
        rospy.Subscriber(t.estop, Bool, self._on_estop, queue_size=10)
        rospy.Service(t.protective_stop_service, Trigger, self._on_protective_stop)
        rospy.Service(t.digital_input_service, SetIO, self._on_digital_input)
        rospy.Service(t.capture_service, CaptureImage, self._on_capture)
        self._legacy_interfaces(t)
        self.fixed_cameras = FixedCameraPublisher(self.driver, t, config.fixed_camera_rate, self._stamp)
        self.ros_plugins = [import_spec(spec, "ROS plug-in", error=PluginError)(self.driver, self.driver.plugins)
                            for spec in config.ros_plugins]
        rospy.loginfo(f"sim_driver: {len(config.joints.names)} joints, physics {config.physics_rate:g} Hz, "
                      f"real_time_factor {config.real_time_factor:g}, "
                      f"{'publishing /clock' if self.publish_clock else 'wall-clock time'}, "
                      f"cell {config.cell_config or '(none)'} {config.cell_arg}".rstrip())

    def _action_server(self, name: str, msgs) -> actionlib.ActionServer:
        server = actionlib.ActionServer(name, msgs.FollowJointTrajectoryAction,
                                        lambda handle: self._on_goal(handle, msgs), self._on_cancel,
                                        auto_start=False)
        server.start()
        return server

    def _legacy_interfaces(self, t) -> None:
        """Deprecated private interfaces (each disabled by an empty name)."""
        self.status_pub = rospy.Publisher(t.robot_status, RobotStatus, queue_size=5, latch=True) \
            if t.robot_status else None
        self.command_status_pub = rospy.Publisher(t.command_status, String, queue_size=10) \
            if t.command_status else None
        if t.legacy_trajectory_action:
            self.servers.append(self._action_server(t.legacy_trajectory_action, legacy_msgs))
        if t.command:
            rospy.Subscriber(t.command, JointTrajectory, self._on_command, queue_size=10)
        if t.stop_service:
            rospy.Service(t.stop_service, Trigger, self._on_stop)
        if t.reset_service:
            rospy.Service(t.reset_service, Trigger, self._on_reset)

    @staticmethod
    def _robot_description(param: str) -> str:
        if not rospy.has_param(param):
            raise RobotDescriptionError(f"parameter {rospy.resolve_name(param)!r} (the URDF) is not set; "
                                        "load it first (launch/sim.launch does)")
        text = rospy.get_param(param)
        if not isinstance(text, str) or not text.strip():
            raise RobotDescriptionError(f"parameter {rospy.resolve_name(param)!r} does not hold a URDF")
        return text

    def spin(self) -> None:
        """Run the simulation in this thread until ROS shuts down."""
        try:
            self.driver.run(rospy.is_shutdown)
        finally:
            self.output.stop()
            for plugin in self.ros_plugins:
                getattr(plugin, "shutdown", lambda: None)()
            self.driver.close()

    # ------------------------------------------------------------------ time

    def _stamp(self, sim_time: float) -> rospy.Time:
        return rospy.Time.from_sec(sim_time) if self.use_sim_time else rospy.Time.now()

    def _stamp_to_sim(self, stamp: rospy.Time) -> Optional[float]:
        if stamp.is_zero():
            return None
        if self.use_sim_time:
            return stamp.to_sec()
        # Wall-clock stamps: the offset from now, scaled into sim seconds.
        factor = self.config.real_time_factor if self.config.real_time_factor > 0 else 1.0
        return self.driver.time + (stamp - rospy.Time.now()).to_sec() * factor

    # ------------------------------------------------------------------ ROS callbacks (queue only)

    @guarded_goal("sim_driver: trajectory", result_of=_invalid_goal_result)
    def _on_goal(self, handle: actionlib.ServerGoalHandle, msgs) -> None:
        """The point count (before any conversion); then the goal goes to the goal thread
        (`_prepare_loop`): this callback runs under actionlib's server lock, which the
        simulation thread needs to publish feedback and results, so it must stay short."""
        goal_id = handle.get_goal_id().id
        count = len(handle.get_goal().trajectory.points)
        if count > MAX_TRAJECTORY_POINTS:
            message = (f"trajectory has {count} points, more than the maximum of {MAX_TRAJECTORY_POINTS} "
                       "(see arm_commander.sim.validation)")
            rospy.logwarn(f"trajectory goal {goal_id} rejected (INVALID_GOAL): {message}")
            handle.set_rejected(msgs.FollowJointTrajectoryResult(error_code=int(ErrorCode.INVALID_GOAL),
                                                                 error_string=message), message)
            return
        with self._lock:
            self._handles[goal_id] = (handle, msgs)
            self._preparing.add(goal_id)
        if self.watchdog is not None and msgs is control_msgs:
            self.watchdog.track(goal_id, goal_owner(handle))
        self._goal_queue.put((handle, msgs))

    def _prepare_loop(self) -> None:
        """The action's goal thread: conversion, checks and interpolation of each goal in
        arrival order (`SimDriver.prepare_goal`), then the hand-over to the simulation loop,
        which only places the prepared trajectory in time."""
        while not rospy.is_shutdown():
            try:
                handle, msgs = self._goal_queue.get(timeout=0.5)
            except queue.Empty:
                continue
            try:
                self._prepare(handle, msgs)
            except Exception as exc:  # noqa: BLE001 - the goal is ended with the reason; the thread goes on
                goal_id = handle.get_goal_id().id
                with self._lock:
                    self._preparing.discard(goal_id)
                    self._cancelled.discard(goal_id)
                self._handle(goal_id, drop=True)
                fail_goal(handle, "sim_driver: trajectory", exc, _invalid_goal_result)

    def _prepare(self, handle: actionlib.ServerGoalHandle, msgs) -> None:
        goal_id = handle.get_goal_id().id
        try:
            prepared = self.driver.prepare_goal(convert.goal_from_msg(handle.get_goal(), self._stamp_to_sim))
        except TrajectoryRejected as exc:
            with self._lock:
                self._preparing.discard(goal_id)
                self._cancelled.discard(goal_id)
            self.on_goal_rejected(goal_id, exc.code, exc.message)
            return
        with self._lock:  # with the cancel callback's check: a cancel is never lost in between
            self._preparing.discard(goal_id)
            cancelled = goal_id in self._cancelled
            self._cancelled.discard(goal_id)
            if not cancelled:
                self.driver.submit_prepared(goal_id, prepared)
        if cancelled:
            self._handle(goal_id, drop=True)
            handle.set_canceled(msgs.FollowJointTrajectoryResult(error_code=0, error_string="cancelled before it "
                                                                 "started"), "cancelled before it started")

    @guarded_cancel("sim_driver: trajectory")
    def _on_cancel(self, handle: actionlib.ServerGoalHandle) -> None:
        goal_id = handle.get_goal_id().id
        with self._lock:
            if goal_id in self._preparing:  # still in the goal thread: it ends the goal cancelled
                self._cancelled.add(goal_id)
                return
        self.driver.cancel_goal(goal_id)

    def _on_command(self, msg: JointTrajectory) -> None:
        if len(msg.points) > MAX_TRAJECTORY_POINTS:  # before any conversion, as for goals
            self.on_command_status(self.driver.time, False, f"command rejected (INVALID_GOAL): {len(msg.points)} "
                                   f"points, more than the maximum of {MAX_TRAJECTORY_POINTS}")
            return
        self.driver.stream(convert.trajectory_from_msg(msg, self._stamp_to_sim))

    def _on_estop(self, msg: Bool) -> None:
        self.driver.set_estop(msg.data)

    @guarded_service(TriggerResponse, "sim_driver: trigger_protective_stop")
    def _on_protective_stop(self, _request) -> TriggerResponse:
        self.driver.trigger_protective_stop()
        return TriggerResponse(success=True, message="protective stop at the next step")

    @guarded_service(SetIOResponse, "sim_driver: set_digital_input")
    def _on_digital_input(self, request) -> SetIOResponse:
        if request.fun != 1:
            rospy.logerr(f"sim_driver: set_digital_input: fun must be 1 (FUN_SET_DIGITAL_OUT), got {request.fun}")
            return SetIOResponse(success=False)
        if request.state not in (0.0, 1.0):   # as set_io: a digital state is 0 or 1, not "anything >= 0.5"
            ok, message = False, f"digital input state must be 0 or 1, got {request.state!r}"
        else:
            ok, message = self.driver.set_digital_input(request.pin, request.state == 1.0)
        if not ok:
            rospy.logerr(f"sim_driver: set_digital_input: {message}")
        return SetIOResponse(success=ok)

    @guarded_service(TriggerResponse, "sim_driver: stop")
    def _on_stop(self, _request) -> TriggerResponse:
        self.driver.request_stop("stopped by the stop service")
        return TriggerResponse(success=True, message="stopping: motion halts and goals are refused until reset")

    @guarded_service(TriggerResponse, "sim_driver: reset")
    def _on_reset(self, _request) -> TriggerResponse:
        try:
            ok, message = self.driver.reset().result(timeout=SERVICE_TIMEOUT)
        except concurrent.futures.TimeoutError:
            return TriggerResponse(success=False, message=f"the simulation did not answer within {SERVICE_TIMEOUT} s")
        return TriggerResponse(success=ok, message=message)

    @guarded_service(CaptureImageResponse, "sim_driver: capture")
    def _on_capture(self, _request) -> CaptureImageResponse:
        try:
            image = self.driver.capture().result(timeout=SERVICE_TIMEOUT)
        except concurrent.futures.TimeoutError:
            return CaptureImageResponse(success=False,
                                        message=f"the simulation did not render within {SERVICE_TIMEOUT} s")
        except Exception as exc:  # a render failure is reported, not raised into rospy
            return CaptureImageResponse(success=False, message=f"render failed: {exc}")
        img, info = convert.image_msgs(self._stamp(image.time), image.frame, image)
        self.image_pub.publish(img)
        self.info_pub.publish(info)
        return CaptureImageResponse(success=True, message=f"{img.width}x{img.height} rgb8 at t = {image.time:.3f} s",
                                    image=img, camera_info=info)

    # ------------------------------------------------------------------ driver output (sim thread)

    def _handle(self, goal_id, drop: bool = False) -> Tuple[Optional[actionlib.ServerGoalHandle], Any]:
        with self._lock:
            entry = self._handles.pop(goal_id, None) if drop else self._handles.get(goal_id)
        if drop and self.watchdog is not None:
            self.watchdog.forget(goal_id)
        return entry if entry is not None else (None, None)

    def on_goal_accepted(self, goal_id) -> None:
        handle, _ = self._handle(goal_id)
        if handle is not None:
            handle.set_accepted("trajectory accepted")

    def on_goal_rejected(self, goal_id, code: ErrorCode, message: str) -> None:
        handle, msgs = self._handle(goal_id, drop=True)
        rospy.logwarn(f"trajectory goal {goal_id} rejected ({code.name}): {message}")
        if handle is not None:
            message = short_text(message)
            handle.set_rejected(msgs.FollowJointTrajectoryResult(error_code=int(code), error_string=message), message)

    def on_goal_finished(self, outcome: Outcome) -> None:
        handle, msgs = self._handle(outcome.goal_id, drop=True)
        if handle is None:
            return
        if msgs is control_msgs and outcome.controller_stopped:
            # A real trajectory controller that is stopped (program stop, protective stop,
            # e-stop, switch_controller) cancels its goal: PREEMPTED, error_code 0.
            rospy.logwarn(f"trajectory goal {outcome.goal_id} preempted: {outcome.message}")
            handle.set_canceled(msgs.FollowJointTrajectoryResult(error_code=0, error_string=outcome.message),
                                outcome.message)
            return
        result = msgs.FollowJointTrajectoryResult(error_code=int(outcome.error_code), error_string=outcome.message)
        if outcome.status is GoalStatus.SUCCEEDED:
            handle.set_succeeded(result, outcome.message)
        elif outcome.status is GoalStatus.PREEMPTED:
            handle.set_canceled(result, outcome.message)
        else:
            rospy.logwarn(f"trajectory goal {outcome.goal_id} aborted ({outcome.error_code.name}): {outcome.message}")
            handle.set_aborted(result, outcome.message)

    def on_goal_feedback(self, goal_id, feedback: Feedback) -> None:
        handle, msgs = self._handle(goal_id)
        if handle is not None:
            handle.publish_feedback(convert.feedback_msg(self._stamp(feedback.time), feedback,
                                                         msgs.FollowJointTrajectoryFeedback))

    def on_joint_state(self, time, names, measurement) -> None:
        if self.joint_pub.get_num_connections():   # rospy serialises at publish: the message is reused
            msg = convert.fill_joint_state(self._joint_msg, self._stamp(time), names, measurement)
            self.joint_pub.publish(msg)

    def on_clock(self, time: float) -> None:
        if self.clock_pub is not None and self.clock_pub.get_num_connections():
            self._clock_msg.clock = rospy.Time.from_sec(time)
            self.clock_pub.publish(self._clock_msg)

    def on_range(self, time: float, distance: float) -> None:
        rf = self.config.range_finder
        self.range_pub.publish(convert.range_msg(self._stamp(time), rf.frame, distance, rf.min_range,
                                                 rf.max_range, rf.field_of_view))

    def on_status(self, time: float, status: DriverStatus) -> None:
        if self.status_pub is not None:
            self.status_pub.publish(convert.status_msg(self._stamp(time), status))

    def on_command_status(self, time: float, accepted: bool, message: str) -> None:
        if self.command_status_pub is not None:
            self.command_status_pub.publish(String(data=message))

    def on_robot_state(self, time: float, state) -> None:
        self.hardware.publish_state(state)

    def on_speed_scaling(self, time: float, factor: float) -> None:
        self.hardware.publish_speed_scaling(factor)

    def on_io_states(self, time: float, io) -> None:
        self.hardware.publish_io(io)

    def on_log(self, level: str, message: str) -> None:
        {"error": rospy.logerr, "warn": rospy.logwarn}.get(level, rospy.loginfo)(f"sim_driver: {message}")


def main() -> int:
    """Entry point of nodes/sim_driver (remapping arguments are read from sys.argv)."""
    rospy.init_node("sim_driver")
    try:
        if rospy.has_param("~robots"):   # several robots in one world: multi_driver_node.py
            from arm_commander.sim.ros.multi_driver_node import MultiSimDriverNode
            node: Any = MultiSimDriverNode()
        else:
            node = SimDriverNode()
    except (ConfigError, RobotDescriptionError, CellDescriptionError, PluginError, KeyError, OSError) as exc:
        rospy.logfatal(f"sim_driver cannot start: {exc}")
        return 1
    except Exception as exc:  # e.g. pybullet.error: no display for gui:=true
        rospy.logfatal(f"sim_driver cannot start: {type(exc).__name__}: {exc}")
        return 1
    node.spin()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
