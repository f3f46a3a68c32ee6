"""Benchmark of several arms on one master in one sim world, over ROS: two cells.

* the mixed cell (launch/cell_mixed.launch, `python -m mixed_cell.ros.mission`): arm1 calibrates
  the CGRAS tank and images its 12 tiles while arm2 picks 10 objects off the conveyor; the arms'
  workspaces are apart (the workspace arbiter holds both);
* the shared tank (launch/cell_multi.launch, `python -m cgras.ros.mission_multi`): two CGRAS arms
  across one tank, which take turns over it (see that module for why).

Each cell's mission runs twice, each in a subprocess with its own ROS master: concurrent (both
arms' missions at the same time) and sequential (the in-run baseline: arm1's whole mission, then
arm2's, i.e. the two single-arm missions back to back in the same cell).

Figures per cell: the ratio of the concurrent mission's sim duration to the sequential one's
(target <= 0.6 for the mixed cell; 0.5 would be perfect overlap), the minimum distance between the
arms' sphere models over each run (from the bag's joint states), per-arm mission durations, and
the applications' outcomes (images, calibration error, objects placed, throughput).

    scripts/with-env.sh python bench/multi_arm.py [--real-time-factor 2] [--cells mixed,shared-tank]

Writes bench/results/multi_arm.json and prints a table (the ratios first).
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


#: cell -> (mission module, its extra arguments, the ratio target or None: reported only).
CELLS = {"mixed": ("mixed_cell.ros.mission", ["--objects", "10"], TARGET_RATIO),
         "shared-tank": ("cgras.ros.mission_multi", [], None)}


def run(cell: str, real_time_factor: float, sequential: bool) -> dict:
    module, extra, _ = CELLS[cell]
    run_dir = pathlib.Path(tempfile.mkdtemp(prefix=f"bench_multi_arm_{cell}_{'seq' if sequential else 'conc'}_"))
    cmd = [sys.executable, "-m", module, "--run-dir", str(run_dir), "--real-time-factor", str(real_time_factor),
           *extra] + (["--sequential"] if sequential else [])
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=WALL_LIMIT, env=dict(os.environ))
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"{NAME}: the {cell} mission did not finish within {WALL_LIMIT:g} s "
                           f"(output in {run_dir})") from None
    path = run_dir / "summary.json"
    if not path.exists():
        output = proc.stdout[-3000:] + proc.stderr[-3000:]
        raise RuntimeError(f"{NAME}: no summary.json of the {cell} mission (exit {proc.returncode}):\n{output}")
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
                       "images": len(part.get("images", [])),
                       "objects_placed": (part.get("totals") or {}).get("placed"),
                       "throughput_picks_per_min": part.get("throughput_picks_per_min"),
                       "tasks": [{k: t.get(k) for k in ("name", "state", "sim_duration", "trajectories",
                                                        "trajectory_time")} for t in part.get("tasks", [])]}
                 for arm, part in (s.get("arms") or {}).items()},
    }


def _cell(cell: str, real_time_factor: float) -> tuple:
    """(figures, table rows) of one cell: its concurrent and sequential missions."""
    concurrent = _figures(run(cell, real_time_factor, sequential=False))
    sequential = _figures(run(cell, real_time_factor, sequential=True))
    tc, ts = concurrent["mission_sim_duration_s"], sequential["mission_sim_duration_s"]
    ratio = tc / ts if tc and ts else None
    target = CELLS[cell][2]
    figures = {"ratio": ratio, "ratio_target": target,
               "ratio_met": None if target is None else ratio is not None and ratio <= target,
               "concurrent": concurrent, "sequential": sequential}
    p = f"{cell}, rtf {real_time_factor:g}"
    rows = [(f"{p}: two-arm mission / the two single-arm missions back to back (sim)", ratio,
             f"<= {target}" if target is not None else "reported"),
            (f"{p}: two-arm mission, sim [s]", tc, None),
            (f"{p}: arm1 then arm2, sim [s]", ts, None),
            (f"{p}: min distance between the arms, concurrent [m]", concurrent["min_arm_distance_m"], "> 0"),
            (f"{p}: min distance between the arms, sequential [m]", sequential["min_arm_distance_m"], None),
            (f"{p}: succeeded concurrent / sequential", f"{concurrent['succeeded']} / {sequential['succeeded']}",
             "True / True")]
    for label, f in (("concurrent", concurrent), ("sequential", sequential)):
        for arm, part in f["arms"].items():
            outcome = (f"{part['images']} images" if part["images"] else
                       f"{part['objects_placed']} placed" if part["objects_placed"] is not None else "")
            rows.append((f"{p}: {label} {arm} mission sim [s] ({outcome})", part["mission_sim_duration_s"], None))
    return figures, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-time-factor", type=float, default=2.0, help="the missions' default (see them)")
    parser.add_argument("--cells", default=",".join(CELLS), help=f"comma-separated, of {', '.join(CELLS)}")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    cells = [c.strip() for c in args.cells.split(",") if c.strip()]
    unknown = [c for c in cells if c not in CELLS]
    if unknown or not cells:
        parser.error(f"--cells: unknown {unknown} (known: {', '.join(CELLS)})")
    figures, rows = {}, []
    for cell in cells:
        figures[cell], cell_rows = _cell(cell, args.real_time_factor)
        rows += cell_rows
    rows.sort(key=lambda r: "ratio" not in r[0] and "/ the two" not in r[0])   # the ratios first
    write_result(NAME, figures)
    print_table(NAME, rows)
    failed = [(cell, label, f[label]["errors"]) for cell, f in figures.items() for label in ("concurrent", "sequential")
              if not f[label]["succeeded"]]
    if failed:
        raise RuntimeError(f"{NAME}: a mission failed: {failed}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
