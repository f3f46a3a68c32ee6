"""Prefixed robots (ROS-free): one robot config + its URDF -> the same robot with every link and
joint prefixed and placed at a base pose in the cell (several arms on one /tf tree and in one
simulated world), written as a URDF and a robot config next to the others.

    python -m arm_commander.planning.robot_prefix --robot-config config/robots/ur10_camera.yaml \\
        --prefix arm2_ --name arm2 --base-pose 1.5 0 0 0 0 3.141592653589793 \\
        --urdf-out urdf/multi/arm2_ur10_camera.urdf --config-out config/robots/multi/arm2_ur10_camera.yaml

The URDF is :func:`~.urdf_prefix.prefix_urdf` of the config's URDF (the base pose on the joint
from ``world``). The config renames what names links and joints (planning joints, end-effector
link, joint_limits keys, allowed_collisions pairs, named poses' keys, the base frame unless it
is kept) and takes ``robot_name`` = the given name; the end-effector commands (I/O pins) and the
driver's interface names (relative: the arm's namespace makes them per arm) stay as they are;
an explicit ``workspace_bound`` moves with the base (the bounding box of the moved box).

The output is a pure function of the inputs (no dates), so a test can check committed files
against a regeneration (:func:`prefixed_robot_files`).
"""
from __future__ import annotations

import argparse
import copy
import itertools
import os
import sys
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from arm_commander.geometry.transforms import transform_points, xyzrpy_to_matrix
from arm_commander.planning.errors import InvalidInputError, ModelError
from arm_commander.planning.robot_config import RobotConfig
from arm_commander.planning.urdf_prefix import check_prefix, prefix_urdf, prefixed_names
from arm_commander.planning.urdf_tree import parse_urdf_tree
from arm_commander.validation.checks import check_name, finite_vector
from arm_commander.validation.config_loader import read_yaml_file

__all__ = ["prefix_robot_document", "prefixed_robot_files", "write_prefixed_robot", "main"]

_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), *([os.pardir] * 5)))
_IDENTITY = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _shown_path(path: str) -> str:
    """``path`` relative to the workspace when inside it (headers that do not depend on where
    the workspace is checked out), else absolute."""
    path = os.path.abspath(path)
    return os.path.relpath(path, _ROOT) if os.path.commonpath([path, _ROOT]) == _ROOT else path


def _relative(path: str, start_dir: str) -> str:
    return os.path.relpath(os.path.abspath(path), os.path.abspath(start_dir))


def _moved_bound(bound: Mapping[str, Any], base_pose: Sequence[float]) -> Dict[str, list]:
    """The axis-aligned box holding ``bound`` moved by ``base_pose`` (conservative under yaw)."""
    lo, hi = np.asarray(bound["minimum"], float), np.asarray(bound["maximum"], float)
    corners = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    moved = transform_points(xyzrpy_to_matrix(base_pose), corners)
    return {"minimum": [round(float(v), 9) for v in moved.min(axis=0)],
            "maximum": [round(float(v), 9) for v in moved.max(axis=0)]}


def prefix_robot_document(document: Mapping[str, Any], links: Mapping[str, str], joints: Mapping[str, str],
                          name: str, urdf_ref: str, base_pose: Sequence[float] = _IDENTITY) -> Dict[str, Any]:
    """The robot config ``document`` (a parsed, valid config) for the prefixed robot: link and
    joint names through the ``links``/``joints`` rename maps, ``robot_name`` = ``name``,
    ``urdf`` = ``urdf_ref``; see the module docstring for what stays."""
    doc = copy.deepcopy(dict(document))

    def link(n: str) -> str:
        return links.get(n, n)

    def joint(n: str) -> str:
        return joints.get(n, n)

    doc["robot_name"] = name
    doc["urdf"] = urdf_ref
    doc["base_frame"] = link(doc["base_frame"])
    doc["planning_joints"] = [joint(j) for j in doc["planning_joints"]]
    doc["end_effector_link"] = link(doc["end_effector_link"])
    doc["joint_limits"] = {joint(j): v for j, v in doc["joint_limits"].items()}
    acm = doc["allowed_collisions"]
    acm["disabled"] = [{**pair, "link1": link(pair["link1"]), "link2": link(pair["link2"])}
                       for pair in acm.get("disabled") or []]
    doc["named_poses"] = {pose: {joint(j): v for j, v in values.items()}
                          for pose, values in doc["named_poses"].items()}
    if doc.get("workspace_bound"):
        doc["workspace_bound"] = _moved_bound(doc["workspace_bound"], base_pose)
    return doc


def prefixed_robot_files(robot_config: str, prefix: str, name: str, base_pose: Optional[Sequence[float]],
                         urdf_out: str, config_out: str, keep: Sequence[str] = ("world",)) -> Tuple[str, str]:
    """(URDF text, robot config YAML text) of the prefixed robot, as they would be written to
    ``urdf_out`` and ``config_out`` (paths in them are relative to where they are written)."""
    import yaml

    prefix = check_prefix(prefix, "--prefix")
    name = check_name(name, "--name", error=InvalidInputError)
    pose = tuple(float(v) for v in finite_vector(_IDENTITY if base_pose is None else base_pose, 6,
                                                 "--base-pose [x, y, z, roll, pitch, yaw]", error=InvalidInputError))
    source = RobotConfig.load(robot_config)        # the source must be valid before we rename it
    document = read_yaml_file(robot_config, error=InvalidInputError, what="the robot config")
    with open(source.urdf_path, encoding="utf-8") as fh:
        urdf_text = fh.read()
    tree = parse_urdf_tree(urdf_text, source.urdf_path)
    links = prefixed_names(tree.links, prefix, keep)
    joints = prefixed_names(tree.joints, prefix, ())
    out_dir = os.path.dirname(os.path.abspath(urdf_out))
    urdf = prefix_urdf(urdf_text, prefix, pose, keep=keep, urdf_dir=os.path.dirname(source.urdf_path),
                       relative_to=out_dir, robot_name=name)
    pose_text = "[" + ", ".join(f"{v:g}" if v == round(v, 6) else repr(v) for v in pose) + "]"
    command = ("python -m arm_commander.planning.robot_prefix --robot-config " + _shown_path(robot_config)
               + f" --prefix {prefix} --name {name} --base-pose " + " ".join(repr(v) for v in pose)
               + f" --urdf-out {_shown_path(urdf_out)} --config-out {_shown_path(config_out)}")
    origin = (f"{_shown_path(source.urdf_path)} with prefix {prefix!r} at base pose {pose_text} "
              "(x y z roll pitch yaw in world)")
    # No command line in the comment: "--" may not appear in an XML comment.
    urdf = urdf.replace("?>\n", f"?>\n<!-- Generated by arm_commander.planning.robot_prefix from {origin}.\n"
                                f"     Regenerate instead of editing by hand (the command is in the header of\n"
                                f"     {_shown_path(config_out)}). -->\n", 1)
    doc = prefix_robot_document(document, links, joints, name, _relative(urdf_out, os.path.dirname(
        os.path.abspath(config_out))), pose)
    header = (f"# Robot config generated by arm_commander.planning.robot_prefix from {_shown_path(robot_config)}\n"
              f"# ({name}: prefix {prefix!r}, base pose {pose_text}).\n"
              f"# Regenerate instead of editing by hand: {command}\n")
    body = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
    return urdf, header + body


def _write(path: str, text: str) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(path)) or ".", exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)


def write_prefixed_robot(robot_config: str, prefix: str, name: str, base_pose: Optional[Sequence[float]],
                         urdf_out: str, config_out: str, keep: Sequence[str] = ("world",)) -> RobotConfig:
    """Write the prefixed URDF and robot config (:func:`prefixed_robot_files`); the written
    config is loaded back (it must be valid) and returned."""
    urdf, config = prefixed_robot_files(robot_config, prefix, name, base_pose, urdf_out, config_out, keep)
    _write(urdf_out, urdf)
    _write(config_out, config)
    return RobotConfig.load(config_out)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="robot_prefix", description=(
        "Write a robot's URDF and robot config with every link and joint prefixed (like "
        "ur_description's prefix argument) and the robot placed at a base pose under 'world'."))
    p.add_argument("--robot-config", required=True, help="source robot config YAML (its urdf is prefixed)")
    p.add_argument("--prefix", required=True, help="name prefix, e.g. arm2_")
    p.add_argument("--name", required=True, help="robot_name of the written config, e.g. arm2")
    p.add_argument("--base-pose", type=float, nargs=6, default=None, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="the robot's base in the world frame (m, rad; default: the origin)")
    p.add_argument("--keep", default="world", help="comma-separated links left unprefixed (default: world)")
    p.add_argument("--urdf-out", required=True, help="URDF file to write")
    p.add_argument("--config-out", required=True, help="robot config YAML to write")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    """CLI entry point; returns the process exit code."""
    args = _parser().parse_args(argv)
    keep = tuple(k.strip() for k in args.keep.split(",") if k.strip())
    try:
        config = write_prefixed_robot(args.robot_config, args.prefix, args.name, args.base_pose,
                                      args.urdf_out, args.config_out, keep)
    except (InvalidInputError, ModelError, OSError) as exc:
        print(f"robot_prefix: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.urdf_out} and {args.config_out}: {config.robot_name}, joints {', '.join(config.joint_names)}, "
          f"end effector {config.end_effector_link}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
