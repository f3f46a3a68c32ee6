"""Benchmark of the PyBullet UR10 driver, measured through ROS against the bare loop.

Starts its own roscore on a free port and runs launch/sim.launch (driver + robot_state_publisher,
use_sim_time) twice:

1. real_time_factor 1: the /joint_states rate in sim time (target 125 Hz within 1 %), the rate
   in wall time, messages lost (gaps longer than one period), and the real-time factor reached.
   Lost: a joint state the driver's loop made and this subscriber never got (a gap in the
   stamps); the driver never drops one (its output thread makes the loop wait instead), it only
   coalesces a queued /clock, which is no loss (sim/ros/output_thread.py).
2. real_time_factor 0 (as fast as possible, headless): the real-time factor reached (/clock
   against the wall clock) and the /joint_states rate in sim time; then the latency of the
   CaptureImage service (640x480 rgb8 round trip).

Baselines measured in the same run, in this process, without ROS: the bare loop (the same
SimDriver with the same config file, cell and physics step, `SimDriver.run` unpaced with no
listener) for the same wall time, half before and half after the unlimited run (the load
changes), and the render alone of the same camera in the same cell. The table leads with the
ratios: real-time factor through ROS / bare loop, capture service / render alone.

Usage: scripts/with-env.sh python bench/sim_driver.py [--seconds S] [--cell SPEC --cell-arg ARG]
"""
from __future__ import annotations

import argparse
import os
import pathlib
import signal
import socket
import subprocess
import sys
import threading
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from arm_commander.ros.session import loopback_env  # noqa: E402
from benchlib import percentile, print_table, write_result  # noqa: E402

JOINT_STATE_RATE = 125.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    raise RuntimeError(f"timed out after {timeout} s waiting for {what}")


class Recorder:
    """Joint-state stamps and /clock samples with their wall arrival times."""

    def __init__(self):
        self.lock = threading.Lock()
        self.joint_stamps = []
        self.clock = []   # (wall, sim)
        self.recording = False

    def on_joint_state(self, msg):
        if self.recording:
            with self.lock:
                self.joint_stamps.append(msg.header.stamp.to_sec())

    def on_clock(self, msg):
        if self.recording:
            with self.lock:
                self.clock.append((time.monotonic(), msg.clock.to_sec()))

    def take(self, seconds: float):
        with self.lock:
            self.joint_stamps, self.clock = [], []
        self.recording = True
        time.sleep(seconds)
        self.recording = False
        with self.lock:
            return list(self.joint_stamps), list(self.clock)


def rates(stamps, clock):
    """(sim-time rate, wall rate, lost messages, real-time factor) of one recording."""
    if len(stamps) < 3 or len(clock) < 3:
        raise RuntimeError(f"too few messages recorded ({len(stamps)} joint states, {len(clock)} clocks)")
    sim_span = stamps[-1] - stamps[0]
    sim_rate = (len(stamps) - 1) / sim_span
    period = 1.0 / JOINT_STATE_RATE
    gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
    lost = sum(max(0, round(g / period) - 1) for g in gaps)
    (w0, s0), (w1, s1) = clock[0], clock[-1]
    rtf = (s1 - s0) / (w1 - w0)
    wall_rate = sim_rate * rtf
    return sim_rate, wall_rate, lost, rtf


def launch(env, real_time_factor: float, log_path: pathlib.Path, cell_spec: str = "",
           cell_arg: str = "") -> subprocess.Popen:
    log = open(log_path, "w")
    return subprocess.Popen(
        ["roslaunch", str(ROOT / "launch" / "sim.launch"), "use_sim_time:=true",
         f"real_time_factor:={real_time_factor}", f"cell_config:={cell_spec}", f"cell_arg:={cell_arg}"],
        cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


def _bare_driver(cell_spec: str, cell_arg: str):
    """The driver the launch starts (config/sim_driver.yaml, the launch's URDF, the same cell),
    in this process, unpaced and without a listener: the baseline without ROS."""
    import yaml

    from arm_commander.cell import resolve_cell
    from arm_commander.sim.config import SimDriverConfig
    from arm_commander.sim.driver import SimDriver

    params = yaml.safe_load((ROOT / "config" / "sim_driver.yaml").read_text())
    config = SimDriverConfig.from_mapping(params, "config/sim_driver.yaml").replace(real_time_factor=0.0)
    return SimDriver(config, (ROOT / "urdf" / "ur10_camera.urdf").read_text(),
                     cell=resolve_cell(cell_spec, cell_arg))


def bare_loop_rtf(seconds: float, cell_spec: str = "", cell_arg: str = "") -> float:
    """Real-time factor of the bare loop: `SimDriver.run` (the loop the node runs) for `seconds`
    wall seconds after 0.5 s of warm-up; sim seconds over wall seconds."""
    driver = _bare_driver(cell_spec, cell_arg)
    try:
        for duration in (0.5, seconds):
            t0, s0 = time.monotonic(), driver.time
            driver.run(lambda end=t0 + duration: time.monotonic() >= end)
        return (driver.time - s0) / (time.monotonic() - t0)
    finally:
        driver.close()


def render_only_ms(samples: int = 10, cell_spec: str = "", cell_arg: str = ""):
    """Camera render time in-process, without ROS, in the cell the launch has (median, ms)."""
    driver = _bare_driver(cell_spec, cell_arg)
    try:
        driver.run_for(0.05)
        times = []
        for _ in range(samples):
            t0 = time.perf_counter()
            driver.camera.render()
            times.append((time.perf_counter() - t0) * 1000.0)
        return percentile(times, 50)
    finally:
        driver.close()


def _pan_goal(driver, delta: float, duration: float):
    from arm_commander.sim.trajectory import TrajectoryCommand, TrajectoryGoal, TrajectoryPoint

    target = driver.measurement.position.copy()
    target[0] += delta
    return TrajectoryGoal(TrajectoryCommand(tuple(driver.limits.names),
                                            (TrajectoryPoint(duration, tuple(target), (0.0,) * len(target)),)))


def _timed_goal(driver, events, delta: float, duration: float):
    """(accepted-to-first-motion sim s, wall s; executed sim duration) of one pan move: the
    executed duration is twice the time to half way (a rest-to-rest cubic is symmetric)."""
    q0 = driver.measurement.position.copy()
    events.clear()
    driver.submit_goal(len(events), _pan_goal(driver, delta, duration))
    driver.step()
    t_acc, w_acc = driver.time, time.perf_counter()
    while abs(driver.measurement.position[0] - q0[0]) < 1e-4:
        driver.step()
    latency_sim, latency_wall = driver.time - t_acc, time.perf_counter() - w_acc
    while (driver.measurement.position[0] - (q0[0] + delta / 2)) * delta < 0:
        driver.step()
    executed = 2 * (driver.time - t_acc)
    end = driver.time + 4 * duration
    while not events and driver.time < end:
        driver.step()
    return latency_sim, latency_wall, executed


def slider_figures(duration: float = 2.0) -> dict:
    """In-process (no ROS) trajectory figures: accepted-to-first-motion latency with its baseline
    (one physics step) and the speed-slider tracking (executed duration at slider s over the
    nominal one measured in the same run at s = 1; want 1/s)."""
    from arm_commander.sim.config import SimDriverConfig
    from arm_commander.sim.driver import DriverListener, SimDriver

    events: list = []

    class Finished(DriverListener):
        def on_goal_finished(self, outcome):
            events.append(outcome)

    driver = SimDriver(SimDriverConfig(), (ROOT / "urdf" / "ur10_camera.urdf").read_text(), Finished())
    figures = {}
    try:
        driver.run_for(0.05)
        latency_sim, latency_wall, nominal = _timed_goal(driver, events, 0.3, duration)
        step = driver.config.physics_dt
        figures["trajectory_first_motion_latency_sim_ms"] = latency_sim * 1000.0
        figures["trajectory_first_motion_latency_wall_ms"] = latency_wall * 1000.0
        figures["trajectory_first_motion_latency.baseline_physics_step_ms"] = step * 1000.0
        figures["trajectory_first_motion_latency.ratio_to_step"] = latency_sim / step
        figures["slider.nominal_duration_s"] = nominal
        sign = -1.0
        for s in (0.25, 0.5, 1.0):
            ok, message = driver.set_speed_slider(s)
            if not ok:
                raise RuntimeError(message)
            _, _, executed = _timed_goal(driver, events, sign * 0.3, duration)
            sign = -sign
            figures[f"slider_{s:g}.duration_s"] = executed
            figures[f"slider_{s:g}.ratio_to_nominal"] = executed / nominal
            figures[f"slider_{s:g}.ratio_times_slider"] = executed / nominal * s  # want 1 +- 2 %
    finally:
        driver.close()
    return figures


def main(argv=None) -> dict:
    # long: the benchmark script: arguments, the measurements in order, and the report table.
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=6.0, help="wall seconds recorded per run")
    parser.add_argument("--captures", type=int, default=10)
    parser.add_argument("--cell", default="", help="cell_config of the launch and the baselines (default: robot alone)")
    parser.add_argument("--cell-arg", default="", help="cell_arg of the launch and the baselines")
    args = parser.parse_args(argv if argv is not None else [])

    port = free_port()
    loopback_env(os.environ)    # this process's node and the roscore: 127.0.0.1 unless ROS_IP says
    env = dict(os.environ)
    env["ROS_MASTER_URI"] = f"http://127.0.0.1:{port}"
    env.setdefault("ROS_HOME", str(ROOT / "build" / "ros_home"))
    log_dir = ROOT / "build" / "bench_logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"]
    master = subprocess.Popen(["roscore", "-p", str(port)], env=env, stdout=open(log_dir / "roscore.log", "w"),
                              stderr=subprocess.STDOUT, start_new_session=True)
    driver = None
    try:
        import rosgraph
        wait(lambda: rosgraph.is_master_online(env["ROS_MASTER_URI"]), 30, "roscore")
        import rospy
        from arm_commander_pkg.srv import CaptureImage
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        from arm_commander.sim.config import SimDriverConfig

        topics = SimDriverConfig().topics  # the names config/sim_driver.yaml gives, in the root ns
        joint_states, capture_service = "/" + topics.joint_states, "/" + topics.capture_service

        # This node keeps wall time (it needs it to measure); the driver follows /use_sim_time.
        rospy.init_node("bench_sim_driver", anonymous=True, disable_signals=True)
        rec = Recorder()
        rospy.Subscriber(joint_states, JointState, rec.on_joint_state, queue_size=1000)
        rospy.Subscriber("/clock", Clock, rec.on_clock, queue_size=1000)

        figures = {}
        cell = (args.cell, args.cell_arg)
        bare = []
        for label, factor in (("rtf_1", 1.0), ("unlimited", 0.0)):
            if label == "unlimited":   # half of the baseline before the run, half after
                bare.append(bare_loop_rtf(args.seconds / 2, *cell))
            driver = launch(env, factor, log_dir / f"sim_{label}.log", *cell)
            rospy.wait_for_service(capture_service, timeout=60.0)
            time.sleep(1.0)  # past start-up
            stamps, clock = rec.take(args.seconds)
            sim_rate, wall_rate, lost, rtf = rates(stamps, clock)
            figures[f"{label}.joint_states_rate_sim_hz"] = sim_rate
            figures[f"{label}.joint_states_rate_wall_hz"] = wall_rate
            figures[f"{label}.joint_states_lost"] = lost
            figures[f"{label}.real_time_factor"] = rtf
            if label == "unlimited":
                capture = rospy.ServiceProxy(capture_service, CaptureImage)
                latencies = []
                for _ in range(args.captures):
                    t0 = time.perf_counter()
                    response = capture()
                    latencies.append((time.perf_counter() - t0) * 1000.0)
                    if not response.success or (response.image.width, response.image.height) != (640, 480):
                        raise RuntimeError(f"capture failed: {response.message}")
                figures["capture_service_ms_p50"] = percentile(latencies, 50)
                figures["capture_service_ms_p95"] = percentile(latencies, 95)
            stop(driver)
            driver = None
            if label == "unlimited":
                bare.append(bare_loop_rtf(args.seconds / 2, *cell))
        figures["unlimited.bare_loop_real_time_factor"] = sum(bare) / len(bare)
        figures["unlimited.bare_loop_real_time_factor_before_after"] = bare
        figures["unlimited.ratio_ros_to_bare"] = figures["unlimited.real_time_factor"] / (sum(bare) / len(bare))
        figures["render_only_ms_p50"] = render_only_ms(cell_spec=args.cell, cell_arg=args.cell_arg)
        figures["capture_service.ratio_to_render_only"] = (figures["capture_service_ms_p50"]
                                                           / figures["render_only_ms_p50"])
        figures["load_average_1min"] = os.getloadavg()[0]
        figures.update(slider_figures())
        rospy.signal_shutdown("benchmark done")
    finally:
        if driver is not None:
            stop(driver)
        stop(master)

    rows = [
        ("real-time factor unlimited: through ROS / bare loop", figures["unlimited.ratio_ros_to_bare"],
         ">= 0.6 (15 of 25)"),
        ("  real-time factor reached, unlimited, through ROS", figures["unlimited.real_time_factor"], ">= 15 quiet"),
        ("  real-time factor of the bare loop (no ROS, same run)",
         figures["unlimited.bare_loop_real_time_factor"], "about 25 quiet"),
        ("capture service / render alone, p50", figures["capture_service.ratio_to_render_only"], None),
        ("/joint_states rate, sim time, rtf 1 (Hz)", figures["rtf_1.joint_states_rate_sim_hz"], "125 +- 1 %"),
        ("/joint_states rate, wall time, rtf 1 (Hz)", figures["rtf_1.joint_states_rate_wall_hz"], "125"),
        ("/joint_states lost, rtf 1", figures["rtf_1.joint_states_lost"], "0"),
        ("real-time factor reached, rtf 1", figures["rtf_1.real_time_factor"], "1.0"),
        ("/joint_states rate, sim time, unlimited (Hz)", figures["unlimited.joint_states_rate_sim_hz"], "125 +- 1 %"),
        ("/joint_states lost, unlimited", figures["unlimited.joint_states_lost"], "0"),
        ("capture service 640x480, p50 (ms)", figures["capture_service_ms_p50"], None),
        ("capture service 640x480, p95 (ms)", figures["capture_service_ms_p95"], None),
        ("render only 640x480, p50 (ms)", figures["render_only_ms_p50"], None),
        ("trajectory accepted -> first motion, sim (ms)", figures["trajectory_first_motion_latency_sim_ms"],
         f"vs 1 physics step {figures['trajectory_first_motion_latency.baseline_physics_step_ms']:g} ms"),
        ("trajectory accepted -> first motion / physics step",
         figures["trajectory_first_motion_latency.ratio_to_step"], None),
        ("trajectory accepted -> first motion, wall (ms)", figures["trajectory_first_motion_latency_wall_ms"], None),
    ] + [(f"slider {s:g}: duration / nominal x s", figures[f"slider_{s:g}.ratio_times_slider"], "1 +- 2 %")
         for s in (0.25, 0.5, 1.0)] + [("load average (1 min) at the end", figures["load_average_1min"], None)]
    write_result("sim_driver", figures)
    print_table("sim_driver", rows)
    return figures


if __name__ == "__main__":
    main(sys.argv[1:])
