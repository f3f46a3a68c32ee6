"""Benchmark of the kinematics part of the planning library.

Figures:
    * UR10 closed-form IK (solve_ik on urdf/ur10_camera.urdf, frame ee_tip; example-robot-data's
      UR10 with tool0 while that URDF is missing) on 10,000 reachable poses: FK of random
      configurations within limits (seeded), seed = a random other configuration for half the
      queries and the home pose for the other half. Success = solution returned and its FK
      matches the pose to 1e-9 m / 1e-9 rad. In-run baseline: PyBullet's
      calculateInverseKinematics on the same URDF, poses and seeds, in blocks of BLOCK queries
      that each solver runs in turn (see PB_TUNED, PB_DEFAULTS; its success: its own FK within
      1e-4 m / 1e-3 rad, within limits). The table leads with the
      ratio ours / PyBullet (medians, same run); a second pass alternates the two query by
      query ("cold calls": each evicts the other from the CPU caches).
      Targets: ratio <= 0.1, success 100 %, median <= 100 us (quiet machine).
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
import os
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
#: PyBullet's IK settings (max iterations, residual threshold). Its defaults (20, 1e-4) reach no
#: pose to PB_*_TOL, so the baseline of the ratio is PyBullet given 200 iterations and a 1e-9
#: threshold, the closest it gets to our 1e-9 answers; the defaults are measured too.
PB_TUNED = (200, 1e-9)
#: Queries per block of the main measurement (each solver runs the block in turn), and queries of
#: the cold-call pass.
BLOCK = 250
N_COLD = 2000
PB_DEFAULTS = (20, 1e-4)
#: PyBullet's success: its FK within 0.1 mm / 1 mrad of the target (it builds its model in
#: single-precision-ish steps, about 3e-8 m off Pinocchio at best; 1e-9 would fail it always).
PB_POSITION_TOL = 1e-4
PB_ORIENTATION_TOL = 1e-3


def load_ur10() -> tuple[RobotModel, str]:
    if CGRAS_URDF.exists():
        robot = RobotModel.from_urdf(CGRAS_URDF)
        if robot.has_frame("ee_tip"):
            return robot, "ee_tip"
    return RobotModel.from_urdf(ERD_UR10), "tool0"


def pose_error(robot, q, T, frame, data):
    M = robot.frame_pose(q, frame, data)
    return float(np.linalg.norm(M[:3, 3] - T[:3, 3])), _angle(M[:3, :3].T @ T[:3, :3])


class PyBulletIk:
    """The in-run baseline: PyBullet's ``calculateInverseKinematics`` on the same URDF and frame,
    started from the same seed (``currentPositions``), checked by PyBullet's own FK."""

    def __init__(self, robot: RobotModel, frame: str):
        import pybullet as pb

        self.pb = pb
        self.cid = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(robot.urdf_path), useFixedBase=True, physicsClientId=self.cid)
        info = [pb.getJointInfo(self.body, j, physicsClientId=self.cid)
                for j in range(pb.getNumJoints(self.body, physicsClientId=self.cid))]
        by_name = {i[1].decode(): i[0] for i in info}
        self.link = {i[12].decode(): i[0] for i in info}[frame]
        self.joints = [by_name[n] for n in robot.joint_names]
        movable = [i[0] for i in info if i[2] != pb.JOINT_FIXED]
        # calculateInverseKinematics returns one value per movable joint, in index order.
        assert movable == sorted(self.joints), "the group must be the URDF's movable joints"

    def solve(self, T: np.ndarray, seed: np.ndarray, iterations: int, threshold: float) -> list:
        orn = _quaternion(T[:3, :3])
        return list(self.pb.calculateInverseKinematics(
            self.body, self.link, T[:3, 3].tolist(), orn, currentPositions=seed.tolist(),
            maxNumIterations=iterations, residualThreshold=threshold, physicsClientId=self.cid))

    def pose_error(self, q, T) -> tuple[float, float]:
        pb = self.pb
        for j, v in zip(self.joints, q, strict=True):
            pb.resetJointState(self.body, j, v, physicsClientId=self.cid)
        st = pb.getLinkState(self.body, self.link, computeForwardKinematics=True,
                             physicsClientId=self.cid)
        R = np.array(pb.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        return float(np.linalg.norm(np.array(st[4]) - T[:3, 3])), _angle(R.T @ T[:3, :3])

    def close(self):
        self.pb.disconnect(self.cid)


def _quaternion(R: np.ndarray) -> list:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat().tolist()


def _angle(R: np.ndarray) -> float:
    # atan2 form: acos(trace) loses half the digits near zero angle.
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return math.atan2(s, 0.5 * (np.trace(R) - 1.0))


def _summary(times, ok, n) -> dict:
    return {"success_rate": ok / n, "median_us": percentile(times, 50),
            "p90_us": percentile(times, 90), "p99_us": percentile(times, 99)}


def _timed(fn, queries) -> tuple[list, list]:
    """(answers, times [us]) of fn(T, seed) on each query, back to back."""
    clock = time.perf_counter
    out, times = [], []
    for T, seed in queries:
        t0 = clock()
        out.append(fn(T, seed))
        times.append((clock() - t0) * 1e6)
    return out, times


def bench_ur_ik():
    # long: the measurement in blocks, the cold-call pass and the success checks of each solver.
    robot, frame = load_ur10()
    solver_for(robot)  # UR detection once, outside the timing
    data = robot.new_data()
    rng = np.random.default_rng(20240611)
    targets = [robot.frame_pose(robot.random_configuration(rng), frame, data) for _ in range(N_IK)]
    seeds = [robot.random_configuration(rng) if i % 2 == 0 else HOME for i in range(N_IK)]
    queries = list(zip(targets, seeds, strict=True))
    pyb = PyBulletIk(robot, frame)
    solvers = {"ours": lambda T, seed: solve_ik(robot, T, frame, seed)}
    for key, (iters, thr) in (("tuned", PB_TUNED), ("defaults", PB_DEFAULTS)):
        solvers[key] = lambda T, seed, i=iters, t=thr: pyb.solve(T, seed, i, t)
    answers: dict = {k: [] for k in solvers}
    times: dict = {k: [] for k in solvers}
    # Blocks of queries, each solver on the same block in turn: every solver runs warm, and a
    # change of load during the run hits all of them alike.
    for start in range(0, N_IK, BLOCK):
        block = queries[start:start + BLOCK]
        for key, fn in solvers.items():
            out, t = _timed(fn, block)
            answers[key] += out
            times[key] += t
    # Cold calls: ours and PyBullet's alternating query by query (each evicts the other from
    # the caches, as other work between IK calls does in a planner).
    cold: dict = {"ours": [], "tuned": []}
    for T, seed in queries[:N_COLD]:
        for key in cold:
            cold[key] += _timed(solvers[key], [(T, seed)])[1]
    ok, max_err = 0, 0.0
    for res, (T, _) in zip(answers["ours"], queries, strict=True):
        if res.success:
            dp, dr = pose_error(robot, res.q, T, frame, data)
            max_err = max(max_err, dp, dr)
            ok += dp <= 1e-9 and dr <= 1e-9 and robot.within_limits(res.q)
    base = {}
    for key, (iters, thr) in (("tuned", PB_TUNED), ("defaults", PB_DEFAULTS)):
        good = 0
        for q, (T, _) in zip(answers[key], queries, strict=True):
            dp, dr = pyb.pose_error(q, T)
            good += dp <= PB_POSITION_TOL and dr <= PB_ORIENTATION_TOL and robot.within_limits(q)
        base[key] = {**_summary(times[key], good, N_IK), "max_iterations": iters,
                     "residual_threshold": thr}
    pyb.close()
    ours = _summary(times["ours"], ok, N_IK)
    cold_ours, cold_pb = percentile(cold["ours"], 50), percentile(cold["tuned"], 50)
    return {
        "urdf": str(robot.urdf_path), "frame": frame, "queries": N_IK, "block": BLOCK,
        **ours, "max_pose_error": max_err,
        "ratio_median": ours["median_us"] / base["tuned"]["median_us"],
        "ratio_p90": ours["p90_us"] / base["tuned"]["p90_us"],
        "ratio_median_vs_defaults": ours["median_us"] / base["defaults"]["median_us"],
        "cold": {"queries": N_COLD, "median_us": cold_ours, "pybullet_median_us": cold_pb,
                 "ratio_median": cold_ours / cold_pb},
        "pybullet": base,
        "pybullet_success_tolerance": {"position_m": PB_POSITION_TOL,
                                       "orientation_rad": PB_ORIENTATION_TOL},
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
    figures = {"ur10_ik": ur, "panda_ik": panda, "time_parameterization": timing,
               "load_average": os.getloadavg()[0]}
    write_result("kinematics", figures)
    tuned, defaults = ur["pybullet"]["tuned"], ur["pybullet"]["defaults"]
    rows = [
        ("UR10 IK ratio ours / PyBullet, median", ur["ratio_median"], "<= 0.1"),
        ("UR10 IK ratio ours / PyBullet, p90", ur["ratio_p90"], None),
        ("UR10 IK ratio ours / PyBullet defaults", ur["ratio_median_vs_defaults"], None),
        ("UR10 IK median [us] ours / PyBullet", f"{ur['median_us']:.1f} / {tuned['median_us']:.1f}",
         "<= 100 ours"),
        ("UR10 IK p90 [us] ours / PyBullet", f"{ur['p90_us']:.1f} / {tuned['p90_us']:.1f}", None),
        ("UR10 IK success ours / PyBullet", f"{ur['success_rate']:.4f} / {tuned['success_rate']:.4f}",
         "1.0 ours"),
        ("PyBullet defaults median [us] / success",
         f"{defaults['median_us']:.1f} / {defaults['success_rate']:.4f}", None),
        ("UR10 IK p99 [us]", ur["p99_us"], None),
        ("cold calls: ratio ours / PyBullet, median", ur["cold"]["ratio_median"], None),
        ("cold calls: median [us] ours / PyBullet",
         f"{ur['cold']['median_us']:.1f} / {ur['cold']['pybullet_median_us']:.1f}", None),
        ("UR10 IK max pose error", ur["max_pose_error"], "<= 1e-9"),
        ("load average (1 min) at the end", figures["load_average"], None),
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
