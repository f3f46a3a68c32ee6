"""A tree too wide for one picture, cut into parts (task_trees.views.tree_parts) and written as a
picture set (tree_pictures, display.snapshot with max_width): real Graphviz layouts and renders.
The trees here are built from plain behaviours; the application trees are tested in their packages
(test_cgras_tree_picture.py, test_pickplace_tree_picture.py)."""
import xml.etree.ElementTree as ElementTree

import py_trees
import pytest

from task_trees.manager.task_manager import TaskManager
from task_trees.views import display, tabulate, tree_parts, tree_pictures
from task_trees_testing import Work


def task(name: str, steps: int) -> py_trees.behaviour.Behaviour:
    """A task-shaped subtree: a sequence of `steps` long-named leaves under a decorator."""
    leaves = [Work(f"{name}_step_{i}_with_a_long_descriptive_name", True) for i in range(steps)]
    body = py_trees.composites.Sequence(f"{name}_steps", memory=True, children=leaves)
    return py_trees.decorators.SuccessIsRunning(f"{name}_guard", child=body)


def wide_tree(tasks: int = 6, steps: int = 9) -> py_trees.behaviour.Behaviour:
    """Wider than 2000 px top-down in one picture: tasks x steps leaves side by side."""
    return py_trees.composites.Selector("wide_root", memory=False,
                                        children=[task(f"task{t}", steps) for t in range(tasks)])


def names(root) -> set:
    return {node.name for _, node in tabulate.walk(root)}


def test_the_whole_wide_tree_does_not_fit_one_picture():
    # The premise of the other tests: py_trees' one picture of this tree is wider than 2000 px.
    width, _ = tree_parts.layout_size_px(display.dot_text(wide_tree()))
    assert width > 4000


def test_parts_fit_and_draw_every_node_once():
    root = wide_tree()
    parts = tree_parts.split(root, 2000)
    assert len(parts) > 1
    assert parts[0].root is root
    assert all(part.width_px <= 2000 for part in parts)
    drawn = [node.name for part in parts for node in part.nodes()]
    assert sorted(drawn) == sorted(names(root))          # every node in exactly one part
    cut = [node.name for part in parts for node in part.cut]
    assert sorted(cut) == sorted(part.root.name for part in parts[1:])


def test_a_tree_that_fits_is_one_part_drawn_top_down():
    root = wide_tree(tasks=2, steps=2)
    parts = tree_parts.split(root, 2000)
    assert [(p.root.name, p.rankdir, p.cut) for p in parts] == [("wide_root", "TB", [])]


def test_a_long_row_of_leaves_is_laid_out_left_to_right():
    leaves = [Work(f"step_{i}_with_a_long_descriptive_name", True) for i in range(30)]
    root = py_trees.composites.Sequence("long_row", memory=True, children=leaves)
    parts = tree_parts.split(root, 2000, max_height_px=3000)
    assert [(p.rankdir, len(p.nodes())) for p in parts] == [("LR", 31)]


def test_a_width_too_small_for_one_row_is_scaled_down_by_graphviz(tmp_path):
    # Sixty leaves side by side: no cut helps, left to right is too tall: the `size` bound scales.
    leaves = [Work(f"step_{i}_with_a_long_descriptive_name", True) for i in range(60)]
    root = py_trees.composites.Sequence("very_long_row", memory=True, children=leaves)
    paths = display.snapshot(root, str(tmp_path), max_width=800)
    assert tree_pictures.png_size(paths["png"])[0] <= 800
    assert tree_pictures.check(paths, root, 800) == []


def test_the_picture_set_of_a_wide_tree(tmp_path):
    root = wide_tree()
    paths = display.snapshot(root, str(tmp_path / "tree"), "wide", max_width=2000)
    assert tree_pictures.check(paths, root, 2000) == []
    pngs = {key: path for key, path in paths.items() if path.endswith(".png")}
    assert len(pngs) > 1 and paths["png"].endswith("/wide.png")
    assert all(tree_pictures.png_size(path)[0] <= 2000 for path in pngs.values())
    # The whole tree is one SVG, and it is wider than any part: the parts are needed.
    full = ElementTree.parse(paths["svg"]).getroot()
    assert float(full.get("width").rstrip("pt")) * 96 / 72 > 4000
    texts = tree_pictures.svg_texts(paths["svg"])       # py_trees' labels: "Ⓜ name" with memory
    assert all(any(text.endswith(name) for text in texts) for name in names(root))
    # A stub names the part it continues in; in SVG it links to that part's SVG.
    top = open(paths["part00.svg"], encoding="utf-8").read()
    assert "part 01" in top and 'href="wide.part01.' in top
    html = open(paths["html"], encoding="utf-8").read()
    md = open(paths["md"], encoding="utf-8").read()
    for key, path in pngs.items():
        name = path.rsplit("/", 1)[1]
        assert f'src="{name}"' in html and f"]({name})" in md, key
    assert "<th>Conditions</th>" in html and "<th>Status</th>" in html
    assert "| Node Names | Behaviour Classes | Conditions | Parameters |" in md
    assert md.count("_with_a_long_descriptive_name |") == 6 * 9


def test_the_checks_fail_on_a_picture_set_that_breaks_the_rules(tmp_path):
    root = wide_tree()
    paths = display.snapshot(root, str(tmp_path), "wide", max_width=2000)
    assert any("px wide" in p for p in tree_pictures.check(paths, root, 500))
    with open(paths["part01.svg"], "w", encoding="utf-8") as f:
        f.write("<svg><g>")                                             # cut short
    problems = tree_pictures.check(paths, root, 2000)
    assert any("does not parse" in p for p in problems)
    assert any("in no part picture" in p for p in problems)


def test_a_smaller_drawing_removes_the_earlier_parts(tmp_path):
    big = display.snapshot(wide_tree(), str(tmp_path), "same", max_width=2000)
    small = display.snapshot(wide_tree(tasks=2, steps=2), str(tmp_path), "same", max_width=2000)
    assert len(big) > len(small)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.rsplit("/", 1)[1] for p in small.values())


def test_without_a_width_the_snapshot_is_as_before(tmp_path):
    paths = display.snapshot(wide_tree(), str(tmp_path), "one", max_width=None)
    assert sorted(paths) == ["dot", "md", "png", "txt"]
    assert tree_pictures.png_size(paths["png"])[0] > 4000


def test_the_manager_tree_with_the_task_skeleton(tmp_path):
    manager = TaskManager("parts_arm")
    for t in range(5):
        manager.register_task(f"Task{t}", task(f"t{t}", 8), validator=lambda p: None)
    root = manager.build().root
    paths = display.snapshot(root, str(tmp_path), max_width=2000)
    assert tree_pictures.check(paths, root, 2000) == []
    assert sum(1 for key in paths if key.endswith(".png") or key == "png") > 1


def test_a_width_below_the_margins_is_refused():
    with pytest.raises(ValueError, match="max_width_px"):
        tree_parts.split(wide_tree(), 50)
