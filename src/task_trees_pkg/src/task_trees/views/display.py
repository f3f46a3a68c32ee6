"""Pictures of a tree: graphviz dot text, a PNG or SVG rendered with `dot`, an ascii tree, and a
snapshot that writes them beside the tabulated view (with a width bound: the full tree as SVG and
PNGs of parts a screen wide, :mod:`task_trees.views.tree_pictures`)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from typing import Optional

import py_trees

from arm_commander.validation.safe_files import atomic_write
from task_trees.views import tabulate, tree_pictures


def dot_text(root: py_trees.behaviour.Behaviour, *, with_qualified_names: bool = True) -> str:
    """The graphviz dot source of the tree (py_trees.display.dot_tree)."""
    graph = py_trees.display.dot_tree(root, with_qualified_names=with_qualified_names)
    return graph.to_string()


def ascii_tree(root: py_trees.behaviour.Behaviour, *, show_status: bool = False) -> str:
    """The tree as ascii art (py_trees.display.ascii_tree)."""
    return py_trees.display.ascii_tree(root, show_status=show_status)


def render_png(dot_source: str, path: str, *, timeout: float = 60.0) -> str:
    """Render dot source to a PNG file with graphviz `dot` (bounded by `timeout` s). Returns path.
    The image goes through `dot`'s stdout and is written atomically (never through a symlink)."""
    return render(dot_source, "png", path, timeout=timeout)


def render(dot_source: str, fmt: str, path: str, *, timeout: float = 60.0) -> str:
    """Render dot source to `path` in Graphviz output format `fmt` ("png", "svg"), as render_png."""
    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError(f"graphviz 'dot' is not on PATH; cannot render a {fmt.upper()}")
    proc = subprocess.run([dot, f"-T{fmt}"], input=dot_source.encode(), capture_output=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"dot -T{fmt} failed ({proc.returncode}): {proc.stderr.decode(errors='replace')[:500]}")
    return _write(path, proc.stdout)


def _write(path: str, data) -> str:
    """Atomic write of one snapshot file: a previous regular file is replaced, a symlink, FIFO
    or directory in its place is refused (the snapshot directory is configured, the names are
    the tree's)."""
    return atomic_write(path, data, overwrite=True, what="tree snapshot file", error=RuntimeError)


def snapshot(root: py_trees.behaviour.Behaviour, directory: str, name: Optional[str] = None, *,
             png: bool = True, max_width: Optional[float] = None) -> dict[str, str]:
    """Write <name>.dot, <name>.png (if `png`), <name>.txt (ascii tree) and <name>.md (table) to
    `directory`. Returns the paths by extension.

    Without `max_width` <name>.png is the whole tree however wide. With it (and `png`) the
    pictures are made for a screen: <name>.svg is the whole tree, <name>.png the top part and
    <name>.partNN.<node>.png the other parts, each at most `max_width` px wide; <name>.html and
    <name>.md list the parts beside the table (keys "svg", "partNN", "html" added)."""
    os.makedirs(directory, exist_ok=True)
    base = os.path.join(directory, py_trees.utilities.get_valid_filename(name or root.name))
    paths: dict[str, str] = {}
    source = dot_text(root)
    paths["dot"] = _write(base + ".dot", source)
    paths["txt"] = _write(base + ".txt", ascii_tree(root))
    if png and max_width:
        paths["svg"] = render(source, "svg", base + ".svg")
        paths.update(tree_pictures.write_parts(root, base, max_width, render, _write))
        return paths
    if png:
        paths["png"] = render_png(source, base + ".png")
    paths["md"] = _write(base + ".md", f"# {root.name}\n\n" + tabulate.as_markdown(root))
    return paths


def snapshot_where_possible(root: py_trees.behaviour.Behaviour, directory: str, name: Optional[str] = None, *,
                            max_width: Optional[float] = None) -> dict[str, str]:
    """`snapshot`, with the PNG/SVG pictures only where graphviz's ``dot`` is installed (said on
    stderr otherwise): for the tree-picture tools of the applications."""
    graphviz = shutil.which("dot") is not None
    if not graphviz:
        print("no PNG/SVG: graphviz 'dot' is not on PATH", file=sys.stderr)
    return snapshot(root, directory, name, png=graphviz, max_width=max_width)
