"""A rosbag recorder in Python (`rosrun arm_commander_pkg bag_recorder -O out.bag /t1 /t2 ...`).

`rosbag record` runs a C++ node (rosbag/record) whose XML-RPC server (xmlrpcpp) binds 0.0.0.0
whatever ROS_IP says; the mission runner records with this rospy node instead, which binds
127.0.0.1 when ROS_IP is loopback (README: "Network exposure"). It subscribes each topic with
rospy.AnyMsg and writes the serialized messages unchanged (type, md5sum and message definition
from the publisher's connection header), stamped with the ROS time of receipt like rosbag
record; a writer thread does the file I/O, so the callbacks never wait on the disk. SIGINT (or
any ROS shutdown) closes the bag (index written), as rosbag record does.
"""
from __future__ import annotations

import argparse
import sys
from typing import List

DEFAULT_QUEUE_SIZE = 10000


class _RawType:
    """What rosbag.Bag.write(raw=True) reads from a message class: md5sum and definition."""

    def __init__(self, md5sum: str, definition: str):
        self._md5sum, self._full_text = md5sum, definition


class BagRecorder:
    """Subscribes ``topics`` (any type) and writes what arrives to the bag ``path``."""

    def __init__(self, path: str, topics: List[str], queue_size: int = DEFAULT_QUEUE_SIZE):
        import rosbag
        import rospy

        from arm_commander.ros.background_writer import BackgroundWriter

        self.path = path
        self.count = 0
        self._bag = rosbag.Bag(path, "w")
        self._types: dict = {}
        self.writer = BackgroundWriter(self._write, queue_size, finish=self._bag.close, name="bag_writer")
        self._subs = [rospy.Subscriber(t, rospy.AnyMsg, self._on_message, callback_args=t,
                                       queue_size=100) for t in topics]

    def _on_message(self, msg, topic: str) -> None:
        import rospy
        header = getattr(msg, "_connection_header", None) or {}
        self.writer.put((topic, header.get("type", ""), header.get("md5sum", ""),
                         header.get("message_definition", ""), bytes(msg._buff), rospy.Time.now()))

    def _write(self, item) -> None:
        topic, msg_type, md5sum, definition, data, stamp = item
        pytype = self._types.setdefault(topic, _RawType(md5sum, definition))
        self._bag.write(topic, (msg_type, data, md5sum, pytype), stamp, raw=True)
        self.count += 1

    def close(self) -> None:
        """Stop subscribing, write what is queued, close the bag."""
        for sub in self._subs:
            sub.unregister()
        self.writer.close()


def main(argv=None) -> int:
    """Entry point of nodes/bag_recorder."""
    import rospy

    args = rospy.myargv(argv if argv is not None else sys.argv)[1:]
    parser = argparse.ArgumentParser(description="record topics to a bag (rospy; see the module doc)")
    parser.add_argument("-O", "--output", required=True, help="the bag file to write")
    parser.add_argument("--queue-size", type=int, default=DEFAULT_QUEUE_SIZE,
                        help="messages waiting for the writer; beyond it they are dropped and counted")
    parser.add_argument("topics", nargs="+")
    opts = parser.parse_args(args)
    rospy.init_node("bag_recorder", anonymous=True)
    try:
        recorder = BagRecorder(opts.output, opts.topics, opts.queue_size)
    except (OSError, ValueError) as exc:
        rospy.logfatal(f"bag_recorder cannot open {opts.output!r}: {exc}")
        return 1
    rospy.on_shutdown(recorder.close)
    rospy.spin()
    if recorder.writer.dropped or recorder.writer.errors:
        sys.stderr.write(f"bag_recorder: {recorder.writer.dropped} messages dropped; "
                         f"errors: {recorder.writer.errors}\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
