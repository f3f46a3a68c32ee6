"""The perception configuration of a pick-and-place cell: the belt's rectangle and height and
the object kinds come from the cell's YAML (``config/pickplace_cell.yaml``: ``frame``,
``robots.<name>.belt_y/belt_top_z``, ``belt.x_start/length/width``, ``spawn.kinds``,
``spawn.colours``), the detector's and tracker's tuning from an optional perception YAML
(``config/pickplace_perception.yaml``: ``detector`` keys other than belt/object_types, ``tracker``).

So the camera looks for what the cell spawns where the cell puts its belt, whatever the robot.
"""
from __future__ import annotations

from typing import Any, Dict, Mapping, Optional

from arm_commander.validation.checks import short_repr
from arm_commander.validation.config_loader import ConfigError, read_yaml_file
from pickplace.perception.config import PerceptionConfig, perception_config_from_mapping

__all__ = ["perception_config_for_cell"]


def _section(data: Any, key: str, source: str) -> Mapping[str, Any]:
    value = data.get(key) if isinstance(data, Mapping) else None
    if not isinstance(value, Mapping):
        raise ConfigError(f"{source}: {key}: expected a mapping, got {short_repr(value)}")
    return value


def _cell_part(cell: Mapping[str, Any], robot: Optional[str], source: str) -> Dict[str, Any]:
    robots = _section(cell, "robots", source)
    name = str(robot or cell.get("default_robot"))
    if name not in robots:
        raise ConfigError(f"{source}: robots: no entry {short_repr(name)} (known: {', '.join(sorted(robots))})")
    placement = robots[name]
    belt = _section(cell, "belt", source)
    spawn = _section(cell, "spawn", source)
    try:
        x0, length, width = float(belt["x_start"]), float(belt["length"]), float(belt["width"])
        y, z = float(placement["belt_y"]), float(placement["belt_top_z"])
        kinds = [{"shape": k["shape"], "size": list(k["size"])} for k in spawn.get("kinds", [])]
        palette = {str(n): [int(round(255 * float(c))) for c in rgba[:3]]
                   for n, rgba in dict(spawn.get("colours", {})).items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: belt / robots.{name} / spawn: missing or malformed {exc}") from None
    for kind in kinds:   # the detector wants length >= width
        kind["size"][:2] = sorted(kind["size"][:2], reverse=True)
    out: Dict[str, Any] = {"belt": {"frame": str(cell.get("frame", "world")), "z": z, "x_min": x0,
                                    "x_max": x0 + length, "y_min": y - width / 2.0, "y_max": y + width / 2.0},
                           "object_types": kinds}
    if palette:
        out["palette"] = palette
    return out


def perception_config_for_cell(cell_yaml: str, robot: Optional[str] = None,
                               tuning_yaml: Optional[str] = None) -> PerceptionConfig:
    """The PerceptionConfig for the cell in `cell_yaml` as placed for `robot` (its
    ``default_robot`` when None), tuned by `tuning_yaml` (ConfigError naming file and key)."""
    cell = read_yaml_file(cell_yaml, what="cell config")
    if not isinstance(cell, Mapping):
        raise ConfigError(f"{cell_yaml}: expected a mapping, got {short_repr(cell)}")
    tuning: Mapping[str, Any] = {}
    if tuning_yaml:
        tuning = read_yaml_file(tuning_yaml, what="perception config") or {}
        if not isinstance(tuning, Mapping):
            raise ConfigError(f"{tuning_yaml}: expected a mapping, got {short_repr(tuning)}")
    detector = dict(tuning.get("detector") or {})
    for key in ("belt", "object_types"):
        if key in detector:
            raise ConfigError(f"{tuning_yaml}: detector.{key}: comes from the cell ({cell_yaml}), not here")
    detector.update(_cell_part(cell, robot, str(cell_yaml)))
    data = {"detector": detector}
    if "tracker" in tuning:
        data["tracker"] = tuning["tracker"]
    unknown = sorted(set(tuning) - {"detector", "tracker"})
    if unknown:
        raise ConfigError(f"{tuning_yaml}: unknown key(s) {', '.join(map(str, unknown))} (known: detector, tracker)")
    return perception_config_from_mapping(data, source=f"{tuning_yaml or cell_yaml}")
