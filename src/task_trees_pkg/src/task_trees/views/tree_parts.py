"""A tree too wide for one picture, cut into parts that each fit a width on screen.

py_trees draws a tree top-down with every leaf side by side, so an application tree with a few
tasks of ten steps each is thousands of pixels wide. :func:`split` cuts it into parts: the first
part is the top of the tree, and a subtree that makes a part too wide is drawn there as a stub
(a dashed box naming the part it continues in) and becomes a part of its own. Which subtree is
cut follows the leaf count: the deepest subtree whose cut alone is enough, else the widest one;
the width of each candidate picture is Graphviz's own layout (``dot -Tplain``), so labels of any
length are measured, not guessed. A part too wide top-down but not left to right (a sequence of
many short branches) is laid out left to right before anything is cut from it; every picture also
carries Graphviz's ``size`` bound, so a rendered picture never exceeds the width, at worst scaled
down.

Every node of the tree is drawn in exactly one part (a cut subtree's root also shows as the stub
in its parent part). Labels are the node name and the short behaviour class.
"""
from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass, field
from typing import Callable, Iterator, Optional

import py_trees

DPI = 96.0                  # Graphviz's default for bitmaps: inches of layout -> pixels
MARGIN_PX = 24              # pad and rounding Graphviz adds around the drawing
LAYOUT_TIMEOUT = 30.0       # s per `dot` call


@dataclass
class Part:
    """One picture: the subtree under `root` with the subtrees in `cut` drawn as stubs."""

    index: int
    root: py_trees.behaviour.Behaviour
    cut: list = field(default_factory=list)         # behaviours drawn as stubs (roots of later parts)
    rankdir: str = "TB"
    width_px: float = 0.0                           # Graphviz's layout width at 96 dpi, before `size`

    def nodes(self) -> list:
        """The behaviours drawn in full in this part (depth first; stubs excluded)."""
        return [node for _, node in _visible(self.root, self._cut_ids())]

    def _cut_ids(self) -> set:
        return {node.id for node in self.cut}


def _visible(node, cut_ids: set, depth: int = 0) -> Iterator[tuple[int, py_trees.behaviour.Behaviour]]:
    yield depth, node
    for child in node.children:
        if child.id not in cut_ids:
            yield from _visible(child, cut_ids, depth + 1)


def _visible_leaves(node, cut_ids: set) -> int:
    """Leaves as drawn: a stub counts as one, as does a node without children."""
    if node.id in cut_ids or not node.children:
        return 1
    return sum(_visible_leaves(child, cut_ids) for child in node.children)


# -- dot text ----------------------------------------------------------------------------------
def _style(node) -> tuple[str, str]:
    """Shape and fill as py_trees.display draws them, so both pictures read alike."""
    if isinstance(node, py_trees.composites.Selector):
        return "octagon", "cyan"
    if isinstance(node, py_trees.composites.Sequence):
        return "box", "orange"
    if isinstance(node, py_trees.composites.Parallel):
        return "parallelogram", "gold"
    if isinstance(node, py_trees.decorators.Decorator):
        return "ellipse", "ghostwhite"
    return "ellipse", "gray"


def _quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _label(node) -> str:
    # In words: py_trees' "Ⓜ" is not in the fonts Graphviz finds on a bare machine.
    memory = ", memory" if getattr(node, "memory", False) else ""
    return f"{node.name}\n({type(node).__name__}{memory})"


def part_dot(part: Part, links: Optional[dict] = None, *, max_width_px: Optional[float] = None) -> str:
    """The dot text of one part. `links`: stub node id -> (part label, target file or ''): the
    stub names the part it continues in and, in SVG, links to it. `max_width_px` adds
    Graphviz's `size` bound so the rendering is scaled down rather than wider."""
    links = links or {}
    cut_ids = part._cut_ids()
    lines = ["digraph tree_part {", "ordering=out;", f"rankdir={part.rankdir};",
             'graph [fontname="times-roman"];', 'node [fontname="times-roman", fontsize=9, style=filled];']
    if max_width_px:
        # Graphviz scales a drawing larger than `size` down (never up without "!").
        lines.append(f'size="{(max_width_px - MARGIN_PX) / DPI:.3f},1000";')
    ids: dict = {}

    def node_id(node) -> str:
        return ids.setdefault(node.id, f"n{len(ids)}")

    for _, node in _visible(part.root, cut_ids):
        shape, fill = _style(node)
        lines.append(f"{node_id(node)} [label={_quote(_label(node))}, shape={shape}, fillcolor={fill}];")
        for child in node.children:
            if child.id in cut_ids:
                target, href = links.get(child.id, ("another part", ""))
                url = f", URL={_quote(href)}" if href else ""
                lines.append(f"{node_id(child)} [label={_quote(_label(child) + chr(10) + '▶ ' + target)}, "
                             f'shape=box, style="filled,dashed", fillcolor=white{url}];')
            lines.append(f"{node_id(node)} -> {node_id(child)};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _dot_executable() -> str:
    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError("graphviz 'dot' is not on PATH; cannot lay out the tree")
    return dot


def layout_size_px(dot_source: str) -> tuple[float, float]:
    """(width, height) of Graphviz's layout of `dot_source` in pixels at 96 dpi (``dot -Tplain``:
    the first line is ``graph <scale> <width in> <height in>``)."""
    proc = subprocess.run([_dot_executable(), "-Tplain"], input=dot_source.encode(), capture_output=True,
                          timeout=LAYOUT_TIMEOUT)
    if proc.returncode != 0:
        raise RuntimeError(f"dot -Tplain failed ({proc.returncode}): {proc.stderr.decode(errors='replace')[:500]}")
    first = proc.stdout.decode(errors="replace").split("\n", 1)[0].split()
    if len(first) < 4 or first[0] != "graph":
        raise RuntimeError(f"dot -Tplain: unexpected first line {first!r}")
    return float(first[2]) * DPI + MARGIN_PX, float(first[3]) * DPI + MARGIN_PX


# -- splitting ---------------------------------------------------------------------------------
def _candidates(part: Part) -> list[tuple[int, py_trees.behaviour.Behaviour]]:
    """Subtrees that can be cut from the part: drawn nodes with children, below its root."""
    return [(depth, node) for depth, node in _visible(part.root, part._cut_ids()) if depth > 0 and node.children]


def _next_cut(part: Part, width: float, budget: float) -> Optional[py_trees.behaviour.Behaviour]:
    """The subtree to cut next (None: nothing left that narrows the picture)."""
    cut_ids = part._cut_ids()
    total = _visible_leaves(part.root, cut_ids)
    # Width grows with the leaves drawn side by side: how many leaves must go for the budget.
    need = total - int(total * budget / width)
    scored = [(_visible_leaves(node, cut_ids) - 1, depth, node) for depth, node in _candidates(part)]
    scored = [s for s in scored if s[0] > 0]
    if not scored:
        return None
    enough = [s for s in scored if s[0] >= need]
    if enough:      # the deepest single cut that is enough keeps most of the part together
        return max(enough, key=lambda s: (s[1], -s[0]))[2]
    return max(scored, key=lambda s: (s[0], s[1]))[2]


def split(root: py_trees.behaviour.Behaviour, max_width_px: float = 2000.0, *,
          max_height_px: Optional[float] = None,
          measure: Callable[[str], tuple[float, float]] = layout_size_px) -> list[Part]:
    """The parts of the tree under `root`, each at most `max_width_px` wide as laid out (see the
    module docstring); part 0 is the top of the tree, the others follow in the order they were cut.
    A part is drawn top-down if that fits, else left to right if that fits within `max_height_px`
    too (default: the width bound), else a subtree is cut from it and it is tried again."""
    if not max_width_px > 4 * MARGIN_PX:
        raise ValueError(f"tree parts: max_width_px must exceed {4 * MARGIN_PX}, got {max_width_px!r}")
    max_height_px = max_width_px if max_height_px is None else max_height_px
    parts = [Part(0, root)]
    pending = [parts[0]]
    while pending:
        part = pending.pop(0)
        _fit(part, max_width_px, max_height_px, measure)
        for node in part.cut:
            child = Part(len(parts), node)
            parts.append(child)
            pending.append(child)
    return parts


def _fit(part: Part, max_width: float, max_height: float, measure: Callable[[str], tuple[float, float]]) -> None:
    """Choose the part's layout and cuts (in place)."""
    while True:
        part.rankdir = "TB"
        width, _ = measure(part_dot(part))
        part.width_px = width
        if width <= max_width:
            return
        # Left to right a long row of children becomes a column: often fits without a cut.
        part.rankdir = "LR"
        lr_width, lr_height = measure(part_dot(part))
        if lr_width <= max_width and lr_height <= max_height:
            part.width_px = lr_width
            return
        node = _next_cut(part, width, max_width)
        if node is None:
            # Nothing left to cut: the narrower layout; `size` scales it down when rendered.
            part.rankdir = "LR" if lr_width < width else "TB"
            part.width_px = min(lr_width, width)
            return
        part.cut.append(node)


def part_of_nodes(parts: list[Part]) -> dict:
    """Behaviour id -> the index of the part that draws it in full."""
    return {node.id: part.index for part in parts for node in part.nodes()}
