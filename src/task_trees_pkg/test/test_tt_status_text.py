"""The task status as text for RViz (task_trees.views.status_text, ROS-free)."""
import json

import pytest

from task_trees.views.status_text import IDLE_TEXT, STATE_COLOURS, parse_status, status_colour, status_text


def test_a_working_task_names_itself_its_behaviour_and_its_message():
    status = {"task_id": "CaptureAllTask-3", "name": "CaptureAllTask", "state": "WORKING",
              "running_behaviour": "MoveToTile", "message": "tile 5/12", "result": "", "goal_id": "g"}
    assert status_text(status) == "task CaptureAllTask-3: WORKING\nrunning: MoveToTile\ntile 5/12"
    assert status_colour(status) == STATE_COLOURS["WORKING"]


def test_an_id_without_the_name_gets_the_name_and_missing_fields_are_left_out():
    assert status_text({"task_id": "7", "name": "CalibrateTask", "state": "FAILED"}) == "task 7 (CalibrateTask): FAILED"
    assert status_text({"state": "SUCCEEDED"}) == "task: SUCCEEDED"
    assert status_text({}) == IDLE_TEXT
    assert status_colour({"state": "FAILED"}) != status_colour({"state": "SUCCEEDED"})
    assert status_colour({"state": "SOMETHING_NEW"}) == status_colour({})


def test_long_messages_are_cut_and_bad_reports_are_named():
    text = status_text({"task_id": "a", "state": "FAILED", "message": "x" * 500})
    assert len(text.splitlines()[-1]) < 100 and "500 characters" in text
    assert parse_status(json.dumps({"state": "WORKING"})) == {"state": "WORKING"}
    with pytest.raises(ValueError, match="not JSON"):
        parse_status("{broken")
    with pytest.raises(ValueError, match="not a JSON object"):
        parse_status("[1, 2]")


def test_the_text_says_the_progress_when_there_is_one():
    status = {"task_id": "SortAllTask-2", "name": "SortAllTask", "state": "WORKING", "running_behaviour": "lift",
              "progress": {"done": 5, "total": 12, "unit": "item", "text": "item 5/12"}}
    assert status_text(status).splitlines()[:3] == ["task SortAllTask-2: WORKING", "progress: item 5/12",
                                                    "running: lift"]
    assert "progress" not in status_text({**status, "progress": {"done": 0, "total": 0, "unit": "", "text": ""}})
