#!/usr/bin/env python3
"""rostest node for cgras_mission.test: the CGRAS application over ROS with the real simulation.

Ordered cases over one launch of launch/cgras.launch (the arm keeps its state between them):
bad goals are rejected with a reason and nothing moves; capture before calibration is refused;
calibration finds the injected tank offset within 5 mm and 0.5 deg; a tile out of range is
refused after calibration too; cancel in the middle of CaptureAllTask stops the arm (joint
velocities < 1e-3 rad/s) and the next task succeeds; the whole mission (every tile, then stow),
with moves the tree planned while the move before executed (plan-ahead over the Move action:
the commander's log line of such a move names the stored plan it executed), its CaptureAllTask's
feedback reporting tile k/12 as the tiles are done, recorded in a bag (the mission runner's
topics); the run report built from that bag has every section, each plot drawn from it
(task_trees.report, cgras.report); the typed topics of the mission bag (task status,
calibration), recorded by the mission runner's recorder (a process of its own) from the start,
hold task_trees_pkg/TaskStatus and cgras_pkg/TankCalibration messages with their fields.
After every case: no PROTECTIVE_STOP (or e-stop) on ur_hardware_interface/safety_mode, i.e. the end-effector never
touched the tank.
"""
import json
import math
import pathlib
import re
import unittest

from arm_commander.workspace_venv import reexec_in_workspace_venv  # noqa: E402 - stdlib only

reexec_in_workspace_venv(__file__, "py_trees")  # py_trees, PyBullet, ... live in the workspace .venv

import numpy as np  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from actionlib_msgs.msg import GoalStatus  # noqa: E402
from rosgraph_msgs.msg import Log  # noqa: E402

from cgras.ros.mission import BAG_TOPICS, MissionObserver, TaskClient, calibration_error, wait_for  # noqa: E402
from cgras.scene import CGRASSceneModel  # noqa: E402
from task_trees.ros.bag_recording import BagRecording  # noqa: E402

TYPED_TOPICS = ("task_status", "tank_calibration")   # of the mission bag's topics: the typed results

STARTUP = 240.0        # wall s: sim, commander, task server up and the arm at stow
TASK_TIMEOUT = 400.0   # wall s per task
NOTHING_MOVED = 1e-4   # rad: joint change allowed across a rejected goal

REPORT_SECTIONS = ["Joint positions", "Joint velocities", "End-effector path", "Timeline", "Behaviour tree",
                   "Tile mosaic", "Calibration", "Range finder"]


class TestCGRASMission(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rostest_cgras_mission")
        cls.output_dir = pathlib.Path(rospy.get_param("~output_dir"))
        cls.cell_config = pathlib.Path(rospy.get_param("~cell_config"))
        cls.scene = CGRASSceneModel.load()
        cls.stow = np.asarray(cls.scene.named_pose("stow"), dtype=float)
        cls.observer = MissionObserver()
        cls.move_logs = []   # the commander's one line per move goal (arm_commander.ros.node.move_action)
        cls._rosout = rospy.Subscriber("/rosout", Log, lambda m: cls.move_logs.append(m.msg)
                                       if "commander: move goal" in m.msg else None, queue_size=200)
        # The mission runner's recorder on the mission bag's typed topics, from the start (the
        # calibration topic's first message, before any calibration, is latched).
        assert set(TYPED_TOPICS) <= set(BAG_TOPICS), BAG_TOPICS
        cls.bag_path = cls.output_dir / "typed_topics.bag"
        cls.bag_path.parent.mkdir(parents=True, exist_ok=True)
        cls.recorder = BagRecording(str(cls.bag_path), TYPED_TOPICS)
        cls.client = TaskClient(rospy.get_param("~action", "task"))
        assert cls.client.wait_for_server(STARTUP), "no task server"
        assert wait_for(lambda: cls.observer.joint_positions() is not None and cls.observer.at_rest()
                        and np.max(np.abs(cls.observer.joint_positions() - cls.stow)) < 0.02, STARTUP, 0.1), \
            "the arm did not come to rest at stow (init branch)"

    def tearDown(self):
        stops = self.observer.protective_stops()
        self.assertEqual(stops, [], f"the robot left NORMAL mode (end-effector touched something): {stops}")

    # -- helpers ------------------------------------------------------------------------------
    def assert_refused_and_still(self, name, parameters, *reason_parts):
        """The goal ends INVALID (rejected, or accepted then invalidated by the validator) with a
        reason containing every part, and no trajectory is sent and no joint moves."""
        before_q = self.observer.joint_positions()
        before = self.observer.snapshot()
        goal = self.client.run(name, parameters, timeout=60.0)
        self.assertTrue(goal.done.is_set(), f"{name} {parameters}: no result")
        self.assertIn(goal.status, (GoalStatus.REJECTED, GoalStatus.ABORTED), f"{name} {parameters}: {goal.text}")
        self.assertEqual(goal.state, "INVALID", f"{name} {parameters}: {goal.state}: {goal.text}")
        for part in reason_parts:
            self.assertIn(part, goal.text, f"{name} {parameters}: reason {goal.text!r} lacks {part!r}")
        rospy.sleep(0.5)   # sim time: a move that started would show by now
        moved = MissionObserver.difference(before, self.observer.snapshot())
        self.assertEqual(moved["trajectories"], 0, f"{name} {parameters} sent a trajectory")
        self.assertLess(float(np.max(np.abs(self.observer.joint_positions() - before_q))), NOTHING_MOVED)
        return goal

    def run_task(self, name, parameters=None):
        goal = self.client.run(name, parameters or {}, timeout=TASK_TIMEOUT)
        self.assertTrue(goal.done.is_set(), f"{name}: no result within {TASK_TIMEOUT} s")
        return goal

    def images_of(self, goal):
        match = re.search(r"task (\S+) SUCCEEDED", goal.handle.get_goal_status_text())
        self.assertIsNotNone(match, f"no task id in {goal.handle.get_goal_status_text()!r}")
        return sorted((self.output_dir / "images" / match.group(1)).glob("tile_*.png"))

    # -- cases, in order ------------------------------------------------------------------------
    def test_01_bad_goals_are_rejected_with_a_reason_and_nothing_moves(self):
        self.assert_refused_and_still("FlyToTheMoonTask", {}, "unknown task", "FlyToTheMoonTask")
        self.assert_refused_and_still("CaptureTask", '{"tile_x": 1, "tile_y": ', "malformed parameters_json")
        self.assert_refused_and_still("CaptureTask", "[1, 2]", "JSON object")
        self.assert_refused_and_still("CaptureTask", {"tile_x": 9, "tile_y": 0}, "9")
        self.assert_refused_and_still("CaptureTask", {"tile_x": "one", "tile_y": 0}, "one")
        self.assert_refused_and_still("CaptureTask", {"tile_x": 1}, "tile_y")
        self.assert_refused_and_still("MoveNamedPoseTask", {"named_pose": "moon"}, "moon")
        self.assert_refused_and_still("CalibrateTask", {"speed": 3}, "speed")

    def test_02_capture_before_calibration_is_refused_with_a_clear_reason(self):
        self.assert_refused_and_still("CaptureTask", {"tile_x": 1, "tile_y": 1}, "not calibrated", "CalibrateTask")
        self.assert_refused_and_still("CaptureAllTask", {}, "not calibrated")

    def test_03_calibration_finds_the_injected_tank_offset(self):
        goal = self.run_task("CalibrateTask")
        self.assertEqual(goal.state, "SUCCEEDED", goal.text)
        self.assertTrue(wait_for(lambda: bool((self.observer.calibration or {}).get("calibrated")), 30.0),
                        "no calibrated tank pose on the calibration topic")
        estimate = np.asarray(self.observer.calibration["tank_pose_matrix"])
        error = calibration_error(estimate, self.cell_config)
        self.assertLessEqual(error["position_error_m"], 0.005, error)
        self.assertLessEqual(error["rotation_error_deg"], 0.5, error)
        # The commander's planning scene follows: its cell frame `tank` on /tf is the estimate.
        import tf2_ros

        from arm_commander.geometry import transforms as tf
        buffer = tf2_ros.Buffer()
        listener = tf2_ros.TransformListener(buffer)  # noqa: F841 (keeps the subscription)

        def commander_tank():
            try:
                t = buffer.lookup_transform("world", "tank", rospy.Time(0)).transform
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                return None
            T = tf.pose_to_matrix([t.translation.x, t.translation.y, t.translation.z],
                                  [t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w])
            return T if np.allclose(T, estimate, atol=1e-6) else None

        self.assertTrue(wait_for(lambda: commander_tank() is not None, 30.0),
                        "the commander's tank frame on /tf is not the calibrated pose")
        nominal = calibration_error(self.scene.cell.tank_nominal_pose(), self.cell_config)
        # The injected offset is a few cm: the nominal pose itself would fail the tolerance.
        self.assertGreater(nominal["position_error_m"], 0.02, nominal)

    def test_04_tile_out_of_range_is_refused_after_calibration_too(self):
        rows, cols = self.scene.grid_shape
        self.assert_refused_and_still("CaptureTask", {"tile_x": rows, "tile_y": 0}, str(rows))
        self.assert_refused_and_still("CaptureTask", {"tile_x": 0, "tile_y": -1}, "-1")

    def test_05_cancel_in_the_middle_stops_the_arm_and_the_next_task_succeeds(self):
        before = self.observer.snapshot()
        goal = self.client.send("CaptureAllTask", {})
        # The middle of the task: several moves done and the arm moving.
        def going() -> bool:
            moves = MissionObserver.difference(before, self.observer.snapshot())["trajectories"]
            return moves >= 4 and not self.observer.at_rest()
        self.assertTrue(wait_for(going, TASK_TIMEOUT), "CaptureAllTask did not get going")
        self.assertFalse(goal.done.is_set(), goal.text)
        goal.cancel()
        self.assertTrue(goal.wait(60.0), "no result within 60 s of the cancel")
        self.assertEqual(goal.status, GoalStatus.PREEMPTED, goal.text)
        self.assertEqual(goal.state, "CANCELLED", goal.text)
        # The server ends a cancelled goal only once the arm has stopped: the next joint state says so.
        stamp = self.observer.latest_joint_state.header.stamp
        self.assertTrue(wait_for(lambda: self.observer.latest_joint_state.header.stamp > stamp, 10.0))
        self.assertLess(self.observer.max_joint_speed(), 1e-3)
        nxt = self.run_task("CaptureTask", {"tile_x": 2, "tile_y": 2})
        self.assertEqual(nxt.state, "SUCCEEDED", nxt.text)
        self.assertEqual([p.name for p in self.images_of(nxt)], ["tile_2_2.png"])

    def test_06_the_whole_mission_captures_every_tile_and_stows(self):
        # The mission's bag, recorded with the mission runner's topics but /tf (the report reads
        # /tf_static; /tf is the heaviest topic on a loaded machine), for the run report (test_07).
        with BagRecording(self.output_dir / "mission.bag", [t for t in BAG_TOPICS if t != "/tf"]):
            self.whole_mission()

    def whole_mission(self):
        logged = len(self.move_logs)
        calibrate = self.run_task("CalibrateTask")
        self.assertEqual(calibrate.state, "SUCCEEDED", calibrate.text)
        capture_all = self.run_task("CaptureAllTask")
        self.assertEqual(capture_all.state, "SUCCEEDED", capture_all.text)
        # Progress came as feedback while it ran: tile k/12 for every k, increasing, and the
        # result says 12/12 (the last feedback and the result come on two topics: when the result
        # is handled first, actionlib drops that feedback).
        tiles = len(self.scene.capture_order())
        final = capture_all.final_progress
        self.assertEqual((final.done, final.total, final.unit, final.text),
                         (tiles, tiles, "tile", f"tile {tiles}/{tiles}"))
        done = [f.progress.done for f in capture_all.feedback if f.progress.unit == "tile"] + [final.done]
        self.assertEqual(done, sorted(done), done)
        self.assertEqual(sorted(set(done) - {0}), list(range(1, tiles + 1)), done)
        self.assertEqual({f.progress.total for f in capture_all.feedback if f.progress.unit == "tile"}, {tiles})
        self.assertEqual(capture_all.progress[-1][1], f"tile {tiles}/{tiles}", capture_all.progress)
        times = [t for t, _ in capture_all.progress]
        self.assertEqual(times, sorted(times), capture_all.progress)
        status_text = capture_all.handle.get_goal_status_text()
        type(self).capture_all_id = re.search(r"task (\S+) SUCCEEDED", status_text).group(1)
        images = self.images_of(capture_all)
        rows, cols = self.scene.grid_shape
        self.assertEqual(sorted(p.name for p in images),
                         sorted(f"tile_{x}_{y}.png" for x in range(rows) for y in range(cols)))
        for png in images:
            self.assertTrue(png.with_suffix(".json").is_file(), f"no metadata for {png}")
        stow = self.run_task("MoveNamedPoseTask", {"named_pose": "stow"})
        self.assertEqual(stow.state, "SUCCEEDED", stow.text)
        self.assertTrue(wait_for(lambda: self.observer.at_rest(), 30.0))
        self.assertLess(float(np.max(np.abs(self.observer.joint_positions() - self.stow))), 0.02)
        moves = self.move_logs[logged:]
        self.assertTrue(any("(planned ahead)" in line for line in moves),
                        f"no move of the mission executed a plan made ahead: {moves[:5]}")

    def test_07_the_run_report_of_the_whole_mission_has_every_section_with_data_from_its_bag(self):
        from task_trees.report.ros.cli import make_report
        self.assertTrue((self.output_dir / "mission.bag").is_file(), "test_06 left no bag")
        result = make_report(self.output_dir, plugins=["cgras.report:plugin"])
        self.assertEqual(result.errors, [])
        html = (self.output_dir / "report.html").read_text()
        record = json.loads((self.output_dir / "report.json").read_text())
        titles = [s["title"] for s in record["sections"]]
        self.assertEqual(titles, REPORT_SECTIONS)
        for section in record["sections"]:
            self.assertFalse(section["empty"], section)
            self.assertIn(f">{section['title']}</h2>", html)
            for plot in section["plots"]:
                self.assertTrue((self.output_dir / plot["path"]).is_file(), plot)
                self.assertIn(f"src='{plot['path']}'", html)
                drawn = {k: v for k, v in plot["series"].items() if k not in ("cell_objects", "detected", "image")}
                self.assertTrue(drawn and all(v > 0 for v in drawn.values()), f"{section['title']}: {plot}")
        tree = next(s for s in record["sections"] if s["title"] == "Behaviour tree")
        self.assertTrue(all(p["path"].startswith("tree/") for p in tree["plots"]), tree)
        self.assertIn("<td>. . . ", html)   # the tabulated view's rows, indented by depth
        plots = {pathlib.Path(p["path"]).name: p["series"] for s in record["sections"] for p in s["plots"]
                 if s["title"] != "Behaviour tree"}
        self.assertEqual(set(plots), {"joint_positions.png", "joint_velocities.png", "ee_path_3d.png",
                                      "ee_top_view.png", "timeline.png", "cgras_mosaic.png",
                                      "cgras_calibration.png", "cgras_range.png"})
        self.assertGreater(plots["ee_top_view.png"]["cell_objects"], 0)   # the tank under the path
        rows, cols = self.scene.grid_shape
        self.assertEqual(plots["cgras_mosaic.png"]["tiles"], rows * cols)
        self.assertGreater(plots["timeline.png"]["move"], 10)
        self.assertGreater(plots["timeline.png"]["driver trajectory"], 10)
        self.assertGreater(plots["cgras_range.png"]["range_in_descents"], 0)
        self.assertTrue(any("robot config ur10_camera" in n for n in record["notes"]), record["notes"])
        targets = {t["target"]: t for t in record["targets"]}
        self.assertTrue(all(t["met"] for t in targets.values()), targets)
        self.assertIn("every tile imaged", targets)

    def test_08_the_bag_holds_typed_task_status_and_calibration(self):
        import rosbag
        self.recorder.stop()
        status, calibration = [], []
        with rosbag.Bag(str(self.bag_path)) as bag:
            types = {t: i.msg_type for t, i in bag.get_type_and_topic_info().topics.items()}
            for topic, msg, _t in bag.read_messages():
                (status if topic == "/task_status" else calibration).append(msg)
        self.assertEqual(types, {"/task_status": "task_trees_pkg/TaskStatus",
                                 "/tank_calibration": "cgras_pkg/TankCalibration"})
        # The task status: every task of the cases, the CaptureAllTask with its progress to the end.
        capture = [m for m in status if m.task_id == getattr(self, "capture_all_id", "")]
        self.assertTrue(capture, [(m.task_id, m.state) for m in status][-20:])
        self.assertEqual(capture[-1].state, "SUCCEEDED")
        self.assertEqual(capture[-1].name, "CaptureAllTask")
        self.assertEqual((capture[-1].progress.done, capture[-1].progress.total, capture[-1].progress.text),
                         (12, 12, "tile 12/12"))
        self.assertTrue(any(m.running_behaviour == "all_capture" for m in capture))
        self.assertTrue(all(m.goal_id for m in capture) and all(m.header.stamp.to_sec() > 0 for m in capture))
        self.assertTrue(any(m.state == "INVALID" and "not calibrated" in m.result for m in status))
        # The calibration: nothing before the first calibration, then a result with its detections.
        self.assertFalse(calibration[0].has_result or calibration[0].calibrated)
        self.assertTrue(math.isnan(calibration[0].reprojection_error_px))
        done = [m for m in calibration if m.has_result and m.success]
        self.assertTrue(done, "no successful calibration on the topic")
        last = done[-1]
        self.assertTrue(last.calibrated and last.reason == "" and last.header.frame_id)
        self.assertGreaterEqual(len(last.tag_ids), 3)
        self.assertTrue(0.0 <= last.reprojection_error_px < 2.0, last.reprojection_error_px)
        self.assertEqual(sorted(d.id for d in last.detections), sorted(last.detected_ids))
        self.assertEqual(sorted(d.id for d in last.detections if d.used), sorted(last.tag_ids))
        self.assertTrue(all(len(d.corners_px) == 8 and all(v > 0 for v in d.corners_px) for d in last.detections))
        self.assertTrue(last.image_path.endswith("calibration.png") and pathlib.Path(last.image_path).is_file(),
                        last.image_path)
        q = last.tank_pose.orientation
        self.assertAlmostEqual(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, places=6)


if __name__ == "__main__":
    rostest.rosrun("cgras_pkg", "rostest_cgras_mission", TestCGRASMission)
