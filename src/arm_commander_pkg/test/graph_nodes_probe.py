"""Client side of test_graph_nodes_ros.py, run as its own process (rospy.init_node once per
process; the pytest process stays ROS-free): prints one JSON object on its last stdout line.

    python graph_nodes_probe.py rosout <unique text>
    python graph_nodes_probe.py tf '<json {joint: position}>'
"""
from __future__ import annotations

import json
import sys
import threading
import time

import rospy
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

WAIT = 30.0


def _wait(event: threading.Event, timeout: float, publish=None) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not event.is_set():
        if publish is not None:
            publish()
        event.wait(0.2)
    return event.is_set()


def rosout(text: str) -> dict:
    """Publish a Log on /rosout until it comes back on /rosout_agg."""
    got = threading.Event()
    seen: dict = {}

    def on_agg(msg: Log) -> None:
        if msg.msg == text:
            seen.update(name=msg.name, level=msg.level, file=msg.file, line=msg.line,
                        function=msg.function, topics=list(msg.topics), stamp=[msg.header.stamp.secs,
                                                                               msg.header.stamp.nsecs])
            got.set()

    rospy.Subscriber("/rosout_agg", Log, on_agg)
    pub = rospy.Publisher("/rosout", Log, queue_size=10)
    msg = Log(level=Log.WARN, name="/probe_sender", msg=text, file="probe.py", function="send",
              line=42, topics=["/a", "/b"])
    msg.header.stamp = rospy.Time(1234, 5678)
    t0 = time.monotonic()
    ok = _wait(got, WAIT, lambda: pub.publish(msg))
    return {"received": ok, "seconds": time.monotonic() - t0, **seen}


def tf(positions: dict) -> dict:
    """Publish joint_states until /tf carries them; collect /tf_static."""
    got_tf, got_static = threading.Event(), threading.Event()
    frames: dict = {}
    static: dict = {}

    def collect(store, event):
        def on(msg: TFMessage) -> None:
            for t in msg.transforms:
                r, q = t.transform.translation, t.transform.rotation
                store[f"{t.header.frame_id}->{t.child_frame_id}"] = [r.x, r.y, r.z, q.x, q.y, q.z, q.w,
                                                                      t.header.stamp.to_sec()]
            if store:
                event.set()
        return on

    rospy.Subscriber("/tf", TFMessage, collect(frames, got_tf))
    rospy.Subscriber("/tf_static", TFMessage, collect(static, got_static))
    pub = rospy.Publisher("joint_states", JointState, queue_size=10)
    stamp = rospy.Time(100, 0)

    def publish():
        nonlocal stamp
        stamp += rospy.Duration(0, 50_000_000)
        msg = JointState(name=list(positions), position=list(positions.values()))
        msg.header.stamp = stamp
        pub.publish(msg)

    t0 = time.monotonic()
    ok = _wait(got_tf, WAIT, publish) and _wait(got_static, WAIT)
    return {"received": ok, "seconds": time.monotonic() - t0, "tf": frames, "tf_static": static}


def main() -> int:
    mode, arg = sys.argv[1], sys.argv[2]
    rospy.init_node("graph_nodes_probe", disable_signals=True)
    time.sleep(0.5)   # let the subscriptions connect before the first publication counts
    result = rosout(arg) if mode == "rosout" else tf(json.loads(arg))
    print(json.dumps(result))
    rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
