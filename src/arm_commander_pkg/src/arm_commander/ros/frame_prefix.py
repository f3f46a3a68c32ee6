"""The commander's frame prefix (``~frame_prefix``): several commanders on one /tf tree.

Every frame a commander broadcasts that is not a robot link nor its planning frame (scene
objects, attached objects, custom frames, the cell's frames) goes on /tf and into the
FrameRegistry as ``<prefix><name>``, so two commanders loading the same cell publish
``arm1_table`` and ``arm2_table``, never two ``table``s. Names inside a commander (its API, its
services) stay unprefixed; the ROS client core maps them back (:func:`unprefixed_parents`) and
prefixes them for its tf2 lookups (:func:`tf_name`).

A name is the commander's own when it is one of the broadcast children: a parent that is not
(a robot link, the planning frame) is somebody else's frame and is left alone. The functions
take plain (parent, child, ...) data, so the node and the client apply one rule.
"""
from __future__ import annotations

from typing import Container, Dict, List, Mapping, Sequence, Tuple, TypeVar

__all__ = ["prefixed_frames", "unprefixed_parents", "tf_name"]

T = TypeVar("T")


def prefixed_frames(frames: Sequence[Tuple[str, str, T]], prefix: str) -> List[Tuple[str, str, T]]:
    """(parent, child, transform) as broadcast on /tf: every child prefixed, and every parent
    that is itself one of the children (a frame hanging from an object or a custom frame)."""
    frames = list(frames)
    if not prefix:
        return frames
    own = {child for _, child, _ in frames}
    return [(prefix + parent if parent in own else parent, prefix + child, T_) for parent, child, T_ in frames]


def unprefixed_parents(registry: Mapping[str, str], prefix: str) -> Dict[str, str]:
    """The inverse for a client: {prefixed child: parent} as read from the FrameRegistry ->
    {child: parent} in the commander's own names (a child without the prefix is kept as it is:
    a node without ``frame_prefix`` has nothing to strip)."""
    if not prefix:
        return dict(registry)

    def strip(name: str) -> str:
        return name[len(prefix):] if name.startswith(prefix) else name

    own = set(registry)
    return {strip(child): strip(parent) if parent in own else parent for child, parent in registry.items()}


def tf_name(name: str, own: Container[str], prefix: str) -> str:
    """The /tf name of a frame the commander calls ``name`` (``own``: its frames, unprefixed)."""
    return prefix + name if prefix and name in own else name
