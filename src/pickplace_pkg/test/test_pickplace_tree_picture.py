"""The pick-and-place tree's pictures (pickplace.tree_picture, the task server's snapshot set):
built over the real in-process rig (the manager not started), laid out and rendered by Graphviz.
Every PNG is at most 2000 px wide (read from its header), every SVG parses, every behaviour of
the tree is drawn in some part, and the index lists every part beside the table."""
import pytest

from pickplace import tree_picture
from task_trees.views import display, tabulate, tree_pictures

MAX_WIDTH = 2000


@pytest.fixture(scope="module")
def pictures(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("pickplace_tree"))
    root = tree_picture.build_root("ur10_suction")
    return root, display.snapshot(root, out, tree_picture.NAME, max_width=MAX_WIDTH)


def test_every_png_fits_the_width(pictures):
    root, paths = pictures
    widths = {key: tree_pictures.png_size(path)[0] for key, path in paths.items() if path.endswith(".png")}
    assert len(widths) >= 3, widths
    assert max(widths.values()) <= MAX_WIDTH, widths


def test_every_behaviour_is_drawn_in_some_part_and_listed(pictures):
    root, paths = pictures
    assert tree_pictures.check(paths, root, MAX_WIDTH) == []
    drawn = tree_pictures.drawn_in_parts(paths)
    behaviours = {node.name for _, node in tabulate.walk(root)}
    assert {"hunt", "follow_sense", "suction_on", "bin_release", "task_PickAllTask"} <= behaviours
    assert behaviours <= drawn
    with open(paths["html"], encoding="utf-8") as f:
        html = f.read()
    assert html.count("<tr>") == 1 + len(list(tabulate.walk(root)))
