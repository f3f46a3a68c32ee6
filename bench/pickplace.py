"""Benchmark of the pick-and-place application in-process (pickplace.inprocess.PickPlaceRig).

For each belt speed (0.05, 0.1, 0.2, 0.3 m/s) a fresh rig (in-process commander core, PyBullet
cell with the conveyor, perception on the rendered overhead camera, the task tree) gets
`--objects` objects spawned upstream of the camera, one every `--interval` s of sim time, and a
PickAllTask for all of them. Figures per speed:

* pick success rate: objects placed in the bin / objects spawned;
* throughput: placements per minute of sim time, from the first detection to the last placement;
* tracking error at grasp [mm, median/p95]: the suction tip against the true top face centre of the
  object it grasped (the sim's truth), and against the object's tracked frame (what the tree saw);
* perception error (mm, deg; median/p95): every detection of every frame against the sim's truth
  moved to the image's time (pickplace.perception.scoring).

Targets (UR10): 100 % at 0.1 m/s, >= 95 % at 0.2 m/s.

    scripts/with-env.sh python bench/pickplace.py [--robot ur10_suction] [--objects 20]
        [--speeds 0.05 0.1 0.2 0.3] [--interval 9] [--real-time-factor 3] [--jobs 1]

The spawn interval (9 s of sim time, every speed) is longer than the UR10's pick-and-place cycle
(~7.5 s measured: hunt, follow, grasp, lift, straight to the bin, release, back to the ready
pose), so objects do not arrive faster than the arm can handle them; the throughput is then
bounded by the interval (at most 60/9 = 6.7 picks/min), not by the arm.

Writes bench/results/pickplace.json (pickplace_<robot>.json for another robot) and prints a table.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing
import pathlib
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from benchlib import percentile, print_table, write_result  # noqa: E402

# This file is bench/pickplace.py: with bench/ on the path, "import pickplace" would find it, not
# the application's package.
sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]

NAME = "pickplace"
TARGETS = {0.1: 1.0, 0.2: 0.95}
SPAWN_X = 0.45          # m from the belt's upstream end: under the camera (x = -1.25)


def _stats(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return {"median": None, "p95": None, "n": 0}
    return {"median": round(percentile(values, 50), 2), "p95": round(percentile(values, 95), 2), "n": len(values)}


def _r(value):
    return None if value is None else round(value, 2)


def run_speed(robot: str, speed: float, objects: int, interval: float, rtf: float) -> dict:
    from pickplace.inprocess import PickPlaceRig
    from pickplace.perception.scoring import Score, score, truths_of
    from pickplace.tasks import PickAllTask

    def setup(conveyor):
        conveyor.set_spawn_interval(0.0)
        conveyor.set_speed(speed)
    rig = PickPlaceRig.start(robot, real_time_factor=rtf, name=f"bench_{robot}", conveyor_setup=setup)
    total = Score()
    truth_errors: list = []
    lock = threading.Lock()

    def on_frame(result, image):
        truths = truths_of(rig.conveyor.true_objects(), at=float(image.time))
        frame = score(result.detections, truths)
        with lock:
            total.add(frame)

    def on_grasp(object_id, tip):
        held = [t for t in rig.conveyor.true_objects() if t.where in ("held", "on_belt")]
        if held:
            d = [float(np.linalg.norm(np.asarray(t.top_pose)[:3, 3] - tip[:3, 3])) for t in held]
            truth_errors.append(1000.0 * min(d))
    rig.perception.frame_observers.append(on_frame)
    rig.context.grasp_observers.append(on_grasp)
    wall0 = time.monotonic()
    try:
        assert rig.wait_for(lambda: rig.manager.skeleton.init_branch.done, 300), "the init branch did not finish"
        time.sleep(0.2)                            # the conveyor's counts are refreshed at 20 Hz
        earlier = rig.conveyor.state().spawned     # e.g. one the cell's spawner put on at the start
        if earlier:
            # Not one of the benchmark's: the arm deals with it first, so that it does not take
            # the first benchmark object's turn.
            first = PickAllTask(count=earlier, time_limit=120.0)
            rig.manager.submit_task(first)
            first.wait_for_completion(timeout=600)
        t0 = rig.driver.time
        stop = threading.Event()

        def spawner():
            for i in range(objects):
                while rig.driver.time < t0 + i * interval and not stop.is_set():
                    time.sleep(0.01)
                if stop.is_set():
                    return
                rig.conveyor.spawn(x=SPAWN_X).result(timeout=30)
        thread = threading.Thread(target=spawner, daemon=True)
        thread.start()
        limit = objects * interval + 120.0
        task = PickAllTask(count=objects, time_limit=limit)
        rig.manager.submit_task(task)
        task.wait_for_completion(timeout=3600)
        stop.set()
        thread.join(5)
        records = [r for r in rig.book.records() if r.first_seen >= t0]
        placed = [r for r in records if r.placed]
        state = rig.conveyor.state()
        first = min((r.first_seen for r in records), default=t0)
        last = max((r.ended for r in placed if r.ended is not None), default=first)
        minutes = max(1e-9, (last - first) / 60.0)
        with lock:
            perception = total.summary()
        return {
            "speed": speed, "objects": objects, "spawn_interval_s": interval, "task": task.state.name,
            "detected": len(records), "placed": len(placed), "in_bin": state.in_bin,
            "rejected": state.rejected, "dropped": state.dropped,
            "success_rate": round(len(placed) / objects, 3),
            "throughput_picks_per_min": round(len(placed) / minutes, 2),
            "grasp_attempts": sum(r.grasp_attempts for r in records),
            "missed": {str(r.id): r.missed for r in records if not r.placed},
            "tracking_error_at_grasp_mm": {"vs_truth": _stats(truth_errors),
                                           "vs_tracked_frame": _stats([None if r.tracking_error_at_grasp is None
                                                                       else 1000.0 * r.tracking_error_at_grasp
                                                                       for r in placed])},
            "perception_error": perception,
            "perception_frames": rig.perception.frames,
            "sim_time_s": round(rig.driver.time - t0, 1), "wall_time_s": round(time.monotonic() - wall0, 1),
            "protective_stop": rig.core.driver.status.mode.name != "NORMAL",
        }
    finally:
        rig.close()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", default="ur10_suction")
    parser.add_argument("--objects", type=int, default=20)
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.3])
    parser.add_argument("--interval", type=float, default=9.0, help="s of sim time between objects")
    parser.add_argument("--real-time-factor", type=float, default=3.0)
    parser.add_argument("--jobs", type=int, default=1, help="speeds run in this many processes at once")
    args = parser.parse_args(argv)
    jobs = [(args.robot, s, args.objects, args.interval, args.real_time_factor) for s in args.speeds]
    name = NAME if args.robot == "ur10_suction" else f"{NAME}_{args.robot}"
    runs: list = []

    def save(run: dict) -> None:
        # After every speed, so that a run stopped early keeps the speeds it finished.
        runs.append(run)
        write_result(name, {"robot": args.robot, "targets_success_rate": {str(k): v for k, v in TARGETS.items()},
                            "complete": len(runs) == len(jobs), "runs": runs})
    if args.jobs > 1:
        # One rig per process (its own PyBullet and commander core); the figures are in sim time.
        with ProcessPoolExecutor(max_workers=args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            for run in pool.map(run_speed, *zip(*jobs, strict=True)):
                save(run)
    else:
        for job in jobs:
            save(run_speed(*job))
    rows = []
    for r in runs:
        target = TARGETS.get(r["speed"])
        grasp = r["tracking_error_at_grasp_mm"]["vs_truth"]
        perc = r["perception_error"]
        rows.append((f"{r['speed']:g} m/s success", r["success_rate"], ">= %g" % target if target else ""))
        rows.append((f"{r['speed']:g} m/s picks/min (sim)", r["throughput_picks_per_min"], ""))
        rows.append((f"{r['speed']:g} m/s grasp error mm med/p95", f"{grasp['median']}/{grasp['p95']}", ""))
        pos, yaw = perc.get("position_mm") or {}, perc.get("yaw_deg") or {}
        rows.append((f"{r['speed']:g} m/s perception mm med/p95", f"{_r(pos.get('median'))}/{_r(pos.get('p95'))}", ""))
        rows.append((f"{r['speed']:g} m/s perception deg med/p95", f"{_r(yaw.get('median'))}/{_r(yaw.get('p95'))}", ""))
    print_table(name, rows)
    ok = all(r["success_rate"] >= TARGETS[r["speed"]] for r in runs if r["speed"] in TARGETS) \
        or args.robot != "ur10_suction"
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
