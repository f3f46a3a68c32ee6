"""Every socket that our launch files and the mission runner open listens on 127.0.0.1 unless
configured otherwise (issue 10, item 6; README "Network exposure").

The sockets are read from /proc (tests/listening_sockets.py): every listening TCP socket and
unbound-remote UDP socket of every process below this pytest process. Cases:

1. the env hook: devel/setup.bash sets ROS_IP=127.0.0.1 and ROS_ETC_DIR (our roscore.xml) unless
   ROS_IP / ROS_HOSTNAME is set;
2. what `make demo` starts (RosSession on a free port, no ROS_IP in the environment,
   launch/cgras.launch, the mission's bag recorder): all on loopback, and each expected process
   is seen listening (so the check cannot pass on an empty list);
3. ROS_IP set to this machine's address (RosSession(ros_ip=...)) + launch/sim.launch: the
   master, rosout and the nodes listen on 0.0.0.0, i.e. opening up is a setting;
4. Debian's C++ robot_state_publisher under ROS_IP=127.0.0.1 still listens on 0.0.0.0 (its
   XML-RPC server, xmlrpcpp): why sim.launch starts ours by default.
A rostest-started master is covered by src/arm_commander_pkg/test/bind_address.test.
"""
from __future__ import annotations

import os
import pathlib
import socket
import subprocess
import sys
import time
import xmlrpc.client

import pytest
from listening_sockets import ListeningSocket, descendants, listening_sockets

ROOT = pathlib.Path(__file__).resolve().parents[1]
URDF = ROOT / "urdf" / "ur10_camera.urdf"

pytestmark = pytest.mark.ros

# cmdline fragment -> the process it names, for everything cgras.launch + the mission start.
MISSION_PROCESSES = {
    "rosmaster": "master", "arm_commander_pkg/rosout": "rosout", "nodes/sim_driver": "sim driver",
    "nodes/state_publisher": "state publisher", "nodes/commander_node": "commander",
    "nodes/task_server": "task server", "bag_recorder": "bag recorder", "roslaunch": "roslaunch",
}

# Processes with an XML-RPC server only (no topics, so no TCPROS server).
ONLY_XMLRPC = ("master", "roslaunch")


def _sockets() -> list:
    return listening_sockets(descendants(os.getpid())[1:])


def _report(title: str, sockets) -> None:
    print(f"\n{title}: {len(sockets)} listening sockets")
    for s in sorted(sockets, key=lambda s: (s.pid, s.protocol, s.port)):
        print(("  loopback " if s.loopback else "  OPEN     ") + str(s))


def _listening_by(sockets, fragments) -> dict:
    return {name: [s for s in sockets if frag in s.command] for frag, name in fragments.items()}


def _wait_for_listeners(fragments, timeout: float) -> list:
    """The sockets, once every process named in ``fragments`` listens on its TCP ports
    (a node: XML-RPC + TCPROS; the master, roslaunch: XML-RPC); fails naming those that never did."""
    deadline = time.monotonic() + timeout
    while True:
        sockets = _sockets()
        missing = [n for n, socks in _listening_by(sockets, fragments).items()
                   if len({(s.protocol, s.port) for s in socks if s.protocol.startswith("tcp")}) < (
                       1 if n in ONLY_XMLRPC else 2)]
        if not missing:
            return sockets
        if time.monotonic() > deadline:
            _report("so far", sockets)
            pytest.fail(f"not listening after {timeout:g} s: {missing}")
        time.sleep(1.0)


def _machine_address():
    """A non-loopback IPv4 address of this machine (no packet is sent), or None."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("203.0.113.1", 9))   # TEST-NET-3: picks the default route's source address
            address = probe.getsockname()[0]
        except OSError:
            return None
    return None if address.startswith("127.") or address == "0.0.0.0" else address


def _hook_env(**preset: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_IP", "ROS_HOSTNAME", "ROS_ETC_DIR")}
    env.update(preset)
    out = subprocess.run(["bash", "-c", f"set --; source '{ROOT}/devel/setup.bash' && env"], env=env,
                         capture_output=True, text=True, timeout=120, check=True).stdout
    return dict(line.split("=", 1) for line in out.splitlines() if "=" in line)


def test_env_hook_defaults_to_loopback_and_our_roscore():
    env = _hook_env()
    assert env.get("ROS_IP") == "127.0.0.1"
    etc = pathlib.Path(env["ROS_ETC_DIR"])
    assert (etc / "roscore.xml").is_file() and "arm_commander_pkg" in (etc / "roscore.xml").read_text()
    assert (etc / "python_logging.conf").is_file()
    assert _hook_env(ROS_IP="192.0.2.7")["ROS_IP"] == "192.0.2.7"        # a deliberate setting stays
    opened = _hook_env(ROS_HOSTNAME="robot-pc")
    assert opened["ROS_HOSTNAME"] == "robot-pc" and "ROS_IP" not in opened


def test_everything_the_mission_starts_listens_on_loopback(tmp_path, monkeypatch):
    from arm_commander.ros.session import RosSession
    monkeypatch.delenv("ROS_IP", raising=False)            # only the master URI, as the issue did
    monkeypatch.delenv("ROS_HOSTNAME", raising=False)
    t0 = time.monotonic()
    with RosSession(log_dir=tmp_path / "logs", startup_timeout=120.0) as ros:
        ros.launch(ROOT / "launch" / "cgras.launch", use_sim_time="true", real_time_factor="2",
                   output_dir=str(tmp_path / "out"))
        ros.wait_for_topic("/task/status", timeout=600.0)
        ros.run([sys.executable, "-m", "arm_commander.ros.bag_recorder", "-O", str(tmp_path / "m.bag"),
                 "/joint_states", "/tf"], "bag_recorder")
        sockets = _wait_for_listeners(MISSION_PROCESSES, timeout=300.0)
        print(f"graph up after {time.monotonic() - t0:.0f} s")
    _report("cgras.launch + mission recorder, ROS_IP unset", sockets)
    assert all(isinstance(s, ListeningSocket) for s in sockets)
    open_sockets = [str(s) for s in sockets if not s.loopback]
    assert not open_sockets, "listening beyond loopback:\n" + "\n".join(open_sockets)


def test_ros_ip_set_to_the_machine_address_opens_the_graph(tmp_path):
    address = _machine_address()
    if address is None:
        pytest.skip("this machine has no non-loopback IPv4 address to open the graph on")
    from arm_commander.ros.session import RosSession
    fragments = {"rosmaster": "master", "arm_commander_pkg/rosout": "rosout",
                 "nodes/sim_driver": "sim driver", "nodes/state_publisher": "state publisher"}
    with RosSession(log_dir=tmp_path / "logs", startup_timeout=120.0, ros_ip=address) as ros:
        assert os.environ["ROS_IP"] == address
        ros.launch(ROOT / "launch" / "sim.launch", use_sim_time="true", real_time_factor="2")
        ros.wait_for_topic("/tf_static", timeout=600.0)
        sockets = _wait_for_listeners(fragments, timeout=300.0)
    _report(f"sim.launch with ROS_IP={address}", sockets)
    for name, socks in _listening_by(sockets, fragments).items():
        tcp = [s for s in socks if s.protocol.startswith("tcp")]
        assert tcp and all(s.address in ("0.0.0.0", "::") for s in tcp), (name, [str(s) for s in tcp])


def test_debian_robot_state_publisher_ignores_loopback_ros_ip(tmp_path):
    from arm_commander.ros.session import RosSession
    with RosSession(log_dir=tmp_path / "logs", startup_timeout=120.0, ros_ip="127.0.0.1") as ros:
        xmlrpc.client.ServerProxy(ros.master_uri).setParam("/test", "/robot_description", URDF.read_text())
        ros.run(["rosrun", "robot_state_publisher", "robot_state_publisher"], "robot_state_publisher")
        ros.wait_for_topic("/tf_static", timeout=300.0)
        sockets = _wait_for_listeners({"robot_state_publisher/robot_state_publisher": "C++ rsp"}, 120.0)
    cpp = [s for s in sockets if "robot_state_publisher/robot_state_publisher" in s.command]
    _report("Debian's robot_state_publisher, ROS_IP=127.0.0.1", cpp)
    assert any(s.address == "0.0.0.0" for s in cpp), [str(s) for s in cpp]      # xmlrpcpp: INADDR_ANY
    assert any(s.loopback for s in cpp), [str(s) for s in cpp]                  # its TCPROS: loopback
