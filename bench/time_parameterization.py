"""Benchmark of time_parameterize (TOPP-RA) on the moves of a real CGRAS mission.

The paths are the ones the move pipeline timed during a CGRAS mission on the in-process core
(bench/data/cgras_paths.json, recorded by bench/_record_cgras_paths.py), on the UR10 of
config/robots/ur10_camera.yaml, each with the scaling its move asked for. Figures:

* Wall time of `time_parameterize` per move (the pipeline's call: TOPP-RA, limits check, effort
  limits), median / p90 / max, against the in-run baseline: the trapezoidal (per-joint
  synchronised, straight segments) timing of the same path, `method="trapezoidal"`, timed
  alternately with it in the same run. The table leads with the ratio of the medians, ours /
  trapezoidal (target: ours <= 20 ms median on a quiet machine).
* Duration of the trajectory against the time-optimal reference: a dense-grid TOPP-RA solve
  (toppra directly, >= 5,000 gridpoints) of the same path (the chord-length not-a-knot cubic
  spline through the waypoints) under the same velocity and acceleration limits; worst and
  median ratio over the moves (target: worst <= 1.05). The effort-limit stretch (a different
  constraint, 1.0 on these moves) is divided out and counted. Also the duration ratio ours /
  trapezoidal: what the near-optimal timing buys.

Run: scripts/with-env.sh python bench/time_parameterization.py [--repeats 5]
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from arm_commander.planning.setup_assistant import RobotConfig  # noqa: E402
from arm_commander.planning.time_parameterization import TimingMethod, preload, time_parameterize  # noqa: E402
from benchlib import percentile, print_table, write_result  # noqa: E402

NAME = "time_parameterization"
CONFIG = ROOT / "config" / "robots" / "ur10_camera.yaml"
PATHS = HERE / "data" / "cgras_paths.json"
SAMPLE_PERIOD = 0.01          # the move pipeline's (arm_commander.moves.timing.SAMPLE_PERIOD)
REFERENCE_GRIDPOINTS = 5000   # at least, and 2,000 per rad of path


def load_moves() -> list[tuple[np.ndarray, float, float]]:
    doc = json.loads(PATHS.read_text())
    return [(np.array(m["path"], dtype=float), float(m["velocity_scaling"]), float(m["acceleration_scaling"]))
            for m in doc["moves"]]


def reference_duration(path: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> float:
    """Duration of a dense-grid TOPP-RA solve of the chord-length not-a-knot spline through the
    de-duplicated waypoints, under joint velocity and acceleration limits."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    keep = np.concatenate(([True], np.max(np.abs(np.diff(path, axis=0)), axis=1) > 1e-9))
    waypoints = path[keep]
    knots = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))))
    length = float(knots[-1])
    grid = np.union1d(np.linspace(0.0, length, max(REFERENCE_GRIDPOINTS, int(2000 * length)) + 1), knots)
    geometric = ta.SplineInterpolator(knots, waypoints, bc_type="not-a-knot")
    instance = algo.TOPPRA([constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
                            constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1))],
                           geometric, gridpoints=grid)
    instance.compute_parameterization(0.0, 0.0)
    sd = np.asarray(instance.problem_data.sd_vec, dtype=float)
    ss = np.asarray(instance.problem_data.gridpoints, dtype=float)
    return float(np.sum(2.0 * np.diff(ss) / np.maximum(sd[:-1] + sd[1:], 1e-300)))


def _loadavg() -> float:
    try:
        return float(pathlib.Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return math.nan


def bench(repeats: int) -> dict:
    robot = RobotConfig.load(CONFIG).robot_model()
    moves = load_moves()
    preload()
    for path, vs, acc in moves[:3]:   # warm-up: imports, first calls
        time_parameterize(robot, path, vs, acc, sample_period=SAMPLE_PERIOD)
    ours_ms: list[float] = []
    trap_ms: list[float] = []
    duration_ratios, vs_trapezoid, stretched, methods = [], [], 0, set()
    load_before = _loadavg()
    for path, vs, acc in moves:
        for _ in range(repeats):   # alternate, so both see the same load
            t0 = time.perf_counter()
            ours = time_parameterize(robot, path, vs, acc, sample_period=SAMPLE_PERIOD)
            t1 = time.perf_counter()
            trap = time_parameterize(robot, path, vs, acc, sample_period=SAMPLE_PERIOD,
                                     method=TimingMethod.TRAPEZOIDAL)
            t2 = time.perf_counter()
            ours_ms.append((t1 - t0) * 1e3)
            trap_ms.append((t2 - t1) * 1e3)
        methods.add(ours.method.value)
        stretched += ours.effort_stretch > 1.0
        ref = reference_duration(path, robot.velocity_limits * vs, robot.acceleration_limits * acc)
        duration_ratios.append(ours.duration / ours.effort_stretch / ref)
        vs_trapezoid.append(ours.duration / trap.duration)
    median, base = percentile(ours_ms, 50), percentile(trap_ms, 50)
    return {"time_ratio_ours_over_trapezoidal": median / base,
            "median_ms": median, "p90_ms": percentile(ours_ms, 90), "max_ms": max(ours_ms),
            "trapezoidal_median_ms": base,
            "duration_ratio_over_dense_reference_max": max(duration_ratios),
            "duration_ratio_over_dense_reference_median": percentile(duration_ratios, 50),
            "duration_ratio_over_trapezoidal_median": percentile(vs_trapezoid, 50),
            "moves": len(moves), "repeats": repeats, "effort_stretched_moves": stretched,
            "methods": sorted(methods), "loadavg_1min": [load_before, _loadavg()]}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    figures = bench(args.repeats)
    write_result(NAME, figures)
    f = figures
    print_table(NAME, [
        ("time ours / trapezoidal (medians, same run)", f["time_ratio_ours_over_trapezoidal"], None),
        ("time_parameterize median per move [ms]", f["median_ms"], "<= 20 (quiet)"),
        ("  p90 / max [ms]", f"{f['p90_ms']:.2f} / {f['max_ms']:.2f}", None),
        ("trapezoidal median per move [ms]", f["trapezoidal_median_ms"], None),
        ("duration / dense TOPP-RA reference, worst", f["duration_ratio_over_dense_reference_max"], "<= 1.05"),
        ("duration / dense TOPP-RA reference, median", f["duration_ratio_over_dense_reference_median"], None),
        ("duration / trapezoidal duration, median", f["duration_ratio_over_trapezoidal_median"], None),
        ("moves (x repeats)", f"{f['moves']} (x{f['repeats']})", None),
        ("effort-stretched moves", f["effort_stretched_moves"], None),
        ("load average (1 min) before / after", " / ".join(f"{x:.2f}" for x in f["loadavg_1min"]), None),
    ])


if __name__ == "__main__":
    main()
