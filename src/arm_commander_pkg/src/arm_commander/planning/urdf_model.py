"""Building the Pinocchio model of a planning group from a URDF: the URDF read (continuous
joints given a finite range), the group checked, the other joints locked, and the position,
velocity and acceleration limits resolved. :meth:`.robot_model.RobotModel.from_urdf` uses it.
"""
from __future__ import annotations

import dataclasses
import math
import os
import xml.etree.ElementTree as ET
from typing import Any, Mapping, Sequence, Union

import numpy as np
import pinocchio as pin

from arm_commander.planning.errors import InvalidInputError, ModelError, UnknownNameError
from arm_commander.validation.checks import finite_float

__all__ = ["GroupModel", "build_group_model", "CONTINUOUS_JOINT_RANGE", "DEFAULT_ACCELERATION_RAMP_TIME",
           "AccelerationConfig", "joint_link"]

#: Range given to URDF ``continuous`` joints (which Pinocchio would otherwise model with a
#: 2-dimensional unit-complex configuration): ±2π, like the UR joints, so that every joint of a
#: group is a scalar with finite bounds that samplers and IK can use.
CONTINUOUS_JOINT_RANGE = 2.0 * math.pi

#: Default acceleration-limit policy, used for a joint when neither the URDF (which has no field
#: for it) nor the ``acceleration_limits`` configuration gives one: the joint reaches its
#: velocity limit in this many seconds, i.e. a_max = v_max / DEFAULT_ACCELERATION_RAMP_TIME.
DEFAULT_ACCELERATION_RAMP_TIME = 0.5

AccelerationConfig = Union[None, float, Sequence[float], Mapping[str, float], str, os.PathLike]


@dataclasses.dataclass
class GroupModel:
    """What :func:`build_group_model` resolved: the RobotModel constructor's arguments."""

    model: pin.Model
    path: str
    joint_names: list
    end_effector_link: str
    base_frame: str
    velocity_limits: np.ndarray
    acceleration_limits: np.ndarray
    acceleration_limit_sources: list
    locked_joints: dict
    joint_links: dict


def build_group_model(urdf_path, joint_names: Sequence[str] | None, end_effector_link: str | None,
                      acceleration_limits: AccelerationConfig, velocity_limits: Mapping[str, float] | None,
                      position_limits: Mapping[str, tuple[float, float]] | None,
                      locked_positions: Mapping[str, float] | None, urdf_string: str | None) -> GroupModel:
    """The reduced model of a planning group and its limits (arguments as RobotModel.from_urdf)."""
    path = os.fspath(urdf_path) if urdf_path is not None else ""
    where = path or "<urdf string>"
    root, text = _read_urdf(path, urdf_string)
    xml_joints, children, root_link = _joint_table(root)
    full = _build_full_model(root, text, where)
    movable = [full.names[i] for i in range(1, full.njoints)]
    group = _check_group(joint_names, movable, xml_joints, where)
    model, locked = _reduce(full, movable, group, locked_positions)
    model.name = os.path.splitext(os.path.basename(path))[0] if path else model.name
    _set_position_limits(model, group, position_limits, where)
    vel = _velocity_limits(model, group, velocity_limits, where)
    model.velocityLimit = vel
    acc, sources = _acceleration_limits(acceleration_limits, group, vel)
    if end_effector_link is None:
        end_effector_link = _default_end_effector(children, xml_joints[group[-1]])
    joint_links = {n: (joint_link(xml_joints[n], "parent"), joint_link(xml_joints[n], "child")) for n in group}
    return GroupModel(model, path, group, str(end_effector_link), root_link, vel, acc, sources, locked, joint_links)


def joint_link(joint: ET.Element, tag: str) -> str:
    """The link named by a URDF joint's ``<parent>`` or ``<child>`` (``tag``), or ModelError."""
    node = joint.find(tag)
    link = node.get("link") if node is not None else None
    if link is None:
        raise ModelError(f"URDF joint {joint.get('name')!r} has no <{tag} link=...>")
    return link


def _name_of(element: ET.Element, kind: str) -> str:
    name = element.get("name")
    if name is None:
        raise ModelError(f"URDF has a <{kind}> without a name")
    return name


def _read_urdf(path: str, urdf_string: str | None) -> tuple[ET.Element, str]:
    if urdf_string is None:
        try:
            with open(path, "r", encoding="utf-8") as fh:
                urdf_string = fh.read()
        except OSError as exc:
            raise ModelError(f"cannot read URDF {path!r}: {exc}") from exc
    try:
        return ET.fromstring(urdf_string), urdf_string
    except ET.ParseError as exc:
        raise ModelError(f"{path or '<urdf string>'}: not valid XML: {exc}") from exc


def _build_full_model(root: ET.Element, text: str, where: str) -> pin.Model:
    """The Pinocchio model of the whole URDF, continuous joints made revolute with a finite
    range (see CONTINUOUS_JOINT_RANGE); only 1-DoF joints are accepted."""
    rewritten = False
    for j in root.findall("joint"):
        if j.get("type") == "continuous":
            rewritten = True
            j.set("type", "revolute")
            limit = j.find("limit")
            if limit is None:
                limit = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
            limit.set("lower", repr(-CONTINUOUS_JOINT_RANGE))
            limit.set("upper", repr(CONTINUOUS_JOINT_RANGE))
    try:
        full = pin.buildModelFromXML(ET.tostring(root, encoding="unicode") if rewritten else text)
    except Exception as exc:  # Pinocchio raises plain RuntimeError/ValueError
        raise ModelError(f"{where}: Pinocchio cannot build a model: {exc}") from exc
    for i in range(1, full.njoints):
        if full.joints[i].nq != 1 or full.joints[i].nv != 1:
            # Only floating/planar joints get here (continuous ones were rewritten above).
            raise ModelError(f"{where}: joint {full.names[i]!r} has {full.joints[i].nq} "
                             "configuration variables; only 1-DoF joints are supported")
    return full


def _check_group(joint_names, movable: list, xml_joints: Mapping[str, ET.Element], where: str) -> list:
    if joint_names is None:
        group = list(movable)
    else:
        group = [str(n) for n in joint_names]
        for n in group:
            if n not in movable:
                kind = "fixed joint" if n in xml_joints else "joint"
                raise UnknownNameError(f"{kind} (not a movable joint of {where})", n, movable)
        if len(set(group)) != len(group):
            raise InvalidInputError(f"joint_names has duplicates: {group}")
    if not group:
        raise ModelError(f"{where}: the planning group has no joints")
    return group


def _reduce(full: pin.Model, movable: list, group: list, locked_positions) -> tuple[pin.Model, dict]:
    """The model reduced to ``group``, the other joints locked at their configured value
    (default 0) clipped into their limits; and those values."""
    locked_positions = dict(locked_positions or {})
    for n in locked_positions:
        if n not in movable:
            raise UnknownNameError("joint (locked_positions)", n, movable)
        if n in group:
            raise InvalidInputError(f"locked_positions: {n!r} is in the planning group")
    q_ref = np.zeros(full.nq)
    locked: dict[str, float] = {}
    lock_ids = []
    for n in movable:
        if n in group:
            continue
        jid = full.getJointId(n)
        iq = full.joints[jid].idx_q
        lo, hi = full.lowerPositionLimit[iq], full.upperPositionLimit[iq]
        v = finite_float(locked_positions.get(n, 0.0), f"locked_positions[{n!r}]", error=InvalidInputError)
        v = float(np.clip(v, lo, hi)) if lo <= hi else v
        q_ref[iq] = v
        locked[n] = v
        lock_ids.append(jid)
    model = pin.buildReducedModel(full, lock_ids, q_ref) if lock_ids else full.copy()
    model_names = [model.names[i] for i in range(1, model.njoints)]
    if model_names != group:
        # Pinocchio orders joints along the tree; the group order must match it so that
        # q[i] <-> joint_names[i] without a permutation in every call.
        raise ModelError(f"joint_names must follow the kinematic-tree order {model_names}, "
                         f"got {group}")
    return model, locked


def _set_position_limits(model: pin.Model, group: list, position_limits, where: str) -> None:
    """The URDF's position limits, optionally narrowed (or replaced) by configuration."""
    lower = model.lowerPositionLimit.copy()
    upper = model.upperPositionLimit.copy()
    for n, lim in (position_limits or {}).items():
        if n not in group:
            raise UnknownNameError("joint (position_limits)", n, group)
        try:
            lo, hi = (float(x) for x in lim)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"position_limits[{n!r}] must be (lower, upper), "
                                    f"got {lim!r}") from exc
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise InvalidInputError(f"position_limits[{n!r}] = ({lo}, {hi}) is not a finite "
                                    "interval with lower <= upper")
        lower[group.index(n)], upper[group.index(n)] = lo, hi
    for i, n in enumerate(group):
        if not (np.isfinite(lower[i]) and np.isfinite(upper[i]) and lower[i] <= upper[i]):
            raise ModelError(f"{where}: joint {n!r} has no usable position limits "
                             f"[{lower[i]}, {upper[i]}]; give position_limits")
    model.lowerPositionLimit = lower
    model.upperPositionLimit = upper


def _velocity_limits(model: pin.Model, group: list, velocity_limits, where: str) -> np.ndarray:
    vel = np.array(model.velocityLimit, dtype=float)
    for n, v in (velocity_limits or {}).items():
        if n not in group:
            raise UnknownNameError("joint (velocity_limits)", n, group)
        v = float(v)
        if not (math.isfinite(v) and v > 0):
            raise InvalidInputError(f"velocity_limits[{n!r}] = {v} must be finite and > 0")
        vel[group.index(n)] = v
    for i, n in enumerate(group):
        if not (np.isfinite(vel[i]) and vel[i] > 0):
            raise ModelError(f"{where}: joint {n!r} has velocity limit {vel[i]}; give a "
                             "positive one in the URDF or in velocity_limits")
    return vel


def _joint_table(root: ET.Element) -> tuple[dict[str, ET.Element], dict[str, list[ET.Element]], str]:
    """Joints by name, the joints leaving each link (document order) and the root link name."""
    joints = {_name_of(j, "joint"): j for j in root.findall("joint")}
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for j in root.findall("joint"):
        children.setdefault(joint_link(j, "parent"), []).append(j)
        child_links.add(joint_link(j, "child"))
    links = [_name_of(link, "link") for link in root.findall("link")]
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise ModelError(f"URDF must have exactly one root link, found {roots}")
    return joints, children, roots[0]


def _default_end_effector(children: Mapping[str, list[ET.Element]], joint: ET.Element) -> str:
    """The deepest leaf link below ``joint`` (ties: the one defined last in the URDF)."""
    best: tuple[int, int, str] | None = None
    order = 0
    stack = [(joint_link(joint, "child"), 0)]
    while stack:
        link, depth = stack.pop(0)
        below = children.get(link, [])
        if not below:
            order += 1
            key = (depth, order, link)
            if best is None or key[:2] > best[:2]:
                best = key
        for j in below:
            stack.append((joint_link(j, "child"), depth + 1))
    assert best is not None
    return best[2]



def _acceleration_limits(config: AccelerationConfig, group: Sequence[str],
                         vel: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Resolve the acceleration-limit configuration (see RobotModel.from_urdf)."""
    acc = vel / DEFAULT_ACCELERATION_RAMP_TIME
    sources = ["default"] * len(group)
    where = "acceleration_limits"
    # Raw entries as given (numbers checked below), keyed by the joint's index in the group.
    values: dict[int, Any] = {}
    if config is None:
        pass
    elif isinstance(config, (str, os.PathLike)):
        where = os.fspath(config)
        values = _load_joint_limits_yaml(where, group)
    elif isinstance(config, Mapping):
        for n, a in config.items():
            if n not in group:
                raise UnknownNameError("joint (acceleration_limits)", n, group)
            values[group.index(n)] = a
    elif np.isscalar(config):
        values = {i: config for i in range(len(group))}
    else:
        seq = list(config)  # type: ignore[arg-type]
        if len(seq) != len(group):
            raise InvalidInputError(f"acceleration_limits: expected {len(group)} values "
                                    f"{list(group)}, got {len(seq)}: {seq}")
        values = dict(enumerate(seq))
    for i, raw in values.items():
        try:
            a = float(raw)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"{where}: {group[i]}: acceleration limit {raw!r} is not a "
                                    "number") from exc
        if not (math.isfinite(a) and a > 0):
            raise InvalidInputError(f"{where}: {group[i]}: acceleration limit {a} must be finite "
                                    "and > 0")
        acc[i] = a
        sources[i] = "config"
    return acc, sources


def _load_joint_limits_yaml(path: str, group: Sequence[str]) -> dict[int, float]:
    """Acceleration limits of a MoveIt-style joint_limits.yaml (joints not in the group ignored)."""
    import yaml  # only needed for this input form

    try:
        with open(path, "r", encoding="utf-8") as fh:
            doc = yaml.safe_load(fh) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ModelError(f"cannot read joint limits {path!r}: {exc}") from exc
    limits = doc.get("joint_limits", doc) if isinstance(doc, dict) else None
    if not isinstance(limits, dict):
        raise ModelError(f"{path}: expected a mapping 'joint_limits: {{joint: {{...}}}}'")
    out: dict[int, float] = {}
    for name, entry in limits.items():
        if name not in group or not isinstance(entry, dict):
            continue
        if entry.get("has_acceleration_limits", True) is False:
            continue
        if "max_acceleration" in entry:
            out[group.index(name)] = entry["max_acceleration"]
    return out
