#!/usr/bin/env python3
"""Test node of bind_address.test: every process under the rostest process (rostest itself, which
runs the master in-process and starts no rosout; the state publisher; this node) listens on
loopback only (sockets read from /proc by tests/listening_sockets.py)."""
import os
import pathlib
import sys
import time
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "tests"))

import rosgraph  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402
from listening_sockets import descendants, listening_sockets  # noqa: E402

WAIT = 120.0


def _cmdline(pid: int) -> str:
    try:
        return pathlib.Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _rostest_root() -> int:
    """The nearest ancestor process running rostest (the root of the test's graph)."""
    pid = os.getpid()
    while pid > 1:
        if "rostest" in _cmdline(pid) and "rostest_bind_address" not in _cmdline(pid):
            return pid
        stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
        pid = int(stat.rsplit(")", 1)[1].split()[1])
    raise AssertionError("no rostest process above this test node")


class BindAddressTest(unittest.TestCase):
    def test_everything_under_rostest_listens_on_loopback(self):
        master = rosgraph.Master("/rostest_bind_address")
        deadline = time.monotonic() + WAIT
        while time.monotonic() < deadline:
            publishers = dict((t, p) for t, p in master.getSystemState()[0])
            if "/robot_state_publisher" in publishers.get("/tf_static", []):
                break
            time.sleep(0.5)
        else:
            self.fail("the state publisher did not come up")
        root = _rostest_root()
        sockets = listening_sockets(descendants(root))
        for s in sockets:
            print(("loopback " if s.loopback else "OPEN     ") + str(s))
        commands = {s.command for s in sockets}
        # rostest runs the master inside its own process and starts no rosout.
        for fragment in ("bin/rostest", "state_publisher", "rostest_bind_address"):
            self.assertTrue(any(fragment in c for c in commands), f"no listening socket of {fragment}: {commands}")
        self.assertEqual([str(s) for s in sockets if not s.loopback], [])


if __name__ == "__main__":
    rospy.init_node("rostest_bind_address")
    rostest.rosrun("arm_commander_pkg", "rostest_bind_address", BindAddressTest)
