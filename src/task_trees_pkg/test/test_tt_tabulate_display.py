"""Tabulated view of a subtree (generated from the tree) beside dot/PNG and ascii pictures."""
import py_trees
import pytest

from task_trees.behaviours.base import Policy
from task_trees.manager.task_manager import TaskManager
from task_trees.views import display, tabulate
from task_trees_testing import Work


class CgrasLike:
    def in_a_region(self, logical_region):
        return True

    def below_hover_level(self):
        return False

    def at_hover_level(self):
        return True

    def wrong_orientation(self):
        return False


def task_subtree():
    app = CgrasLike()
    return py_trees.composites.Sequence("move_named_pose_task", memory=True, children=[
        Work("move_up_if_in_water", [{"_fn": app.in_a_region, "logical_region": "work"}, app.below_hover_level]),
        Work("move_home_first", [{"_fn": app.in_a_region, "logical_region": "work"}, app.at_hover_level,
                                 {"_not_fn": app.wrong_orientation}], Policy.FAILURE_IF_FALSE),
        Work("move_task_pose", True),
    ])


def test_rows_come_from_the_tree():
    rows = tabulate.tabulate(task_subtree())
    by_name = {r.name: r for r in rows}
    assert [r.name for r in rows] == ["move_named_pose_task", "move_up_if_in_water", "move_home_first",
                                      "move_task_pose"]
    assert by_name["move_named_pose_task"].condition == tabulate.NIL
    assert by_name["move_named_pose_task"].parameters == "memory=True"
    assert by_name["move_up_if_in_water"].behaviour_class == "Work"
    assert by_name["move_up_if_in_water"].condition == "in_a_region(logical_region='work') and below_hover_level()"
    assert by_name["move_home_first"].condition == (
        "in_a_region(logical_region='work') and at_hover_level() and not wrong_orientation()")
    assert by_name["move_home_first"].parameters == "policy=FAILURE_IF_FALSE"
    assert by_name["move_task_pose"].condition == "True"
    assert [r.depth for r in rows] == [0, 1, 1, 1]
    assert [r.name for r in tabulate.tabulate(task_subtree(), leaves_only=True)][0] == "move_up_if_in_water"


def test_text_and_markdown_tables():
    root = task_subtree()
    text = tabulate.as_text(root)
    assert text.splitlines()[0].split() == ["Node", "Names", "Behaviour", "Classes", "Conditions", "Parameters"]
    assert "  move_home_first" in text
    md = tabulate.as_markdown(root)
    lines = md.splitlines()
    assert lines[0] == "| Node Names | Behaviour Classes | Conditions | Parameters |"
    assert lines[1] == "|---|---|---|---|"
    assert any("not wrong_orientation()" in line for line in lines)
    assert len(lines) == 2 + 4


def test_skeleton_nodes_are_described():
    manager = TaskManager("tabulate_arm")
    manager.register_task("MoveNamedPoseTask", task_subtree(), validator=lambda p: None)
    manager.set_idle_timeout(30.0, Work("go_stow"))
    skeleton = manager.build()
    rows = {r.name: r for r in tabulate.tabulate(skeleton.root)}
    assert (rows["is_MoveNamedPoseTask"].parameters
            == "check=task.name == 'MoveNamedPoseTask' and task.state == SUBMITTED")
    assert rows["guard_MoveNamedPoseTask"].condition == "task working and not cancelled"
    assert rows["idle_for_timeout"].parameters == "timeout=30 s"
    assert rows["validate_MoveNamedPoseTask"].parameters == "validator=<lambda>()"


def test_dot_png_ascii_and_snapshot(tmp_path):
    root = task_subtree()
    dot = display.dot_text(root)
    assert dot.lstrip().startswith("digraph") and "move_home_first" in dot
    ascii_art = display.ascii_tree(root)
    assert "move_named_pose_task" in ascii_art and "move_task_pose" in ascii_art
    png = display.render_png(dot, str(tmp_path / "tree.png"))
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    paths = display.snapshot(root, str(tmp_path / "snap"))
    assert sorted(paths) == ["dot", "md", "png", "txt"]
    with open(paths["md"], encoding="utf-8") as f:
        assert "in_a_region(logical_region='work') and below_hover_level()" in f.read()


def test_snapshot_files_are_replaced_atomically_and_never_through_a_symlink(tmp_path):
    import os

    root = task_subtree()
    first = display.snapshot(root, str(tmp_path / "snap"), png=False)
    again = display.snapshot(root, str(tmp_path / "snap"), png=False)      # its own files: replaced
    assert first == again
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    os.unlink(first["txt"])
    os.symlink(victim, first["txt"])
    with pytest.raises(RuntimeError, match="symbolic link"):
        display.snapshot(root, str(tmp_path / "snap"), png=False)
    assert victim.read_text() == "keep"
    assert not [n for n in os.listdir(tmp_path / "snap") if n.endswith(".tmp")]


def test_blackboard_check_shows_variable_operator_and_value():
    # py_trees keeps the compared value as a generator; the table shows the value itself.
    import operator
    check = py_trees.common.ComparisonExpression("/demo/abort_signal", None, operator.eq)
    node = py_trees.behaviours.CheckBlackboardVariableValue("no_abort", check=check)
    assert tabulate.parameters_text(node) == "check=/demo/abort_signal eq None"
