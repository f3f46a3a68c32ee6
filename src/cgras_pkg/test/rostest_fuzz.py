#!/usr/bin/env python3
"""rostest node for fuzz.test: thousands of bad inputs to every action, service and command
topic of the running CGRAS system (sim driver, commander, task server), enumerated from the
master at run time.

For each input: an answer within 10 s (a service reply, a goal's terminal state, or for a topic
the subscribers still answering), a clear error (non-empty, <= 2,000 chars, naming the field or
the value), no motion (every /joint_states sample within 1e-4 rad of the state before), every
node alive (registered, getPid answering, same pid). Before and after: no file changed outside
the allowed directories (workspace sources, the top level of /, a decoy directory the bad paths
aim at). A summary table (interface, inputs, rejected, errors, max answer time) goes to stdout,
to $ROS_HOME/fuzz_summary.txt and next to the rostest results.
"""
import os
import pathlib
import sys

from arm_commander.workspace_venv import reexec_in_workspace_venv  # noqa: E402 - stdlib only

reexec_in_workspace_venv(__file__, "py_trees")  # py_trees, PyBullet, ... live in the workspace .venv
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import unittest  # noqa: E402

import rosgraph.masterapi  # noqa: E402
import rospy  # noqa: E402
import rostest  # noqa: E402

from fuzz_cases_move import Ctx  # noqa: E402
from fuzz_plan import EXCLUDED_TOPICS, Plan, uncovered  # noqa: E402
from fuzz_probes import ServiceProbe  # noqa: E402
from fuzz_report import Report, make_decoys  # noqa: E402
from fuzz_rig import Answer, FileSnapshot, JointWatch, Liveness, judge, offered_interfaces  # noqa: E402
from fuzz_values import Picker  # noqa: E402

STARTUP = 240.0        # wall s: every node up, the arm at rest
NOTHING_MOVED = 1e-4   # rad


class TestFuzz(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("fuzz")
        cls.master = rosgraph.masterapi.Master(rospy.get_name())
        cls.watch = JointWatch(rospy.get_param("~joint_states", "/joint_states"), rospy.get_name())
        foreign = set(rospy.get_param("~foreign_nodes", "/rosout /robot_state_publisher").split())
        cls.ours = sorted(rospy.get_param("~nodes").split())
        cls._wait_ready()
        cls.nodes = sorted(n for n in _master_nodes(cls.master) if n != rospy.get_name())
        cls.liveness = Liveness(cls.master, cls.nodes)
        cls.ifaces = offered_interfaces(cls.master, [n for n in cls.nodes if n not in foreign])
        workspace = pathlib.Path(rospy.get_param("~workspace")).resolve()
        allowed = [pathlib.Path(p) for p in rospy.get_param("~allowed_dirs", "").split()]
        cls.decoys = pathlib.Path(tempfile.mkdtemp(prefix="fuzz_decoys_"))
        make_decoys(cls.decoys)
        cls.files_before = FileSnapshot(workspace, cls.decoys, allowed)
        cls.snapshot_args = (workspace, cls.decoys, allowed)
        ctx = cls._context()
        sizes = {k: int(rospy.get_param(f"~{k}", v)) for k, v in (
            ("service", 12), ("random_moves", 200), ("random_servo", 30), ("random_tasks", 60),
            ("trajectories", 40), ("topic", 12))}
        pings = [_ping(ServiceProbe(f"{n}/get_loggers")) for n in cls.ours]
        cls.plan = Plan(cls.ifaces, ctx, pings, sizes)
        cases = cls.plan.build()
        cases += cls.plan.slave_cases({n: cls.master.lookupNode(n) for n in cls.ours})
        cls.report = Report(rospy.get_param("~summary", _summary_path()))
        cls.missing = uncovered(cls.ifaces, cls.plan.covered)
        cls.owners = {f"service:{k}": v[1] for k, v in cls.ifaces.services.items()}
        cls.owners.update({f"action:{k}": v[1] for k, v in cls.ifaces.actions.items()})
        cls.owners.update({f"xmlrpc:{n}": n for n in cls.ours})
        cls._run(cases, float(rospy.get_param("~budget", 400.0)))
        cls.files_after = FileSnapshot(*cls.snapshot_args)
        ServiceProbe(f"{rospy.get_param('~commander', '/commander')}/frames/remove").proxy(name="fuzz_anchor")
        cls.report.write(EXCLUDED_TOPICS, cls.missing)

    @classmethod
    def _wait_ready(cls) -> None:
        deadline = time.monotonic() + STARTUP
        ready = rospy.get_param("~ready_topic", "/task/status")
        registered = False
        while time.monotonic() < deadline and not rospy.is_shutdown():
            registered = registered or set(cls.ours) <= set(_master_nodes(cls.master))
            if registered and cls.watch.latest is not None and _published(cls.master, ready):
                break
            time.sleep(0.2)
        assert registered, f"not every node of {cls.ours} registered within {STARTUP} s"
        # The task server's init branch moves the arm to its initial pose: wait for 2 s at rest.
        still_since = time.monotonic()
        while time.monotonic() < deadline:
            cls.watch.arm()
            time.sleep(0.25)
            if cls.watch.deviation() > 1e-6:
                still_since = time.monotonic()
            elif time.monotonic() - still_since > 2.0:
                return
        raise AssertionError("the arm did not come to rest")

    @classmethod
    def _context(cls) -> Ctx:
        ns = rospy.get_param("~commander", "/commander")
        info = ServiceProbe(f"{ns}/get_robot_info").proxy()
        by_name = dict(zip(cls.watch.names, cls.watch.latest, strict=True))
        q = [float(by_name[n]) for n in info.joint_names]
        fk = ServiceProbe(f"{ns}/kinematics/compute_fk").proxy()
        pos, ori = fk.pose.pose.position, fk.pose.pose.orientation
        frames = ServiceProbe(f"{ns}/frames/list").proxy()
        objects = ServiceProbe(f"{ns}/scene/list_objects").proxy()
        ServiceProbe(f"{ns}/frames/remove").proxy(name="fuzz_anchor")   # left by an earlier run on this master
        add = ServiceProbe(f"{ns}/frames/add")
        anchor = add.request()
        anchor.frame.name = "fuzz_anchor"
        anchor.frame.pose.pose.orientation.w = 1.0
        assert add.proxy(anchor).success, "could not add the custom frame the update cases aim at"
        return Ctx(list(info.joint_names), q, (pos.x, pos.y, pos.z), (ori.x, ori.y, ori.z, ori.w), str(cls.decoys),
                   list(frames.cell_frames), [o.name for o in objects.objects if o.baseline],
                   Picker(int(rospy.get_param("~seed", 10))))

    @classmethod
    def _run(cls, cases, budget: float) -> None:
        """Send every case (within ``budget`` wall seconds: the rest count as failures)."""
        start = time.monotonic()
        for i, case in enumerate(cases):
            if time.monotonic() - start > budget:
                for rest in cases[i:]:
                    cls.report.add(rest, Answer(False, False, "not sent", 0.0,
                                                [f"not sent: the {budget:g} s budget is spent"]))
                break
            if i % 100 == 0:
                rospy.loginfo(f"fuzz: {i}/{len(cases)} inputs sent in {time.monotonic() - start:.0f} s, "
                              f"now {case.interface}")
            cls.watch.arm()
            answer = case.send()
            judge(answer, case.expect, case.hints)
            if not cls.watch.wait_fresh(1, 5.0) or cls.watch.age() > 2.0:
                answer.problems.append(f"no fresh joint state ({cls.watch.age():.1f} s since the last)")
            moved = cls.watch.deviation()
            if moved > NOTHING_MOVED:
                answer.problems.append(f"the arm moved {moved:.4g} rad")
            # The node serving the interface after every input, every node after every tenth.
            owner = cls.owners.get(case.interface)
            answer.problems += cls.liveness.problems(ask_master=i % 50 == 0,
                                                     nodes=None if i % 10 == 0 or not owner else [owner])
            cls.report.add(case, answer)
            if rospy.is_shutdown():
                break

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.decoys, ignore_errors=True)

    def test_every_interface_has_fuzz_cases(self):
        missing = self.missing
        self.assertEqual(missing, [], f"interfaces without fuzz cases: {missing}")

    def test_at_least_1000_bad_inputs(self):
        self.assertGreaterEqual(self.report.total(), 1000, self.report.table())

    def test_every_input_answered_clearly_with_nothing_moving_and_no_node_dying(self):
        failures = self.report.failures()
        self.assertEqual(len(failures), 0, f"{len(failures)} failing inputs:\n" + "\n".join(failures[:80])
                         + "\n" + self.report.table())

    def test_no_file_changed_outside_the_allowed_dirs(self):
        changes = self.files_before.changes(self.files_after)
        self.assertEqual(changes, [], changes[:40])

    def test_every_node_still_alive(self):
        self.assertEqual(self.liveness.problems(), [])


def _master_nodes(master: rosgraph.masterapi.Master):
    pubs, subs, srvs = master.getSystemState()
    return {n for _, nodes in pubs + subs + srvs for n in nodes}


def _ping(probe: ServiceProbe):
    return lambda: probe.call(probe.request())


def _published(master: rosgraph.masterapi.Master, topic: str) -> bool:
    return any(t == topic for t, _ in master.getSystemState()[0])


def _summary_path() -> str:
    """Next to the rostest results (rostest passes --gtest_output=xml:<file>), else ''."""
    for arg in sys.argv:
        if arg.startswith("--gtest_output=xml:"):
            return str(pathlib.Path(arg.split(":", 1)[1]).parent / "fuzz_summary.txt")
    return ""


if __name__ == "__main__":
    code = 0
    try:
        rostest.rosrun("cgras_pkg", "fuzz", TestFuzz)
    except SystemExit as exc:
        code = int(exc.code or 0)
    # Calls left blocked in worker threads by a hung service must not keep the process alive.
    sys.stdout.flush()
    os._exit(code)
