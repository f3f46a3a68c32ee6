"""rosout in Python (`rosrun arm_commander_pkg rosout`; started by etc/ros/roscore.xml).

The same interfaces as Debian's C++ rosout: subscribes ``/rosout`` (rosgraph_msgs/Log, every
node's log messages), republishes each message on ``/rosout_agg`` and appends it to
``rosout.log`` in the run's log directory, one line each in the C++ node's format::

    <stamp secs>.<nsecs> <LEVEL> <node> [<file>:<line>(<function>)] [topics: <t1>, <t2>] <msg>

It exists because the C++ node's XML-RPC server (xmlrpcpp) binds 0.0.0.0 whatever ROS_IP says;
this one is a rospy node, so it binds 127.0.0.1 when ROS_IP is loopback (README: "Network
exposure").

Parameters (private): ``~input_topic`` (/rosout), ``~output_topic`` (/rosout_agg),
``~log_file`` (default: ``rosout.log`` in the directory of the node's ``__log`` file, which
roslaunch puts in the run's log directory like the C++ node, else in ROS_LOG_DIR),
``~max_file_size`` (bytes, 100 MiB; then rosout.log becomes rosout.log.1, ...),
``~max_backup_index`` (10), ``~omit_topics`` (false), ``~queue_size`` (lines waiting for the
file writer; beyond it lines are dropped and counted, the republication goes on).

The subscriber callback only republishes and queues the line; a writer thread does the file
I/O, so a slow disk never blocks the callback.
"""
from __future__ import annotations

import os
import sys
from typing import Iterable

from arm_commander.ros.background_writer import BackgroundWriter

LEVEL_NAMES = {1: "DEBUG", 2: "INFO", 4: "WARN", 8: "ERROR", 16: "FATAL"}
DEFAULT_MAX_FILE_SIZE = 100 * 1024 * 1024
DEFAULT_MAX_BACKUP_INDEX = 10
DEFAULT_QUEUE_SIZE = 10000


def format_line(secs: int, nsecs: int, level: int, name: str, file: str, line: int,
                function: str, topics: Iterable[str], msg: str, omit_topics: bool = False) -> str:
    """One rosout.log line (newline included) in the C++ rosout's format."""
    level_name = LEVEL_NAMES.get(level, str(level))
    where = f"[{file}:{line}({function})] "
    listed = "" if omit_topics else f"[topics: {', '.join(topics)}] "
    return f"{secs}.{nsecs:09d} {level_name} {name} {where}{listed}{msg}\n"


class RotatingLog:
    """An append-only text file rotated like the C++ rosout's: past ``max_bytes`` the file
    becomes ``<path>.1`` (``.1`` becomes ``.2`` ..., up to ``backups``) and a new one starts."""

    def __init__(self, path: str, max_bytes: int, backups: int):
        if max_bytes <= 0 or backups < 0:
            raise ValueError(f"max_file_size must be > 0 and max_backup_index >= 0, got "
                             f"{max_bytes!r} and {backups!r}")
        self.path, self.max_bytes, self.backups = path, max_bytes, backups
        directory = os.path.dirname(path)
        if directory:
            os.makedirs(directory, exist_ok=True)
        self._fh = open(path, "a", encoding="utf-8", errors="replace")
        self._size = self._fh.tell()

    def write(self, text: str) -> None:
        """Append ``text``, rotating first when the file is full."""
        if self._size > 0 and self._size + len(text) > self.max_bytes:
            self._rotate()
        self._fh.write(text)
        self._size += len(text)

    def flush(self) -> None:
        """Flush to the operating system."""
        self._fh.flush()

    def close(self) -> None:
        """Flush and close the file."""
        self._fh.close()

    def _rotate(self) -> None:
        self._fh.close()
        for i in range(self.backups - 1, 0, -1):
            older = f"{self.path}.{i}"
            if os.path.exists(older):
                os.replace(older, f"{self.path}.{i + 1}")
        if self.backups > 0:
            os.replace(self.path, f"{self.path}.1")
        self._fh = open(self.path, "w", encoding="utf-8", errors="replace")
        self._size = 0


def default_log_file(argv: Iterable[str], environ=os.environ) -> str:
    """rosout.log beside the node's ``__log:=`` file (what roslaunch passes: the run's log
    directory), else in ROS_LOG_DIR, ROS_HOME/log or ~/.ros/log (rospkg's rule)."""
    for arg in argv:
        if arg.startswith("__log:="):
            return os.path.join(os.path.dirname(arg[len("__log:="):]), "rosout.log")
    import rospkg
    return os.path.join(rospkg.get_log_dir(env=environ), "rosout.log")


class RosoutNode:
    """Subscribes the log topic, republishes on the aggregate topic, writes the file."""

    def __init__(self):
        import rospy
        from rosgraph_msgs.msg import Log

        self.omit_topics = bool(rospy.get_param("~omit_topics", False))
        path = str(rospy.get_param("~log_file", "") or default_log_file(sys.argv))
        log = RotatingLog(path, int(rospy.get_param("~max_file_size", DEFAULT_MAX_FILE_SIZE)),
                          int(rospy.get_param("~max_backup_index", DEFAULT_MAX_BACKUP_INDEX)))
        now = rospy.Time.now()
        log.write(f"\n\n{now.secs}.{now.nsecs:09d}  Node Startup\n")
        self.writer = BackgroundWriter(log.write, int(rospy.get_param("~queue_size", DEFAULT_QUEUE_SIZE)),
                                       flush=log.flush, finish=log.close, name="rosout_writer")
        self.path = path
        self._pub = rospy.Publisher(rospy.get_param("~output_topic", "/rosout_agg"), Log,
                                    queue_size=1000)
        self._sub = rospy.Subscriber(rospy.get_param("~input_topic", "/rosout"), Log,
                                     self._on_log, queue_size=1000)

    def _on_log(self, msg) -> None:
        self._pub.publish(msg)
        stamp = msg.header.stamp
        self.writer.put(format_line(stamp.secs, stamp.nsecs, msg.level, msg.name, msg.file,
                                    msg.line, msg.function, msg.topics, msg.msg, self.omit_topics))

    def close(self) -> None:
        """Stop receiving, write what is queued and close the file."""
        self._sub.unregister()
        self.writer.close()


def main() -> int:
    """Entry point of nodes/rosout."""
    import rospy

    rospy.init_node("rosout")
    try:
        node = RosoutNode()
    except (OSError, ValueError) as exc:
        rospy.logfatal(f"rosout cannot start: {exc}")
        return 1
    rospy.loginfo(f"rosout: logging to {node.path}")
    rospy.on_shutdown(node.close)
    rospy.spin()
    if node.writer.dropped:
        sys.stderr.write(f"rosout: {node.writer.dropped} lines not written (writer queue full)\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
