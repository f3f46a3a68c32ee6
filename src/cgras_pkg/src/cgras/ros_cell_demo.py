"""The simulated cell with a scripted trajectory: what `make demo` runs until the CGRAS mission exists.

Starts a private ROS master, launch/sim.launch (headless, sim time, faster than real time), a
rosbag recorder, then drives the UR10 through a scripted joint trajectory over the tank via the
driver's FollowJointTrajectory action, captures a camera frame at two stops and writes
runs/<timestamp>/ with the images, the bag and summary.json.

    scripts/with-env.sh python -m cgras.ros_cell_demo [--real-time-factor 4] [--runs-dir runs]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[4]

# Joint waypoints (shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3), seconds apart:
# over the pedestal -> hover over the tank -> hover further along y -> back up.
SCRIPT = [
    ([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0], 0.0),
    ([0.0, -1.0, 1.6, -2.17, -1.5708, 0.0], 4.0),
    ([0.3, -1.0, 1.6, -2.17, -1.5708, 0.0], 7.0),
    ([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0], 11.0),
]
CAPTURE_AFTER = (1, 2)   # indices of the waypoints at which a frame is captured


def _trajectory_goal(names, start, waypoints, begin, end):
    from trajectory_msgs.msg import JointTrajectoryPoint
    import rospy
    from arm_commander_pkg.msg import FollowJointTrajectoryGoal
    goal = FollowJointTrajectoryGoal()
    goal.trajectory.joint_names = list(names)
    t0 = waypoints[begin][1]
    points = [(list(start), 0.0)] + [(q, t - t0) for q, t in waypoints[begin + 1:end + 1]]
    for q, t in points:
        goal.trajectory.points.append(JointTrajectoryPoint(
            positions=q, velocities=[0.0] * len(q), time_from_start=rospy.Duration(t)))
    return goal


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-time-factor", type=float, default=4.0)
    parser.add_argument("--runs-dir", default=str(ROOT / "runs"))
    args = parser.parse_args(argv)

    from arm_commander.ros_session import RosSession
    run_dir = pathlib.Path(args.runs_dir) / time.strftime("%Y%m%d-%H%M%S")
    run_dir.mkdir(parents=True, exist_ok=True)
    print("make demo: the CGRAS mission is not implemented yet; running the simulated cell with a "
          f"scripted trajectory instead. Output: {run_dir}")
    summary = {"kind": "scripted-trajectory demo (CGRAS mission not yet available)",
               "real_time_factor": args.real_time_factor, "segments": [], "images": []}
    with RosSession(log_dir=run_dir / "logs") as ros:
        ros.launch(ROOT / "launch/sim.launch", use_sim_time="true",
                   real_time_factor=str(args.real_time_factor))
        ros.wait_for_topic("/joint_states", timeout=120)
        bag = ros.run(["rosbag", "record", "-O", str(run_dir / "demo.bag"), "/joint_states", "/tf",
                       "/tf_static", "/range_finder", "/robot_status", "/clock"], "rosbag")
        import actionlib
        import cv2
        import numpy as np
        import rospy
        from sensor_msgs.msg import JointState
        from arm_commander_pkg.msg import FollowJointTrajectoryAction
        from arm_commander_pkg.srv import CaptureImage

        rospy.init_node("cgras_cell_demo", disable_signals=True)
        client = actionlib.SimpleActionClient("follow_joint_trajectory", FollowJointTrajectoryAction)
        if not client.wait_for_server(rospy.Duration(60)):
            print("demo: the driver's trajectory action did not come up", file=sys.stderr)
            return 1
        rospy.wait_for_service("camera/capture", timeout=60)
        capture = rospy.ServiceProxy("camera/capture", CaptureImage)
        ok = True
        for i in range(len(SCRIPT) - 1):
            state = rospy.wait_for_message("joint_states", JointState, timeout=30)
            goal = _trajectory_goal(state.name, state.position, SCRIPT, i, i + 1)
            sim_start, wall_start = rospy.get_time(), time.monotonic()
            client.send_goal(goal)
            duration = SCRIPT[i + 1][1] - SCRIPT[i][1]
            finished = client.wait_for_result(rospy.Duration(duration + 30))
            result = client.get_result()
            seg = {"segment": i, "planned_duration": duration, "sim_duration": rospy.get_time() - sim_start,
                   "wall_duration": time.monotonic() - wall_start,
                   "error_code": None if result is None else result.error_code,
                   "error_string": "" if result is None else result.error_string,
                   "finished": bool(finished)}
            summary["segments"].append(seg)
            print(f"demo: segment {i}: error_code={seg['error_code']} sim {seg['sim_duration']:.2f} s "
                  f"wall {seg['wall_duration']:.2f} s")
            ok = ok and finished and result is not None and result.error_code == 0
            if not ok:
                break
            if i + 1 in CAPTURE_AFTER:
                frame = capture()
                if frame.success:
                    img = np.frombuffer(frame.image.data, dtype=np.uint8).reshape(
                        frame.image.height, frame.image.width, 3)
                    path = run_dir / f"frame_{i + 1}.png"
                    cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
                    summary["images"].append(str(path.name))
                else:
                    print(f"demo: capture failed: {frame.message}", file=sys.stderr)
                    ok = False
        ros.stop(bag)
    summary["succeeded"] = bool(ok)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"demo: {'succeeded' if ok else 'FAILED'}; {len(summary['images'])} images, bag and "
          f"summary.json in {run_dir}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
