"""Bad Move and Servo goals for the fuzz rostest.

Every goal starts from a base that would not move the arm even if it were accepted (a JOINT goal
to the current joint positions, a pose goal to the current end-effector pose, a zero
displacement, a zero twist) and gets one *fatal* mutation (a field that makes it invalid) plus,
for the seeded random ones, up to two more mutations of other fields. A goal the commander
accepts anyway ends SUCCEEDED: the case fails as "accepted", and nothing has moved.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Sequence, Tuple

from arm_commander_pkg.msg import (
    JointConstraint,
    MoveTarget,
    OrientationConstraint,
    PositionConstraint,
)
from geometry_msgs.msg import Quaternion

from fuzz_rig import Case
from fuzz_values import BAD_ANGLES, BAD_CODES_U8, BAD_PARAMETERS, Picker, bad_quaternions, unknown_names

NAMED, JOINT, POSE, POSITION, ORIENTATION, DISPLACEMENT, MULTI_POSE, MULTI_POSITION = range(1, 9)
TARGET_KINDS = (POSE, POSITION, ORIENTATION, MULTI_POSE, MULTI_POSITION)


@dataclass
class Ctx:
    """What the generators know of the rig at the start."""

    joint_names: List[str]
    q: List[float]
    ee_position: Tuple[float, float, float]
    ee_quaternion: Tuple[float, float, float, float]
    decoy_dir: str
    cell_frames: List[str]
    cell_objects: List[str]
    picker: Picker
    probes: Dict[str, Any] = field(default_factory=dict)


# A mutation: (field it touches, applicable kinds or None for all, function(goal, ctx) -> hints).
Mutation = Tuple[str, Any, Callable[[Any, Ctx], Tuple[str, ...]]]


def base_goal(goal: Any, kind: int, ctx: Ctx) -> Any:
    """A goal of ``kind`` to where the arm is now."""
    goal.kind = kind
    if kind == JOINT:
        goal.joint_names = list(ctx.joint_names)
        goal.joint_positions = list(ctx.q)
    elif kind == NAMED:
        goal.named_pose = "fuzz_no_such_pose"
    elif kind == DISPLACEMENT:
        goal.displacement = [0.0, 0.0, 0.0]
    elif kind in TARGET_KINDS:
        goal.targets = [_target(ctx)]
    return goal


def _target(ctx: Ctx) -> MoveTarget:
    t = MoveTarget()
    t.position = list(ctx.ee_position)
    t.position_given = [True, True, True]
    t.has_quaternion = True
    t.quaternion = Quaternion(*ctx.ee_quaternion)
    return t


def _set(name: str, values: Sequence[Any], hints: Tuple[str, ...] = ()) -> Callable[[Any, Ctx], Tuple[str, ...]]:
    def apply(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
        value = ctx.picker.one(values)
        setattr(goal, name, value)
        return (name, name.replace("_", " ")) + hints
    return apply


def _joint_positions(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.joint_positions = ctx.picker.bad_vector(len(ctx.joint_names))
    return ("joint_positions", "joint positions", "position", "values", "joint")


def _duplicate_joint(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    names = list(ctx.joint_names)
    i, j = ctx.picker.rng.sample(range(len(names)), 2)
    names[j] = names[i]
    goal.joint_names = names
    goal.joint_positions = list(ctx.q)
    goal.joint_positions[j] = ctx.q[j] + ctx.picker.one((0.5, -0.5, 1.0))   # "the last value wins" would move
    return (names[i], "more than once", "duplicate")


def _unknown_joint(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    names = list(ctx.joint_names)
    bad = ctx.picker.one(unknown_names("joint"))
    names[ctx.picker.rng.randrange(len(names))] = bad
    goal.joint_names = names
    return ("joint_names", "joint name", bad[:12], "unknown")


def _many_joint_names(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.joint_names = [f"j{i}" for i in range(100_000)]
    goal.joint_positions = [0.0] * 100_000
    return ("joint_names", "joint name", "joints", "unknown", "j0")


def _joint_given(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.joint_given = [True] * ctx.picker.one((1, 5, 7, 50))
    return ("joint_given",)


def _named(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.named_pose = ctx.picker.one(unknown_names("pose") + [""])
    return ("named_pose", "named pose", goal.named_pose[:12] or "empty")


def _target_position(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    t = goal.targets[ctx.picker.rng.randrange(len(goal.targets))] if goal.targets else None
    if t is None:
        goal.targets = [t := _target(ctx)]
    t.position = [ctx.picker.number() if ctx.picker.chance(0.5) else p for p in t.position]
    if all(abs(a - b) < 1e-12 for a, b in zip(t.position, ctx.ee_position, strict=True)):
        t.position[0] = ctx.picker.number()
    return ("position", "target", "reach", "workspace", "ik", "finite")


def _target_quaternion(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    if not goal.targets:
        goal.targets = [_target(ctx)]
    t = goal.targets[0]
    t.has_quaternion = True
    t.quaternion = Quaternion(*ctx.picker.one(bad_quaternions()))
    return ("quaternion", "orientation")


def _target_rpy(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    if not goal.targets:
        goal.targets = [_target(ctx)]
    t = goal.targets[0]
    t.has_quaternion = False
    t.rpy = [ctx.picker.one(BAD_ANGLES) for _ in range(3)]
    t.rpy_given = [True, True, True]
    return ("rpy", "orientation", "roll", "finite")


def _no_targets(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.targets = []
    return ("target", "waypoint")


def _many_targets(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    t = _target(ctx)
    t.position = [ctx.picker.number()] * 3
    goal.targets = [t] * ctx.picker.one((20_000, 100_000))
    return ("target", "waypoint", "point")


def _target_frame(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    if not goal.targets:
        goal.targets = [_target(ctx)]
    goal.targets[0].frame = ctx.picker.one(unknown_names("frame"))
    return ("frame", goal.targets[0].frame[:12])


def _frame(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.frame = ctx.picker.one(unknown_names("frame"))
    return ("frame", goal.frame[:12])


def _link(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.link = ctx.picker.one(unknown_names("link"))
    return ("link", goal.link[:12])


def _displacement(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.displacement = ctx.picker.bad_vector(3)
    return ("displacement", "dx", "dy", "dz")


def _planner(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    goal.planner = ctx.picker.one(unknown_names("planner"))
    return ("planner", goal.planner[:12])


def _joint_constraint(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    p = ctx.picker
    c = JointConstraint(joint=p.one(unknown_names("joint") + list(ctx.joint_names)),
                        minimum=p.one((1.0, float("nan"), float("inf"))), maximum=p.one((-1.0, float("nan"))))
    goal.constraints.joints = [c]
    return ("constraint", "joint", "minimum", "maximum", c.joint[:12])


def _orientation_constraint(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    p = ctx.picker
    c = OrientationConstraint(link=p.one(["", "fuzz_no_such_link"]),
                              orientation=p.one(([1.0] * 5, [float("nan")] * 3, [0.0] * 4, [])),
                              tolerance=p.one(([0.0, 0.1, 0.1], [-1.0] * 3, [4.0] * 3, [float("nan")] * 3, [0.1])))
    if not c.orientation and c.link == "" and len(c.tolerance) == 3 and 0 < c.tolerance[0]:
        c.tolerance = [0.0, 0.0, 0.0]
    goal.constraints.orientations = [c]
    return ("constraint", "orientation", "tolerance", "link")


def _position_constraint(goal: Any, ctx: Ctx) -> Tuple[str, ...]:
    p = ctx.picker
    c = PositionConstraint(frame=p.one(["", "fuzz_no_such_frame"]),
                           minimum=p.one(([1.0, 1.0, 1.0], [float("nan")] * 3, [0.0])),
                           maximum=p.one(([-1.0, -1.0, -1.0], [float("inf")] * 3, [0.0] * 5)))
    goal.constraints.positions = [c]
    return ("constraint", "position", "minimum", "maximum", "frame", "box")


POSITIVE_PARAMETERS = tuple(v for v in BAD_PARAMETERS if not v > 1)   # negative or non-finite
MOVE_MUTATIONS: List[Mutation] = [
    ("kind", None, _set("kind", (0,) + BAD_CODES_U8)),
    ("joint_positions", (JOINT,), _joint_positions),
    ("joint_names", (JOINT,), _duplicate_joint),
    ("joint_names", (JOINT,), _unknown_joint),
    ("joint_names", (JOINT,), _many_joint_names),
    ("joint_given", (JOINT,), _joint_given),
    ("named_pose", (NAMED,), _named),
    ("targets", (POSE, POSITION, MULTI_POSE, MULTI_POSITION), _target_position),
    ("targets", (POSE, ORIENTATION, MULTI_POSE), _target_quaternion),
    ("targets", (ORIENTATION,), _target_rpy),
    ("targets", TARGET_KINDS, _no_targets),
    ("targets", (MULTI_POSE, MULTI_POSITION), _many_targets),
    ("targets", TARGET_KINDS, _target_frame),
    ("frame", TARGET_KINDS + (DISPLACEMENT,), _frame),   # JOINT and NAMED goals use no frame
    ("link", None, _link),
    ("displacement", (DISPLACEMENT,), _displacement),
    ("velocity_scaling", None, _set("velocity_scaling", BAD_PARAMETERS + (1.5,))),
    ("acceleration_scaling", None, _set("acceleration_scaling", BAD_PARAMETERS + (2.0,))),
    ("max_cartesian_speed", None, _set("max_cartesian_speed", POSITIVE_PARAMETERS)),
    ("planning_time", None, _set("planning_time", BAD_PARAMETERS)),
    ("planner", (NAMED, JOINT, POSE, POSITION, ORIENTATION), _planner),   # cartesian moves use no planner
    ("goal_joint_tolerance", None, _set("goal_joint_tolerance", POSITIVE_PARAMETERS)),
    ("goal_position_tolerance", None, _set("goal_position_tolerance", POSITIVE_PARAMETERS)),
    ("goal_orientation_tolerance", None, _set("goal_orientation_tolerance", POSITIVE_PARAMETERS)),
    ("cartesian_step", (DISPLACEMENT, MULTI_POSE, MULTI_POSITION), _set("cartesian_step", BAD_PARAMETERS + (1e-9,))),
    ("accept_fraction", (DISPLACEMENT, MULTI_POSE, MULTI_POSITION), _set("accept_fraction", BAD_PARAMETERS + (1.5,))),
    ("constraints", None, _joint_constraint),
    ("constraints", None, _orientation_constraint),
    ("constraints", None, _position_constraint),
]


def _applicable(kind: int, exclude: str = "") -> List[Mutation]:
    return [m for m in MOVE_MUTATIONS if (m[1] is None or kind in m[1]) and m[0] != exclude]


def move_cases(iface: str, probe: Any, ctx: Ctx, random_count: int) -> List[Case]:
    """Every mutation once on every kind it applies to, then ``random_count`` seeded random
    goals (one fatal mutation plus up to two others; one in eight cancelled right after send)."""
    cases: List[Case] = []

    def add(label: str, goal: Any, hints: Tuple[str, ...], cancel: bool = False) -> None:
        cases.append(Case(iface, label, lambda: probe.send(goal, cancel=cancel),
                          "any" if cancel else "reject", hints))

    named = ("named_pose", "named pose", "fuzz_no_such")   # the NAMED base names no real pose
    for kind in range(1, 9):
        for name, _kinds, mutate in _applicable(kind):
            goal = base_goal(probe.goal(), kind, ctx)
            hints = mutate(goal, ctx) + (named if kind == NAMED else ())
            add(f"kind {kind} {name} {_value_label(goal, name, ctx)}", goal, hints)
    p = ctx.picker
    for i in range(random_count):
        kind = p.rng.randrange(1, 9)
        goal = base_goal(probe.goal(), kind, ctx)
        fatal = p.one(_applicable(kind))
        hints = fatal[2](goal, ctx) + (named if kind == NAMED else ())
        for _ in range(p.rng.randrange(3)):
            extra = p.one(_applicable(kind, exclude=fatal[0]))
            if extra[0] not in ("targets", "joint_names", "joint_positions"):
                hints += extra[2](goal, ctx)
        goal.description = p.one(["", "fuzz", "x" * 100_000, "\x00\ud7ff"])
        if len(goal.description) > 4096:
            hints += ("description",)
        add(f"random {i} kind {kind} {fatal[0]} {_value_label(goal, fatal[0], ctx)}", goal, hints,
            cancel=p.chance(0.125))
    return cases


def _value_label(goal: Any, name: str, ctx: Ctx) -> str:
    value = getattr(goal, name, None)
    return ctx.picker.describe(value) if isinstance(value, (int, float, str)) else ""


def servo_cases(iface: str, probe: Any, ctx: Ctx, random_count: int) -> List[Case]:
    """Zero-twist sessions of 0.3 s, each with a bad field (a bad twist, frame, link, duration,
    timeout, cap or threshold); some cancelled right after send."""
    p = ctx.picker
    negative = tuple(v for v in BAD_PARAMETERS if not v > 0 or v != v or v == float("inf"))
    fields = {
        "twist": lambda: p.bad_vector(6),
        "frame": lambda: p.one(unknown_names("frame")),
        "link": lambda: p.one(unknown_names("link")),
        "duration": lambda: p.one((-1.0, float("nan"), float("inf"), -float("inf"))),
        "deadman_timeout": lambda: p.one(negative),
        "max_linear_speed": lambda: p.one(negative),
        "max_angular_speed": lambda: p.one(negative),
        "singularity_threshold": lambda: p.one(negative),
        "collision_lookahead": lambda: p.one(negative),
    }
    cases = []
    names = sorted(fields)
    for i in range(len(names) * 3 + random_count):
        goal = probe.goal(twist=[0.0] * 6, duration=0.3)
        fatal = names[i % len(names)] if i < len(names) * 3 else p.one(names)
        value = fields[fatal]()
        setattr(goal, fatal, value)
        hints: Tuple[str, ...] = (fatal, fatal.replace("_", " "))
        if isinstance(value, str):
            hints += (value[:12],)
        cancel = i >= len(names) * 3 and p.chance(0.2)
        cases.append(Case(iface, f"servo {i} {fatal}={p.describe(value)}",
                          lambda g=goal, c=cancel: probe.send(g, cancel=c), "any" if cancel else "reject", hints))
    return cases
