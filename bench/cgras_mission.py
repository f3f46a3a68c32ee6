"""Benchmark of the CGRAS mission over ROS (launch/cgras.launch): calibrate, capture every tile, stow.

Runs the mission runner (`python -m cgras.ros.mission`) in a subprocess (its own ROS master and
rospy node, so it never clashes with other benchmarks), then reads its summary.json:

* mission duration in sim time against the sum of the durations of the trajectories the driver
  was sent (their last point's time_from_start, from the follow_joint_trajectory goals) - the
  overhead ratio, target <= 1.05 at rtf 1 and <= 1.10 at rtf 4; also the time /joint_states shows
  the arm moving;
* each factor twice in the same run: with plan-ahead (the commander plans the next move while one
  executes and reuses repeated plans) and without (``--no-plan-ahead``, the baseline); the table
  leads with the overhead ratios and the ratio of the two;
* from the commander's log: how many moves executed a stored plan, and the wall seconds of each
  step of a move (state wait, plan, rest wait) summed;
* wall time at the real-time factor used;
* per-task sim and wall durations, trajectory counts and times.

    scripts/with-env.sh python bench/cgras_mission.py [--real-time-factor 1 4] [--tick-rate-hz 50] [--only-plan-ahead]

Writes bench/results/cgras_mission.json and prints a table.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from benchlib import print_table, write_result  # noqa: E402

NAME = "cgras_mission"
TARGET_OVERHEAD = {1.0: 1.05, 4.0: 1.10}   # by real-time factor (others: 1.10)
WALL_LIMIT = 1800.0   # s for the whole subprocess


def _target(rtf: float) -> float:
    return TARGET_OVERHEAD.get(float(rtf), 1.10)


def run(real_time_factor: float, tick_rate_hz: float, plan_ahead: bool = True) -> dict:
    run_dir = pathlib.Path(tempfile.mkdtemp(prefix="bench_cgras_mission_"))
    cmd = [sys.executable, "-m", "cgras.ros.mission", "--run-dir", str(run_dir),
           "--real-time-factor", str(real_time_factor), "--tick-rate-hz", str(tick_rate_hz)]
    if not plan_ahead:
        cmd.append("--no-plan-ahead")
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
    summary["plan_ahead"] = plan_ahead
    summary["move_steps"] = move_steps(run_dir / "logs")
    summary["load_average"] = _load()
    return summary


_STEP = re.compile(r"commander: move goal \S+: (\w+): (.*)")


def move_steps(logs: pathlib.Path) -> dict:
    """From the commander's log lines (one per move goal): the number of moves, of moves that
    executed a stored plan, and the wall seconds of the steps summed."""
    steps = {"moves": 0, "stored_plans": 0, "planned_ahead": 0, "state_s": 0.0, "plan_s": 0.0, "rest_s": 0.0}
    for path in sorted(logs.glob("*.log")):
        for line in path.read_text(errors="replace").splitlines():
            m = _STEP.search(line)
            if not m:
                continue
            steps["moves"] += 1
            steps["stored_plans"] += int("stored plan" in m.group(2))
            steps["planned_ahead"] += int("(planned ahead)" in m.group(2))
            for key, value in re.findall(r"(state|plan|rest) ([\d.]+) s", m.group(2)):
                steps[f"{key}_s"] += float(value)
    return steps


def _load() -> str:
    try:
        return " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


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
        "plan_ahead": s.get("plan_ahead", True), "move_steps": s.get("move_steps"),
        "load_average": s.get("load_average"),
        "overhead_ratio": ratio, "overhead_ratio_target": _target(s["real_time_factor"]),
        "overhead_ratio_met": ratio is not None and ratio <= _target(s["real_time_factor"]),
        "mission_wall_duration_s": wall,
        "effective_real_time_factor": (sim / wall) if sim and wall else None,
        "total_wall_duration_s": s.get("total_wall_duration"),
        "calibration_position_error_mm": cal.get("position_error_m", float("nan")) * 1000 if cal else None,
        "calibration_rotation_error_deg": cal.get("rotation_error_deg") if cal else None,
        "images": len(s.get("images", [])),
        "tasks": [{k: t.get(k) for k in ("name", "state", "sim_duration", "wall_duration", "trajectories",
                                         "trajectory_time", "motion_time")} for t in s["tasks"]],
    }


def _ratio_rows(pairs: list) -> list:
    """The leading rows: per factor, the overhead ratio with and without plan-ahead and their ratio."""
    rows = []
    for on, off in pairs:
        tag, target = f"rtf {on['real_time_factor']:g}", on["overhead_ratio_target"]
        rows.append((f"{tag}: overhead ratio with plan-ahead", on["overhead_ratio"], f"<= {target}"))
        if off is not None:
            rows.append((f"{tag}: overhead ratio without (baseline, same run)", off["overhead_ratio"], None))
            if on["overhead_ratio"] and off["overhead_ratio"]:
                rows.append((f"{tag}: overhead time with / without (sim s)",
                             f"{_overhead(on):.1f} / {_overhead(off):.1f} = {_overhead(on) / _overhead(off):.2f}"
                             if _overhead(off) > 0 else "-", None))
    return rows


def _overhead(f: dict) -> float:
    return float(f["mission_sim_duration_s"] - f["trajectory_time_s"])


def _rows(f: dict) -> list:
    tag = f"rtf {f['real_time_factor']:g} {'plan-ahead' if f['plan_ahead'] else 'baseline'}"
    eff = f["effective_real_time_factor"]
    steps = f.get("move_steps") or {}
    rows = [(f"{tag}: mission sim duration [s]", f["mission_sim_duration_s"], None),
            (f"{tag}: sum of trajectory durations [s]", f["trajectory_time_s"], None),
            (f"{tag}: overhead ratio (sim / trajectories)", f["overhead_ratio"], f"<= {f['overhead_ratio_target']}"),
            (f"{tag}: moves from stored plans (planned ahead) / moves",
             f"{steps.get('stored_plans', '?')} ({steps.get('planned_ahead', '?')}) / {steps.get('moves', '?')}", None),
            (f"{tag}: wall s in state wait / plan / rest wait",
             f"{steps.get('state_s', 0):.2f} / {steps.get('plan_s', 0):.2f} / {steps.get('rest_s', 0):.2f}", None),
            (f"{tag}: load average at the end", f["load_average"], None),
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
    parser.add_argument("--only-plan-ahead", action="store_true", help="skip the baseline runs")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    pairs = []
    for rtf in args.real_time_factor:   # the baseline right after, under the same load
        on = _figures(run(rtf, args.tick_rate_hz, plan_ahead=True))
        off = None if args.only_plan_ahead else _figures(run(rtf, args.tick_rate_hz, plan_ahead=False))
        pairs.append((on, off))
    runs = [f for pair in pairs for f in pair if f is not None]
    write_result(NAME, {f"rtf_{f['real_time_factor']:g}{'' if f['plan_ahead'] else '_baseline'}": f for f in runs})
    print_table(NAME, _ratio_rows(pairs) + [row for f in runs for row in _rows(f)])
    failed = [f for f in runs if not f["succeeded"]]
    if failed:
        raise RuntimeError(f"{NAME}: the mission failed: {[(f['real_time_factor'], f['errors']) for f in failed]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
