"""Benchmark of the CGRAS mission over ROS (launch/cgras.launch): calibrate, capture every tile, stow.

Runs the mission runner (`python -m cgras.ros.mission`) in a subprocess (its own ROS master and
rospy node, so it never clashes with other benchmarks), then reads its summary.json:

* mission duration in sim time against the sum of the durations of the trajectories the driver
  was sent (their last point's time_from_start, from the follow_joint_trajectory goals) - the
  overhead ratio, target <= 1.10; also the time /joint_states shows the arm moving;
* wall time at the real-time factor used;
* per-task sim and wall durations, trajectory counts and times.

    scripts/with-env.sh python bench/cgras_mission.py [--real-time-factor 1 4] [--tick-rate-hz 50]

Writes bench/results/cgras_mission.json and prints a table.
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

NAME = "cgras_mission"
TARGET_OVERHEAD = 1.10
WALL_LIMIT = 1800.0   # s for the whole subprocess


def run(real_time_factor: float, tick_rate_hz: float) -> dict:
    run_dir = pathlib.Path(tempfile.mkdtemp(prefix="bench_cgras_mission_"))
    cmd = [sys.executable, "-m", "cgras.ros.mission", "--run-dir", str(run_dir),
           "--real-time-factor", str(real_time_factor), "--tick-rate-hz", str(tick_rate_hz)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=WALL_LIMIT, env=dict(os.environ))
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{NAME}: the mission did not finish within {WALL_LIMIT:g} s "
                           f"(output in {run_dir})") from None
    summary_path = run_dir / "summary.json"
    if not summary_path.exists():
        output = proc.stdout[-3000:] + proc.stderr[-3000:]
        raise RuntimeError(f"{NAME}: no summary.json (exit {proc.returncode}):\n{output}")
    summary = json.loads(summary_path.read_text())
    summary["exit_code"] = proc.returncode
    return summary


def _figures(s: dict) -> dict:
    sim = s.get("mission_sim_duration")
    ratio = s.get("overhead_ratio")
    cal = s.get("calibration") or {}
    wall = s.get("mission_wall_duration")
    return {
        "succeeded": s["succeeded"], "errors": s["errors"], "run_dir": s["run_dir"],
        "real_time_factor": s["real_time_factor"], "tick_rate_hz": s.get("tick_rate_hz"),
        "mission_sim_duration_s": sim, "trajectory_time_s": s.get("trajectory_time"),
        "motion_time_s": s.get("motion_time"),
        "overhead_ratio": ratio, "overhead_ratio_target": TARGET_OVERHEAD,
        "overhead_ratio_met": ratio is not None and ratio <= TARGET_OVERHEAD,
        "mission_wall_duration_s": wall,
        "effective_real_time_factor": (sim / wall) if sim and wall else None,
        "total_wall_duration_s": s.get("total_wall_duration"),
        "calibration_position_error_mm": cal.get("position_error_m", float("nan")) * 1000 if cal else None,
        "calibration_rotation_error_deg": cal.get("rotation_error_deg") if cal else None,
        "images": len(s.get("images", [])),
        "tasks": [{k: t.get(k) for k in ("name", "state", "sim_duration", "wall_duration", "trajectories",
                                         "trajectory_time", "motion_time")} for t in s["tasks"]],
    }


def _rows(f: dict) -> list:
    tag = f"rtf {f['real_time_factor']:g}"
    eff = f["effective_real_time_factor"]
    rows = [(f"{tag}: mission sim duration [s]", f["mission_sim_duration_s"], None),
            (f"{tag}: sum of trajectory durations [s]", f["trajectory_time_s"], None),
            (f"{tag}: overhead ratio (sim / trajectories)", f["overhead_ratio"], f"<= {TARGET_OVERHEAD}"),
            (f"{tag}: arm moving per /joint_states [s]", f["motion_time_s"], None),
            (f"{tag}: mission wall duration [s]", f["mission_wall_duration_s"], None),
            (f"{tag}: real-time factor achieved", eff, None),
            (f"{tag}: calibration error [mm / deg]",
             f"{f['calibration_position_error_mm']:.2f} / {f['calibration_rotation_error_deg']:.3f}"
             if f["calibration_position_error_mm"] is not None else "-", "<= 5 / 0.5"),
            (f"{tag}: images", f["images"], None), (f"{tag}: succeeded", f["succeeded"], True)]
    for t in f["tasks"]:
        rows.append((f"{tag}: {t['name']} sim / wall [s] ({t['trajectories']} traj, {t['trajectory_time']:.1f} s)",
                     f"{t['sim_duration']:.2f} / {t['wall_duration']:.2f}" if t.get("sim_duration") is not None
                     else t["state"], None))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # 1.0 is how the real robot runs (the overhead target applies there); a faster factor shows
    # what tests see: each wall second of planning then costs `factor` seconds of sim time.
    parser.add_argument("--real-time-factor", type=float, nargs="+", default=[1.0, 4.0])
    parser.add_argument("--tick-rate-hz", type=float, default=50.0)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    runs = [_figures(run(rtf, args.tick_rate_hz)) for rtf in args.real_time_factor]
    write_result(NAME, {f"rtf_{f['real_time_factor']:g}": f for f in runs})
    print_table(NAME, [row for f in runs for row in _rows(f)])
    failed = [f for f in runs if not f["succeeded"]]
    if failed:
        raise RuntimeError(f"{NAME}: the mission failed: {[(f['real_time_factor'], f['errors']) for f in failed]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
