"""The kinematic tree of a URDF (joints, links, root) as read by the robot config and the setup
assistant, without building a Pinocchio model."""
from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from typing import Mapping, Tuple

from arm_commander.planning.errors import ModelError

__all__ = ["UrdfTree", "read_urdf_tree", "parse_urdf_tree", "urdf_tree_of", "movable", "attribute"]


def attribute(element: ET.Element | None, tag: str, name: str, urdf_path: str) -> str:
    """The ``name`` attribute of ``element``'s child ``tag`` (or of ``element`` itself when
    ``tag`` is ""); ModelError naming the file when it is absent."""
    node = element if not tag or element is None else element.find(tag)
    value = node.get(name) if node is not None else None
    if value is None:
        where = f"<{tag}> of " if tag else ""
        owner = element.get("name", "?") if element is not None else "?"
        raise ModelError(f"{urdf_path}: {where}{owner!r} has no {name!r} attribute")
    return value


@dataclasses.dataclass(frozen=True)
class UrdfTree:
    """Joints by name, the joints leaving and entering each link, the root link and all links."""

    joints: Mapping[str, ET.Element]
    children: Mapping[str, Tuple[ET.Element, ...]]
    parent_joint: Mapping[str, ET.Element]
    root: str
    links: Tuple[str, ...]
    path: str = ""

    def child_link(self, joint: ET.Element) -> str:
        """The child link of ``joint``."""
        return attribute(joint, "child", "link", self.path)

    def parent_link(self, joint: ET.Element) -> str:
        """The parent link of ``joint``."""
        return attribute(joint, "parent", "link", self.path)


def read_urdf_tree(urdf_path: str) -> UrdfTree:
    """The tree of the URDF at ``urdf_path``; ModelError if unreadable or not one tree."""
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"cannot read URDF {urdf_path!r}: {exc}") from exc
    return urdf_tree_of(root, urdf_path)


def parse_urdf_tree(urdf_text: str, where: str = "<urdf string>") -> UrdfTree:
    """The tree of a URDF document given as text (e.g. the robot_description parameter);
    ``where`` names it in errors. ModelError if not XML or not one tree."""
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ModelError(f"{where}: not valid XML: {exc}") from exc
    return urdf_tree_of(root, where)


def urdf_tree_of(root: ET.Element, urdf_path: str) -> UrdfTree:
    """The tree of a parsed URDF ``<robot>`` element (``urdf_path`` names it in errors)."""
    joints = {attribute(j, "", "name", urdf_path): j for j in root.findall("joint")}
    children: dict[str, list] = {}
    parent_joint = {}
    for j in joints.values():
        children.setdefault(attribute(j, "parent", "link", urdf_path), []).append(j)
        parent_joint[attribute(j, "child", "link", urdf_path)] = j
    links = tuple(attribute(link, "", "name", urdf_path) for link in root.findall("link"))
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        raise ModelError(f"{urdf_path}: expected one root link, found {roots}")
    return UrdfTree(joints, {k: tuple(v) for k, v in children.items()}, parent_joint, roots[0], links, urdf_path)


def movable(joint: ET.Element) -> bool:
    """Whether a joint can be a planning joint (revolute, continuous, prismatic)."""
    return joint.get("type") not in ("fixed", "floating", "planar")
