"""Bad inputs to the driver (trajectory actions and topic, its services, its command topics), the
task server (Task action, services) and the state topics our nodes subscribe to, for the fuzz
rostest; plus the protocol-level inputs every interface gets (wrong type, garbage bytes).
"""
from __future__ import annotations

import copy
import json
import struct
from typing import Any, Dict, List, Tuple

import rospy
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from fuzz_cases_move import Ctx
from fuzz_values import BAD_NUMBERS, BAD_PARAMETERS, HUGE_STRING, bad_json_texts, unknown_names

Request = Tuple[str, Dict[str, Any], Tuple[str, ...]]


def bad_trajectory(ctx: Ctx, i: int) -> Tuple[JointTrajectory, Tuple[str, ...]]:
    """A trajectory to the current joint positions (a no-op if accepted) made invalid one way."""
    p = ctx.picker
    names = list(ctx.joint_names)
    t = JointTrajectory(joint_names=names,
                        points=[JointTrajectoryPoint(positions=list(ctx.q), time_from_start=rospy.Duration(1.0))])
    pt = t.points[0]
    kind = i % 11
    if kind == 0:
        names[p.rng.randrange(1, len(names))] = names[0]
        pt.positions[1] += 0.5
        return t, ("duplicate", names[0])
    if kind == 1:
        names[p.rng.randrange(len(names))] = p.one(unknown_names("joint"))
        return t, ("unknown", "joint")
    if kind == 2:
        t.joint_names = names[:-1]
        return t, ("missing", names[-1])
    if kind == 3:
        pt.positions = p.bad_vector(len(names))
        return t, ("position", "point 0", "joints", "finite", "limit", "nan", "inf")
    if kind == 4:
        t.points = []
        return t, ("no points", "points")
    if kind == 5:
        t.points = [copy.deepcopy(pt), copy.deepcopy(pt)]
        t.points[1].time_from_start = rospy.Duration(p.one((0.5, 1.0)))
        return t, ("increase", "time_from_start")
    if kind == 6:
        pt.time_from_start = rospy.Duration(-p.one((1.0, 1e6)))
        return t, ("negative", "time_from_start")
    if kind == 7:
        pt.velocities = p.one(([1e6] * len(names), [float("nan")] * len(names), [0.0] * 2))
        return t, ("velocit",)
    if kind == 8:
        pt.accelerations = [0.0] * len(names)
        return t, ("acceleration",)
    if kind == 9:
        t.header.stamp = rospy.Time(1)   # long past: the whole trajectory ends before now
        return t, ("old", "before the current time", "stamp")
    count = p.one((60_000, 100_000))
    t.points = _HugePoints(count, len(names))   # built when sent
    return t, ("point", "nan", "finite", "many", str(count))


class _HugePoints(list):
    """A marker for a huge point list, expanded by :func:`expand` right before sending (the plan
    stays small and quick to build)."""

    def __init__(self, count: int, joints: int) -> None:
        super().__init__()
        self.count, self.joints = count, joints


def bound_of(traj: JointTrajectory) -> float:
    """The answer bound (wall s) for ``traj``: 10 s, 30 s for a huge one (rospy alone takes
    seconds to deserialize it on a loaded machine, before any check can run)."""
    return 30.0 if isinstance(traj.points, _HugePoints) else 10.0


def expand(traj: JointTrajectory) -> JointTrajectory:
    """``traj`` with a huge point list built (NaN points, one per second)."""
    if isinstance(traj.points, _HugePoints):
        n, j = traj.points.count, traj.points.joints
        traj = copy.copy(traj)
        traj.points = [JointTrajectoryPoint(positions=[float("nan")] * j, time_from_start=rospy.Duration(k + 1))
                       for k in range(n)]
    return traj


def trajectory_cases(ctx: Ctx, n: int) -> List[Tuple[str, Any, Tuple[str, ...]]]:
    """``n`` bad trajectories (label, trajectory, hints); the huge ones only twice."""
    out, huge = [], 0
    for i in range(n):
        if i % 11 == 10:
            huge += 1
            if huge > 2:
                continue
        traj, hints = bad_trajectory(ctx, i)
        out.append((f"trajectory {i} kind {i % 11}", traj, hints))
    return out


def tolerance_cases(ctx: Ctx) -> List[Tuple[str, Dict[str, Any], Tuple[str, ...]]]:
    """FollowJointTrajectory goals bad in their tolerances (trajectory otherwise a no-op)."""
    from control_msgs.msg import JointTolerance
    out = []
    for name in unknown_names("joint")[:4] + [ctx.joint_names[0]]:
        for value in (float("nan"), -1.0, float("inf")):
            tol = JointTolerance(name=name, position=value)
            out.append((f"path tolerance {name[:10]} {value}", {"path_tolerance": [tol]}, ("tolerance", name[:10])))
            out.append((f"goal tolerance {name[:10]} {value}", {"goal_tolerance": [tol]}, ("tolerance", name[:10])))
    for d in (-1.0, -1e6):
        out.append((f"goal_time_tolerance {d}", {"goal_time_tolerance": rospy.Duration(d)}, ("goal_time_tolerance",)))
    return out


def driver_requests(ctx: Ctx, n: int) -> Dict[str, List[Request]]:
    """The driver's services with fields: set_io, set_digital_input, set_speed_slider,
    switch_controller."""
    p = ctx.picker
    out: Dict[str, List[Request]] = {"ur_hardware_interface/set_io": [], "sim/set_digital_input": [],
                                     "ur_hardware_interface/set_speed_slider": [],
                                     "controller_manager/switch_controller": []}
    for i in range(n):
        fun, pin, state = p.one(((0, 0, 1.0), (99, 0, 1.0), (-1, 0, 0.0), (1, -1, 1.0), (1, 127, 1.0),
                                 (1, 0, float("nan")), (1, 0, float("inf")), (1, 0, 2.5), (1, 0, -3.0)))
        req = {"fun": fun, "pin": pin, "state": state}
        for srv in ("ur_hardware_interface/set_io", "sim/set_digital_input"):
            out[srv].append((f"set_io {fun} {pin} {state}", req, ()))   # SetIO answers only success
        fraction = p.one(BAD_PARAMETERS + (2.0, 1.0 + 1e-9))
        out["ur_hardware_interface/set_speed_slider"].append(
            (f"slider {fraction}", {"speed_slider_fraction": fraction}, ()))   # answers only success
        names = p.one(unknown_names("controller"))
        start, stop = ([names], []) if i % 2 else ([], [names, names])
        strictness = p.one((2, 3, 99, -1))   # STRICT or a bad code (BEST_EFFORT ignores unknown names)
        out["controller_manager/switch_controller"].append(
            (f"switch {names[:12]!r} strict {strictness}",
             {"start_controllers": start, "stop_controllers": stop, "strictness": strictness,
              "timeout": p.one((0.0, -1.0, float("nan"), 1e9))}, ()))   # SwitchController answers only ok
    return out


# The task server's known tasks and bad parameters for each (each case is invalid: a bad value,
# an unknown key, a missing key, or a task the state refuses, e.g. capture before calibration).
TASK_PARAMETERS: Dict[str, List[Tuple[Any, Tuple[str, ...]]]] = {
    "CaptureTask": [({"tile_x": "one", "tile_y": 0}, ("tile_x", "one")), ({"tile_x": 1}, ("tile_y",)),
                    ({"tile_x": -1, "tile_y": 0}, ("tile_x", "-1")), ({"tile_x": 1e308, "tile_y": 0}, ("tile_x",)),
                    ({"tile_x": None, "tile_y": 0}, ("tile_x",)), ({"tile_x": True, "tile_y": 0}, ("tile_x", "True")),
                    ({"tile_x": [1], "tile_y": 0}, ("tile_x",)), ({"tile_x": 99, "tile_y": 99}, ("99",)),
                    ({"tile_x": 1, "tile_y": 1, "speed": 3}, ("speed",)), ({"tile_x": 1, "tile_y": 1},
                                                                          ("calibrat",))],
    "CaptureAllTask": [({"speed": 1}, ("speed",)), ({}, ("calibrat",)), ({"x" * 300: 1}, ("xxxx",))],
    "MoveNamedPoseTask": [({"named_pose": "moon"}, ("moon",)), ({"named_pose": ""}, ("named_pose",)),
                          ({"named_pose": 7}, ("named_pose", "7")), ({}, ("named_pose",)),
                          ({"named_pose": "x" * 100_000}, ("named_pose", "xxxx")),
                          ({"named_pose": "stow", "extra": 1}, ("extra",))],
    "CalibrateTask": [({"speed": 3}, ("speed",)), ({"tank": "x"}, ("tank",)), ({"": None}, ("parameter",))],
}


def task_goals(ctx: Ctx, n_random: int) -> List[Tuple[str, str, str, Tuple[str, ...], bool]]:
    """(label, name, parameters_json, hints, cancel): unknown names, bad JSON for every task, bad
    parameters, goals of other actions squeezed into the fields, cancels right after send."""
    p = ctx.picker
    out = []
    for name in unknown_names("Task") + ["", HUGE_STRING, "CaptureTask\x00", "capturetask"]:
        out.append((f"name {p.describe(name)}", name, "{}", ("task", name[:10] or "name"), False))
    for name in TASK_PARAMETERS:
        for text in bad_json_texts():
            out.append((f"{name} json {p.describe(text)}", name, text, ("json", "parameter", "object"), False))
        for params, hints in TASK_PARAMETERS[name]:
            text = json.dumps(params)
            hints = hints + (("parameters_json",) if len(text) > 4096 else ())
            out.append((f"{name} {p.describe(text)}", name, text, hints, False))
    move_goal = json.dumps({"kind": 2, "joint_positions": [0.0] * 6, "trajectory": {"points": []}})
    for name in ("MoveTask", "move", "FollowJointTrajectory", "Servo"):
        out.append((f"other action {name}", name, move_goal, ("task", name), False))
    out.append(("move goal as named pose", "MoveNamedPoseTask", json.dumps({"named_pose": move_goal}),
                ("named_pose", "kind"), False))
    names = list(TASK_PARAMETERS)
    for i in range(n_random):
        name = p.one(names)
        params, hints = p.one(TASK_PARAMETERS[name])
        if p.chance(0.5):
            params = dict(params, **{f"fuzz_{i}": p.one([1, "x", None, [1] * 1000, {"a": {"b": {}}}])})
            hints = hints + (f"fuzz_{i}",)
        out.append((f"random {i} {name}", name, json.dumps(params), hints, p.chance(0.25)))
    return out


def topic_messages(ctx: Ctx, n: int) -> Dict[str, List[Tuple[str, Any]]]:
    """Bad messages for the command and state topics our nodes subscribe to (relative names)."""
    from arm_commander_pkg.msg import FrameRegistry, ServoTwist
    from geometry_msgs.msg import TransformStamped
    from sensor_msgs.msg import JointState, Range
    from std_msgs.msg import Bool, Float64
    from tf2_msgs.msg import TFMessage
    from ur_dashboard_msgs.msg import RobotMode, SafetyMode
    p = ctx.picker
    out: Dict[str, List[Tuple[str, Any]]] = {}
    out["joint_group_vel_controller/command"] = [
        (f"velocity {p.describe(v)}", Float64MultiArray(data=v)) for v in
        [p.bad_vector(len(ctx.joint_names)) for _ in range(n)]]
    out["commander/servo/twist"] = [
        (f"twist {gid[:10]!r} {p.describe(v)}", ServoTwist(goal_id=gid, twist=v)) for gid, v in
        [(p.one(["", "fuzz-no-such-goal", HUGE_STRING[:10000]]), p.bad_vector(6)) for _ in range(n)]]
    # Fixed cases, not drawn from the picker: a draw would shift every later case of the seeded stream.
    nan, inf = float("nan"), float("inf")
    out["commander/track/target"] = [_track_target(gid, v) for gid, v in (
        ("", [0.0] * 6 + [1.0]), ("fuzz-no-such-goal", [nan, 0, 0, 0, 0, 0, 1]),
        (HUGE_STRING[:10000], [0, 0, inf, 0, 0, 0, 1]), ("fuzz-no-such-goal", [0.0] * 7),
        ("", [1e308, -1e308, 0, 0, 0, 0, 1]))]
    out["sim/estop"] = [("estop release while not stopped", Bool(data=False))] * 3
    # The commander's latched ~status, which its clients read (RosCore.wait_until_ready): spoofed
    # values must not break them; the node's own value is restored last.
    out["commander/status"] = [(f"status spoof {v[:12]!r}", String(data=v)) for v in (
        "", "ERROR: fuzz", "READY\x00", HUGE_STRING[:10000], "READY")]
    out["speed_scaling_factor"] = [(f"scaling {v}", Float64(data=v)) for v in BAD_PARAMETERS]
    out["ur_hardware_interface/safety_mode"] = [(f"safety mode {m}", SafetyMode(mode=m)) for m in (99, 200)]
    out["ur_hardware_interface/robot_mode"] = [(f"robot mode {m}", RobotMode(mode=m)) for m in (-5, 99)]
    out["ur_hardware_interface/robot_program_running"] = []   # a Bool has no bad value: protocol cases only
    out["ur_hardware_interface/io_states"] = _io_states()
    joints = []
    for i in range(n // 2):
        names, pos = list(ctx.joint_names), p.bad_vector(len(ctx.joint_names))
        if i % 3 == 1:
            names[1] = names[0]
            pos = list(ctx.q)
        joints.append((f"joint state {i}", JointState(name=names, position=pos)))
    out["joint_states"] = joints
    tfs = []
    for i in range(6):
        t = TransformStamped()
        t.header.frame_id = p.one(["world", "", "fuzz_no_such_parent"])
        t.child_frame_id = f"fuzz_tf_{i}"
        t.transform.rotation.w = p.one((0.0, float("nan"), 1.0))
        t.transform.translation.x = p.one(BAD_NUMBERS)
        tfs.append((f"tf {i}", TFMessage(transforms=[t])))
    out["tf"] = tfs
    out["tf_static"] = tfs[:3]
    out["sim/range_finder"] = [(f"range {v}", Range(range=v, min_range=0.1, max_range=2.0))
                               for v in (float("nan"), -1.0, float("inf"))]
    out["commander/frames/registry"] = [
        ("registry mismatched lists", FrameRegistry(version=0, objects=["a"], attached_objects=["b", "c"],
                                                    attached_links=[], custom_frames=["d"], custom_parents=[])),
        ("registry huge", FrameRegistry(version=0, custom_frames=[f"f{i}" for i in range(50_000)]))]
    return out


def _track_target(goal_id: str, values: List[float]) -> Tuple[str, Any]:
    """A relative-target update for a track goal with bad numbers in its pose (position, quaternion)."""
    from arm_commander_pkg.msg import TrackTarget
    msg = TrackTarget(goal_id=goal_id)
    v = (list(values) + [0.0] * 7)[:7]
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = v[0], v[1], v[2]
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = v[3:7]
    return f"track target {goal_id[:10]!r} {v}"[:200], msg


def _io_states() -> List[Tuple[str, Any]]:
    """IOStates the commander's end-effector reading must survive: pins out of range or twice,
    non-finite analog values, a huge list (the driver's next message sets it right again)."""
    from ur_msgs.msg import Analog, Digital, IOStates
    return [("io pins out of range and twice", IOStates(digital_in_states=[Digital(pin=255, state=True)] * 3,
                                                        digital_out_states=[Digital(pin=0, state=True),
                                                                            Digital(pin=0, state=False)])),
            ("io analog non-finite", IOStates(analog_out_states=[Analog(pin=0, domain=9, state=float("nan")),
                                                                 Analog(pin=1, state=float("inf"))])),
            ("io huge", IOStates(flag_states=[Digital(pin=i % 256, state=True) for i in range(50_000)]))]


def garbage_payloads() -> List[Tuple[str, bytes]]:
    """Byte strings that are no TCPROS handshake."""
    return [("random bytes", bytes(range(256)) * 4),
            ("huge header length", struct.pack("<I", 0x7FFFFFFF) + b"x" * 64),
            ("header field without '='", struct.pack("<I", 12) + struct.pack("<I", 8) + b"no_equal"),
            ("empty", b"")]
