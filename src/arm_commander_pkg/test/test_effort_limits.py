"""Timed trajectories stay within the joints' effort limits, so the simulator's motors (bounded by
the same URDF efforts) can follow them: the Franka Panda of pybullet_data, whose wrist joints have
12 N m for links of 0.1 kg m^2, at acceleration limits of 10 rad/s^2 (the config the second-arm
tests generate). Without the effort check such moves saturated joints 5-7 and ended in
path-tolerance aborts (CI: "panda_joint6 position error -0.1019 rad (tolerance 0.1)").

Real Pinocchio (inverse dynamics), real TOPP-RA, a real PyBullet SimDriver stepped unpaced."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pybullet_data
import pytest

from arm_commander.planning.effort_limits import EFFORT_FRACTION, effort_stretch, peak_effort_ratio
from arm_commander.planning.robot_model import RobotModel
from arm_commander.planning.time_parameterization import TimingMethod, time_parameterize
from arm_commander.sim.config import JointsConfig, SimDriverConfig
from arm_commander.sim.driver import DriverListener, SimDriver
from arm_commander.sim.motion import GoalStatus
from arm_commander.sim.trajectory import TrajectoryCommand, TrajectoryGoal, TrajectoryPoint

PANDA = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
READY = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
# Zig-zag moves around the ready pose, as a planner's paths can be (no self-contact on the way):
# timed within the velocity and acceleration limits alone they need up to 1.47 times the effort
# of joint 6, 5 and 7 respectively, and the sim aborted each (path tolerance, that joint).
MOVES = [np.array([READY] + m) for m in (
    [[-0.48, -0.01, 0.26, -2.28, 0.34, 1.81, 0.44], [0.01, -0.59, -0.01, -1.92, -0.51, 2.4, 0.63],
     [-0.47, -0.06, -0.48, -2.32, 1.2, 1.62, 1.85]],
    [[-0.34, -0.03, 0.46, -2.11, -0.53, 2.34, -0.05], [-0.28, -0.27, -0.1, -2.29, 1.14, 1.47, 1.14],
     [-0.74, -0.54, -0.29, -1.9, 0.54, 2.59, -0.55]],
    [[-0.21, -0.45, -0.39, -2.24, 0.74, 1.58, 1.85], [0.34, -0.48, 0.13, -2.01, 1.04, 1.46, 1.77],
     [0.44, -0.45, -0.21, -1.93, -0.33, 1.66, 1.46]],
)]


@pytest.fixture(scope="module")
def robot():
    return RobotModel.from_urdf(str(PANDA), JOINTS, None, 10.0)


class _Recorder(DriverListener):
    def __init__(self):
        self.finished, self.feedback, self.efforts = [], [], []

    def on_goal_finished(self, outcome):
        self.finished.append(outcome)

    def on_goal_feedback(self, goal_id, feedback):
        self.feedback.append(feedback)

    def on_joint_state(self, time, names, m):
        self.efforts.append(np.abs(m.effort))


@pytest.fixture(scope="module")
def driver():
    joints = JointsConfig(names=JOINTS, initial_positions=dict(zip(JOINTS, READY.tolist(), strict=True)),
                          acceleration_limits={n: 10.0 for n in JOINTS})
    config = SimDriverConfig().replace(joints=joints, real_time_factor=0.0)
    config = config.replace(safety=dataclasses.replace(
        config.safety, allowed_contacts=(("panda_leftfinger", "panda_rightfinger"),)))
    config = config.replace(range_finder=dataclasses.replace(config.range_finder, frame=""),
                            camera=dataclasses.replace(config.camera, frame=""))
    rec = _Recorder()
    d = SimDriver(config, PANDA.read_text(), rec, urdf_dir=str(PANDA.parent))
    d.run_for(0.05)
    yield d, rec
    d.close()


@pytest.mark.parametrize("method", [TimingMethod.TOPPRA, TimingMethod.TRAPEZOIDAL])
def test_timing_keeps_every_joint_within_its_effort_limit(robot, method):
    stretched = 0
    for path in MOVES:
        traj = time_parameterize(robot, path, method=method)
        ratio = peak_effort_ratio(robot, traj)
        print(f"{method.value}: peak effort / limit {np.round(ratio, 2).tolist()}, "
              f"stretch {traj.effort_stretch:.2f}, duration {traj.duration:.2f} s")
        assert np.all(ratio <= EFFORT_FRACTION * 1.01), ratio
        assert effort_stretch(robot, traj) <= 1.0 + 1e-3
        assert traj.effort_stretch >= 1.0 and np.allclose(traj.positions[-1], path[-1])
        stretched += traj.effort_stretch > 1.0
    # The acceleration limits alone ask for more than the wrist motors have on these moves.
    assert stretched == len(MOVES)


def test_a_move_within_the_velocity_limits_is_not_slowed_when_the_efforts_suffice(robot):
    slow = time_parameterize(robot, MOVES[0], velocity_scaling=0.1, acceleration_scaling=0.1)
    assert slow.effort_stretch == 1.0 and slow.velocity_scaling == 0.1


def test_the_sim_tracks_the_timed_moves(robot, driver):
    d, rec = driver
    for k, path in enumerate(MOVES):
        for leg in (path, path[::-1]):
            traj = time_parameterize(robot, leg)
            points = [TrajectoryPoint(t, tuple(p), tuple(v), tuple(a)) for t, p, v, a in traj.points()]
            rec.feedback.clear()
            rec.efforts.clear()
            goal_id = f"move{k}-{len(rec.finished)}"
            d.submit_goal(goal_id, TrajectoryGoal(TrajectoryCommand.of(JOINTS, points)))
            end = d.time + traj.duration + 5.0
            while d.time < end and not any(o.goal_id == goal_id for o in rec.finished):
                d.step()
            outcome = next(o for o in rec.finished if o.goal_id == goal_id)
            error = max(np.max(np.abs(f.desired[0] - f.actual_position)) for f in rec.feedback)
            effort = np.max(rec.efforts, axis=0) / np.array(d.world.max_forces)
            print(f"{goal_id}: {outcome.status.name}, max tracking error {error:.2e} rad, "
                  f"peak effort / limit {np.round(effort, 2).tolist()}")
            assert outcome.status is GoalStatus.SUCCEEDED, outcome.message
            assert error < 0.01
