"""The fuzz plan: which generator covers which interface, and the cases of a run.

:data:`COVERED` names every interface our nodes offer that has content-level cases (relative to
the namespace of the node serving it); :func:`uncovered` compares it with what the master lists
at run time, so a new service, action or command topic without fuzz cases fails the test.
Services whose request has no fields can carry no bad content: they get the protocol-level
cases (wrong type, garbage bytes) and a plain call in the wrong state where that is harmless.
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List

from fuzz_cases_move import Ctx, move_cases, servo_cases
from fuzz_cases_services import commander_requests
from fuzz_cases_system import (
    bound_of,
    driver_requests,
    expand,
    garbage_payloads,
    task_goals,
    tolerance_cases,
    topic_messages,
    trajectory_cases,
)
from fuzz_probes import (
    ActionProbe,
    ServiceProbe,
    TopicProbe,
    bad_slave_call,
    garbage_to_service,
    wrong_type_service,
    wrong_type_topic,
)
from fuzz_rig import Answer, Case, Interfaces

# Topics our nodes subscribe to that are not fuzzed, with the reason (reported in the summary).
EXCLUDED_TOPICS = {
    "/clock": "a clock jump rewinds every node: the liveness part's clock-jump fault test covers it",
}
# Empty-request services that may be called as they are: harmless in any state (queries, popups,
# an unlock or play while nothing is stopped, a reset of a guard that is not set).
HARMLESS_CALLS = ("get_loggers", "list", "get_robot_info", "list_objects", "list_controllers", "get_robot_mode",
                  "get_safety_mode", "program_running", "close_popup", "close_safety_popup",
                  "unlock_protective_stop", "play", "reset_robot", "reset_guard", "tree/dot", "tree/table",
                  "tf2_frames", "brake_release", "capture")


def _service_cases(name: str, probe: ServiceProbe, requests: List) -> List[Case]:
    # rospy's own set_logger_level has no error channel (an empty response, a log line): any answer.
    expect = "any" if name.endswith("/set_logger_level") else "reject"
    return [Case(f"service:{name}", label, (lambda f=fields: probe.call(probe.request(**f))), expect, hints)
            for label, fields, hints in requests]


class Plan:
    """Builds every case of a run from the interfaces the master lists."""

    def __init__(self, ifaces: Interfaces, ctx: Ctx, pings: List[Callable[[], Answer]], sizes: Dict[str, int]) -> None:
        self.ifaces = ifaces
        self.ctx = ctx
        self.pings = pings
        self.sizes = sizes
        self.covered: Dict[str, int] = {}
        self.cases: List[Case] = []

    def _add(self, cases: List[Case]) -> None:
        for case in cases:
            if not case.protocol:
                self.covered[case.interface] = self.covered.get(case.interface, 0) + 1
        self.cases.extend(cases)

    def build(self) -> List[Case]:
        """Content cases for each interface, then the protocol cases for all."""
        self._services()
        self._actions()
        self._topics()
        self._protocol()
        return self.cases

    def _services(self) -> None:
        requests: Dict[str, List] = {}
        for prefix, made in (("/commander/", commander_requests(self.ctx, self.sizes["service"])),
                             ("/", driver_requests(self.ctx, self.sizes["service"]))):
            requests.update({prefix + k: v for k, v in made.items()})
        requests.update(_logger_requests(self.ifaces))
        for name in sorted(self.ifaces.services):
            probe = ServiceProbe(name)
            if name in requests:
                self._add(_service_cases(name, probe, requests[name]))
            elif not probe.request_class.__slots__ and name.endswith(HARMLESS_CALLS):
                self._add([Case(f"service:{name}", "call in the current state", (lambda p=probe: p.call(p.request())),
                                "any")])

    def _actions(self) -> None:
        sizes = self.sizes
        for name, (action_type, _node) in sorted(self.ifaces.actions.items()):
            probe = ActionProbe(name, action_type)
            iface = f"action:{name}"
            if action_type.endswith("/MoveAction"):
                self._add(move_cases(iface, probe, self.ctx, sizes["random_moves"]))
            elif action_type.endswith("/ServoAction"):
                self._add(servo_cases(iface, probe, self.ctx, sizes["random_servo"]))
            elif action_type.endswith("/TaskAction"):
                self._add([Case(iface, label,
                                (lambda n=n, j=j, c=c, pr=probe: pr.send(pr.goal(name=n, parameters_json=j), cancel=c)),
                                "any" if c else "reject", hints)
                           for label, n, j, hints, c in task_goals(self.ctx, sizes["random_tasks"])])
            elif action_type.endswith("/FollowJointTrajectoryAction"):
                self._add(self._trajectory_goals(iface, probe))
            self._add(_cancel_cases(iface, probe))

    def _trajectory_goals(self, iface: str, probe: ActionProbe) -> List[Case]:
        out = [Case(iface, label, (lambda t=t: probe.send(probe.goal(trajectory=expand(t)), bound=bound_of(t))),
                    "reject", hints)
               for label, t, hints in trajectory_cases(self.ctx, self.sizes["trajectories"])]
        if hasattr(probe.goal_class(), "goal_tolerance") and "control_msgs" in probe.type:
            base = trajectory_cases(self.ctx, 1)[0][1]   # duplicate joint: invalid on its own too
            base.joint_names = list(self.ctx.joint_names)
            base.points[0].positions = list(self.ctx.q)
            for label, fields, hints in tolerance_cases(self.ctx):
                out.append(Case(iface, label, (lambda f=fields: probe.send(probe.goal(trajectory=base, **f))),
                                "any", hints))
        return out

    def _topics(self) -> None:
        messages = topic_messages(self.ctx, self.sizes["topic"])
        from trajectory_msgs.msg import JointTrajectory
        for topic in sorted(self.ifaces.topics):
            if topic in EXCLUDED_TOPICS:
                continue
            rel = topic.lstrip("/")
            if rel == "sim/command":
                probe = TopicProbe(topic, JointTrajectory, self.pings, status_topic="/sim/command_status")
                self._add([Case(f"topic:{topic}", label,
                                (lambda t=t, pr=probe: pr.publish(expand(t), expect_status=True, bound=bound_of(t))),
                                "reject", hints)
                           for label, t, hints in trajectory_cases(self.ctx, self.sizes["topic"])
                           if t.points or "no points" not in hints])   # an empty command means "stop"
            elif rel in messages:
                items = messages[rel]
                if items:
                    probe = TopicProbe(topic, type(items[0][1]), self.pings)
                    self._add([Case(f"topic:{topic}", label, (lambda m=m, pr=probe: pr.publish(m)), "any")
                               for label, m in items])
                else:
                    self.covered[f"topic:{topic}"] = 0

    def _protocol(self) -> None:
        from std_msgs.msg import Int8, String
        from std_srvs.srv import SetBool, Trigger
        for name, (srv_type, _node) in sorted(self.ifaces.services.items()):
            wrong = SetBool if srv_type == "std_srvs/Trigger" else Trigger
            self.cases.append(Case(f"service:{name}", "wrong request type",
                                   (lambda n=name, w=wrong: wrong_type_service(n, w)), "any", protocol=True))
            for label, payload in garbage_payloads():
                self.cases.append(Case(f"service:{name}", f"garbage: {label}",
                                       (lambda n=name, b=payload: garbage_to_service(n, b)), "any", protocol=True))
        topics = [f"{a}/goal" for a in self.ifaces.actions] + [f"{a}/cancel" for a in self.ifaces.actions]
        topics += [t for t in self.ifaces.topics if t not in EXCLUDED_TOPICS]
        for topic in sorted(topics):
            msg_type = self.ifaces.topics.get(topic, ("",))[0]
            wrong, msg = (Int8, Int8(data=-1)) if msg_type == "std_msgs/String" else (String, String(data="{" * 1000))
            iface = f"action:{topic.rsplit('/', 1)[0]}" if topic not in self.ifaces.topics else f"topic:{topic}"
            self.cases.append(Case(iface, f"wrong type on {topic}",
                                   (lambda t=topic, w=wrong, m=msg: wrong_type_topic(t, w, m)), "any", protocol=True))

    def slave_cases(self, uris: Dict[str, str]) -> List[Case]:
        """Bad XML-RPC calls to each node's slave API (never publisherUpdate or shutdown: those are
        the master's to make)."""
        out = []
        for node, uri in sorted(uris.items()):
            calls = [("requestTopic", "/fuzz", "/fuzz_no_such_topic", [["TCPROS"]]),
                     ("requestTopic", "/fuzz", "/joint_states", [["UDPROS", "x", 1]]),
                     ("requestTopic", "/fuzz", "/joint_states", [[]]), ("requestTopic", "/fuzz", "/joint_states", []),
                     ("paramUpdate", "/fuzz", "/fuzz_no_such_param", 1), ("getPid",),
                     ("fuzzNoSuchMethod", "/fuzz"), ("getBusStats", "/fuzz", "extra", "args")]
            for method, *args in calls:
                out.append(Case(f"xmlrpc:{node}", f"{method}{tuple(args)}"[:60],
                                (lambda u=uri, m=method, a=args: bad_slave_call(u, m, *a)), "any"))
        return out


def _cancel_cases(iface: str, probe: ActionProbe) -> List[Case]:
    import rospy

    def cancel(goal_id: str, stamp: Any) -> Answer:
        probe.cancel(goal_id, stamp)
        return Answer(True, True, f"cancel {goal_id[:20]!r} published", 0.0)
    return [Case(iface, f"cancel {label}", (lambda g=g, s=s: cancel(g, s)), "any")
            for label, g, s in (("unknown id", "fuzz-no-such-goal", None), ("all (stamp 0)", "", None),
                                ("huge id", "x" * 100_000, None), ("past stamp", "", rospy.Time(1)))]


def _logger_requests(ifaces: Interfaces) -> Dict[str, List]:
    out = {}
    for name in ifaces.services:
        if name.endswith("/set_logger_level"):
            out[name] = [("unknown level", {"logger": "rosout", "level": "NOT_A_LEVEL"}, ("level", "NOT_A_LEVEL")),
                         ("empty level", {"logger": "rosout", "level": ""}, ("level",)),
                         ("huge logger", {"logger": "x" * 100_000, "level": "bogus"}, ("level", "bogus"))]
    return out


def uncovered(ifaces: Interfaces, covered: Dict[str, int]) -> List[str]:
    """Interfaces the master lists that have no content case and no reason to have none."""
    out = []
    for name in ifaces.all_names():
        if name in covered:
            continue
        kind, _, real = name.partition(":")
        if kind == "topic" and real in EXCLUDED_TOPICS:
            continue
        if kind == "service" and not ServiceProbe(real).request_class.__slots__:
            continue   # no request fields: protocol cases only
        out.append(name)
    return out
