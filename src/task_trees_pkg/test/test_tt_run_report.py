"""The run report's ROS-free core (task_trees.report): the timeline derived from status and action
records, the plots and the page on data built here, plug-ins, and refusing empty plots."""
import json
import pathlib

import numpy as np
import pytest

from task_trees.report import plots
from task_trees.report.build import build_report
from task_trees.report.data import (
    Interval,
    JointLimits,
    RunData,
    Series,
    behaviour_intervals,
    command_intervals,
    commander_intervals,
    task_intervals,
)
from task_trees.report.plugins import PluginError, Section, Target, load_plugin

JOINTS = ("j1", "j2")


def _status(t, task_id, state, behaviour="", typed=False, result=""):
    rec = {"task_id": task_id, "name": "DemoTask", "state": state, "running_behaviour": behaviour,
           "result": result, "message": ""}
    if typed:
        rec["header"] = {"stamp": t, "seq": 0, "frame_id": ""}
        rec["progress"] = {"done": 0, "total": 0, "unit": "", "text": ""}
    else:
        rec["stamp"] = t
    return (t + 0.01, rec)   # received a little after its stamp


def _statuses(typed):
    return [_status(1.0, "DemoTask-1", "SUBMITTED", typed=typed),
            _status(1.1, "DemoTask-1", "WORKING", "move_a", typed),
            _status(2.5, "DemoTask-1", "WORKING", "move_b", typed),
            _status(4.0, "DemoTask-1", "SUCCEEDED", "", typed, "done"),
            _status(5.0, "DemoTask-2", "WORKING", "move_a", typed)]


def _run_data(tmp_path, n=200):
    t = np.linspace(0.0, 6.0, n)
    q = np.column_stack([np.sin(t), 0.5 * np.cos(t)])
    data = RunData(str(tmp_path / "mission.bag"), tmp_path, {"mission": [{"name": "DemoTask"}],
                                                             "tasks": [{"state": "SUCCEEDED"}],
                                                             "protective_stops": [], "errors": []})
    data.positions = Series(t, q, JOINTS)
    data.velocities = Series(t, np.gradient(q, t, axis=0), JOINTS)
    data.limits = JointLimits(JOINTS, np.array([-2.0, -1.0]), np.array([2.0, 1.0]), np.array([1.5, 1.5]), "test")
    data.ee_path = Series(t, np.column_stack([0.5 + 0.1 * q[:, 0], 0.1 * q[:, 1], 0.3 + 0.01 * t]), "xyz")
    data.ee_link, data.ee_frame = "tool0", "world"
    status = _statuses(typed=False)
    data.tasks = task_intervals(status, 6.0)
    data.behaviours = behaviour_intervals(status, 6.0)
    data.commands = command_intervals("move", [(1.2, "g1", "to a"), (2.6, "g2", "to b")],
                                      [(2.4, "g1", "SUCCEEDED", ""), (3.9, "g2", "ABORTED", "stopped")], 6.0)
    data.commander = commander_intervals([(0.5, "READY")], data.commands, 0.0, 6.0)
    return data


def test_the_timeline_is_the_same_from_typed_and_json_status_records():
    for typed in (False, True):
        tasks = task_intervals(_statuses(typed), 6.0)
        assert [(i.label, i.start, i.end, i.outcome) for i in tasks] == [
            ("DemoTask (DemoTask-1)", 1.0, 4.0, "SUCCEEDED"), ("DemoTask (DemoTask-2)", 5.0, 6.0, "RUNNING")]
        assert tasks[0].detail == "done"
        behaviours = behaviour_intervals(_statuses(typed), 6.0)
        assert [(b.label, b.start, b.end) for b in behaviours] == [
            ("move_a", 1.1, 2.5), ("move_b", 2.5, 4.0), ("move_a", 5.0, 6.0)]


def test_commands_pair_goals_with_results_and_the_commander_is_busy_while_they_run():
    cmds = command_intervals("move", [(1.0, "a", "first"), (3.0, "b", "second")], [(2.0, "a", "SUCCEEDED", "")], 5.0)
    assert [(c.label, c.start, c.end, c.outcome) for c in cmds] == [
        ("first", 1.0, 2.0, "SUCCEEDED"), ("second", 3.0, 5.0, "NO RESULT")]
    states = commander_intervals([(0.5, "READY"), (2.5, "ERROR: the driver is gone")], cmds, 0.0, 5.0)
    assert [(s.label, s.start, s.end) for s in states] == [
        ("READY", 0.5, 1.0), ("BUSY", 1.0, 2.0), ("READY", 2.0, 2.5), ("ERROR", 2.5, 3.0), ("BUSY", 3.0, 5.0)]
    assert states[3].detail == "ERROR: the driver is gone"
    assert commander_intervals([], [], 0.0, 5.0) == []


class _DemoPlugin:
    name = "demo"

    def sections(self, data, out_dir):
        fig, ax = plots.figure(4, 3)
        ax.plot([0, 1], [0, 1])
        return [Section("Demo section", [plots.Plot(plots.save(fig, out_dir, "demo.png"), {"line": 2})], text="hi")]

    def targets(self, data):
        return [Target("demo target", "7 of 8", False, self.name)]


class _BrokenPlugin:
    name = "broken"

    def sections(self, data, out_dir):
        raise RuntimeError("no tank today")

    def targets(self, data):
        return []


def _tree_pictures(run_dir):
    """The picture set a task server's snapshot_dir gets, of a real (small) py_trees tree."""
    import py_trees

    from task_trees.views.display import snapshot
    leaves = [py_trees.behaviours.Success(f"leaf_{i}") for i in range(4)]
    root = py_trees.composites.Sequence("demo_root", memory=True, children=[
        py_trees.composites.Selector("left", memory=False, children=leaves[:2]),
        py_trees.composites.Sequence("right", memory=True, children=leaves[2:])])
    root.tick_once()
    return snapshot(root, str(run_dir / "tree"), max_width=2000)


def test_the_report_has_every_section_each_plot_drew_points_and_the_targets_table_says_not_met(tmp_path):
    data = _run_data(tmp_path)
    paths = _tree_pictures(tmp_path)
    result = build_report(data, tmp_path / "report.html", [_DemoPlugin()])
    html = result.html.read_text()
    titles = ["Joint positions", "Joint velocities", "End-effector path", "Timeline", "Behaviour tree",
              "Demo section"]
    for title in titles:
        assert f">{title}</h2>" in html
    record = json.loads((tmp_path / "report.json").read_text())
    assert [s["title"] for s in record["sections"]] == titles
    for section in record["sections"]:
        assert not section["empty"] and section["plots"], section
        for plot in section["plots"]:
            assert (tmp_path / plot["path"]).is_file() and plot["path"].startswith(("report/", "tree/"))
            assert f"src='{plot['path']}'" in html
            assert all(v > 0 for k, v in plot["series"].items() if k != "cell_objects"), plot
    joints = record["sections"][0]["plots"][0]["series"]
    assert joints == {"j1": 200, "j2": 200}
    assert record["sections"][3]["plots"][0]["series"] == {"tasks": 2, "behaviour": 3, "commander": 5, "move": 2}
    # The tree: its part picture(s) and the tabulated view, every node a row with its status.
    tree = record["sections"][4]
    assert [p["path"] for p in tree["plots"]][0] == "tree/" + pathlib.Path(paths["png"]).name
    assert sum(p["series"]["behaviours"] for p in tree["plots"]) >= 7
    assert "<td>. . leaf_3</td>" in html and "demo_root.svg" in tree["text"]
    assert html.count("<td>SUCCESS</td>") == 6 and html.count("<td>INVALID</td>") == 1   # leaf_1: not ticked
    assert not result.met and not record["met"]
    assert "NOT MET: 3 of 4 targets met" in html and "demo target" in html
    assert {t["target"] for t in record["targets"]} >= {"every task of the mission SUCCEEDED", "no protective stop"}


def test_a_section_without_data_says_so_instead_of_drawing_empty_axes(tmp_path):
    data = RunData(str(tmp_path / "x.bag"), tmp_path)
    result = build_report(data, tmp_path / "out" / "r.html", [_BrokenPlugin()])
    record = json.loads(result.json.read_text())
    by_title = {s["title"]: s for s in record["sections"]}
    assert by_title["Joint positions"]["empty"] and "no joint states" in by_title["Joint positions"]["text"]
    assert by_title["End-effector path"]["empty"] and "no end-effector path" in by_title["End-effector path"]["text"]
    assert by_title["Timeline"]["empty"] and "no data" in by_title["Timeline"]["text"]
    assert not list((tmp_path / "out" / "r").glob("*.png"))
    assert record["errors"] == ["plug-in broken: sections: RuntimeError: no tank today"]
    assert "no tank today" in result.html.read_text() and "class='empty'" in result.html.read_text()
    with pytest.raises(plots.EmptyPlotError, match="no joint states"):
        plots.joint_positions(Series([], np.zeros((0, 2)), JOINTS), None, tmp_path)
    with pytest.raises(plots.EmptyPlotError, match="tasks, behaviours or commands"):
        plots.timeline([("tasks", []), ("move", [])], tmp_path)
    nan = Series([0.0, 1.0], np.full((2, 2), np.nan), JOINTS)
    with pytest.raises(plots.EmptyPlotError):
        plots.joint_velocities(nan, None, tmp_path)


def test_the_end_effector_plots_draw_cell_objects_near_the_path(tmp_path):
    data = _run_data(tmp_path)
    square = np.array([[0.4, -0.1], [0.6, -0.1], [0.6, 0.1], [0.4, 0.1]])
    far = square + 30.0
    fps = [("table", square, (0.0, 0.2), (0.5, 0.3, 0.1, 1.0)), ("far away", far, (0.0, 0.2), (0, 0, 0, 1))]
    top = plots.ee_top_view(data.ee_path, fps, tmp_path, "tool0", "world")
    assert top.series == {"ee_path": 200, "cell_objects": 1}


def test_plugin_specs_are_checked_and_named_in_the_error():
    for spec, part in (("nocolon", "expected 'module:attr'"), ("no_such_module_xyz:plugin", "cannot import"),
                       ("json:no_such_attr", "has no 'no_such_attr'"), ("json:JSONDecoder", "lacks name"),
                       ("json:JSONDecodeError", r"calling JSONDecodeError\(\) failed")):
        with pytest.raises(PluginError, match=part) as err:
            load_plugin(spec)
        assert spec in str(err.value)


def test_interval_duration():
    assert Interval("tasks", "a", 1.0, 3.5).duration == 2.5
