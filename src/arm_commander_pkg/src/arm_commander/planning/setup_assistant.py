"""Setup assistant: from a URDF to the robot config YAML the commander loads (MoveIt's idea,
without SRDF and without a GUI), and :class:`RobotConfig`, the validated loader of that file.

The generated config holds everything that makes "a new arm is a config change" true:

* ``urdf``: the robot description, relative to the config file's directory when possible;
* ``planning_joints`` and ``end_effector_link`` (``auto``: the movable joints from the root to
  the end-effector; the end-effector is the tip of the serial chain, see :func:`auto_end_effector`);
* ``joint_limits``: position and velocity limits from the URDF, acceleration limits from
  ``--accel-limits`` (default: the robot model's default policy, velocity / 0.5 s);
* ``allowed_collisions``: the ACM sampled as in :mod:`.acm`, each disabled pair with its reason
  (adjacent / always / never) and the sample count and seed that produced it;
* ``named_poses``: ``zero`` (all zeros, or the nearest collision-free configuration) and ``home``
  (see :func:`compute_home_pose`), both collision-free under the sampled ACM.

Command line (``rosrun arm_commander_pkg setup_assistant`` or ``python -m
arm_commander.planning.setup_assistant``)::

    setup_assistant --urdf urdf/ur10_cgras.urdf --end-effector-link ee_tip \\
        --output config/robots/ur10_cgras.yaml [--joints auto|j1,j2,...] \\
        [--accel-limits default|<value>|j1=v1,j2=v2] [--samples 10000] [--seed 0]
"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import os
import sys
import xml.etree.ElementTree as ET
from typing import Any, Mapping, Sequence, Tuple

import numpy as np

from arm_commander.planning.acm import REASONS, AllowedCollisionMatrix, sample_allowed_collisions
from arm_commander.planning.errors import InvalidInputError, ModelError

__all__ = ["RobotConfig", "RobotConfigError", "generate_robot_config", "write_robot_config",
           "auto_end_effector", "chain_joints", "compute_home_pose", "compute_zero_pose", "main",
           "CONFIG_VERSION"]

#: Format version written into (and required from) the config files.
CONFIG_VERSION = 1


class RobotConfigError(InvalidInputError):
    """A robot config file is unreadable or invalid; the message names file, key path and problem."""


# ----------------------------------------------------------------------------------------------
# URDF structure
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Tree:
    joints: Mapping[str, ET.Element]          # by name
    children: Mapping[str, Tuple[ET.Element, ...]]  # joints leaving each link
    parent_joint: Mapping[str, ET.Element]    # joint entering each link
    root: str
    links: Tuple[str, ...]


def _tree(urdf_path: str) -> _Tree:
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"cannot read URDF {urdf_path!r}: {exc}") from exc
    joints = {j.get("name"): j for j in root.findall("joint")}
    children: dict[str, list] = {}
    parent_joint = {}
    for j in joints.values():
        children.setdefault(j.find("parent").get("link"), []).append(j)
        parent_joint[j.find("child").get("link")] = j
    links = tuple(l.get("name") for l in root.findall("link"))
    roots = [l for l in links if l not in parent_joint]
    if len(roots) != 1:
        raise ModelError(f"{urdf_path}: expected one root link, found {roots}")
    return _Tree(joints, {k: tuple(v) for k, v in children.items()}, parent_joint, roots[0], links)


def _movable(joint: ET.Element) -> bool:
    return joint.get("type") not in ("fixed", "floating", "planar")


def _has_movable_below(tree: _Tree, link: str) -> bool:
    stack = [link]
    while stack:
        for j in tree.children.get(stack.pop(), ()):
            if _movable(j):
                return True
            stack.append(j.find("child").get("link"))
    return False


def auto_end_effector(urdf_path: str) -> str:
    """The tip of the URDF's serial chain.

    Walk down from the root while exactly one child subtree contains movable joints. Where
    none does (the last moving link) or several do (a hand with fingers), stop; then if the
    fixed-joint subtree below has exactly one leaf link (e.g. a tool or grasp frame) that leaf
    is the end-effector, otherwise the link where the walk stopped.
    """
    tree = _tree(urdf_path)
    link = tree.root
    while True:
        moving = [j for j in tree.children.get(link, ()) if _movable(j) or _has_movable_below(tree, j.find("child").get("link"))]
        if len(moving) != 1:
            break
        link = moving[0].find("child").get("link")
    leaves, stack = [], [j for j in tree.children.get(link, ()) if not _movable(j)
                         and not _has_movable_below(tree, j.find("child").get("link"))]
    while stack:
        child = stack.pop().find("child").get("link")
        below = tree.children.get(child, ())
        if not below:
            leaves.append(child)
        stack.extend(below)
    return leaves[0] if len(leaves) == 1 else link


def chain_joints(urdf_path: str, end_effector_link: str) -> list[str]:
    """Movable joints from the root to ``end_effector_link``, root first."""
    tree = _tree(urdf_path)
    if end_effector_link not in tree.links:
        from arm_commander.planning.errors import UnknownNameError

        raise UnknownNameError(f"link (end effector) of {urdf_path}", end_effector_link, tree.links)
    out, link = [], end_effector_link
    while link in tree.parent_joint:
        joint = tree.parent_joint[link]
        if _movable(joint):
            out.append(joint.get("name"))
        link = joint.find("parent").get("link")
    if not out:
        raise ModelError(f"{urdf_path}: no movable joint between the root and {end_effector_link!r}")
    return out[::-1]


# ----------------------------------------------------------------------------------------------
# Named poses
# ----------------------------------------------------------------------------------------------

def _nearest_valid(scene, q0: np.ndarray, rng: np.random.Generator, tries: int = 4000) -> np.ndarray:
    """q0 if valid; else the first valid configuration found moving one joint at a time by
    growing amounts (the smallest change that frees the pose), then random nearby samples."""
    robot = scene.robot
    q0 = np.clip(q0, robot.lower, robot.upper)
    if scene.is_state_valid(q0):
        return q0
    for step in np.linspace(0.05, math.pi, 63):
        for i in range(robot.nq):
            for sign in (1.0, -1.0):
                q = q0.copy()
                q[i] = np.clip(q[i] + sign * step, robot.lower[i], robot.upper[i])
                if scene.is_state_valid(q):
                    return q
    span = robot.upper - robot.lower
    for k in range(tries):
        radius = 0.02 + 0.5 * k / tries
        q = np.clip(q0 + rng.uniform(-1, 1, robot.nq) * radius * span, robot.lower, robot.upper)
        if scene.is_state_valid(q):
            return q
    raise ModelError("no collision-free configuration found near " + str(np.round(q0, 3).tolist()))


def compute_zero_pose(scene, seed: int = 0) -> np.ndarray:
    """All joints at 0 (clipped into the limits), or the nearest collision-free configuration."""
    return _nearest_valid(scene, np.zeros(scene.robot.nq), np.random.default_rng(seed))


def compute_home_pose(scene, seed: int = 0, candidates: int = 3000) -> np.ndarray:
    """A collision-free, well-conditioned ready pose, generic over the arm.

    Candidates are the middle of the joint ranges and random configurations within the central
    half of each range. A candidate must be collision free (sampled ACM), stay so under small
    perturbations (0.05 rad), and keep every link origin at or above the first moving joint (an
    arm hanging below its base would hit the table or pedestal). Among those whose
    manipulability sqrt(det(J J^T)) of the end-effector is at least 80 % of the best found (far
    from singularities, elbow bent, ready to move in every direction), the one nearest the
    middle of the joint ranges wins (so a UR faces forward rather than backward).
    """
    robot = scene.robot
    rng = np.random.default_rng(seed)
    mid = 0.5 * (robot.lower + robot.upper)
    quarter = 0.25 * (robot.upper - robot.lower)
    samples = [mid] + [rng.uniform(mid - quarter, mid + quarter) for _ in range(candidates)]
    data = robot.new_data()
    first_joint_z = _first_joint_height(robot, data)
    scored = []
    for q in samples:
        if not scene.is_state_valid(q):
            continue
        poses = robot.link_poses(q, data)
        if min(T[2, 3] for T in poses.values()) < first_joint_z - 1e-6 and not _static_low(robot, poses, first_joint_z):
            continue
        J = robot.jacobian(q, data=data)
        score = float(math.sqrt(max(np.linalg.det(J @ J.T), 0.0))) if J.shape[0] <= J.shape[1] else \
            float(math.sqrt(max(np.linalg.det(J.T @ J), 0.0)))
        scored.append((score, q))
    if not scored:
        return compute_zero_pose(scene, seed)
    top = max(score for score, _ in scored)
    good = sorted((float(np.sum(((q - mid) / quarter) ** 2)), k) for k, (score, q) in enumerate(scored)
                  if score >= 0.8 * top)
    for _, k in good:
        q = scored[k][1]
        if all(scene.is_state_valid(np.clip(q + rng.uniform(-0.05, 0.05, robot.nq), robot.lower, robot.upper))
               for _ in range(6)):
            return q
    return compute_zero_pose(scene, seed)


def _first_joint_height(robot, data) -> float:
    import pinocchio as pin

    q = 0.5 * (robot.lower + robot.upper)
    pin.forwardKinematics(robot.model, data, q)
    return float(data.oMi[1].translation[2])


def _static_low(robot, poses: Mapping[str, np.ndarray], z: float) -> bool:
    """True if every link below height ``z`` is one no planning joint moves (pedestal, base)."""
    model = robot.model
    for name, T in poses.items():
        if T[2, 3] < z - 1e-6:
            fid = robot.frame_id(name)
            if model.frames[fid].parentJoint != 0:
                return False
    return True


# ----------------------------------------------------------------------------------------------
# Generation
# ----------------------------------------------------------------------------------------------

def _parse_accel(value: Any, joints: Sequence[str]):
    """--accel-limits: 'default' / None, a number, or 'j1=v1,j2=v2' / a mapping."""
    if value is None or (isinstance(value, str) and value.strip().lower() == "default"):
        return None
    if isinstance(value, Mapping):
        return dict(value)
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, (list, tuple)):
        return list(value)
    text = str(value).strip()
    if "=" in text:
        out = {}
        for item in text.split(","):
            name, _, number = item.partition("=")
            try:
                out[name.strip()] = float(number)
            except ValueError:
                raise InvalidInputError(f"--accel-limits: {item!r} is not joint=value") from None
        return out
    try:
        return float(text)
    except ValueError:
        raise InvalidInputError(f"--accel-limits: {value!r} is not 'default', a number or j1=v1,j2=v2") from None


def _relative_urdf(urdf_path: str, output: str | None) -> str:
    urdf_abs = os.path.abspath(urdf_path)
    if output is None:
        return urdf_abs
    base = os.path.dirname(os.path.abspath(output))
    try:
        common = os.path.commonpath([urdf_abs, base])
    except ValueError:  # another drive (Windows)
        return urdf_abs
    # Relative only within one tree (the repository): a config in /tmp keeps an absolute path.
    if common in ("/", "") or os.path.dirname(common) == "/":
        return urdf_abs
    return os.path.relpath(urdf_abs, base)


def generate_robot_config(urdf_path: str, joints: str | Sequence[str] = "auto",
                          end_effector_link: str | None = None, accel_limits: Any = "default",
                          samples: int = 10000, seed: int = 0, output: str | None = None) -> dict:
    """Build the robot config document (a dict ready for YAML) for ``urdf_path``.

    ``output`` is only used to express the URDF path relative to where the file will be.
    """
    from arm_commander.planning.robot_model import RobotModel
    from arm_commander.planning.scene import PlanningScene

    urdf_path = os.fspath(urdf_path)
    if not os.path.isfile(urdf_path):
        raise InvalidInputError(f"--urdf: {urdf_path!r} does not exist")
    ee = end_effector_link or auto_end_effector(urdf_path)
    if joints == "auto" or joints is None:
        group = chain_joints(urdf_path, ee)
    else:
        group = [j.strip() for j in joints.split(",")] if isinstance(joints, str) else list(joints)
    accel = _parse_accel(accel_limits, group)
    robot = RobotModel.from_urdf(urdf_path, group, ee, accel)
    acm, report = sample_allowed_collisions(robot, samples=samples, seed=seed)
    scene = PlanningScene(robot, acm)
    zero = compute_zero_pose(scene, seed)
    home = compute_home_pose(scene, seed)
    name = ET.parse(urdf_path).getroot().get("name") or os.path.splitext(os.path.basename(urdf_path))[0]

    def pose_dict(q):
        return {j: round(float(v), 6) for j, v in zip(robot.joint_names, q, strict=False)}

    return {
        "config_version": CONFIG_VERSION,
        "robot_name": name,
        "urdf": _relative_urdf(urdf_path, output),
        "base_frame": robot.base_frame,
        "planning_joints": list(robot.joint_names),
        "end_effector_link": robot.end_effector_link,
        "joint_limits": {
            j: {"lower": float(lo), "upper": float(hi), "max_velocity": float(v), "max_acceleration": float(a),
                "acceleration_source": src}
            for j, lo, hi, v, a, src in zip(robot.joint_names, robot.lower, robot.upper, robot.velocity_limits,
                                            robot.acceleration_limits, robot.acceleration_limit_sources, strict=False)},
        "allowed_collisions": {
            "samples": int(report.samples),
            "seed": int(report.seed),
            "checked_link_pairs": int(report.checked_pairs),
            "disabled": acm.to_list(),
        },
        "named_poses": {"home": pose_dict(home), "zero": pose_dict(zero)},
    }


def write_robot_config(document: Mapping, output: str, command: str = "") -> str:
    """Write a config document as YAML with a header saying how it was generated."""
    import yaml

    os.makedirs(os.path.dirname(os.path.abspath(output)) or ".", exist_ok=True)
    header = ["# Robot config generated by arm_commander.planning.setup_assistant "
              f"({datetime.date.today().isoformat()}).",
              "# Regenerate instead of editing by hand" + (f": {command}" if command else ".")]
    text = "\n".join(header) + "\n" + yaml.safe_dump(dict(document), sort_keys=False, default_flow_style=None, width=100)
    tmp = output + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, output)
    return output


# ----------------------------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RobotConfig:
    """A validated robot config (see the module docstring for the file layout).

    Attributes: ``source`` (the file), ``robot_name``, ``urdf_path`` (absolute), ``base_frame``,
    ``joint_names``, ``end_effector_link``, ``lower``/``upper``/``velocity_limits``/
    ``acceleration_limits`` (per planning joint), ``allowed_collisions`` ((a, b, reason), ...),
    ``acm_samples``, ``acm_seed``, ``named_poses`` (name -> tuple in joint order).
    """

    source: str
    robot_name: str
    urdf_path: str
    base_frame: str
    joint_names: Tuple[str, ...]
    end_effector_link: str
    lower: Tuple[float, ...]
    upper: Tuple[float, ...]
    velocity_limits: Tuple[float, ...]
    acceleration_limits: Tuple[float, ...]
    allowed_collisions: Tuple[Tuple[str, str, str], ...]
    acm_samples: int
    acm_seed: int
    named_poses: Mapping[str, Tuple[float, ...]]

    @classmethod
    def load(cls, path: str) -> "RobotConfig":
        """Read and validate a config file; RobotConfigError names file, key path and problem."""
        import yaml

        path = os.fspath(path)
        try:
            with open(path, "r", encoding="utf-8") as fh:
                data = yaml.safe_load(fh)
        except OSError as exc:
            raise RobotConfigError(f"{path}: cannot read: {exc}") from None
        except yaml.YAMLError as exc:
            raise RobotConfigError(f"{path}: not valid YAML: {exc}") from None
        return cls.from_dict(data, path)

    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> "RobotConfig":
        """Validate a parsed document; relative paths resolve against ``source``'s directory."""
        def fail(key: str, problem: str):
            raise RobotConfigError(f"{source}: {key}: {problem}")

        if not isinstance(data, Mapping):
            raise RobotConfigError(f"{source}: the document must be a mapping, got {type(data).__name__}")

        def get(mapping, key, kind, where=None):
            where = where or key
            if key not in mapping:
                fail(where, "missing")
            value = mapping[key]
            if kind is float:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    fail(where, f"expected a finite number, got {value!r}")
                return float(value)
            if kind is int:
                if isinstance(value, bool) or not isinstance(value, int):
                    fail(where, f"expected an integer, got {value!r}")
                return value
            if not isinstance(value, kind):
                fail(where, f"expected {getattr(kind, '__name__', kind)}, got {type(value).__name__} {value!r}")
            return value

        version = get(data, "config_version", int)
        if version != CONFIG_VERSION:
            fail("config_version", f"unsupported version {version} (this library reads {CONFIG_VERSION})")
        name = get(data, "robot_name", str)
        urdf = get(data, "urdf", str)
        base_dir = os.path.dirname(os.path.abspath(source)) if source and not source.startswith("<") else os.getcwd()
        urdf_path = urdf if os.path.isabs(urdf) else os.path.normpath(os.path.join(base_dir, urdf))
        if not os.path.isfile(urdf_path):
            fail("urdf", f"file {urdf_path!r} does not exist")
        try:
            tree = _tree(urdf_path)
        except ModelError as exc:
            fail("urdf", str(exc))
        base_frame = get(data, "base_frame", str)
        if base_frame != tree.root:
            fail("base_frame", f"{base_frame!r} is not the root link of {urdf} ({tree.root!r})")
        joints = get(data, "planning_joints", list)
        if not joints:
            fail("planning_joints", "empty")
        for i, j in enumerate(joints):
            if not isinstance(j, str):
                fail(f"planning_joints[{i}]", f"expected a joint name, got {j!r}")
            if j not in tree.joints:
                fail(f"planning_joints[{i}]", f"unknown joint {j!r} (not in {urdf})")
            if not _movable(tree.joints[j]):
                fail(f"planning_joints[{i}]", f"joint {j!r} is {tree.joints[j].get('type')}, not movable")
        if len(set(joints)) != len(joints):
            fail("planning_joints", f"duplicate joint names in {joints}")
        ee = get(data, "end_effector_link", str)
        if ee not in tree.links:
            fail("end_effector_link", f"unknown link {ee!r} (not in {urdf})")
        limits = get(data, "joint_limits", Mapping)
        lower, upper, vel, acc = [], [], [], []
        for j in joints:
            entry = limits.get(j)
            if not isinstance(entry, Mapping):
                fail(f"joint_limits.{j}", "missing (every planning joint needs lower, upper, max_velocity, max_acceleration)")
            lo = get(entry, "lower", float, f"joint_limits.{j}.lower")
            hi = get(entry, "upper", float, f"joint_limits.{j}.upper")
            if lo > hi:
                fail(f"joint_limits.{j}", f"lower {lo} exceeds upper {hi}")
            v = get(entry, "max_velocity", float, f"joint_limits.{j}.max_velocity")
            a = get(entry, "max_acceleration", float, f"joint_limits.{j}.max_acceleration")
            for key, value in (("max_velocity", v), ("max_acceleration", a)):
                if value <= 0:
                    fail(f"joint_limits.{j}.{key}", f"must be positive, got {value}")
            lower.append(lo), upper.append(hi), vel.append(v), acc.append(a)
        extra = [k for k in limits if k not in joints]
        if extra:
            fail("joint_limits", f"entries for joints that are not planning joints: {extra}")
        acm_doc = get(data, "allowed_collisions", Mapping)
        samples = get(acm_doc, "samples", int, "allowed_collisions.samples")
        seed = get(acm_doc, "seed", int, "allowed_collisions.seed")
        disabled = get(acm_doc, "disabled", list, "allowed_collisions.disabled")
        entries = []
        for i, item in enumerate(disabled):
            where = f"allowed_collisions.disabled[{i}]"
            if not isinstance(item, Mapping):
                fail(where, f"expected a mapping {{link1, link2, reason}}, got {item!r}")
            a = get(item, "link1", str, where + ".link1")
            b = get(item, "link2", str, where + ".link2")
            reason = get(item, "reason", str, where + ".reason")
            for key, link in (("link1", a), ("link2", b)):
                if link not in tree.links:
                    fail(f"{where}.{key}", f"unknown link {link!r} (not in {urdf})")
            if a == b:
                fail(where, f"a link is never checked against itself ({a!r})")
            if reason not in REASONS:
                fail(f"{where}.reason", f"unknown reason {reason!r} (known: {', '.join(REASONS)})")
            entries.append((a, b, reason))
        poses_doc = get(data, "named_poses", Mapping)
        poses = {}
        for pose_name, values in poses_doc.items():
            where = f"named_poses.{pose_name}"
            if not isinstance(values, Mapping):
                fail(where, f"expected a mapping joint -> value, got {values!r}")
            missing = [j for j in joints if j not in values]
            if missing:
                fail(where, f"no value for joints {missing}")
            unknown = [k for k in values if k not in joints]
            if unknown:
                fail(where, f"values for joints that are not planning joints: {unknown}")
            q = []
            for k, j in enumerate(joints):
                v = get(values, j, float, f"{where}.{j}")
                if not lower[k] - 1e-9 <= v <= upper[k] + 1e-9:
                    fail(f"{where}.{j}", f"{v} outside the joint limits [{lower[k]}, {upper[k]}]")
                q.append(v)
            poses[str(pose_name)] = tuple(q)
        return cls(source, name, urdf_path, base_frame, tuple(joints), ee, tuple(lower), tuple(upper), tuple(vel),
                   tuple(acc), tuple(entries), samples, seed, poses)

    def robot_model(self):
        """The RobotModel of the planning group, with the config's limits."""
        from arm_commander.planning.robot_model import RobotModel

        return RobotModel.from_urdf(
            self.urdf_path, list(self.joint_names), self.end_effector_link,
            dict(zip(self.joint_names, self.acceleration_limits, strict=False)),
            velocity_limits=dict(zip(self.joint_names, self.velocity_limits, strict=False)),
            position_limits=dict(zip(self.joint_names, zip(self.lower, self.upper, strict=False), strict=False)))

    def acm(self) -> AllowedCollisionMatrix:
        """The allowed-collision matrix of the robot."""
        return AllowedCollisionMatrix(self.allowed_collisions)

    def named_pose(self, name: str) -> np.ndarray:
        """A named configuration (joint order of ``joint_names``)."""
        try:
            return np.array(self.named_poses[name], dtype=float)
        except KeyError:
            from arm_commander.planning.errors import UnknownNameError

            raise UnknownNameError(f"named pose (in {self.source})", name, tuple(self.named_poses)) from None

    def planning_scene(self, robot=None, backend: str = "coal"):
        """An empty PlanningScene of this robot with the config's ACM."""
        from arm_commander.planning.scene import PlanningScene

        return PlanningScene(robot if robot is not None else self.robot_model(), self.acm(), backend=backend)


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------

def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="setup_assistant", description=(
        "Write the robot config YAML (planning group, limits, sampled allowed-collision matrix, "
        "named poses) that the commander loads, from a URDF."))
    p.add_argument("--urdf", required=True, help="robot URDF file")
    p.add_argument("--joints", default="auto", help="'auto' (root to end-effector) or comma-separated joint names")
    p.add_argument("--end-effector-link", default=None, help="planning end-effector link (default: tip of the chain)")
    p.add_argument("--accel-limits", default="default",
                   help="'default' (velocity / 0.5 s), one value for all joints, or j1=v1,j2=v2")
    p.add_argument("--samples", type=int, default=10000, help="random configurations for the ACM (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the ACM and named-pose sampling")
    p.add_argument("--output", required=True, help="config YAML to write")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the process exit code."""
    args = _parser().parse_args(argv)
    try:
        doc = generate_robot_config(args.urdf, args.joints, args.end_effector_link, args.accel_limits,
                                    args.samples, args.seed, args.output)
        command = "setup_assistant " + " ".join(argv if argv is not None else sys.argv[1:])
        write_robot_config(doc, args.output, command)
        RobotConfig.load(args.output)  # what we wrote must load
    except (InvalidInputError, ModelError) as exc:
        print(f"setup_assistant: {exc}", file=sys.stderr)
        return 2
    disabled = doc["allowed_collisions"]["disabled"]
    counts = {r: sum(1 for d in disabled if d["reason"] == r) for r in REASONS}
    print(f"wrote {args.output}: {len(doc['planning_joints'])} joints, end effector {doc['end_effector_link']}, "
          f"{len(disabled)} disabled link pairs ({', '.join(f'{k} {v}' for k, v in counts.items() if v)}) "
          f"of {doc['allowed_collisions']['checked_link_pairs']}, named poses {', '.join(doc['named_poses'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
