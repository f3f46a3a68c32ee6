"""The run report's bag reader (task_trees.report.ros.bag_data) on bags written here with rosbag's
API (no master): typed and JSON task status give the same timeline, commands pair goals and
results, the robot config is found by the joints, and clear errors for a folder without a bag
and a bag without joint states."""
import json

import pytest

rosbag = pytest.importorskip("rosbag")
rospy = pytest.importorskip("rospy")

from task_trees.report.data import ReportDataError  # noqa: E402
from task_trees.report.ros.bag_data import find_bag, read_run  # noqa: E402
from task_trees.report.ros.cli import main  # noqa: E402

UR = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
STATES = [(1.0, "SUBMITTED", ""), (1.2, "WORKING", "go_home"), (2.0, "WORKING", "go_up"), (3.0, "SUCCEEDED", "")]


def _status_message(typed, t, state, behaviour):
    if typed:
        from task_trees_pkg.msg import TaskStatus
        msg = TaskStatus(task_id="DemoTask-1", name="DemoTask", state=state, running_behaviour=behaviour,
                         result="done" if state == "SUCCEEDED" else "")
        msg.header.stamp = rospy.Time.from_sec(t)
        return msg
    from std_msgs.msg import String
    return String(data=json.dumps({"task_id": "DemoTask-1", "name": "DemoTask", "state": state, "stamp": t,
                                   "running_behaviour": behaviour, "result": "done" if state == "SUCCEEDED" else ""}))


def _write_bag(path, typed=True, joints=True):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    with rosbag.Bag(str(path), "w") as bag:
        if joints:
            for i in range(40):
                t = 0.1 * i
                msg = JointState(name=UR, position=[0.01 * i] * 6, velocity=[0.1] * 6)
                msg.header.stamp = rospy.Time.from_sec(t)
                bag.write("/joint_states", msg, rospy.Time.from_sec(t))
        for t, state, behaviour in STATES:
            bag.write("/task_status", _status_message(typed, t, state, behaviour), rospy.Time.from_sec(t + 0.01))
        bag.write("/commander/status", String(data="READY"), rospy.Time.from_sec(0.5))
        _write_move(bag)


def _write_move(bag, goal_id="g1", start=1.3, end=1.9, named_pose="home", status=4, state="ABORTED",
                message="stopped by the test", plan_only=False, plan_id=""):
    """A named-pose Move goal at `start` and its result at `end`."""
    from arm_commander_pkg.msg import MoveActionGoal, MoveActionResult
    goal = MoveActionGoal()
    goal.header.stamp = rospy.Time.from_sec(start)
    goal.goal_id.id = goal_id
    goal.goal.kind = 1
    goal.goal.named_pose = named_pose
    goal.goal.plan_only = plan_only
    bag.write("/commander/move/goal", goal, rospy.Time.from_sec(start))
    result = MoveActionResult()
    result.header.stamp = rospy.Time.from_sec(end)
    result.status.goal_id.id = goal_id
    result.status.status = status
    result.result.state = state
    result.result.message = message
    result.result.plan_id = plan_id
    bag.write("/commander/move/result", result, rospy.Time.from_sec(end))


def test_typed_and_json_status_bags_give_the_same_run(tmp_path):
    runs = []
    for typed in (True, False):
        folder = tmp_path / ("typed" if typed else "json")
        folder.mkdir()
        _write_bag(folder / "mission.bag", typed=typed)
        runs.append(read_run(folder))
    typed, old = runs
    assert typed.topic_types["/task_status"] == "task_trees_pkg/TaskStatus"
    assert old.topic_types["/task_status"] == "std_msgs/String"
    for data in runs:
        assert [(i.label, round(i.start, 6), round(i.end, 6), i.outcome, i.detail) for i in data.tasks] == [
            ("DemoTask (DemoTask-1)", 1.0, 3.0, "SUCCEEDED", "done")]
        assert [(b.label, round(b.start, 6), round(b.end, 6)) for b in data.behaviours] == [
            ("go_home", 1.2, 2.0), ("go_up", 2.0, 3.0)]
        assert [(c.lane, c.label, round(c.start, 6), round(c.end, 6), c.outcome, c.detail) for c in data.commands] == [
            ("move", "named pose", 1.3, 1.9, "ABORTED", "stopped by the test")]
        assert [c.label for c in data.commander] == ["READY", "BUSY", "READY"]
        assert data.positions.names == tuple(UR) and len(data.positions) == 40
        # No /tf in the bag: both UR10 configs have these joints; the first is taken and the note says so.
        assert data.limits is not None and data.ee_path is not None and len(data.ee_path) == 40
        assert any("also matching" in n for n in data.notes), data.notes
    assert runs[0].records("commander/status") == [(0.5, {"data": "READY"})]


def test_the_command_line_writes_the_report_of_a_bag_file(tmp_path, capsys):
    _write_bag(tmp_path / "run.bag")
    assert main([str(tmp_path / "run.bag"), "-o", str(tmp_path / "out" / "page.html")]) == 0
    record = json.loads((tmp_path / "out" / "page.json").read_text())
    assert [s["title"] for s in record["sections"] if not s["empty"]] == [
        "Joint positions", "Joint velocities", "End-effector path", "Timeline"]
    assert (tmp_path / "out" / "page" / "timeline.png").is_file()
    assert "run report:" in capsys.readouterr().out


def test_clear_errors_for_a_folder_without_a_bag_and_a_bag_without_joint_states(tmp_path, capsys):
    empty = tmp_path / "empty_run"
    empty.mkdir()
    with pytest.raises(ReportDataError, match=f"{empty}: no bag in this folder"):
        find_bag(empty)
    with pytest.raises(ReportDataError, match="no such bag file or run folder"):
        read_run(tmp_path / "missing")
    _write_bag(tmp_path / "mission.bag", joints=False)
    with pytest.raises(ReportDataError, match=r"mission.bag: no /joint_states in the bag \(topics: \[.*/task_status"):
        read_run(tmp_path)
    (tmp_path / "mission.bag").write_text("not a bag")
    with pytest.raises(ReportDataError, match="not a readable bag"):
        read_run(tmp_path)
    assert main([str(empty)]) == 2
    assert f"run_report: error: {empty}: no bag" in capsys.readouterr().err
    assert main([str(tmp_path), "--plugin", "nope"]) == 2


def test_plan_only_move_goals_get_a_lane_of_their_own(tmp_path):
    with rosbag.Bag(str(tmp_path / "mission.bag"), "w") as bag:
        from sensor_msgs.msg import JointState
        for i in range(10):
            msg = JointState(name=UR, position=[0.0] * 6, velocity=[0.0] * 6)
            msg.header.stamp = rospy.Time.from_sec(0.2 * i)
            bag.write("/joint_states", msg, rospy.Time.from_sec(0.2 * i))
        _write_move(bag)
        _write_move(bag, "ahead1", 1.4, 1.45, "stow", status=3, state="SUCCEEDED", message="", plan_only=True,
                    plan_id="plan7")
    data = read_run(tmp_path)
    assert [(c.lane, c.label, round(c.start, 6), round(c.end, 6), c.outcome) for c in data.commands] == [
        ("move", "named pose", 1.3, 1.9, "ABORTED"), ("plan ahead", "named pose", 1.4, 1.45, "SUCCEEDED")]
    # the commander's state follows its own moves only: the plan made ahead is not a command
    states = [(c.label, round(c.start, 6), round(c.end, 6)) for c in data.commander]
    assert states == [("BUSY", 1.3, 1.8)], data.commander
