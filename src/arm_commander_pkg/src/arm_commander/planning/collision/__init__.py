"""Collision geometry and the collision backends that check a robot configuration against it.

What lives here:

* the shape descriptions of scene objects (:class:`Box`, :class:`Sphere`, :class:`Cylinder`,
  :class:`Mesh`): small frozen dataclasses, picklable, validated on construction;
* the body descriptions a backend is built from (:class:`WorldBody`, :class:`AttachedBody`);
* the query results (:class:`Contact`, :class:`DistanceResult`);
* two backends with one interface, :class:`CollisionBackend`:
  :class:`CoalBackend` (coal through a Pinocchio ``GeometryModel``, the default) and
  :class:`PyBulletBackend` (a private PyBullet DIRECT client). ``bench/planning.py`` measures
  both on the UR10 in the benchmark cell; the figures and the reason for the default are in
  ``bench/results/planning.json`` and the module docstring of :mod:`.scene`.

Which pairs are checked (both backends): a pair of bodies is checked only if the two bodies can
move relative to each other (they hang on different joints of the reduced model; a pair fixed to
one another can never change its collision state, so checking it would only make every state
invalid or none), and the allowed-collision matrix does not allow it. World objects and
workspace-bound walls are never checked against each other or against robot links that no
planning joint moves (the pedestal).

A backend is a mutable workspace (it owns Pinocchio ``Data``/``GeometryData`` or a PyBullet
client): one per thread or process. The planning scene owns one and rebuilds it on each change.
"""
from __future__ import annotations

from typing import Mapping

from arm_commander.planning.collision.base import CollisionBackend
from arm_commander.planning.collision.coal_backend import CoalBackend
from arm_commander.planning.collision.pybullet_backend import PyBulletBackend
from arm_commander.planning.collision.shapes import (
    AttachedBody,
    Box,
    Contact,
    Cylinder,
    DistanceResult,
    Mesh,
    Shape,
    Sphere,
    WorkspaceBounds,
    WorldBody,
    bound_body_names,
    validate_shape,
)
from arm_commander.planning.errors import UnknownNameError

__all__ = [
    "Box", "Sphere", "Cylinder", "Mesh", "Shape", "validate_shape",
    "WorldBody", "AttachedBody", "WorkspaceBounds", "Contact", "DistanceResult",
    "CollisionBackend", "CoalBackend", "PyBulletBackend", "BACKENDS", "make_backend",
    "bound_body_names",
]




BACKENDS: Mapping[str, type] = {"coal": CoalBackend, "pybullet": PyBulletBackend}


def make_backend(name: str, robot, acm=None) -> CollisionBackend:
    """Instantiate the backend registered under ``name`` ("coal" or "pybullet")."""
    try:
        cls = BACKENDS[name]
    except (KeyError, TypeError):
        raise UnknownNameError("collision backend", name, tuple(BACKENDS)) from None
    return cls(robot, acm)
