"""Shared-workspace planning through the move pipeline: two in-process commanders (the prefixed
UR10s arm1 and arm2 facing each other) sharing one SharedWorkspace, on one InProcessCell (one
MultiRobotSim: the arms can touch, and a contact would be a protective stop of both).

Tested: the pipeline never lets the two sphere models come closer than the padding (a monitor
samples ``min_distance`` throughout) while both arms go to where they would overlap (one waits
for the other and re-plans), neither arm is ever protectively stopped, a move blocked for longer
than its wait fails naming the other arm, reservations are released on every end (success,
timeout, cancel), and a servo session reserves a zone that moves with the arm and stops short of
the other arm, naming it. No timing assertions: bounded generous waits only.
"""
from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import CommanderErrorCode, GeneralCommanderStates
from arm_commander.inprocess.multi import ArmSpec, InProcessCell
from arm_commander.planning.shared_workspace import SharedWorkspace
from arm_commander.sim.safety import SafetyMode

S, C = GeneralCommanderStates, CommanderErrorCode
ROOT = Path(__file__).resolve().parents[3]
CONFIGS = {arm: str(ROOT / "config" / "robots" / "multi" / f"{arm}_ur10_camera.yaml") for arm in ("arm1", "arm2")}
#: leaning back, apart; reaching towards the other arm (both there overlap: see test_shared_workspace.py).
TUCKED = [0.0, -2.4, 1.57, -1.57, -1.57, 0.0]
REACH = [0.0, -1.0, 1.0, -1.57, -1.57, 0.0]
#: upright, clear of singularities (servo starts here).
MID = [0.0, -1.5, 1.3, -1.37, -1.57, 0.0]


class Closest:
    """Samples the workspace's closest approach between the arms in a thread."""

    def __init__(self, ws: SharedWorkspace) -> None:
        self.ws, self.low, self._stop = ws, float("inf"), threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            self.low = min(self.low, self.ws.min_distance()[0])
            time.sleep(0.002)

    def __enter__(self) -> "Closest":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(10)


@pytest.fixture(scope="module")
def cell():
    ws = SharedWorkspace(padding=0.05)
    arms = [ArmSpec(arm, config, initial_positions=TUCKED) for arm, config in CONFIGS.items()]
    rig = InProcessCell(arms, real_time_factor=10.0, planning_backend="local", shared_workspace=ws,
                        workspace_wait=600.0)
    try:
        commanders = {arm: rig.commander(arm) for arm in CONFIGS}
        for g in commanders.values():
            g.set_scaling(1.0, 1.0)
        yield ws, rig.cores, commanders
        for arm, driver in rig.sim.drivers.items():
            assert driver.status.mode is SafetyMode.NORMAL, f"{arm}: {driver.status}"
    finally:
        rig.shutdown()


def _no_protective_stop(cores) -> None:
    for arm, core in cores.items():
        assert core.driver.status.mode is SafetyMode.NORMAL, f"{arm} was stopped: {core.driver.status}"


def _wait_for_states(ws: SharedWorkspace, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not np.isfinite(ws.min_distance()[0]):
        time.sleep(0.01)
    assert np.isfinite(ws.min_distance()[0]), "no joint states reached the workspace"


def _sequence(g: GeneralCommander, out: dict) -> None:
    for i, target in enumerate((REACH, TUCKED)):
        out[i] = g.move_to_joint_pose(target)
        g.reset_state()


def test_crossing_moves_wait_for_each_other(cell):
    ws, cores, commanders = cell
    _wait_for_states(ws)
    results = {arm: {} for arm in commanders}
    with Closest(ws) as closest:
        threads = [threading.Thread(target=_sequence, args=(g, results[arm])) for arm, g in commanders.items()]
        for t in threads:
            t.start()
        for t in threads:
            t.join(300)
    for arm, outcomes in results.items():
        assert [o.state for o in outcomes.values()] == [S.SUCCEEDED, S.SUCCEEDED], (arm, outcomes)
    _no_protective_stop(cores)
    # Both reached REACH, where the two would overlap: one waited for the other's return.
    assert closest.low >= ws.padding, f"the arms came within {closest.low:.3f} m (padding {ws.padding} m)"
    assert ws.reservations("arm1") == ws.reservations("arm2") == ()
    print(f"closest approach over the crossing moves: {closest.low:.3f} m")



def test_blocked_move_times_out_naming_the_other_arm(cell):
    ws, cores, commanders = cell
    g1, g2 = commanders["arm1"], commanders["arm2"]
    assert g1.move_to_joint_pose(REACH).state is S.SUCCEEDED
    g1.reset_state()
    gate = cores["arm2"].move_context.workspace
    gate.wait_timeout = 2.0
    try:
        outcome = g2.move_to_joint_pose(REACH)
    finally:
        gate.wait_timeout = 600.0
        g2.reset_state()
    assert outcome.state is S.ABORTED and outcome.error_code is C.TIMEOUT, outcome
    assert "arm 'arm1'" in outcome.message and "2 s of robot time" in outcome.message
    assert ws.reservations("arm2") == ()
    assert g1.move_to_joint_pose(TUCKED).state is S.SUCCEEDED
    g1.reset_state()
    _no_protective_stop(cores)


def test_cancel_releases_the_reservation(cell):
    ws, cores, commanders = cell
    g1 = commanders["arm1"]
    g1.move_to_joint_pose(REACH, wait=False)
    deadline = time.monotonic() + 60.0
    while not ws.reservations("arm1") and time.monotonic() < deadline:
        time.sleep(0.005)
    assert ws.reservations("arm1"), "the move never reserved its motion"
    assert g1.abort_move(wait=True, timeout=60.0)
    assert ws.reservations("arm1") == ()
    g1.reset_state()
    assert g1.move_to_joint_pose(TUCKED).state is S.SUCCEEDED
    g1.reset_state()


def _ee(core, q) -> np.ndarray:
    import pinocchio as pin
    robot = core.move_group.robot
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return np.array(data.oMf[robot.model.getFrameId(robot.end_effector_link)].translation)


def test_servo_reserves_a_zone_that_moves_with_the_arm(cell):
    ws, cores, commanders = cell
    g1 = commanders["arm1"]
    seen = []
    watcher = threading.Thread(target=lambda: [seen.append(ws.reservations("arm1")) or time.sleep(0.01)
                                               for _ in range(400)], daemon=True)
    assert g1.move_to_joint_pose(MID).state is S.SUCCEEDED
    g1.reset_state()
    watcher.start()
    outcome = g1.servo_robot([0.0, 0.0, 0.05, 0.0, 0.0, 0.0], time=2.0)
    watcher.join(30)
    g1.reset_state()
    assert outcome.state is S.SUCCEEDED, outcome
    held = {r for rs in seen for r in rs}
    assert held, "the servo session never reserved a zone"
    assert len(held) >= 2, f"the zone was never renewed as the arm moved 0.1 m: {held}"
    assert ws.reservations("arm1") == ()     # released at the end
    assert g1.move_to_joint_pose(TUCKED).state is S.SUCCEEDED
    g1.reset_state()
    _no_protective_stop(cores)


def test_servo_towards_the_other_arm_stops_naming_it(cell):
    ws, cores, commanders = cell
    g1, g2 = commanders["arm1"], commanders["arm2"]
    assert g1.move_to_joint_pose(MID).state is S.SUCCEEDED
    g1.reset_state()
    # Next to arm2 (0.13 m apart) the zone cannot be reserved: the session does not start.
    assert g2.move_to_joint_pose(list(np.add(TUCKED, 0.55 * np.subtract(REACH, TUCKED)))).state is S.SUCCEEDED
    g2.reset_state()
    outcome = g1.servo_robot([0.0, 0.0, 0.05, 0.0, 0.0, 0.0], time=1.0)
    g1.reset_state()
    assert outcome.error_code is C.NOT_READY and "blocked by arm 'arm2'" in outcome.message, outcome
    assert ws.reservations("arm1") == ()
    # arm2 a quarter of the way out: arm1 servoes towards it and is stopped on the way, short of it.
    assert g2.move_to_joint_pose(list(np.add(TUCKED, 0.25 * np.subtract(REACH, TUCKED)))).state is S.SUCCEEDED
    g2.reset_state()
    start = _ee(cores["arm1"], MID)
    towards = _ee(cores["arm1"], REACH) - start
    twist = list(0.15 * towards / np.linalg.norm(towards)) + [0.0, 0.0, 0.0]
    with Closest(ws) as closest:
        outcome = g1.servo_robot(twist, time=20.0)
    g1.reset_state()
    assert outcome.state is S.ABORTED and "blocked by arm 'arm2'" in outcome.message, outcome
    travelled = float(np.linalg.norm(_ee(cores["arm1"], cores["arm1"].joint_states.latest().position) - start))
    assert travelled > 0.02, f"arm1 hardly moved ({travelled:.3f} m) before it was stopped"
    assert ws.reservations("arm1") == ()
    assert closest.low >= ws.padding, f"the arms came within {closest.low:.3f} m (padding {ws.padding} m)"
    _no_protective_stop(cores)
    print(f"servo towards arm2: {travelled:.3f} m, then stopped {closest.low:.3f} m from it: {outcome.message[:160]}")
    assert g2.move_to_joint_pose(TUCKED).state is S.SUCCEEDED
    g2.reset_state()
    assert g1.move_to_joint_pose(TUCKED).state is S.SUCCEEDED
    g1.reset_state()
