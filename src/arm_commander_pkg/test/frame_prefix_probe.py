"""Client side of test_frame_prefix_ros.py, run as its own process (rospy.init_node once per
process; the pytest process stays ROS-free): prints one JSON object on its last stdout line.

    python frame_prefix_probe.py '<json [[commander_ns, expected own frame], ...]>'

Collects /tf until every commander's prefixed frame is there (bounded), then reads each
commander's registry through the ROS client core's FrameView (with the prefix the node reports
in get_robot_info, as RosCore does) and looks the frame up in its own name.
"""
from __future__ import annotations

import json
import sys
import threading
import time

import rospy
from tf2_msgs.msg import TFMessage

from arm_commander.ros.client_frames import FrameView

WAIT = 60.0


def main(spec: list) -> dict:
    from arm_commander_pkg.srv import GetRobotInfo

    rospy.init_node("frame_prefix_probe", anonymous=True)
    lock = threading.Lock()
    seen: dict = {}   # child -> parents seen on /tf

    def on_tf(msg: TFMessage) -> None:
        with lock:
            for t in msg.transforms:
                seen.setdefault(t.child_frame_id, set()).add(t.header.frame_id)

    rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=100)
    out: dict = {"commanders": {}}
    for ns, frame in spec:
        rospy.wait_for_service(ns + "/get_robot_info", timeout=WAIT)
        info = rospy.ServiceProxy(ns + "/get_robot_info", GetRobotInfo)()
        prefix = json.loads(info.info_json or "{}").get("frame_prefix", "")
        view = FrameView(ns + "/frames/registry", info.planning_frame, tf_timeout=10.0, frame_prefix=prefix)
        view.wait_for_registry(WAIT)
        deadline = time.monotonic() + WAIT
        while time.monotonic() < deadline:
            with lock:
                if prefix + frame in seen:
                    break
            time.sleep(0.1)
        registry = view.registry_frames()
        T = view.transform(info.planning_frame, frame)
        out["commanders"][ns] = {"prefix": prefix, "registry": registry,
                                 "transform": None if T is None else T.tolist()}
    time.sleep(0.5)   # one more broadcast period of every commander
    with lock:
        out["tf"] = {child: sorted(parents) for child, parents in seen.items()}
    return out


if __name__ == "__main__":
    print(json.dumps(main(json.loads(sys.argv[1]))))
