"""A private ROS master on a free port plus roslaunch processes, for runners and benchmarks.

`make demo`, the benchmarks and some tests need a whole ROS graph that they own: their own
roscore (so nothing clashes with a master a user already runs) and launch files started and
stopped by the program. `RosSession` does that with subprocesses and timeouts everywhere:

    with RosSession() as ros:                  # roscore on a free port, ROS_MASTER_URI set
        ros.launch("launch/sim.launch", use_sim_time="true", real_time_factor="4")
        ros.wait_for_topic("/joint_states", timeout=60)
        ...                                    # rospy.init_node(...) in this process is fine now

On exit every launched process group gets SIGINT, then SIGTERM/SIGKILL if it does not end.

Nodes of the launch files may die and be respawned by roslaunch (launch/*.launch: respawn) while
the launch itself runs on; :meth:`RosSession.node_events` reads roslaunch's own reports of that
from the session's logs ("[commander-3] process has died [pid ..., exit code -9, ...]",
"[commander-3] restarting process"), so that a runner can report every death.

Loopback by default: unless ROS_IP or ROS_HOSTNAME is set (or ``ros_ip`` is given), the session
sets ROS_IP=127.0.0.1, so the master and every rospy node it starts listen on 127.0.0.1 only
(README: "Network exposure"); ``loopback_env`` applies the same rule to any environment.
"""
from __future__ import annotations

import os
import pathlib
import re
import signal
import socket
import subprocess
import time
from typing import Dict, List, MutableMapping, Optional

LOOPBACK = "127.0.0.1"


def loopback_env(env: MutableMapping[str, str], ros_ip: Optional[str] = None) -> MutableMapping[str, str]:
    """Apply the workspace's address rule to ``env`` (returned): ``ros_ip`` if given (and
    ROS_HOSTNAME dropped, as it would win over ROS_IP), else ROS_IP / ROS_HOSTNAME as set, else
    ROS_IP=127.0.0.1. An empty value counts as unset (rosgraph ignores it too)."""
    if ros_ip is not None:
        if not ros_ip.strip():
            raise ValueError(f"ros_ip must be an address or host name, got {ros_ip!r}")
        env["ROS_IP"] = ros_ip
        env.pop("ROS_HOSTNAME", None)
    elif not env.get("ROS_IP") and not env.get("ROS_HOSTNAME"):
        env.pop("ROS_HOSTNAME", None)
        env["ROS_IP"] = LOOPBACK
    return env

# roslaunch's process monitor (roslaunch/pmon.py, nodeprocess.py): one line per event.
_NODE_EVENT = re.compile(r"^\[(?P<process>[^\]\s]+)\] (?P<what>process has died|process has finished cleanly|"
                         r"restarting process)(?: \[pid (?P<pid>\d+), exit code (?P<code>-?\d+))?")
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def parse_node_events(text: str) -> List[dict]:
    """roslaunch's node events in `text` (its output), in order: {"process", "event" ("died",
    "exited" cleanly, "restarted"), "pid", "exit_code"} (None where roslaunch does not say)."""
    events = []
    for line in _ANSI.sub("", text).splitlines():
        match = _NODE_EVENT.match(line.strip())
        if match is None:
            continue
        what = match["what"]
        event = "died" if what.startswith("process has died") else "exited" if "cleanly" in what else "restarted"
        events.append({"process": match["process"], "event": event,
                       "pid": int(match["pid"]) if match["pid"] else None,
                       "exit_code": int(match["code"]) if match["code"] else None})
    return events


def free_port() -> int:
    """A TCP port that was free a moment ago (the kernel's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class RosSessionError(RuntimeError):
    """The master or a launched process could not be started or did not come up in time."""


class RosSession:
    """Owns a roscore on a free port and the roslaunch processes started through it."""

    def __init__(self, log_dir: Optional[os.PathLike] = None, port: Optional[int] = None,
                 startup_timeout: float = 30.0, ros_ip: Optional[str] = None):
        """``ros_ip``: the address the nodes advertise and bind to (see ``loopback_env``)."""
        self.port = port or free_port()
        self.ros_ip = ros_ip
        self.master_uri = f"http://127.0.0.1:{self.port}"
        self.log_dir = pathlib.Path(log_dir) if log_dir else None
        self.startup_timeout = startup_timeout
        self._procs: List[subprocess.Popen] = []
        self._logs = []
        self._launch_names: List[str] = []   # log names of the roslaunch processes (kept after shutdown)
        self._saved_env: Dict[str, Optional[str]] = {}

    # -- lifecycle -----------------------------------------------------------------------
    def __enter__(self) -> "RosSession":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.shutdown()

    def start(self) -> None:
        """Start roscore and point this process (and its children) at it."""
        for key in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME"):
            self._saved_env[key] = os.environ.get(key)
        os.environ["ROS_MASTER_URI"] = self.master_uri
        loopback_env(os.environ, self.ros_ip)
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            os.environ.setdefault("ROS_LOG_DIR", str(self.log_dir / "ros_log"))
        roscore = self._spawn(["roscore", "-p", str(self.port)], "roscore")
        deadline = time.monotonic() + self.startup_timeout
        while not self.master_is_up():
            if time.monotonic() > deadline:
                self.shutdown()
                raise RosSessionError(f"roscore on port {self.port} did not come up within "
                                      f"{self.startup_timeout} s")
            if roscore.poll() is not None:
                # roslaunch gives its own master about 10 s to answer; on a loaded machine that
                # can pass ("could not contact master"): start it again while time is left.
                code = roscore.returncode
                self._procs.remove(roscore)
                if time.monotonic() + 5.0 > deadline:
                    self.shutdown()
                    raise RosSessionError(f"roscore exited with code {code}")
                roscore = self._spawn(["roscore", "-p", str(self.port)], "roscore")
                self._procs.insert(0, self._procs.pop())
            time.sleep(0.1)

    def master_is_up(self) -> bool:
        """True once the master answers getSystemState."""
        import xmlrpc.client
        try:
            code, _, _ = xmlrpc.client.ServerProxy(self.master_uri).getSystemState("/ros_session")
            return code == 1
        except OSError:
            return False

    def launch(self, launch_file: os.PathLike, name: Optional[str] = None, **args: str) -> subprocess.Popen:
        """Start `roslaunch <file> key:=value ...` against this session's master."""
        path = pathlib.Path(launch_file)
        if not path.is_file():
            raise RosSessionError(f"launch file {str(path)!r} does not exist")
        cmd = ["roslaunch", "--wait", str(path)] + [f"{k}:={v}" for k, v in args.items()]
        self._launch_names.append(name or path.stem)
        return self._spawn(cmd, name or path.stem)

    def run(self, cmd: List[str], name: str) -> subprocess.Popen:
        """Start any other command (rosbag record, rosrun ...) as part of the session."""
        return self._spawn(cmd, name)

    def stop(self, proc: subprocess.Popen, timeout: float = 15.0) -> Optional[int]:
        """Stop one process group: SIGINT (clean ROS shutdown, rosbag closes its bag), then harder."""
        if proc.poll() is not None:
            return proc.returncode
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                return proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        return proc.poll()

    def shutdown(self) -> None:
        """Stop every process of the session, newest first (roscore last), and restore env."""
        for proc in reversed(self._procs):
            self.stop(proc)
        self._procs.clear()
        for log in self._logs:
            log.close()
        self._logs.clear()
        for key, value in self._saved_env.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        self._saved_env.clear()

    def node_events(self) -> List[dict]:
        """Deaths, clean exits and restarts of launched nodes so far (roslaunch's reports in this
        session's launch logs; each event also names its `launch`). Empty without a log_dir."""
        events: List[dict] = []
        if not self.log_dir:
            return events
        for name in dict.fromkeys(self._launch_names):
            path = self.log_dir / f"{name}.log"
            if not path.is_file():
                continue
            text = path.read_bytes().decode("utf-8", "replace")
            events += [{**event, "launch": name} for event in parse_node_events(text)]
        return events

    # -- waiting -------------------------------------------------------------------------
    def wait_for_topic(self, topic: str, timeout: float) -> None:
        """Block until some node publishes `topic` (raises RosSessionError after `timeout`)."""
        import xmlrpc.client
        proxy = xmlrpc.client.ServerProxy(self.master_uri)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self._check_alive()
            code, _, state = proxy.getSystemState("/ros_session")
            if code == 1 and any(t == topic and pubs for t, pubs in state[0]):
                return
            time.sleep(0.2)
        raise RosSessionError(f"no publisher of {topic!r} within {timeout} s")

    def wait_for_service(self, service: str, timeout: float) -> None:
        """Block until `service` is advertised (raises RosSessionError after `timeout`)."""
        import xmlrpc.client
        proxy = xmlrpc.client.ServerProxy(self.master_uri)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self._check_alive()
            code, _, uri = proxy.lookupService("/ros_session", service)
            if code == 1 and uri:
                return
            time.sleep(0.2)
        raise RosSessionError(f"service {service!r} not advertised within {timeout} s")

    # -- internals -----------------------------------------------------------------------
    def _spawn(self, cmd: List[str], name: str) -> subprocess.Popen:
        if self.log_dir:
            log = open(self.log_dir / f"{name}.log", "ab")
            self._logs.append(log)
            out = err = log
        else:
            out, err = subprocess.DEVNULL, subprocess.DEVNULL
        env = dict(os.environ)
        try:
            proc = subprocess.Popen(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env,
                                    start_new_session=True)
        except FileNotFoundError as exc:
            raise RosSessionError(f"cannot run {cmd[0]!r}: {exc}") from exc
        proc.session_name = name  # type: ignore[attr-defined]
        self._procs.append(proc)
        return proc

    def _check_alive(self) -> None:
        for proc in self._procs:
            if proc.poll() is not None:
                raise RosSessionError(f"{getattr(proc, 'session_name', proc.args[0])} exited with "
                                      f"code {proc.returncode}")
