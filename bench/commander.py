"""Benchmark of the commander node through the ROS core (GeneralCommander(RosCore)).

Starts its own ROS master and launch/arm.launch (sim driver, robot_state_publisher, commander
node) on a free port, with sim time at ``--rtf`` times real time (default 1: the figures in
wall time are then what a real cell sees), and measures:

* abort latency: from the abort_move() call during a joint move (arm at speed) to the first
  joint state with every joint velocity below 1e-3 rad/s, in sim time (stamp of that state minus
  the sim time of the call) and wall time (arrival of that state);
* command overhead: from the move call to the first joint state showing motion (any velocity
  above 1e-3 rad/s), minus the planning time the result reports: what the node, the actions and
  the driver add to a move (wall and sim time);
* callback latency: round trip of a node service (kinematics/check_state_validity) while the
  node is idle and while it plans a long RRTstar plan (the plan runs in the worker process, so
  the node's callbacks are served meanwhile).

Each figure has its baseline measured in the same run, and the table leads with the ratios:

* abort latency against the braking time the driver's cancel ramp needs from the speed the arm
  had at the call (max over the joints of |v| / (cancel_deceleration_scale x acceleration limit),
  config/sim_driver.yaml): what the commander, the actions and the settling add to physics;
* a move, call to result, against its execution time (the result's robot time): the per-move
  form of the missions' overhead ratio (mission time / sum of trajectory durations);
* the node's service round trip idle against a service that does no work over the same rospy
  transport (the driver's dashboard/get_robot_mode), and while planning against idle.

Run: scripts/with-env.sh python bench/commander.py [--rtf 1.0] [--repeats 5]
"""
from __future__ import annotations

import argparse
import math
import os
import pathlib
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from arm_commander.ros.session import loopback_env  # noqa: E402
from benchlib import percentile, print_table, write_result  # noqa: E402

START = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
FAR = [-1.0, -1.3, 1.3, -1.5708, -1.5708, 0.0]
REST = 1e-3
WALL_TIMEOUT = 120.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


class Launch:
    """roslaunch launch/arm.launch on its own master (a process group this benchmark owns)."""

    def __init__(self, rtf: float):
        self.port = free_port()
        self.uri = f"http://localhost:{self.port}"
        self.home = tempfile.mkdtemp(prefix="bench_commander_")
        loopback_env(os.environ)    # the launch and this process's node: 127.0.0.1 unless ROS_IP says
        env = dict(os.environ, ROS_MASTER_URI=self.uri, ROS_HOME=self.home, ROS_LOG_DIR=f"{self.home}/log")
        self.log = open(f"{self.home}/launch.log", "w")
        self.proc = subprocess.Popen(["roslaunch", "-p", str(self.port), str(ROOT / "launch/arm.launch"),
                                      f"real_time_factor:={rtf}", "use_sim_time:=true"],
                                     cwd=ROOT, env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                     start_new_session=True)

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(10)
        self.log.close()


def wait_until(predicate, timeout=WALL_TIMEOUT, what="condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.002)
    raise RuntimeError(f"timed out waiting for {what}")


class Watch:
    """Arrival (wall) of the core's joint states, to time events."""

    def __init__(self, core):
        self.samples = []
        self.lock = threading.Lock()
        self.remove = core.joint_states.add_listener(self._on)

    def _on(self, sample):
        with self.lock:
            self.samples.append((time.monotonic(), sample))

    def first_after(self, wall: float, predicate):
        with self.lock:
            for arrived, s in self.samples:
                if arrived >= wall and predicate(s):
                    return arrived, s
        return None

    def clear(self):
        with self.lock:
            self.samples.clear()


def _param(master, name):
    try:
        return master.getParam(name)
    except Exception:  # master not up yet, or the parameter not set yet
        return None


def moving(s) -> bool:
    return max(abs(v) for v in s.velocity) > REST


def at_rest(s) -> bool:
    return max(abs(v) for v in s.velocity) < REST


def ok(outcome, what):
    from arm_commander.api.states import GeneralCommanderStates as S

    if outcome.state is not S.SUCCEEDED:
        raise RuntimeError(f"{what}: {outcome}")


def braking_time(velocity, config) -> float:
    """Sim s the driver's cancel ramp needs to stop joints moving at `velocity` (the baseline of
    the abort latency)."""
    limits = config.joints.acceleration_limits
    scale = config.stop.cancel_deceleration_scale
    return max(abs(v) / (scale * limits[n]) for n, v in zip(config.joints.names, velocity, strict=True))


def driver_config():
    """The sim driver's parameters arm.launch loads (config/sim_driver.yaml)."""
    import yaml

    from arm_commander.sim.config import SimDriverConfig

    return SimDriverConfig.from_mapping(yaml.safe_load((ROOT / "config" / "sim_driver.yaml").read_text()),
                                        "config/sim_driver.yaml")


def measure_abort(gc, core, watch, repeats):
    import rospy

    sim, wall, braking = [], [], []
    config = driver_config()
    for i in range(repeats):
        target = FAR if i % 2 == 0 else START
        gc.reset_state()
        gc.move_to_joint_pose(target, wait=False)
        wait_until(lambda: (core.joint_states.latest() is not None and
                            max(abs(v) for v in core.joint_states.latest().velocity) > 0.3), what="the arm at speed")
        watch.clear()
        t_wall, t_sim = time.monotonic(), rospy.get_time()
        speed = core.joint_states.latest().velocity
        gc.abort_move(wait=False)
        arrived, s = wait_until(lambda t_wall=t_wall: watch.first_after(t_wall, at_rest), what="the arm at rest")
        sim.append(s.time - t_sim)
        wall.append(arrived - t_wall)
        braking.append(braking_time(speed, config))
        gc.wait_for_busy_end(60.0)
        core.wait_until_at_rest(20.0)
    gc.reset_state()
    return sim, wall, braking


def measure_overhead(gc, core, watch, repeats):
    import rospy

    sim, wall, planning, whole, execution = [], [], [], [], []
    for i in range(repeats):
        target = FAR if i % 2 == 0 else START
        gc.reset_state()
        core.wait_until_at_rest(20.0)
        watch.clear()
        t_wall, t_sim = time.monotonic(), rospy.get_time()
        outcome = gc.move_to_joint_pose(target, wait=True)
        t_end = rospy.get_time()
        ok(outcome, "overhead move")
        found = watch.first_after(t_wall, moving)
        if found is None:
            continue
        arrived, s = found
        planning.append(outcome.planning_time)
        wall.append(arrived - t_wall - outcome.planning_time)
        sim.append(s.time - t_sim - outcome.planning_time)
        whole.append(t_end - t_sim)
        execution.append(outcome.execution_time)
    gc.reset_state()
    return sim, wall, planning, whole, execution


def round_trips(call, n):
    out = []
    for _ in range(n):
        t = time.perf_counter()
        call()
        out.append(time.perf_counter() - t)
    return out


def measure_callbacks(gc, core, n):
    import rospy
    from arm_commander_pkg.srv import CheckStateValidity

    name = core.names["check_state_validity"]
    rospy.wait_for_service(name, 30.0)
    proxy = rospy.ServiceProxy(name, CheckStateValidity, persistent=True)

    def call():
        r = proxy(joint_names=[], positions=[])
        if not r.success:
            raise RuntimeError(r.message)

    trivial = trivial_service()

    gc.reset_state()
    ok(gc.move_to_joint_pose(START), "back to START")
    core.wait_until_at_rest(20.0)
    round_trips(call, 5)
    round_trips(trivial, 5)
    idle, baseline = [], []
    for _ in range(n):    # interleaved: the same load for both
        idle.extend(round_trips(call, 1))
        baseline.extend(round_trips(trivial, 1))
    # A long plan: the straight path to FAR blocked by a box, RRTstar optimising for 30 s.
    mid = [(a + b) / 2 for a, b in zip(START, FAR, strict=False)]
    centre = core.forward_kinematics(mid)[:3, 3]
    gc.add_box_to_scene("bench_wall", [0.14, 0.14, 0.14], list(centre))
    gc.set_planner("RRTstar")
    gc.set_planning_time(30.0)
    gc.reset_state()
    gc.move_to_joint_pose(FAR, wait=False)
    from arm_commander.api.states import GeneralCommanderStates as S

    # BUSY with the arm at rest = still planning (the trajectory has not started).
    def planning_now() -> bool:
        s = core.joint_states.latest()
        return gc.get_commander_state() is S.BUSY and s is not None and at_rest(s)

    time.sleep(0.5)
    planning = []
    for _ in range(n):
        if not planning_now():
            break
        planning.extend(round_trips(call, 1))
    still_planning = planning_now()
    if not planning:
        print(f"bench commander: no round trip during planning: state {gc.get_commander_state()}, "
              f"{gc.get_latest_outcome()}, speed {max(abs(v) for v in core.joint_states.latest().velocity):.2e}")
    gc.abort_move(wait=True, timeout=30.0)
    gc.reset_state()
    gc.set_planner(None)
    gc.set_planning_time(5.0)
    gc.reset_world()
    proxy.close()
    return idle, planning, still_planning, baseline


def trivial_service():
    """A round trip of a service that does no work (the sim driver's dashboard/get_robot_mode,
    answered from a lock): the rospy transport alone, the baseline of the node's service."""
    import rosgraph
    import rospy
    from ur_dashboard_msgs.srv import GetRobotMode

    _, _, services = rosgraph.Master("/bench_commander").getSystemState()
    names = [name for name, _ in services if name.endswith("dashboard/get_robot_mode")]
    if not names:
        raise RuntimeError("no dashboard/get_robot_mode service (the sim driver's) to take as the baseline")
    proxy = rospy.ServiceProxy(names[0], GetRobotMode, persistent=True)

    def call():
        if not proxy().success:
            raise RuntimeError(f"{names[0]} failed")
    return call


def main(argv=None) -> int:
    # long: the benchmark script: arguments, the measurements in order, and the report table.
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rtf", type=float, default=1.0, help="real_time_factor of the simulation")
    parser.add_argument("--repeats", type=int, default=5, help="moves per latency figure")
    parser.add_argument("--calls", type=int, default=50, help="service round trips per callback figure")
    args = parser.parse_args(argv or [])

    launch = Launch(args.rtf)
    os.environ["ROS_MASTER_URI"] = launch.uri
    try:
        # rospy follows /clock only if /use_sim_time is set when the node starts.
        import rosgraph
        import rospy

        from arm_commander.api.general_commander import GeneralCommander
        from arm_commander.ros.client_core import RosCore

        master = rosgraph.Master("/bench_commander")
        wait_until(lambda: _param(master, "/use_sim_time"), what="roslaunch to set /use_sim_time")
        rospy.init_node("bench_commander", anonymous=True, disable_signals=True)
        core = RosCore("commander", connect_timeout=WALL_TIMEOUT)
        gc = GeneralCommander(core, name="bench")
        gc.set_scaling(1.0, 1.0)   # the figures are at full speed (commanders start at the config's 0.1)
        if not gc.wait_for_ready_to_move(WALL_TIMEOUT):
            raise RuntimeError("the commander did not become ready")
        ok(gc.move_to_joint_pose(START), "start")
        watch = Watch(core)
        abort_sim, abort_wall, abort_braking = measure_abort(gc, core, watch, args.repeats)
        over_sim, over_wall, plan_times, move_sim, move_exec = measure_overhead(gc, core, watch, args.repeats)
        idle, planning, still, trivial = measure_callbacks(gc, core, args.calls)
        core.shutdown()
    finally:
        launch.stop()

    def stats(values):
        return {"median": percentile(values, 50), "p95": percentile(values, 95),
                "max": max(values) if values else math.nan, "n": len(values)}

    abort_ratio = [a / b for a, b in zip(abort_sim, abort_braking, strict=True) if b > 0]
    move_ratio = [a / b for a, b in zip(move_sim, move_exec, strict=True) if b > 0]
    idle_ratio = percentile(idle, 50) / percentile(trivial, 50)
    planning_ratio = percentile(planning, 50) / percentile(idle, 50)
    figures = {
        "real_time_factor": args.rtf,
        "abort_latency.ratio_to_braking_time": stats(abort_ratio),
        "abort_latency.baseline_braking_time_sim_s": stats(abort_braking),
        "move.ratio_call_to_result_over_execution_time": stats(move_ratio),
        "move.call_to_result_sim_s": stats(move_sim),
        "move.baseline_execution_time_s": stats(move_exec),
        "service_round_trip_idle.ratio_to_trivial_service": idle_ratio,
        "service_round_trip_idle.baseline_trivial_service_s": stats(trivial),
        "service_round_trip_while_planning.ratio_to_idle": planning_ratio,
        "load_average_1min": os.getloadavg()[0],
        "abort_latency_sim_s": stats(abort_sim),
        "abort_latency_wall_s": stats(abort_wall),
        "command_overhead_wall_s": stats(over_wall),
        "command_overhead_sim_s": stats(over_sim),
        "planning_time_of_those_moves_s": stats(plan_times),
        "service_round_trip_idle_s": stats(idle),
        "service_round_trip_while_planning_s": stats(planning),
        "plan_still_running_after_the_calls": bool(still),
    }
    write_result("commander", figures)
    rows = [
        ("abort latency / braking time from its speed, sim (median / max)",
         f"{percentile(abort_ratio, 50):.2f} / {max(abort_ratio):.2f}", "near 1"),
        ("move call -> result / its execution time, sim (median / max)",
         f"{percentile(move_ratio, 50):.3f} / {max(move_ratio):.3f}", "near 1 (missions: 1.05)"),
        ("service round trip idle / a trivial service's (median)", idle_ratio, "near 1"),
        ("service round trip planning / idle (median)", planning_ratio, "near 1"),
        ("real_time_factor", args.rtf, ""),
        ("abort latency, sim s (median / max)", f"{percentile(abort_sim, 50):.3f} / {max(abort_sim):.3f}", "< 0.5"),
        ("abort latency, wall s (median / max)", f"{percentile(abort_wall, 50):.3f} / {max(abort_wall):.3f}",
         "< 0.5 x 1/rtf"),
        ("  baseline: braking time, sim s (median)", f"{percentile(abort_braking, 50):.3f}", ""),
        ("command overhead, wall s (median / max)", f"{percentile(over_wall, 50):.3f} / {max(over_wall):.3f}", "< 0.1"),
        ("command overhead, sim s (median)", f"{percentile(over_sim, 50):.3f}", ""),
        ("move call -> result, sim s (median)", f"{percentile(move_sim, 50):.3f}", ""),
        ("  baseline: execution time, s (median)", f"{percentile(move_exec, 50):.3f}", ""),
        ("service round trip idle, ms (median / p95)",
         f"{1e3 * percentile(idle, 50):.2f} / {1e3 * percentile(idle, 95):.2f}", ""),
        ("  baseline: trivial service round trip, ms (median)", f"{1e3 * percentile(trivial, 50):.2f}", ""),
        ("service round trip planning, ms (median / p95)",
         f"{1e3 * percentile(planning, 50):.2f} / {1e3 * percentile(planning, 95):.2f} (n={len(planning)})",
         "same order as idle"),
        ("load average (1 min) at the end", figures["load_average_1min"], ""),
    ]
    print_table("commander", rows)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
