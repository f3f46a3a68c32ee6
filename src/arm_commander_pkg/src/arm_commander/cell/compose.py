"""One world of several cells: `compose_cells` and the cell factory ``arm_commander.cell.compose:cell_description``.

A work cell where two applications stand side by side (a fixture at one arm, a belt at another)
is the union of their descriptions, each made by its own factory: every frame, object, sim
plug-in and extra of every part, under the one root. Nothing is moved: each part places its own
frames in the root frame (its config says where). Names must not clash across parts (a frame,
an object, an extras key): the error names the name and both parts, and ``exclude`` drops a
part's objects that another part has too (the floor).

The factory's argument is the path of a composition YAML::

    parts:
      - cell: belt_app.cell:cell_description       # a 'module:function' factory or a description YAML
        arg: belt_cell.yaml#ur10_suction           # the factory's argument; a relative YAML path in it
                                                   # is relative to this file
        exclude: [floor]                           # objects of this part left out (each must exist)
      - cell: other.cell:cell_description
        arg: other_cell.yaml
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Sequence, Tuple, Union

from arm_commander.cell.description import CellDescription
from arm_commander.cell.loader import CellDescriptionError, resolve_cell
from arm_commander.validation.checks import short_repr
from arm_commander.validation.config_loader import from_mapping, read_yaml_file

__all__ = ["CellPart", "compose_cells", "load_composition", "cell_description"]


@dataclass(frozen=True)
class CellPart:
    """One part of a composition: its description and the names of its objects left out."""

    cell: CellDescription
    exclude: Tuple[str, ...] = ()


def _owner(owners: Dict[str, str], kind: str, name: str, source: str) -> None:
    if name in owners:
        fix = "exclude it from one part" if kind == "object" else "rename it in one part"
        raise CellDescriptionError(f"composed cell: {kind} {name!r} is in both {owners[name]} and {source} ({fix})")
    owners[name] = source


def compose_cells(parts: Sequence[CellPart], source: str = "<composed>") -> CellDescription:
    """The union of the parts' descriptions (see the module docstring). Raises
    CellDescriptionError for no part, different roots, an unknown excluded object or a clash."""
    if not parts:
        raise CellDescriptionError(f"{source}: no parts to compose")
    root = parts[0].cell.root
    frames: Dict[str, str] = {root: "the root"}
    objects: Dict[str, str] = {}
    extras_owner: Dict[str, str] = {}
    all_frames: List[Any] = []
    all_objects: List[Any] = []
    plugins: List[str] = []
    extras: Dict[str, Any] = {}
    for part in parts:
        cell = part.cell
        if cell.root != root:
            raise CellDescriptionError(f"{source}: {cell.source} has root frame {cell.root!r}, "
                                       f"{parts[0].cell.source} has {root!r} (one world, one root)")
        names = {o.name for o in cell.objects}
        unknown = [n for n in part.exclude if n not in names]
        if unknown:
            raise CellDescriptionError(f"{source}: exclude {unknown} of {cell.source}: no such object "
                                       f"(objects: {sorted(names)})")
        for frame in cell.frames:
            _owner(frames, "frame", frame.name, cell.source)
            all_frames.append(frame)
        for obj in cell.objects:
            if obj.name in part.exclude:
                continue
            _owner(objects, "object", obj.name, cell.source)
            all_objects.append(obj)
        for key, value in cell.extras.items():
            _owner(extras_owner, "extras key", key, cell.source)
            extras[key] = value
        plugins += [p for p in cell.sim_plugins if p not in plugins]
    clash = sorted(set(frames) & set(objects))
    if clash:  # the commander keeps frame and object names apart
        raise CellDescriptionError(f"{source}: {clash} name both a frame and an object")
    try:
        return CellDescription(root, tuple(all_frames), tuple(all_objects), tuple(plugins), extras, source)
    except ValueError as exc:
        raise CellDescriptionError(f"{source}: {exc}") from None


@dataclass(frozen=True)
class _PartSpec:
    cell: str
    arg: str = ""
    exclude: Tuple[str, ...] = ()


@dataclass(frozen=True)
class _CompositionSpec:
    parts: Tuple[_PartSpec, ...]


def _relative_to(arg: str, base: Path) -> str:
    """`arg` with a relative YAML path (before an optional ``#...``) made absolute against `base`."""
    path, hash_, rest = arg.partition("#")
    if path.endswith((".yaml", ".yml")) and not os.path.isabs(path):
        path = str(base / path)
    return path + hash_ + rest


def load_composition(path: Union[str, Path]) -> CellDescription:
    """The composed description of a composition YAML (see the module docstring); errors name the
    file and the part."""
    path = Path(path)
    data = read_yaml_file(path, error=CellDescriptionError, what="cell composition")
    spec = from_mapping(_CompositionSpec, data, source=str(path), error=CellDescriptionError)
    parts = []
    for i, part in enumerate(spec.parts):
        cell = part.cell if ":" in part.cell and not part.cell.endswith((".yaml", ".yml")) \
            else _relative_to(part.cell, path.parent)
        try:
            description = resolve_cell(cell, _relative_to(part.arg, path.parent))
        except (CellDescriptionError, KeyError) as exc:
            raise CellDescriptionError(f"{path}: parts[{i}] ({short_repr(part.cell)}): {exc}") from None
        if description is None:
            raise CellDescriptionError(f"{path}: parts[{i}]: cell {short_repr(part.cell)} names no description")
        parts.append(CellPart(description, tuple(part.exclude)))
    return compose_cells(parts, source=str(path))


def cell_description(arg: str) -> CellDescription:
    """The cell factory: the composition of the YAML at `arg` (see the module docstring)."""
    if not arg:
        raise CellDescriptionError("arm_commander.cell.compose:cell_description: expected the path of a "
                                   "composition YAML as its argument")
    return load_composition(arg)
