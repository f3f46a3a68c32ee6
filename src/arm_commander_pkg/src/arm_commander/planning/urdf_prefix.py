"""Prefixed robot descriptions (ROS-free): what ur_description's ``prefix`` argument does to a
xacro, done to a plain URDF, so that several robots share one /tf tree and one simulated world.

:func:`prefix_urdf` renames every link and joint (``base_link`` -> ``arm2_base_link``) and every
reference to them (``<parent>``/``<child>``, ``<mimic joint>``, ``<transmission>`` joints and
actuators, ``<gazebo reference>``), except the kept links (by default the root ``world``, which
all robots of a cell share). The robot's base pose in the cell is composed onto the fixed
joint(s) leaving the kept root, so the simulator, the planner and robot_state_publisher read
one pose from one description. Relative mesh file names are made absolute against the source
URDF's directory (the prefixed file is usually written elsewhere), or written relative to the
output directory (``relative_to``).
"""
from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from typing import Dict, Iterable, Mapping, Optional, Sequence

import numpy as np

from arm_commander.geometry.transforms import matrix_to_xyzrpy, xyzrpy_to_matrix
from arm_commander.planning.errors import InvalidInputError, ModelError
from arm_commander.validation.checks import check_name, finite_vector, short_repr

__all__ = ["prefix_urdf", "check_prefix", "prefixed_names"]

# A prefix makes names that tf2, ROS parameters and URDF parsers all accept: no '/', no spaces.
_PREFIX = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
# File names that are not relative paths: URLs (package://, file://) and absolute paths.
_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*://")


def check_prefix(prefix: object, name: str = "prefix") -> str:
    """``prefix`` if it is "" or a valid name start (letters, digits, '_'; not a digit first);
    InvalidInputError naming the value otherwise."""
    if not isinstance(prefix, str) or (prefix and not _PREFIX.match(prefix)):
        raise InvalidInputError(f"{name}: {short_repr(prefix)} is not a valid name prefix "
                                "(letters, digits and '_', not starting with a digit; e.g. 'arm1_')")
    return prefix


def prefixed_names(names: Iterable[str], prefix: str, keep: Iterable[str] = ("world",)) -> Dict[str, str]:
    """name -> prefixed name for every name not in ``keep``."""
    kept = set(keep)
    return {n: n if n in kept else prefix + n for n in names}


def _parse(urdf_text: str) -> ET.Element:
    if not isinstance(urdf_text, str):
        raise InvalidInputError(f"urdf_text: expected the URDF as a string, got {short_repr(urdf_text)}")
    # Comments are kept: a prefixed URDF still explains its geometry.
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    try:
        root = ET.fromstring(urdf_text, parser=parser)
    except ET.ParseError as exc:
        raise ModelError(f"URDF: not valid XML: {exc}") from exc
    if root.tag != "robot":
        raise ModelError(f"URDF: the document element is <{root.tag}>, not <robot>")
    return root


def _rename(element: ET.Element, attr: str, names: Mapping[str, str]) -> None:
    """Rename ``element``'s attribute ``attr`` through ``names`` (left alone when not in it)."""
    value = element.get(attr)
    if value is not None and value in names:
        element.set(attr, names[value])


def _prefix_attr(element: ET.Element, attr: str, prefix: str) -> None:
    value = element.get(attr)
    if value:
        element.set(attr, prefix + value)


def _rename_references(root: ET.Element, prefix: str, links: Dict[str, str], joints: Dict[str, str]) -> None:
    """Rename every reference to a link or joint below ``root`` (not the definitions); the
    transmissions and their actuators are prefixed too (as ur_description's are)."""
    both = {**links, **joints}
    for element in root.iter():
        if element.tag in ("parent", "child"):
            _rename(element, "link", links)
        elif element.tag == "mimic":
            _rename(element, "joint", joints)
        else:
            _rename(element, "reference", both)       # <gazebo reference="link_or_joint">
    for transmission in root.findall("transmission"):
        _prefix_attr(transmission, "name", prefix)
        for joint in transmission.iter("joint"):
            _rename(joint, "name", joints)
        for actuator in transmission.iter("actuator"):
            _prefix_attr(actuator, "name", prefix)


def _number(value: float) -> str:
    """A compact, exact-enough decimal for an origin (round-off below 1e-12 is written as 0)."""
    value = float(value)
    if abs(value) < 1e-12:
        return "0"
    text = repr(value)
    return text[:-2] if text.endswith(".0") else text


def _compose_base_pose(root: ET.Element, root_link: str, base_pose: Sequence[float], where: str) -> int:
    """Left-multiply ``base_pose`` onto the origin of every joint whose parent is ``root_link``;
    the number of such joints."""
    base = xyzrpy_to_matrix(finite_vector(base_pose, 6, "base_pose [x, y, z, roll, pitch, yaw]",
                                          error=InvalidInputError))
    count = 0
    for joint in root.findall("joint"):
        parent = joint.find("parent")
        if parent is None or parent.get("link") != root_link:
            continue
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        try:
            xyz = [float(v) for v in (origin.get("xyz") or "0 0 0").split()]
            rpy = [float(v) for v in (origin.get("rpy") or "0 0 0").split()]
        except ValueError:
            raise ModelError(f"{where}: joint {joint.get('name')!r}: origin "
                             f"{short_repr(dict(origin.attrib))} is not numeric") from None
        if len(xyz) != 3 or len(rpy) != 3:
            raise ModelError(f"{where}: joint {joint.get('name')!r}: origin {short_repr(dict(origin.attrib))} "
                             "needs 3 values in xyz and rpy")
        pose = matrix_to_xyzrpy(base @ xyzrpy_to_matrix(np.array(xyz + rpy)))
        origin.set("xyz", " ".join(_number(v) for v in pose[:3]))
        origin.set("rpy", " ".join(_number(v) for v in pose[3:]))
        count += 1
    return count


def _resolve_files(root: ET.Element, urdf_dir: Optional[str], relative_to: Optional[str]) -> None:
    """Relative ``filename`` attributes (meshes, textures) -> absolute against ``urdf_dir``, or
    relative to ``relative_to`` when given; URLs and absolute paths are left alone."""
    if urdf_dir is None:
        return
    base = os.path.abspath(urdf_dir)
    for element in root.iter():
        name = element.get("filename")
        if not name or _URL.match(name) or os.path.isabs(name):
            continue
        path = os.path.normpath(os.path.join(base, name))
        element.set("filename", os.path.relpath(path, os.path.abspath(relative_to)) if relative_to else path)


def prefix_urdf(urdf_text: str, prefix: str, base_pose: Optional[Sequence[float]] = None,
                keep: Sequence[str] = ("world",), urdf_dir: Optional[str] = None,
                relative_to: Optional[str] = None, robot_name: Optional[str] = None) -> str:
    """The URDF ``urdf_text`` with every link and joint name prefixed by ``prefix``.

    Links in ``keep`` keep their names (default: the shared root ``world``); every reference to a
    renamed link or joint is renamed with it. ``base_pose`` ([x, y, z, roll, pitch, yaw], m and
    rad) is composed (left-multiplied) onto the origin of the joint(s) whose parent is the kept
    root link: the robot's pose in the cell. Relative mesh file names become absolute against
    ``urdf_dir`` (or, with ``relative_to``, relative to that directory: the output's).
    ``robot_name`` renames the ``<robot>`` (default: unchanged).

    Raises InvalidInputError for a bad prefix or base pose and ModelError for a URDF that is not
    one tree, lacks a kept link, or has no kept root to place the base pose on; each names the
    bad value.
    """
    prefix = check_prefix(prefix)
    root = _parse(urdf_text)
    if any(e.get("name") is None for e in root.findall("link") + root.findall("joint")):
        raise ModelError("URDF: a <link> or <joint> has no name attribute")
    link_names = [str(link.get("name")) for link in root.findall("link")]
    joint_names = [str(joint.get("name")) for joint in root.findall("joint")]
    where = f"URDF {root.get('name')!r}"
    missing = [k for k in keep if k not in link_names]
    if missing:
        raise ModelError(f"{where}: no link {short_repr(missing[0])} to keep unprefixed "
                         f"(links: {short_repr(link_names)})")
    children = {child.get("link") for child in root.iter("child")}
    roots = [n for n in link_names if n not in children]
    if len(roots) != 1:
        raise ModelError(f"{where}: expected one root link, found {roots}")
    links = prefixed_names(link_names, prefix, keep)
    joints = prefixed_names(joint_names, prefix, ())
    if len(set(links.values())) != len(links) or len(set(joints.values())) != len(joints):
        renamed = list(links.values()) + list(joints.values())
        raise ModelError(f"{where}: prefix {prefix!r} makes names clash (or the URDF repeats one): "
                         f"{sorted({n for n in renamed if renamed.count(n) > 1})[:5]}")
    for element in root.findall("link"):
        _rename(element, "name", links)
    for element in root.findall("joint"):
        _rename(element, "name", joints)
    _rename_references(root, prefix, links, joints)
    if base_pose is not None:
        if roots[0] not in keep:
            raise ModelError(f"{where}: the root link {roots[0]!r} is not kept ({short_repr(list(keep))}): "
                             "there is no shared root to place the base pose on (give the URDF a 'world' link)")
        if _compose_base_pose(root, links[roots[0]], base_pose, where) == 0:
            raise ModelError(f"{where}: no joint leaves the root link {roots[0]!r} to carry the base pose")
    _resolve_files(root, urdf_dir, relative_to)
    if robot_name is not None:
        root.set("name", check_name(robot_name, "robot_name", error=InvalidInputError))
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``prefixed_urdf FILE PREFIX [--base-pose x y z r p y] [--keep world] [--robot-name N]``:
    print the prefixed URDF (for ``<param name="robot_description" command="...">``, as xacro
    would); FILE is a path or a package:// / file:// URL. Exit code 2 with the reason on error."""
    import argparse
    import sys

    from arm_commander.validation.package_paths import resolve_resource

    p = argparse.ArgumentParser(prog="prefixed_urdf", description=(
        "Print a URDF with every link and joint prefixed (like ur_description's prefix argument), "
        "placed at a base pose under the kept root link."))
    p.add_argument("file", help="URDF file (path, package:// or file:// URL)")
    p.add_argument("prefix", help="name prefix, e.g. arm2_")
    p.add_argument("--base-pose", type=float, nargs=6, default=None, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="the robot's base under the root link (m, rad; default: unchanged)")
    p.add_argument("--keep", default="world", help="comma-separated links left unprefixed (default: world)")
    p.add_argument("--robot-name", default=None, help="name of the <robot> (default: unchanged)")
    args = p.parse_args(argv)
    try:
        path = resolve_resource(args.file)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        keep = tuple(k.strip() for k in args.keep.split(",") if k.strip())
        out = prefix_urdf(text, args.prefix, args.base_pose, keep=keep, urdf_dir=os.path.dirname(path),
                          robot_name=args.robot_name)
    except (InvalidInputError, ModelError, OSError, ValueError) as exc:
        print(f"prefixed_urdf: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(out)
    return 0
