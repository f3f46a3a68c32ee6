"""The pick-and-place report plug-in (pickplace.report) on pick reports of both message forms."""
from task_trees.report.data import RunData
from task_trees.report.plugins import load_plugin


def test_the_pickplace_plugin_reads_either_report_form(tmp_path):
    from pickplace.report import objects_of, plugin
    assert load_plugin("pickplace.report:plugin").name == "pick-and-place"
    json_form = {"objects": [{"id": 3, "shape": "box", "picked": True, "placed": True, "missed": False,
                              "reason": "", "grasp_attempts": 1, "tracking_error_at_grasp_mm": 2.5},
                             {"id": 5, "shape": "cylinder", "picked": False, "placed": False, "missed": True,
                              "reason": "out of reach", "grasp_attempts": 0, "tracking_error_at_grasp_mm": None}],
                 "detected": 2, "placed": 1, "missed": 1}
    errors = [2.5, float("nan")]
    typed_form = {"header": {"stamp": 9.0},
                  "objects": [dict(o, size={"x": 0.1, "y": 0.1, "z": 0.05}, tracking_error_at_grasp_mm=e)
                              for o, e in zip(json_form["objects"], errors, strict=True)]}
    for report in (json_form, typed_form):
        data = RunData("x.bag", tmp_path, {"objects": 2}, messages={"/pick_report": [(9.0, report)]})
        rows = objects_of(data)
        assert [(r["id"], r["placed"], r["missed"], r["error_mm"]) for r in rows] == [(3, True, False, 2.5),
                                                                                       (5, False, True, None)]
        p = plugin()
        sections = p.sections(data, tmp_path)
        assert [len(s.plots) for s in sections] == [1, 1]
        assert sections[1].plots[0].series == {"grasped": 1}
        assert [t.met for t in p.targets(data)] == [False, False]
