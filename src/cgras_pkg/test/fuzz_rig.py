"""The rig of the fuzz rostest (fuzz.test): what it watches and how it talks to the nodes.

* :func:`offered_interfaces` enumerates, from the master at run time, every service, action
  server and subscribed (command) topic of our nodes, so a new interface shows up by itself.
* :class:`JointWatch` samples /joint_states (the driver's messages only) and keeps the largest
  deviation from a reference since it was last armed: the "nothing moved" check of every input.
* :class:`Liveness`: every node the master listed at the start is still registered and its
  XML-RPC ``getPid`` answers.
* :class:`FileSnapshot`: mtimes, sizes and hashes of the workspace sources, the top level of
  ``/`` and the decoy directory; what changed between two snapshots outside the allowed dirs.
* :class:`Answer` is what one input got back; the probes live in ``fuzz_probes``.
"""
from __future__ import annotations

import hashlib
import os
import pathlib
import threading
import time
import xmlrpc.client
from dataclasses import dataclass, field
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np
import rosgraph.masterapi
import rospy
from sensor_msgs.msg import JointState

from arm_commander.validation.ros import goal_owners

# Sub-topics of an action server; the action is fuzzed as one interface.
ACTION_SUFFIXES = ("goal", "cancel", "status", "feedback", "result")
ERROR_TEXT_LIMIT = 2000


@dataclass
class Answer:
    """What one input got: answered at all, rejected (success false, goal not SUCCEEDED, an
    error text), the text, the wall seconds it took, and what went wrong with it (problems)."""

    answered: bool
    rejected: bool
    message: str
    seconds: float
    problems: List[str] = field(default_factory=list)


@dataclass
class Interfaces:
    """Our nodes' interfaces: name -> (type, serving node)."""

    services: Dict[str, Tuple[str, str]]
    actions: Dict[str, Tuple[str, str]]
    topics: Dict[str, Tuple[str, List[str]]]

    def all_names(self) -> List[str]:
        """Every interface as 'service:/x', 'action:/x', 'topic:/x'."""
        return ([f"service:{n}" for n in self.services] + [f"action:{n}" for n in self.actions]
                + [f"topic:{n}" for n in self.topics])


def offered_interfaces(master: rosgraph.masterapi.Master, ours: Sequence[str]) -> Interfaces:
    """Services served, action servers run and topics subscribed by the nodes ``ours``."""
    import rosservice
    pubs, subs, srvs = master.getSystemState()
    types = dict(master.getTopicTypes())
    ours_set = set(ours)
    services = {}
    for name, nodes in srvs:
        node = next((n for n in nodes if n in ours_set), None)
        if node:
            services[name] = (rosservice.get_service_type(name), node)
    published = {t: set(n) for t, n in pubs}
    actions = {}
    for topic, nodes in subs:
        if topic.endswith("/goal"):
            base = topic[: -len("/goal")]
            server = next((n for n in nodes if n in ours_set and n in published.get(base + "/status", ())), None)
            if server and types.get(topic, "").endswith("ActionGoal"):
                actions[base] = (types[topic][: -len("Goal")], server)
    topics = {}
    for topic, nodes in subs:
        mine = sorted(n for n in nodes if n in ours_set)
        base, _, suffix = topic.rpartition("/")
        if not mine or (base in actions and suffix in ACTION_SUFFIXES):
            continue
        topics[topic] = (types.get(topic, ""), mine)
    return Interfaces(services, actions, topics)


class JointWatch:
    """The driver's /joint_states: latest positions, age, and the largest deviation from a
    reference since :meth:`arm` (messages the fuzzer itself publishes are ignored)."""

    def __init__(self, topic: str, own_name: str) -> None:
        self._lock = threading.Lock()
        self._own = own_name
        self.latest: Optional[np.ndarray] = None
        self.names: List[str] = []
        self.stamp_wall = 0.0
        self._reference: Optional[np.ndarray] = None
        self.max_deviation = 0.0
        self.count = 0
        self._sub = rospy.Subscriber(topic, JointState, self._on_state, queue_size=50)

    def _on_state(self, msg: JointState) -> None:
        header = getattr(msg, "_connection_header", None) or {}
        if header.get("callerid") == self._own or not msg.position:
            return
        q = np.asarray(msg.position, dtype=float)
        with self._lock:
            self.names = list(msg.name)
            self.latest = q
            self.stamp_wall = time.monotonic()
            self.count += 1
            if self._reference is not None and q.shape == self._reference.shape:
                dev = float(np.max(np.abs(q - self._reference))) if np.all(np.isfinite(q)) else float("inf")
                self.max_deviation = max(self.max_deviation, dev)

    def arm(self) -> None:
        """Start a new window: the reference is the latest state."""
        with self._lock:
            self._reference = None if self.latest is None else self.latest.copy()
            self.max_deviation = 0.0

    def deviation(self) -> float:
        """Largest deviation (rad) from the reference since :meth:`arm`."""
        with self._lock:
            return self.max_deviation

    def age(self) -> float:
        """Wall seconds since the last joint state."""
        return time.monotonic() - self.stamp_wall

    def wait_fresh(self, count: int = 3, timeout: float = 5.0) -> bool:
        """Wait for ``count`` new joint states (the arm's state after an input)."""
        start = self.count
        deadline = time.monotonic() + timeout
        while self.count < start + count and time.monotonic() < deadline:
            time.sleep(0.005)
        return self.count >= start + count


def node_proxy(uri: str, timeout: float = 5.0) -> xmlrpc.client.ServerProxy:
    """An XML-RPC proxy to a node's slave API whose calls time out."""
    return goal_owners.node_proxy(uri, timeout)


class Liveness:
    """The nodes listed at the start: still registered with the master, getPid answering."""

    def __init__(self, master: rosgraph.masterapi.Master, nodes: Iterable[str]) -> None:
        self.master = master
        self.nodes = sorted(nodes)
        self.uris: Dict[str, str] = {}
        self.proxies: Dict[str, xmlrpc.client.ServerProxy] = {}
        self.pids = {n: self._pid(n, True)[0] for n in self.nodes}

    def _pid(self, node: str, ask_master: bool) -> Tuple[Optional[int], str]:
        uri = self.uris.get(node, "")
        if ask_master or not uri:
            try:
                uri = self.uris[node] = self.master.lookupNode(node)
            except Exception as exc:  # noqa: BLE001 - any failure means the node is gone
                return None, f"{node} not registered with the master ({exc})"
        try:
            if node not in self.proxies or ask_master:
                self.proxies[node] = node_proxy(uri)
            code, msg, pid = self.proxies[node].getPid("/fuzz")
        except Exception as exc:  # noqa: BLE001
            return None, f"{node} getPid at {uri} failed: {exc}"
        return (int(pid), "") if code == 1 else (None, f"{node} getPid answered {code} {msg}")

    def problems(self, ask_master: bool = True, nodes: Optional[Sequence[str]] = None) -> List[str]:
        """What is wrong with ``nodes`` (default: all): a node gone (from the master, when asked),
        not answering, or with a new pid (it was restarted)."""
        out = []
        for node in self.nodes if nodes is None else nodes:
            pid, why = self._pid(node, ask_master)
            if pid is None:
                out.append(why)
            elif pid != self.pids[node]:
                out.append(f"{node} restarted (pid {self.pids[node]} -> {pid})")
        return out


class FileSnapshot:
    """A snapshot of files nothing may change: the workspace (but its build products), the top
    level of /, and a decoy directory (hashed)."""

    SKIP_DIRS = {".git", ".venv", "build", "devel", "runs", "__pycache__", ".mypy_cache", ".ruff_cache",
                 "logs", "bench"}

    def __init__(self, workspace: pathlib.Path, decoys: pathlib.Path, allowed: Sequence[pathlib.Path]) -> None:
        self.allowed = [os.path.realpath(a) for a in allowed]
        self.entries: Dict[str, tuple] = {}
        for root, dirs, files in os.walk(workspace):
            dirs[:] = [d for d in dirs if d not in self.SKIP_DIRS]
            for f in files:
                self._add(os.path.join(root, f), hash_it=False)
        for entry in os.scandir("/"):
            if entry.is_dir(follow_symlinks=False):
                self.entries[entry.path] = ("dir",)   # top-level dirs: presence only (others write in /tmp)
            else:
                self._add(entry.path, hash_it=False)
        for root, dirs, files in os.walk(decoys):
            for f in dirs + files:
                self._add(os.path.join(root, f), hash_it=True)

    def _add(self, path: str, hash_it: bool) -> None:
        if any(os.path.realpath(path).startswith(a + os.sep) for a in self.allowed):
            return
        try:
            st = os.lstat(path)
        except OSError:
            return
        digest = ""
        if hash_it and os.path.isfile(path) and not os.path.islink(path) and st.st_size < 1 << 20:
            digest = hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()
        self.entries[path] = (st.st_mtime_ns, st.st_size, st.st_mode, digest)

    def changes(self, later: "FileSnapshot") -> List[str]:
        """Paths created, removed or changed since this snapshot."""
        out = [f"created {p}" for p in sorted(set(later.entries) - set(self.entries))]
        out += [f"removed {p}" for p in sorted(set(self.entries) - set(later.entries))]
        out += [f"changed {p}" for p in sorted(set(self.entries) & set(later.entries))
                if self.entries[p] != later.entries[p]]
        return out


def judge(answer: Answer, expect: str, hints: Sequence[str]) -> None:
    """Add to ``answer.problems`` what is wrong with the answer to a bad input: no answer,
    accepted when a rejection was due, an error text that is empty, too long, or names
    none of ``hints`` (the field or the value)."""
    if not answer.answered:
        answer.problems.append(f"no answer within the bound ({answer.message})")
        return
    if expect != "reject":
        return
    if not answer.rejected:
        answer.problems.append(f"accepted: {answer.message[:300]!r}")
        return
    text = answer.message
    if not text.strip():
        answer.problems.append("rejected with an empty message")
    elif len(text) > ERROR_TEXT_LIMIT:
        answer.problems.append(f"error text of {len(text)} chars (limit {ERROR_TEXT_LIMIT}): {text[:200]!r}...")
    elif hints and not any(h.lower() in text.lower() for h in hints):
        answer.problems.append(f"error names none of {list(hints)[:4]}: {text[:300]!r}")


@dataclass
class Case:
    """One bad input: the interface it goes to, a label, how to send it, what must come back
    ("reject": a rejection naming one of ``hints``; "any": any answer) and whether it could
    take planning time (such cases are few)."""

    interface: str
    label: str
    send: Callable[[], Answer]
    expect: str = "reject"
    hints: Tuple[str, ...] = ()
    protocol: bool = False   # a protocol-level input (wrong type, garbage), not a content one
