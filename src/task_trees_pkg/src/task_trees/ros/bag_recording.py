"""A bag recorder process for programs that are already nodes (rostests, tools): `BagRecording`.

The mission runner records the mission bag with `arm_commander.ros.bag_recorder` in a process of
its own; a test node that wants the same bag of some topics starts the same recorder the same
way: in-process it would share rospy's one subscription per topic with the node's own typed
subscribers (rospy hands every subscriber of a topic the first one's message class, and the
recorder needs the raw bytes). `BagRecording(path, topics)` starts it and waits (bounded, wall
time) until the master lists it among the subscribers of every topic; `stop()` ends it with
SIGINT (the bag is closed and indexed), bounded, then harder. As a context manager it records
while the block runs and raises if the recorder did not end cleanly (the bag may be incomplete):

    with BagRecording(run_dir / "mission.bag", ["/joint_states", "/task_status"]):
        ...  # run the tasks
    make_report(run_dir, plugins=[...])   # the bag is closed here
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Optional, Sequence

__all__ = ["BagRecording"]


class BagRecording:
    """`python -m arm_commander.ros.bag_recorder -O path topics...` (see the module docstring)."""

    def __init__(self, path: str, topics: Sequence[str], *, ready_timeout: float = 30.0) -> None:
        import rosgraph
        self.path = str(path)
        self.topics = ["/" + t.lstrip("/") for t in topics]
        if not self.topics:
            raise ValueError("BagRecording: no topic to record")
        self.proc = subprocess.Popen([sys.executable, "-m", "arm_commander.ros.bag_recorder", "-O", self.path,
                                      *self.topics], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True)
        master = rosgraph.Master("/bag_recording")
        deadline = time.monotonic() + ready_timeout
        while not self._subscribed(master):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                err = self.stop()
                raise RuntimeError(f"BagRecording: the recorder did not subscribe {self.topics} within "
                                   f"{ready_timeout:g} s: {err}")
            time.sleep(0.1)

    def _subscribed(self, master) -> bool:
        _pubs, subs, _srvs = master.getSystemState()
        recording = {topic for topic, nodes in subs if any("bag_recorder" in n for n in nodes)}
        return set(self.topics) <= recording

    def stop(self, timeout: float = 15.0) -> str:
        """End the recorder (SIGINT: it closes the bag); its stderr ("" if none)."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if self.proc.poll() is not None:
                break
            try:
                os.killpg(self.proc.pid, sig)
                self.proc.wait(timeout=wait)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                continue
        err: Optional[str] = self.proc.stderr.read() if self.proc.stderr is not None else ""
        return err or ""

    def __enter__(self) -> "BagRecording":
        return self

    def __exit__(self, *_exc) -> None:
        err = self.stop()
        if self.proc.returncode != 0:
            raise RuntimeError(f"BagRecording: the recorder of {self.path} ended with exit code "
                               f"{self.proc.returncode}: {err[-500:]}")
