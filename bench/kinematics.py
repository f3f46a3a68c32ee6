"""Benchmark of the kinematics part of the planning library.

Figures:
    * UR10 closed-form IK (solve_ik on urdf/ur10_camera.urdf, frame ee_tip; example-robot-data's
      UR10 with tool0 while that URDF is missing) on 10,000 reachable poses: FK of random
      configurations within limits (seeded), seed = a random other configuration for half the
      queries and the home pose for the other half. Success = solution returned and its FK
      matches the pose to 1e-9 m / 1e-9 rad. Targets: success >= 99.9 %, median <= 200 us.
    * Numerical IK on the Franka Panda (pose, position-only, orientation-only): success rate and
      median time on random reachable targets from random seeds.
    * Time parameterization: duration of time_parameterize (TOPP-RA) relative to an independent
      time-optimal reference on the same geometric path (target <= 1.05). The reference is a
      numerical forward/backward integration of the phase-plane profile x(s) = sdot^2 on a
      20,000-point grid (maximal acceleration forward from rest, maximal deceleration backward
      to rest, both capped by the velocity/acceleration maximum-velocity curve), independent of
      toppra's LP-based algorithm.

Run: scripts/with-env.sh python bench/kinematics.py
"""
from __future__ import annotations

import math
import pathlib
import sys
import time

import numpy as np
from scipy.interpolate import CubicSpline

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from arm_commander.planning.kinematics import solve_ik, solve_orientation_ik, solve_position_ik, solver_for  # noqa: E402
from arm_commander.planning.robot_model import RobotModel  # noqa: E402
from arm_commander.planning.time_parameterization import time_parameterize  # noqa: E402
from benchlib import percentile, print_table, write_result  # noqa: E402

ERD_UR10 = (ROOT / ".venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/"
            "robots/ur_description/urdf/ur10_robot.urdf")
CGRAS_URDF = ROOT / "urdf/ur10_camera.urdf"
HOME = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])
N_IK = 10_000


def load_ur10() -> tuple[RobotModel, str]:
    if CGRAS_URDF.exists():
        robot = RobotModel.from_urdf(CGRAS_URDF)
        if robot.has_frame("ee_tip"):
            return robot, "ee_tip"
    return RobotModel.from_urdf(ERD_UR10), "tool0"


def pose_error(robot, q, T, frame, data):
    M = robot.frame_pose(q, frame, data)
    dp = float(np.linalg.norm(M[:3, 3] - T[:3, 3]))
    R = M[:3, :3].T @ T[:3, :3]
    # atan2 form: acos(trace) loses half the digits near zero angle.
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    dr = math.atan2(s, 0.5 * (np.trace(R) - 1.0))
    return dp, dr


def bench_ur_ik():
    robot, frame = load_ur10()
    solver_for(robot)  # UR detection once, outside the timing
    data = robot.new_data()
    rng = np.random.default_rng(20240611)
    targets = [robot.frame_pose(robot.random_configuration(rng), frame, data) for _ in range(N_IK)]
    seeds = [robot.random_configuration(rng) if i % 2 == 0 else HOME for i in range(N_IK)]
    times, ok, max_err = [], 0, 0.0
    for T, seed in zip(targets, seeds, strict=False):
        t0 = time.perf_counter()
        res = solve_ik(robot, T, frame, seed)
        times.append((time.perf_counter() - t0) * 1e6)
        if res.success:
            dp, dr = pose_error(robot, res.q, T, frame, data)
            max_err = max(max_err, dp, dr)
            ok += dp <= 1e-9 and dr <= 1e-9 and robot.within_limits(res.q)
    return {
        "urdf": str(robot.urdf_path), "frame": frame, "queries": N_IK,
        "success_rate": ok / N_IK, "median_us": percentile(times, 50),
        "p99_us": percentile(times, 99), "max_pose_error": max_err,
    }


def bench_panda_ik(n=200):
    import pybullet_data

    robot = RobotModel.from_urdf(pybullet_data.getDataPath() + "/franka_panda/panda.urdf",
                                 joint_names=[f"panda_joint{i}" for i in range(1, 8)])
    data = robot.new_data()
    rng = np.random.default_rng(7)
    out = {}
    for mode in ("pose", "position", "orientation"):
        times, ok, attempts = [], 0, []
        for _ in range(n):
            T = robot.frame_pose(robot.random_configuration(rng), None, data)
            seed = robot.random_configuration(rng)
            t0 = time.perf_counter()
            if mode == "pose":
                res = solve_ik(robot, T, seed=seed, data=data, rng=rng)
            elif mode == "position":
                res = solve_position_ik(robot, T[:3, 3], seed=seed, data=data, rng=rng)
            else:
                res = solve_orientation_ik(robot, T[:3, :3], seed=seed, data=data, rng=rng)
            times.append((time.perf_counter() - t0) * 1e6)
            ok += res.success
            attempts.append(res.attempts)
        out[mode] = {"success_rate": ok / n, "median_us": percentile(times, 50),
                     "p99_us": percentile(times, 99), "mean_attempts": float(np.mean(attempts))}
    return out


def reference_duration(waypoints, vmax, amax, n_grid=20_000):
    """Time-optimal duration along the chord-length cubic spline through ``waypoints`` by
    forward/backward phase-plane integration (independent of toppra)."""
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    knots = np.concatenate(([0.0], np.cumsum(seg)))
    spline = CubicSpline(knots, waypoints, bc_type="not-a-knot")
    s = np.linspace(0.0, knots[-1], n_grid + 1)
    ds = s[1] - s[0]
    d1, d2 = spline(s, 1), spline(s, 2)
    tiny = 1e-12
    ad1 = np.maximum(np.abs(d1), tiny)
    # Maximum-velocity curve: velocity limits, then the acceleration limits (pairwise bounds
    # of sddot: alpha_i - beta_i x must exceed -alpha_j - beta_j x for all i, j).
    x_v = np.min((vmax / ad1) ** 2, axis=1)
    alpha = amax / ad1
    beta = d2 / np.where(np.abs(d1) > tiny, d1, tiny)
    db = beta[:, None, :] - beta[:, :, None]           # beta_j - beta_i
    sa = alpha[:, :, None] + alpha[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(db > 0, sa / db, np.inf)
    x_a = np.min(bound.reshape(len(s), -1), axis=1)
    x_max = np.minimum(x_v, x_a)

    def u_range(k, x):
        b1 = (amax - d2[k] * x) / np.where(np.abs(d1[k]) > tiny, d1[k], tiny)
        b2 = (-amax - d2[k] * x) / np.where(np.abs(d1[k]) > tiny, d1[k], tiny)
        return float(np.max(np.minimum(b1, b2))), float(np.min(np.maximum(b1, b2)))

    x = np.empty_like(s)
    x[0] = 0.0
    for k in range(n_grid):
        x[k + 1] = min(x_max[k + 1], max(0.0, x[k] + 2.0 * ds * u_range(k, x[k])[1]))
    x[-1] = 0.0
    for k in range(n_grid - 1, -1, -1):
        x[k] = min(x[k], x[k + 1] - 2.0 * ds * u_range(k + 1, x[k + 1])[0])
    v = np.sqrt(np.maximum(x, 0.0))
    denom = v[:-1] + v[1:]
    return float(np.sum(2.0 * ds / np.maximum(denom, 1e-300)))


def bench_timing():
    robot, _ = load_ur10()
    rng = np.random.default_rng(99)
    paths = []
    home = HOME
    # CGRAS-like motions: small hops between nearby configurations, and longer sweeps.
    for scale, n_wp in ((0.2, 3), (0.5, 5), (1.0, 4), (0.3, 8), (1.5, 2)):
        wp = [home + rng.uniform(-scale, scale, 6)]
        for _ in range(n_wp - 1):
            wp.append(wp[-1] + rng.uniform(-scale, scale, 6))
        paths.append(np.clip(np.array(wp), robot.lower, robot.upper))
    ratios, durations, elapsed = [], [], []
    for path in paths:
        for vs, as_ in ((1.0, 1.0), (0.5, 0.5)):
            t0 = time.perf_counter()
            traj = time_parameterize(robot, path, vs, as_)
            elapsed.append((time.perf_counter() - t0) * 1e3)
            ref = reference_duration(path, robot.velocity_limits * vs,
                                     robot.acceleration_limits * as_)
            ratios.append(traj.duration / ref)
            durations.append((traj.method.value, traj.duration, ref))
    return {"paths": len(ratios), "max_duration_ratio": max(ratios),
            "median_duration_ratio": percentile(ratios, 50), "min_duration_ratio": min(ratios),
            "median_time_ms": percentile(elapsed, 50),
            "methods": sorted({d[0] for d in durations}),
            "cases": [{"method": m, "duration_s": d, "reference_s": r} for m, d, r in durations]}


def main():
    ur = bench_ur_ik()
    panda = bench_panda_ik()
    timing = bench_timing()
    figures = {"ur10_ik": ur, "panda_ik": panda, "time_parameterization": timing}
    write_result("kinematics", figures)
    rows = [
        ("UR10 IK success rate", ur["success_rate"], ">= 0.999"),
        ("UR10 IK median [us]", ur["median_us"], "<= 200"),
        ("UR10 IK p99 [us]", ur["p99_us"], None),
        ("UR10 IK max pose error", ur["max_pose_error"], "<= 1e-9"),
    ]
    for mode, f in panda.items():
        rows.append((f"Panda {mode} IK success", f["success_rate"], None))
        rows.append((f"Panda {mode} IK median [us]", f["median_us"], None))
    rows += [
        ("TOPP-RA / optimal, max", timing["max_duration_ratio"], "<= 1.05"),
        ("TOPP-RA / optimal, median", timing["median_duration_ratio"], None),
        ("TOPP-RA / optimal, min", timing["min_duration_ratio"], None),
        ("time_parameterize median [ms]", timing["median_time_ms"], None),
    ]
    print_table("kinematics", rows)


if __name__ == "__main__":
    main()
