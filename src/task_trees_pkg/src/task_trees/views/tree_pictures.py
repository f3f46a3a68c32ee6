"""A tree's picture set for a screen: the full tree as SVG, one PNG per part at most a given
width (:mod:`task_trees.views.tree_parts`), and an index listing the parts beside the tabulated
view (report 5.5), as HTML (self-contained, relative image links) and as markdown.

Files, for a tree drawn under the name ``<base>`` (see :func:`task_trees.views.display.snapshot`):

* ``<base>.svg``: the whole tree (py_trees' drawing, the same as ``<base>.dot``): zoom in a browser;
* ``<base>.png``: part 0, the top of the tree; ``<base>.partNN.<node>.png``: the other parts;
  ``<base>.partNN.<node>.svg``: every part as SVG, its stubs linking to their parts;
* ``<base>.html``: the parts in order, each stub linking to its part, and the table with the
  status of every node when drawn and the part that draws it;
* ``<base>.md``: links to the pictures, then the table;
* ``<base>.json``: the same for programs (the run report): the parts (picture files, root,
  behaviours) and the table's rows with each node's status and part.
"""
from __future__ import annotations

import html
import json
import os
import struct
import xml.etree.ElementTree as ElementTree
from typing import Callable

import py_trees

from task_trees.views import tabulate, tree_parts


def part_file(base: str, part: tree_parts.Part, fmt: str = "png") -> str:
    """The picture path of a part: part 0's PNG keeps the tree's own name (``<base>.png``)."""
    if part.index == 0 and fmt == "png":
        return base + ".png"
    return f"{base}.part{part.index:02d}.{py_trees.utilities.get_valid_filename(part.root.name)}.{fmt}"


def _links(parts: list[tree_parts.Part], base: str, fmt: str) -> dict:
    """Stub id -> (text naming the part, link target: the part's picture in `fmt`) for part_dot."""
    return {part.root.id: (f"part {part.index:02d}", os.path.basename(part_file(base, part, fmt)))
            for part in parts[1:]}


def write_parts(root: py_trees.behaviour.Behaviour, base: str, max_width_px: float,
                render: Callable[..., str], write: Callable[[str, str], str]) -> dict[str, str]:
    """Split the tree, render each part as PNG and SVG (the SVG's stubs link to their parts)
    and write the index files; the paths by key ("png" for part 0's PNG, "partNN.png" for the
    others', "partNN.svg", "html", "md"). `render(dot, fmt, path)` writes a rendering;
    `write(path, text)` writes a text file."""
    parts = tree_parts.split(root, max_width_px)
    paths: dict[str, str] = {}
    png_links = _links(parts, base, "png")
    svg_links = _links(parts, base, "svg")
    for part in parts:
        key = f"part{part.index:02d}"
        paths["png" if part.index == 0 else key + ".png"] = render(
            tree_parts.part_dot(part, png_links, max_width_px=max_width_px), "png", part_file(base, part))
        paths[key + ".svg"] = render(tree_parts.part_dot(part, svg_links, max_width_px=max_width_px), "svg",
                                     part_file(base, part, "svg"))
    paths["html"] = write(base + ".html", index_html(root, parts, base))
    paths["md"] = write(base + ".md", index_markdown(root, parts, base))
    paths["json"] = write(base + ".json", index_json(root, parts, base, max_width_px))
    _remove_stale_parts(base, set(paths.values()))
    return paths


def _remove_stale_parts(base: str, written: set) -> None:
    """Part pictures of an earlier, larger drawing under the same name would read as current."""
    directory, stem = os.path.split(base)
    for entry in os.scandir(directory or "."):
        if (entry.name.startswith(stem + ".part") and entry.name.endswith((".png", ".svg"))
                and entry.is_file(follow_symlinks=False) and os.path.join(directory, entry.name) not in written):
            os.unlink(entry.path)


def _rel(path: str) -> str:
    return os.path.basename(path)


def index_markdown(root: py_trees.behaviour.Behaviour, parts: list[tree_parts.Part], base: str) -> str:
    """Links to the full SVG and the part pictures, then the table of report 5.5."""
    lines = [f"# {root.name}", "", f"The whole tree: [{_rel(base)}.svg]({_rel(base)}.svg) (zoom in a browser); "
             f"the parts, each at most a screen wide, with the table: [{_rel(base)}.html]({_rel(base)}.html).", "",
             "| Part | Root | Behaviours | Picture | Vector |", "|---|---|---|---|---|"]
    for part in parts:
        picture, vector = _rel(part_file(base, part)), _rel(part_file(base, part, "svg"))
        lines.append(f"| {part.index:02d} | {part.root.name} | {len(part.nodes())} | [{picture}]({picture}) "
                     f"| [{vector}]({vector}) |")
    return "\n".join(lines) + "\n\n## Table\n\n" + tabulate.as_markdown(root)


def index_json(root: py_trees.behaviour.Behaviour, parts: list[tree_parts.Part], base: str,
               max_width_px: float) -> str:
    """The picture set's index for programs: the files, the parts and the table (report 5.5) with
    each node's status when drawn and the part that draws it."""
    part_of = tree_parts.part_of_nodes(parts)
    table = []
    for depth, node in tabulate.walk(root):
        row = tabulate.row_of(node, depth)
        table.append({"depth": depth, "name": row.name, "behaviour_class": row.behaviour_class,
                      "condition": row.condition, "parameters": row.parameters, "status": node.status.name,
                      "part": part_of.get(node.id)})
    return json.dumps({"root": root.name, "max_width_px": max_width_px, "svg": _rel(base) + ".svg",
                       "html": _rel(base) + ".html", "md": _rel(base) + ".md",
                       "parts": [{"index": part.index, "root": part.root.name, "png": _rel(part_file(base, part)),
                                  "svg": _rel(part_file(base, part, "svg")), "behaviours": len(part.nodes())}
                                 for part in parts],
                       "table": table}, indent=1) + "\n"


_CSS = ("body{font-family:sans-serif;margin:1em 2em}img{max-width:100%;border:1px solid #ccc}"
        "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ccc;padding:2px 6px;"
        "text-align:left;vertical-align:top}td.cond{font-family:monospace}")


def index_html(root: py_trees.behaviour.Behaviour, parts: list[tree_parts.Part], base: str) -> str:
    """One page: the parts in order (stubs listed with links), then the table with a status and
    a picture column."""
    esc = html.escape
    name = _rel(base)
    out = ["<!DOCTYPE html>", '<html><head><meta charset="utf-8">', f"<title>{esc(root.name)}</title>",
           f"<style>{_CSS}</style></head><body>", f"<h1>{esc(root.name)}</h1>",
           f'<p>The whole tree: <a href="{esc(name)}.svg">{esc(name)}.svg</a> (zoom in a browser), its dot source '
           f'<a href="{esc(name)}.dot">{esc(name)}.dot</a>. Below, the tree cut into {len(parts)} part(s); a dashed '
           'box is a subtree drawn in the part it names. Then <a href="#table">the table</a>.</p>']
    for part in parts:
        out.append(f'<h2 id="part{part.index:02d}">Part {part.index:02d}: {esc(part.root.name)} '
                   f"({len(part.nodes())} behaviours)</h2>")
        picture, vector = esc(_rel(part_file(base, part))), esc(_rel(part_file(base, part, "svg")))
        out.append(f'<p><a href="{vector}"><img src="{picture}" alt="{esc(part.root.name)}"></a></p>')
        if part.cut:
            cut = {node.id for node in part.cut}
            stubs = ", ".join(f'<a href="#part{p.index:02d}">{esc(p.root.name)}</a>' for p in parts if p.root.id in cut)
            out.append(f"<p>Continues in: {stubs}</p>")
    out.append('<h2 id="table">Table</h2>')
    out.append(_table_html(root, tree_parts.part_of_nodes(parts)))
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def _table_html(root: py_trees.behaviour.Behaviour, part_of: dict) -> str:
    esc = html.escape
    heads = (*tabulate.HEADERS, "Status", "Picture")
    rows = ["<table>", "<tr>" + "".join(f"<th>{esc(h)}</th>" for h in heads) + "</tr>"]
    for depth, node in tabulate.walk(root):
        row = tabulate.row_of(node, depth)
        index = part_of.get(node.id)
        link = f'<a href="#part{index:02d}">part {index:02d}</a>' if index is not None else ""
        rows.append(f'<tr><td style="padding-left:{0.4 + 1.2 * depth:.1f}em">{esc(row.name)}</td>'
                    f"<td>{esc(row.behaviour_class)}</td><td class=\"cond\">{esc(row.condition)}</td>"
                    f"<td class=\"cond\">{esc(row.parameters)}</td><td>{esc(node.status.name)}</td>"
                    f"<td>{link}</td></tr>")
    rows.append("</table>")
    return "\n".join(rows)


# -- reading a picture set back ----------------------------------------------------------------
def png_size(path: str) -> tuple[int, int]:
    """(width, height) in pixels from a PNG's header (its IHDR chunk)."""
    with open(path, "rb") as f:
        head = f.read(24)
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise ValueError(f"{path}: not a PNG file")
    width, height = struct.unpack(">II", head[16:24])
    return int(width), int(height)


def svg_texts(path: str) -> list[str]:
    """The text lines drawn in an SVG file (ElementTree raises on a file that does not parse)."""
    root = ElementTree.parse(path).getroot()
    return [element.text for element in root.iter() if element.tag.endswith("}text") and element.text]


def drawn_in_parts(paths: dict[str, str]) -> set[str]:
    """Every text drawn in the part SVGs of a snapshot (its ``partNN...svg`` keys)."""
    drawn: set[str] = set()
    for key, path in paths.items():
        if key.startswith("part") and key.endswith(".svg"):
            drawn.update(svg_texts(path))
    return drawn


def check(paths: dict[str, str], root: py_trees.behaviour.Behaviour, max_width_px: float) -> list[str]:
    """What is wrong with a picture set written by write_parts/snapshot for `root` (empty: none):
    a PNG wider than `max_width_px`, an SVG that does not parse, a behaviour drawn in no part's
    SVG, a part missing from the html index."""
    problems = []
    for key, path in sorted(paths.items()):
        if path.endswith(".png") and png_size(path)[0] > max_width_px:
            problems.append(f"{key}: {path} is {png_size(path)[0]} px wide (> {max_width_px:g})")
    drawn: set = set()
    for key, path in sorted(paths.items()):
        if path.endswith(".svg"):
            try:
                texts = svg_texts(path)
            except ElementTree.ParseError as exc:
                problems.append(f"{key}: {path} does not parse: {exc}")
                continue
            if key.startswith("part"):
                drawn.update(texts)
    missing = sorted({node.name for _, node in tabulate.walk(root)} - drawn)
    if missing:
        problems.append(f"behaviours in no part picture: {missing}")
    with open(paths["html"], encoding="utf-8") as f:
        page = f.read()
    for key, path in sorted(paths.items()):
        if key.startswith("part") or key == "png":
            if os.path.basename(path) not in page:
                problems.append(f"{key}: {os.path.basename(path)} is not in {paths['html']}")
    return problems
