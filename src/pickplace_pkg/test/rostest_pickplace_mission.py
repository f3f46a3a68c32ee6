#!/usr/bin/env python3
"""rostest node for pickplace_mission.test: the pick-and-place application over ROS with the real
simulation, perception and tree.

Ordered cases over one launch of launch/pickplace.launch (6 objects spawned); the belt is held
still (one object waits at its upstream end) until the tree is ready:
the belt speed is set to 0.1 m/s through conveyor/set_speed and conveyor/state reports it; bad
goals are refused with a reason and nothing moves; PickAllTask for the 6 objects succeeds with all
6 picked and placed in the bin (the tree's report and the conveyor's count agree), none fell off
the belt's end (rejected) or anywhere else (dropped), every picked object was detected by the
perception node as a real object of the sim (associated with its true pose), its feedback
reporting object k/6 as they are handled; the typed topics of the mission bag (task status, pick
report), recorded by the mission runner's recorder (a process of its own), hold
task_trees_pkg/TaskStatus and pickplace_pkg/PickReport messages with their fields. The pick is
also recorded in a bag of the mission runner's topics; its run report has every section, each
plot drawn from the bag. After every case: no PROTECTIVE_STOP (or e-stop) on
ur_hardware_interface/safety_mode.
"""
import json
import math
import os
import pathlib
import unittest

from arm_commander.workspace_venv import reexec_in_workspace_venv  # noqa: E402 - stdlib only

reexec_in_workspace_venv(__file__, "py_trees")  # py_trees, PyBullet, ... live in the workspace .venv

import numpy as np  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402

from arm_commander.ros.arm_observer import wait_for  # noqa: E402
from pickplace.ros.mission import BAG_TOPICS, PickPlaceObserver, object_records, set_belt_speed  # noqa: E402
from task_trees.ros.bag_recording import BagRecording  # noqa: E402
from task_trees.ros.task_goals import TaskClient  # noqa: E402

STARTUP = 300.0        # wall s: sim, commander, perception, task server up and the arm at rest
TASK_TIMEOUT = 420.0   # wall s for the 6 objects
NOTHING_MOVED = 1e-4   # rad: joint change allowed across a refused goal
TYPED_TOPICS = ("task_status", "pick_report")   # of the mission bag's topics: the typed results


class TestPickPlaceMission(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_pickplace_mission")
        cls.objects = int(rospy.get_param("~objects", 6))
        cls.belt_speed = float(rospy.get_param("~belt_speed", 0.1))
        cls.output_dir = pathlib.Path(rospy.get_param("~output_dir"))
        response, problem = set_belt_speed(0.0, STARTUP)   # before anything can fall off the belt's end
        assert response is not None and response.success, problem or response.message
        cls.observer = PickPlaceObserver()
        assert set(TYPED_TOPICS) <= set(BAG_TOPICS), BAG_TOPICS
        cls.bag_path = os.path.join(os.environ.get("ROS_HOME", "/tmp"), f"pickplace_typed_{os.getpid()}.bag")
        cls.recorder = BagRecording(cls.bag_path, TYPED_TOPICS)
        cls.client = TaskClient(rospy.get_param("~action", "task"))
        assert cls.client.wait_for_server(STARTUP), "no task server"
        assert cls.observer.wait_at_rest(None, STARTUP), "the arm did not come to rest (init branch)"

    def tearDown(self):
        stops = self.observer.protective_stops()
        self.assertEqual(stops, [], f"the robot left NORMAL mode (the arm touched something): {stops}")

    def assert_refused_and_still(self, name, parameters, *reason_parts):
        before_q = self.observer.joint_positions()
        before = self.observer.snapshot()
        goal = self.client.run(name, parameters, timeout=60.0)
        self.assertTrue(goal.done.is_set(), f"{name} {parameters}: no result")
        self.assertIn(goal.status, (GoalStatus.REJECTED, GoalStatus.ABORTED), f"{name} {parameters}: {goal.text}")
        self.assertEqual(goal.state, "INVALID", f"{name} {parameters}: {goal.state}: {goal.text}")
        for part in reason_parts:
            self.assertIn(part, goal.text, f"{name} {parameters}: reason {goal.text!r} lacks {part!r}")
        rospy.sleep(0.5)   # sim time: a move that started would show by now
        moved = PickPlaceObserver.difference(before, self.observer.snapshot())
        self.assertEqual(moved["trajectories"], 0, f"{name} {parameters} sent a trajectory")
        self.assertLess(float(np.max(np.abs(self.observer.joint_positions() - before_q))), NOTHING_MOVED)

    # -- cases, in order ------------------------------------------------------------------------
    def test_01_the_belt_speed_is_set_through_the_conveyor_service(self):
        response, problem = set_belt_speed(self.belt_speed, 30.0)
        self.assertIsNotNone(response, problem)
        self.assertTrue(response.success, response.message)
        self.assertTrue(wait_for(lambda: abs((self.observer.conveyor_counts() or {}).get("speed", -1.0)
                                             - self.belt_speed) < 1e-6, 30.0),
                        f"conveyor/state does not report {self.belt_speed} m/s: {self.observer.conveyor_counts()}")
        refused, problem = set_belt_speed(5.0, 30.0)
        self.assertIsNotNone(refused, problem)
        self.assertFalse(refused.success, "a belt speed of 5 m/s was accepted")
        self.assertIn("5", refused.message)

    def test_02_bad_goals_are_refused_with_a_reason_and_nothing_moves(self):
        self.assert_refused_and_still("FlyToTheMoonTask", {}, "unknown task", "FlyToTheMoonTask")
        self.assert_refused_and_still("PickAllTask", {"count": "six"}, "six")
        self.assert_refused_and_still("PickObjectTask", {"object_id": 987654}, "987654")

    def test_03_all_objects_are_picked_and_placed_in_the_bin(self):
        # Recorded with the mission runner's topics but /tf (the report reads /tf_static), for the
        # run report (test_05).
        with BagRecording(self.output_dir / "mission.bag", [t for t in BAG_TOPICS if t != "/tf"]):
            goal = self.client.run("PickAllTask", {"count": self.objects}, timeout=TASK_TIMEOUT)
        stopped, problem = set_belt_speed(0.0, 30.0)
        self.assertTrue(stopped is not None and stopped.success, problem)
        self.assertTrue(goal.done.is_set(), f"PickAllTask: no result within {TASK_TIMEOUT} s: {goal.text}")
        self.assertEqual(goal.state, "SUCCEEDED", goal.text)
        self.assertTrue(wait_for(lambda: (self.observer.conveyor_counts() or {}).get("in_bin", 0) >= self.objects,
                                 30.0), f"not all objects in the bin: {self.observer.conveyor_counts()}; "
                        f"the others (truth): {self.observer.truth_table()}; the tree: {self.observer.report}")
        counts = self.observer.conveyor_counts()
        self.assertEqual(counts["in_bin"], self.objects, counts)
        self.assertEqual(counts["rejected"], 0, f"objects fell off the belt's end: {counts}")
        self.assertEqual(counts["dropped"], 0, f"objects dropped outside bin and belt: {counts}")
        self.assertEqual(counts["spawned"], self.objects, counts)
        self.assertTrue(wait_for(lambda: (self.observer.report or {}).get("placed", 0) >= self.objects, 10.0),
                        f"the tree's report: {self.observer.report}")
        records = object_records(self.observer.report, self.observer.track_table())
        placed = [r for r in records if r["placed"]]
        self.assertEqual(len(placed), self.objects, records)
        for record in placed:
            self.assertTrue(record["picked"] and record["grasp_attempts"] >= 1, record)
            self.assertIsNotNone(record["tracking_error_at_grasp_mm"], record)
            self.assertIsNotNone(record["truth_id"], f"track {record['track_id']} is no true object: {record}")
        self.assertEqual(len({r["truth_id"] for r in placed}), self.objects, f"one object placed twice: {records}")
        self.assertTrue(self.observer.wait_at_rest(None, 30.0), "the arm still moves after the task")
        # Progress came as feedback while it ran: object k/6, increasing, and the result says 6/6
        # (when the result is handled before the last feedback, actionlib drops that feedback).
        final = goal.final_progress
        self.assertEqual((final.done, final.total, final.unit), (self.objects, self.objects, "object"))
        done = [f.progress.done for f in goal.feedback if f.progress.unit == "object"] + [final.done]
        self.assertEqual(done, sorted(done), done)
        self.assertEqual(done[-1], self.objects, done)
        self.assertGreaterEqual(len(set(done)), 3, done)     # it was seen advancing, not only at the end
        self.assertEqual(goal.progress[-1][1], f"object {self.objects}/{self.objects}", goal.progress)

    def test_04_the_bag_holds_typed_task_status_and_pick_report(self):
        import rosbag
        self.recorder.stop()
        status, reports = [], []
        with rosbag.Bag(self.bag_path) as bag:
            types = {t: i.msg_type for t, i in bag.get_type_and_topic_info().topics.items()}
            for topic, msg, _t in bag.read_messages():
                (status if topic == "/task_status" else reports).append(msg)
        os.remove(self.bag_path)
        self.assertEqual(types, {"/task_status": "task_trees_pkg/TaskStatus",
                                 "/pick_report": "pickplace_pkg/PickReport"})
        pick_all = [m for m in status if m.name == "PickAllTask" and m.task_id]
        self.assertEqual(pick_all[-1].state, "SUCCEEDED")
        self.assertEqual(pick_all[-1].progress.text, f"object {self.objects}/{self.objects}")
        self.assertTrue(any(m.state == "INVALID" and "six" in m.result for m in status))
        last = reports[-1]
        self.assertEqual((last.placed, last.picked), (self.objects, self.objects))
        self.assertEqual(len([o for o in last.objects if o.placed]), self.objects)
        for o in last.objects:
            if o.placed:
                self.assertTrue(math.isfinite(o.tracking_error_at_grasp_mm) and o.grasp_attempts >= 1, o)
                self.assertTrue(o.shape and o.size.x > 0 and o.ended >= o.first_seen, o)
        self.assertEqual([r.placed for r in reports], sorted(r.placed for r in reports))

    def test_05_the_run_report_has_every_section_with_data_from_the_bag(self):
        from task_trees.report.ros.cli import make_report
        result = make_report(self.output_dir, plugins=["pickplace.report:plugin"])
        self.assertEqual(result.errors, [])
        record = json.loads((self.output_dir / "report.json").read_text())
        self.assertEqual([s["title"] for s in record["sections"]],
                         ["Joint positions", "Joint velocities", "End-effector path", "Timeline", "Behaviour tree",
                          "Objects", "Tracking error at grasp"])
        for section in record["sections"]:
            self.assertFalse(section["empty"], section)
            for plot in section["plots"]:
                self.assertTrue((self.output_dir / plot["path"]).is_file(), plot)
                drawn = {k: v for k, v in plot["series"].items() if k != "cell_objects"}
                self.assertTrue(drawn and all(v > 0 for v in drawn.values()), f"{section['title']}: {plot}")
        plots = {pathlib.Path(p["path"]).name: p["series"] for s in record["sections"] for p in s["plots"]}
        self.assertEqual(plots["pickplace_outcomes.png"]["objects"], self.objects)
        self.assertEqual(plots["pickplace_tracking_error.png"]["grasped"], self.objects)
        self.assertGreater(plots["timeline.png"]["track"], 0)
        self.assertTrue(all(t["met"] for t in record["targets"]), record["targets"])


if __name__ == "__main__":
    rostest.rosrun("pickplace_pkg", "rostest_pickplace_mission", TestPickPlaceMission)
