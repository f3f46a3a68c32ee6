"""The CGRAS tree's pictures (cgras.tree_picture, the task server's snapshot set): built in-process
over the real core, laid out and rendered by Graphviz. Every PNG is at most 2000 px wide (read
from its header), every SVG parses, every behaviour of the tree is drawn in some part, and the
index lists every part beside the table."""
import os

import pytest

from cgras import tree_picture
from task_trees.views import tabulate, tree_pictures

MAX_WIDTH = 2000


@pytest.fixture(scope="module")
def pictures(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("cgras_tree"))
    root = tree_picture.build_root(out)
    from task_trees.views import display
    return root, display.snapshot(root, out, tree_picture.NAME, max_width=MAX_WIDTH)


def test_every_png_fits_the_width_and_the_whole_tree_would_not(pictures):
    root, paths = pictures
    widths = {key: tree_pictures.png_size(path)[0] for key, path in paths.items() if path.endswith(".png")}
    assert len(widths) >= 3, widths                      # the top and at least two parts
    assert max(widths.values()) <= MAX_WIDTH, widths
    from xml.etree import ElementTree
    whole = ElementTree.parse(paths["svg"]).getroot()     # the whole tree, as py_trees draws it
    assert float(whole.get("width").rstrip("pt")) * 96 / 72 > 3 * MAX_WIDTH


def test_every_behaviour_is_drawn_in_some_part_and_listed(pictures):
    root, paths = pictures
    assert tree_pictures.check(paths, root, MAX_WIDTH) == []
    drawn = tree_pictures.drawn_in_parts(paths)
    behaviours = {node.name for _, node in tabulate.walk(root)}
    assert {"cgras_picture_root", "do_work", "all_capture", "cap_submerge", "calibrate", "idle"} <= behaviours
    assert behaviours <= drawn


def test_the_index_and_table_sit_next_to_the_pictures(pictures):
    root, paths = pictures
    folder = os.path.dirname(paths["png"])
    assert {os.path.dirname(p) for p in paths.values()} == {folder}
    for ext in ("dot", "svg", "png", "txt", "md", "html"):
        assert os.path.basename(paths[ext]) == f"{tree_picture.NAME}.{ext}"
    with open(paths["md"], encoding="utf-8") as f:
        md = f.read()
    assert "| Node Names | Behaviour Classes | Conditions | Parameters |" in md
    assert "in_a_region(logical_region='work') and below_hover_level()" in md
    with open(paths["html"], encoding="utf-8") as f:
        html = f.read()
    assert html.count("<tr>") == 1 + len(list(tabulate.walk(root)))      # header + one row a node
    assert "below_hover_level()" in html and "INVALID" in html           # condition and status
