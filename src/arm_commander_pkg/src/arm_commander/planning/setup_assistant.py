"""Setup assistant: from a URDF to the robot config YAML the commander loads (MoveIt's idea,
without SRDF and without a GUI); :mod:`.robot_config` loads the file.

The generated config holds everything that makes "a new arm is a config change" true:

* ``urdf``: the robot description, relative to the config file's directory when possible;
* ``planning_joints`` and ``end_effector_link`` (``auto``: the movable joints from the root to
  the end-effector; the end-effector is the tip of the serial chain, see :func:`auto_end_effector`);
* ``joint_limits``: position and velocity limits from the URDF, acceleration limits from
  ``--accel-limits`` (default: the robot model's default policy, velocity / 0.5 s);
* ``allowed_collisions``: the ACM sampled as in :mod:`.acm`, each disabled pair with its reason
  (adjacent / always / never) and the sample count and seed that produced it;
* ``named_poses``: ``zero`` (all zeros, or the nearest collision-free configuration) and ``home``
  (see :func:`compute_home_pose`), both collision-free under the sampled ACM and at least
  :data:`POSE_LIMIT_MARGIN` inside the joint limits;
* ``default_velocity_scaling`` / ``default_acceleration_scaling``: 0.1, MoveIt's conservative
  default, what a GeneralCommander starts with (edit it for a faster arm).

Hand-written keys (:data:`KEPT_KEYS`: ``end_effector_commands``, the end-effector's I/O wiring)
are added to the generated file by hand; regenerating a config keeps them from the file it
overwrites.

Command line (``rosrun arm_commander_pkg setup_assistant`` or ``python -m
arm_commander.planning.setup_assistant``)::

    setup_assistant --urdf urdf/my_robot.urdf --end-effector-link ee_tip \\
        --output config/robots/my_robot.yaml [--joints auto|j1,j2,...] \\
        [--accel-limits default|<value>|j1=v1,j2=v2] [--samples 10000] [--seed 0]
"""
from __future__ import annotations

import argparse
import datetime
import math
import os
import sys
import xml.etree.ElementTree as ET
from typing import Any, Mapping, Sequence

import numpy as np

from arm_commander.planning.acm import REASONS, sample_allowed_collisions
from arm_commander.planning.errors import InvalidInputError, ModelError, UnknownNameError
from arm_commander.planning.robot_config import CONFIG_VERSION, RobotConfig, RobotConfigError
from arm_commander.planning.urdf_tree import UrdfTree, attribute, movable, read_urdf_tree
from arm_commander.validation.planning_limits import DEFAULT_SCALING

__all__ = ["RobotConfig", "RobotConfigError", "generate_robot_config", "write_robot_config",
           "auto_end_effector", "chain_joints", "compute_home_pose", "compute_zero_pose", "main",
           "CONFIG_VERSION", "POSE_LIMIT_MARGIN", "inner_limits"]


# ----------------------------------------------------------------------------------------------
# URDF structure
# ----------------------------------------------------------------------------------------------

def _has_movable_below(tree: UrdfTree, link: str) -> bool:
    stack = [link]
    while stack:
        for j in tree.children.get(stack.pop(), ()):
            if movable(j):
                return True
            stack.append(tree.child_link(j))
    return False


def auto_end_effector(urdf_path: str) -> str:
    """The tip of the URDF's serial chain.

    Walk down from the root while exactly one child subtree contains movable joints. Where
    none does (the last moving link) or several do (a hand with fingers), stop; then if the
    fixed-joint subtree below has exactly one leaf link (e.g. a tool or grasp frame) that leaf
    is the end-effector, otherwise the link where the walk stopped.
    """
    tree = read_urdf_tree(urdf_path)
    link = tree.root
    while True:
        moving = [j for j in tree.children.get(link, ()) if movable(j) or _has_movable_below(tree, tree.child_link(j))]
        if len(moving) != 1:
            break
        link = tree.child_link(moving[0])
    leaves: list[str] = []
    stack = [j for j in tree.children.get(link, ())
             if not movable(j) and not _has_movable_below(tree, tree.child_link(j))]
    while stack:
        child = tree.child_link(stack.pop())
        below = tree.children.get(child, ())
        if not below:
            leaves.append(child)
        stack.extend(below)
    return leaves[0] if len(leaves) == 1 else link


def chain_joints(urdf_path: str, end_effector_link: str) -> list[str]:
    """Movable joints from the root to ``end_effector_link``, root first."""
    tree = read_urdf_tree(urdf_path)
    if end_effector_link not in tree.links:
        raise UnknownNameError(f"link (end effector) of {urdf_path}", end_effector_link, tree.links)
    out: list[str] = []
    link = end_effector_link
    while link in tree.parent_joint:
        joint = tree.parent_joint[link]
        if movable(joint):
            out.append(attribute(joint, "", "name", urdf_path))
        link = tree.parent_link(joint)
    if not out:
        raise ModelError(f"{urdf_path}: no movable joint between the root and {end_effector_link!r}")
    return out[::-1]


# ----------------------------------------------------------------------------------------------
# Named poses
# ----------------------------------------------------------------------------------------------

#: [rad or m] generated poses keep this far inside the joint limits (at most a quarter of the
#: range): an arm sent to a pose on a limit rests a hair past it.
POSE_LIMIT_MARGIN = 0.01


def inner_limits(robot) -> tuple[np.ndarray, np.ndarray]:
    """The joint limits shrunk by :data:`POSE_LIMIT_MARGIN` (where generated poses lie)."""
    margin = np.minimum(POSE_LIMIT_MARGIN, 0.25 * (robot.upper - robot.lower))
    return robot.lower + margin, robot.upper - margin


def _nearest_valid(scene, q0: np.ndarray, rng: np.random.Generator, tries: int = 4000) -> np.ndarray:
    """q0 if valid; else the first valid configuration found moving one joint at a time by
    growing amounts (the smallest change that frees the pose), then random nearby samples;
    all within :func:`inner_limits`."""
    robot = scene.robot
    lower, upper = inner_limits(robot)
    q0 = np.clip(q0, lower, upper)
    if scene.is_state_valid(q0):
        return q0
    for step in np.linspace(0.05, math.pi, 63):
        for i in range(robot.nq):
            for sign in (1.0, -1.0):
                q = q0.copy()
                q[i] = np.clip(q[i] + sign * step, lower[i], upper[i])
                if scene.is_state_valid(q):
                    return q
    span = robot.upper - robot.lower
    for k in range(tries):
        radius = 0.02 + 0.5 * k / tries
        q = np.clip(q0 + rng.uniform(-1, 1, robot.nq) * radius * span, lower, upper)
        if scene.is_state_valid(q):
            return q
    raise ModelError("no collision-free configuration found near " + str(np.round(q0, 3).tolist()))


def compute_zero_pose(scene, seed: int = 0) -> np.ndarray:
    """All joints at 0 (clipped into :func:`inner_limits`), or the nearest collision-free configuration."""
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
        # What a commander starts with (MoveIt's setup assistant writes 0.1 into joint_limits.yaml).
        "default_velocity_scaling": DEFAULT_SCALING,
        "default_acceleration_scaling": DEFAULT_SCALING,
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


#: Keys of a robot config written by hand, not generated: regenerating the file keeps them.
KEPT_KEYS = ("end_effector_commands",)


def kept_keys(output: str) -> dict:
    """The hand-written keys (:data:`KEPT_KEYS`) of the config already at ``output`` ({} when
    there is none); InvalidInputError naming the file when it cannot be read."""
    from arm_commander.validation.config_loader import read_yaml_file

    if not os.path.exists(output):
        return {}
    previous = read_yaml_file(output, error=InvalidInputError, what="the robot config being regenerated")
    if not isinstance(previous, Mapping):
        return {}
    return {key: previous[key] for key in KEPT_KEYS if key in previous}


def write_robot_config(document: Mapping, output: str, command: str = "") -> str:
    """Write a config document as YAML with a header saying how it was generated."""
    import yaml

    os.makedirs(os.path.dirname(os.path.abspath(output)) or ".", exist_ok=True)
    header = ["# Robot config generated by arm_commander.planning.setup_assistant "
              f"({datetime.date.today().isoformat()}).",
              "# Regenerate instead of editing by hand" + (f": {command}" if command else ".")]
    body = yaml.safe_dump(dict(document), sort_keys=False, default_flow_style=None, width=100)
    text = "\n".join(header) + "\n" + body
    tmp = output + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, output)
    return output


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
    p.add_argument("--group-names", default="", help="comma-separated MoveIt planning-group names this robot "
                   "answers to (GeneralCommander('<name>'), e.g. manipulator or panda_arm)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the process exit code."""
    args = _parser().parse_args(argv)
    try:
        doc = generate_robot_config(args.urdf, args.joints, args.end_effector_link, args.accel_limits,
                                    args.samples, args.seed, args.output)
        groups = [g.strip() for g in args.group_names.split(",") if g.strip()]
        if groups:
            doc["moveit_group_names"] = groups
        doc.update(kept_keys(args.output))   # e.g. the end-effector commands wired by hand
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
