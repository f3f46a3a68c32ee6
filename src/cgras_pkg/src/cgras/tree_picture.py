"""Pictures of the CGRAS tree from the code: ``python -m cgras.tree_picture OUT_DIR [MAX_WIDTH]``.

Writes, as the task server's snapshot does (task_trees.views.display.snapshot): ``cgras_tree.dot``
and ``cgras_tree.svg`` (the whole tree), ``cgras_tree.png`` (the top of the tree) and
``cgras_tree.partNN.<node>.png``/``.svg`` (the other parts, each at most MAX_WIDTH px wide,
default 2000), ``cgras_tree.html`` (the parts and the table), ``cgras_tree.md`` (links and the
tabulated view, report 5.5) and ``cgras_tree.txt`` (the ascii tree). Without Graphviz only the
dot, ascii and table files. The tree is built over a real GeneralCommander over the in-process
core (no ROS); nothing is ticked, nothing moves.
"""
from __future__ import annotations

import os
import sys

import py_trees

from cgras.tree import build_cgras_manager
from task_trees.views import display

NAME = "cgras_tree"
MAX_WIDTH = 2000


def build_root(out_dir: str) -> py_trees.behaviour.Behaviour:
    """The CGRAS tree's root, built over the in-process core (shut down before returning)."""
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.inprocess.core import InProcessCore
    from cgras.cell import cell_description
    core = InProcessCore(cell=cell_description(), real_time_factor=1.0, planning_backend="local")
    try:
        manager = build_cgras_manager(GeneralCommander(core), None, output_dir=os.path.join(out_dir, "images"),
                                      name="cgras_picture", idle_timeout=300.0)
        return manager.build().root
    finally:
        core.shutdown()


def write_pictures(out_dir: str, max_width: float = MAX_WIDTH) -> dict:
    """Build the tree and write its views into `out_dir`; the paths written by key."""
    os.makedirs(out_dir, exist_ok=True)
    root = build_root(out_dir)
    return display.snapshot_where_possible(root, out_dir, NAME, max_width=max_width)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) not in (1, 2):
        print("usage: python -m cgras.tree_picture OUT_DIR [MAX_WIDTH]", file=sys.stderr)
        return 2
    for _, path in sorted(write_pictures(argv[0], float(argv[1]) if len(argv) == 2 else MAX_WIDTH).items()):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
