"""A mission's bag recorded from a program that is itself a node (a rostest node): the mission
runner's recorder (arm_commander.ros.bag_recorder) in its own process, because a rospy node
cannot subscribe a topic as ``AnyMsg`` that it already subscribes with the topic's type.

    with recorded_bag(run_dir / "mission.bag", ["/joint_states", "/task_status"]):
        ...  # run the tasks
    make_report(run_dir, plugins=[...])   # the bag is closed here
"""
from __future__ import annotations

import contextlib
import pathlib
import signal
import subprocess
import sys
import time
from typing import Iterator, Sequence

__all__ = ["recorded_bag", "subscribed"]


def subscribed(node_prefix: str, topics: Sequence[str], caller: str = "/recorded_bag") -> bool:
    """Every topic has a subscriber whose node name starts with ``node_prefix`` (at the master)."""
    import rosgraph
    _, subscribers, _ = rosgraph.Master(caller).getSystemState()
    by_topic = dict(subscribers)
    return all(any(n.startswith(node_prefix) for n in by_topic.get(t, [])) for t in topics)


@contextlib.contextmanager
def recorded_bag(path: pathlib.Path, topics: Sequence[str], timeout: float = 60.0) -> Iterator[subprocess.Popen]:
    """Record ``topics`` (absolute names) to ``path`` while the block runs: waits (at most
    ``timeout`` wall s) until the recorder subscribes each, closes the bag on exit (SIGINT, as
    rosbag record); RuntimeError if it does not subscribe or does not end cleanly in time."""
    topics = ["/" + t.lstrip("/") for t in topics]
    pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen([sys.executable, "-m", "arm_commander.ros.bag_recorder", "-O", str(path), *topics])
    try:
        deadline = time.monotonic() + timeout
        while not subscribed("/bag_recorder", topics):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the bag recorder of {path} did not subscribe {topics} within {timeout:g} s "
                                   f"(exit code {proc.poll()})")
            time.sleep(0.2)
        yield proc
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise RuntimeError(f"the bag recorder of {path} did not end within {timeout:g} s of SIGINT") from None
    if proc.returncode != 0:
        raise RuntimeError(f"the bag recorder of {path} ended with exit code {proc.returncode}")
