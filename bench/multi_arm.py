"""Benchmark of the two-arm CGRAS cell over ROS (launch/cell_multi.launch): two arms sharing a tank.

Runs the two-arm mission (`python -m cgras.ros.mission_multi`: each arm calibrates, captures its
share of the tiles, stows) twice, each in a subprocess with its own ROS master:

* concurrent: both arms' missions at the same time (the workspace arbiter keeps them apart);
* sequential (the in-run baseline): arm1's whole mission, then arm2's, i.e. the two single-arm
  missions back to back in the same cell.

Figures: the ratio of the concurrent mission's sim duration to the sequential one's (target
<= 0.6; 0.5 would be perfect overlap), the minimum distance between the arms' sphere models over
each run (from the bag's joint states), per-arm task durations and the waits the arbiter caused
(concurrent arm time beyond its sequential time).

    scripts/with-env.sh python bench/multi_arm.py [--real-time-factor 2]

Writes bench/results/multi_arm.json and prints a table (the ratio first).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from benchlib import print_table, write_result  # noqa: E402

NAME = "multi_arm"
TARGET_RATIO = 0.6
WALL_LIMIT = 2400.0   # s per mission subprocess


def run(real_time_factor: float, sequential: bool) -> dict:
    run_dir = pathlib.Path(tempfile.mkdtemp(prefix=f"bench_multi_arm_{'seq' if sequential else 'conc'}_"))
    cmd = [sys.executable, "-m", "cgras.ros.mission_multi", "--run-dir", str(run_dir),
           "--real-time-factor", str(real_time_factor)] + (["--sequential"] if sequential else [])
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=WALL_LIMIT, env=dict(os.environ))
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{NAME}: the mission did not finish within {WALL_LIMIT:g} s "
                           f"(output in {run_dir})") from None
    path = run_dir / "summary.json"
    if not path.exists():
        output = proc.stdout[-3000:] + proc.stderr[-3000:]
        raise RuntimeError(f"{NAME}: no summary.json (exit {proc.returncode}):\n{output}")
    summary = json.loads(path.read_text())
    summary["exit_code"] = proc.returncode
    return summary


def _calibration_mm(part: dict):
    calibration = part.get("calibration")
    return None if not calibration else calibration["position_error_m"] * 1000


def _figures(s: dict) -> dict:
    distance = s.get("arm_distance") or {}
    return {
        "succeeded": s["succeeded"], "errors": s["errors"], "run_dir": s["run_dir"],
        "concurrent": s.get("concurrent"), "real_time_factor": s.get("real_time_factor"),
        "mission_sim_duration_s": s.get("mission_sim_duration"),
        "mission_wall_duration_s": s.get("mission_wall_duration"),
        "trajectory_time_s": s.get("trajectory_time"),
        "min_arm_distance_m": distance.get("min_distance_m"),
        "min_arm_distance_at_sim_s": distance.get("at_sim_time"),
        "images": len(s.get("images", [])),
        "protective_stops": s.get("protective_stops"),
        "arms": {arm: {"mission_sim_duration_s": part.get("mission_sim_duration"),
                       "trajectory_time_s": part.get("trajectory_time"),
                       "calibration_position_error_mm": _calibration_mm(part),
                       "tasks": [{k: t.get(k) for k in ("name", "state", "sim_duration", "trajectories",
                                                        "trajectory_time")} for t in part.get("tasks", [])]}
                 for arm, part in (s.get("arms") or {}).items()},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-time-factor", type=float, default=2.0, help="the mission's default (see it)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    concurrent = _figures(run(args.real_time_factor, sequential=False))
    sequential = _figures(run(args.real_time_factor, sequential=True))
    tc, ts = concurrent["mission_sim_duration_s"], sequential["mission_sim_duration_s"]
    ratio = tc / ts if tc and ts else None
    figures = {"ratio": ratio, "ratio_target": TARGET_RATIO, "ratio_met": ratio is not None and ratio <= TARGET_RATIO,
               "concurrent": concurrent, "sequential": sequential}
    write_result(NAME, figures)
    rtf = f"rtf {args.real_time_factor:g}"
    rows = [(f"{rtf}: two-arm mission / two single-arm missions back to back (sim)", ratio, f"<= {TARGET_RATIO}"),
            (f"{rtf}: two-arm mission, sim [s]", tc, None),
            (f"{rtf}: arm1 then arm2, sim [s]", ts, None),
            (f"{rtf}: min distance between the arms, concurrent [m]", concurrent["min_arm_distance_m"], "> 0"),
            (f"{rtf}: min distance between the arms, sequential [m]", sequential["min_arm_distance_m"], None),
            (f"{rtf}: images concurrent / sequential", f"{concurrent['images']} / {sequential['images']}", "12 / 12"),
            (f"{rtf}: succeeded concurrent / sequential", f"{concurrent['succeeded']} / {sequential['succeeded']}",
             "True / True")]
    for label, f in (("concurrent", concurrent), ("sequential", sequential)):
        for arm, part in f["arms"].items():
            rows.append((f"{rtf}: {label} {arm} mission sim [s] (trajectories {part['trajectory_time_s'] or 0:.1f} s)",
                         part["mission_sim_duration_s"], None))
    print_table(NAME, rows)
    failed = [f for f in (concurrent, sequential) if not f["succeeded"]]
    if failed:
        raise RuntimeError(f"{NAME}: a mission failed: {[(f['concurrent'], f['errors']) for f in failed]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
