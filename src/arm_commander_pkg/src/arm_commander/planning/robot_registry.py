"""Robot configs by name: what ``GeneralCommander('panda_arm')`` / ``GeneralCommander('ur10')`` use.

A robot config (:mod:`.robot_config`) is found by a name in the robot config directories
(default: the workspace's ``config/robots``, then every directory of the environment variable
``ARM_COMMANDER_ROBOT_CONFIGS``, ``:``-separated). A name matches a file when it is

1. the file's name without ``.yaml`` (``ur10_camera``),
2. its ``robot_name`` (``ur10_camera``), or
3. one of its ``moveit_group_names`` (the MoveIt planning-group names the published
   arm_commander was constructed with, e.g. ``manipulator`` for a UR, ``panda_arm``).

An unknown name raises :class:`~.errors.UnknownNameError` listing every known name; two files
claiming one name is an InvalidInputError naming both (no silent choice).
"""
from __future__ import annotations

import os
from typing import Dict, Iterable, List, Optional

from arm_commander.planning.errors import InvalidInputError, UnknownNameError
from arm_commander.validation.config_loader import ConfigError, read_yaml_file
from arm_commander.validation.safe_files import split_dirs

__all__ = ["ROBOT_CONFIGS_ENV", "robot_config_dirs", "robot_config_names", "find_robot_config"]

#: Extra robot config directories (``:``-separated), searched after the workspace's.
ROBOT_CONFIGS_ENV = "ARM_COMMANDER_ROBOT_CONFIGS"
_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), *([os.pardir] * 5)))


def robot_config_dirs(extra: Optional[Iterable[str]] = None) -> List[str]:
    """The searched directories in order: ``extra``, the workspace's config/robots, the env's."""
    dirs = list(extra or []) + [os.path.join(_ROOT, "config", "robots")]
    dirs += split_dirs(os.environ.get(ROBOT_CONFIGS_ENV, ""))
    return [d for d in dict.fromkeys(os.path.abspath(d) for d in dirs) if os.path.isdir(d)]


def _names_of(path: str) -> List[str]:
    """The names a config file answers to (its stem always; robot_name and group names if readable)."""
    names = [os.path.splitext(os.path.basename(path))[0]]
    try:
        doc = read_yaml_file(path, error=ConfigError)
    except ConfigError:
        return names   # an unreadable file still answers to its file name; loading it then says why
    if isinstance(doc, dict):
        if isinstance(doc.get("robot_name"), str):
            names.append(doc["robot_name"])
        groups = doc.get("moveit_group_names")
        if isinstance(groups, list):
            names += [g for g in groups if isinstance(g, str)]
    return list(dict.fromkeys(names))


def robot_config_names(dirs: Optional[Iterable[str]] = None) -> Dict[str, List[str]]:
    """Every known name -> the config files answering to it (normally one)."""
    out: Dict[str, List[str]] = {}
    for d in robot_config_dirs(dirs):
        for entry in sorted(os.listdir(d)):
            path = os.path.join(d, entry)
            if entry.endswith((".yaml", ".yml")) and os.path.isfile(path):
                for name in _names_of(path):
                    out.setdefault(name, []).append(path)
    return out


def find_robot_config(name: str, dirs: Optional[Iterable[str]] = None) -> str:
    """The path of the robot config named ``name`` (see the module docstring)."""
    if not isinstance(name, str) or not name:
        raise InvalidInputError(f"robot name: expected a robot config name, got {name!r}")
    known = robot_config_names(dirs)
    paths = list(dict.fromkeys(known.get(name, [])))
    if not paths:
        raise UnknownNameError("robot config", name, tuple(sorted(known)))
    if len(paths) > 1:
        raise InvalidInputError(f"robot name {name!r} is claimed by several robot configs: {paths}; "
                                "give the config file instead")
    return paths[0]
