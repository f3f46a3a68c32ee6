"""Pictures of the pick-and-place tree from the code:
``python -m pickplace.tree_picture OUT_DIR [ROBOT [MAX_WIDTH]]`` (ROBOT: ur10_suction, panda_suction).

Writes the task server's snapshot set (task_trees.views.display.snapshot) under the name
``pickplace_tree``: the whole tree as dot and SVG, ``pickplace_tree.png`` (the top of the tree) and
``pickplace_tree.partNN.<node>.png``/``.svg`` (the other parts, each at most MAX_WIDTH px wide,
default 2000), ``pickplace_tree.html`` and ``.md`` (the parts beside the tabulated view) and the
ascii tree. The tree is built over the in-process rig (real core, conveyor, perception) with the
manager not started: nothing is ticked, nothing moves.
"""
from __future__ import annotations

import sys

import py_trees

from task_trees.views import display

NAME = "pickplace_tree"
MAX_WIDTH = 2000
ROBOT = "ur10_suction"


def build_root(robot: str = ROBOT) -> py_trees.behaviour.Behaviour:
    """The pick-and-place tree's root for `robot` (its rig is closed before returning)."""
    from pickplace.inprocess import PickPlaceRig
    # The perception loop runs while the rig is up; a slow rate keeps its renders few.
    rig = PickPlaceRig.start(robot, name="pickplace_picture", start_manager=False, perception_rate=1.0)
    try:
        return rig.manager.build().root
    finally:
        rig.close()


def write_pictures(out_dir: str, robot: str = ROBOT, max_width: float = MAX_WIDTH) -> dict:
    """Build the tree and write its views into `out_dir`; the paths written by key."""
    root = build_root(robot)
    return display.snapshot_where_possible(root, out_dir, NAME, max_width=max_width)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not 1 <= len(argv) <= 3:
        print("usage: python -m pickplace.tree_picture OUT_DIR [ROBOT [MAX_WIDTH]]", file=sys.stderr)
        return 2
    robot = argv[1] if len(argv) > 1 else ROBOT
    width = float(argv[2]) if len(argv) > 2 else MAX_WIDTH
    for _, path in sorted(write_pictures(argv[0], robot, width).items()):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
