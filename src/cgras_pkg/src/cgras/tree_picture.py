"""Pictures of the CGRAS tree from the code: ``python -m cgras.tree_picture OUT_DIR``.

Writes ``cgras_tree.dot`` (and ``cgras_tree.png`` when Graphviz is installed), the tabulated view
``cgras_tree.md`` (report 5.5) and ``cgras_tree.txt``. The tree is built over a commander-shaped
real GeneralCommander over the in-process core (no ROS); nothing is ticked, nothing moves.
"""
from __future__ import annotations

import os
import sys

from cgras.tree import build_cgras_manager
from task_trees.views import display, tabulate


def write_pictures(out_dir: str) -> list:
    """Build the tree and write its views into `out_dir`; the paths written."""
    os.makedirs(out_dir, exist_ok=True)
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.inprocess.core import InProcessCore
    from cgras.cell import cell_description
    core = InProcessCore(cell=cell_description(), real_time_factor=1.0, planning_backend="local")
    try:
        manager = build_cgras_manager(GeneralCommander(core), None, output_dir=os.path.join(out_dir, "images"),
                                      name="cgras_picture", idle_timeout=300.0)
        root = manager.build().root
    finally:
        core.shutdown()
    written = []
    dot = display.dot_text(root)
    for name, text in (("cgras_tree.dot", dot), ("cgras_tree.md", tabulate.as_markdown(root)),
                       ("cgras_tree.txt", tabulate.as_text(root))):
        path = os.path.join(out_dir, name)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        written.append(path)
    try:
        written.append(display.render_png(dot, os.path.join(out_dir, "cgras_tree.png")))
    except Exception as exc:  # noqa: BLE001 - Graphviz missing: the dot file is still there
        print(f"no PNG: {exc}", file=sys.stderr)
    return written


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m cgras.tree_picture OUT_DIR", file=sys.stderr)
        return 2
    for path in write_pictures(argv[0]):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
