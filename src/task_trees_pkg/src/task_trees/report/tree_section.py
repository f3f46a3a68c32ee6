"""The run report's behaviour-tree section: the tree pictures the task server drew for the run
(``<run>/tree/``: one PNG per part at most a screen wide, the whole tree as SVG) and the tabulated
view of report 5.5, read from the picture set's index (``<root>.json``, written by
:func:`task_trees.views.tree_pictures.write_parts`)."""
from __future__ import annotations

import json
import pathlib
from typing import Any, List, Optional, Sequence

from task_trees.report.plugins import Plot, Section

__all__ = ["tree_section", "tree_indexes", "TITLE"]

TITLE = "Behaviour tree"
HEADER = ["behaviour", "class", "condition", "parameters", "status when drawn", "part"]


def tree_indexes(run_dir: Optional[pathlib.Path], namespace: str = "") -> List[pathlib.Path]:
    """The picture-set indexes of a run folder: ``tree/*.json`` (an arm of a multi-arm run: its
    ``<namespace>/tree/`` first)."""
    if run_dir is None:
        return []
    folders = [run_dir / namespace.strip("/") / "tree"] if namespace.strip("/") else []
    folders.append(run_dir / "tree")
    for folder in folders:
        found = sorted(p for p in folder.glob("*.json") if p.is_file())
        if found:
            return found
    return []


def _rows(index: dict) -> List[List[Any]]:
    rows: List[List[Any]] = [HEADER]
    for row in index.get("table", []):
        part = row.get("part")
        rows.append([". " * int(row.get("depth", 0)) + str(row.get("name", "")), row.get("behaviour_class", ""),
                     row.get("condition", ""), row.get("parameters", ""), row.get("status", ""),
                     "" if part is None else f"{int(part):02d}"])
    return rows


def tree_section(run_dir: Optional[pathlib.Path], namespace: str = "",
                 indexes: Sequence[pathlib.Path] = ()) -> Section:
    """The section (empty, saying why, when the run left no tree pictures)."""
    paths = list(indexes) or tree_indexes(run_dir, namespace)
    if not paths:
        where = run_dir / "tree" if run_dir is not None else "the run folder (a bag alone was given)"
        return Section(TITLE, text=f"No tree pictures in {where}: the task server's snapshot_dir was not set "
                                   "for this run.", empty=True)
    section = Section(TITLE)
    texts = []
    for path in paths:
        try:
            index = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            texts.append(f"{path.name}: unreadable ({exc})")
            continue
        folder = path.parent
        for part in index.get("parts", []):
            picture = folder / str(part.get("png", ""))
            if picture.is_file():
                section.plots.append(Plot(str(picture), {"behaviours": int(part.get("behaviours", 0))},
                                          f"part {int(part.get('index', 0)):02d}: {part.get('root', '')}"))
        section.table = (section.table or []) + _rows(index)
        texts.append(f"{index.get('root', path.stem)}: {len(index.get('parts', []))} part(s), each at most "
                     f"{index.get('max_width_px', '?')} px wide; the whole tree in "
                     f"{folder.name}/{index.get('svg', '')}, the parts with links in "
                     f"{folder.name}/{index.get('html', '')}")
    section.text = "; ".join(texts) + ". The table is the tabulated view of the tree (report 5.5)."
    section.empty = not section.plots and not section.table
    return section
