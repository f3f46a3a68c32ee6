"""Records the paths of a real CGRAS mission's moves for bench/time_parameterization.py.

Runs the mission of `cgras.ros.mission` (CalibrateTask, CaptureAllTask, MoveNamedPoseTask stow)
on the in-process commander core (planner in this process, PyBullet SimDriver, the CGRAS tree),
and keeps every path the move pipeline hands to `time_parameterize` (the planned joint-space
waypoints, with the request's velocity and acceleration scaling) in
bench/data/cgras_paths.json. Retimings of the same path within one move (the end-effector speed
cap, the effort stretch, the straight-segment fallback) are recorded once.

    scripts/with-env.sh python bench/_record_cgras_paths.py [--real-time-factor 4]

The recording is committed (small); re-run it when the planner or the mission changes. The
leading underscore keeps it out of `make bench` (bench/run_all.py).
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
OUT = HERE / "data" / "cgras_paths.json"
TIMEOUT = 900.0   # s per task


def record(real_time_factor: float) -> list[dict]:
    import arm_commander.moves.timing as timing
    from arm_commander.api.general_commander import GeneralCommander
    from arm_commander.inprocess.core import InProcessCore
    from cgras.cell import cell_description
    from cgras.inprocess import inprocess_sensors
    from cgras.tasks import CalibrateTask, CaptureAllTask, MoveNamedPoseTask
    from cgras.tree import build_cgras_manager

    moves: list[dict] = []
    inner = timing.time_parameterize

    def recording(robot, path, velocity_scaling=1.0, acceleration_scaling=1.0, **kwargs):
        # Only the pipeline's first timing of a path: its retimings repeat the same path.
        # 1e-10 rad: far below any tolerance, and the recording stays small.
        waypoints = np.round(np.asarray(path, dtype=float), 10).tolist()
        if not moves or moves[-1]["path"] != waypoints:
            moves.append({"task": current[0], "velocity_scaling": float(velocity_scaling),
                          "acceleration_scaling": float(acceleration_scaling), "path": waypoints})
        return inner(robot, path, velocity_scaling, acceleration_scaling, **kwargs)

    current = [""]
    timing.time_parameterize = recording   # the name time_path calls: recorded, then passed on
    core = InProcessCore(cell=cell_description(), real_time_factor=real_time_factor, planning_backend="local")
    manager = None
    try:
        commander = GeneralCommander(core)
        camera, _ = inprocess_sensors(core, commander, "/record_paths")
        manager = build_cgras_manager(commander, camera, output_dir=tempfile.mkdtemp(prefix="record_paths_"),
                                      name="record_paths")
        manager.start()
        for task in (CalibrateTask(), CaptureAllTask(), MoveNamedPoseTask("stow")):
            current[0] = task.name
            t0 = time.monotonic()
            manager.submit_task(task)
            if not task.wait_for_completion(TIMEOUT) or task.state.name != "SUCCEEDED":
                raise RuntimeError(f"{task} did not succeed: {task.result}")
            print(f"{task.name}: {time.monotonic() - t0:.1f} s wall, {len(moves)} paths so far", flush=True)
    finally:
        timing.time_parameterize = inner
        if manager is not None:
            manager.shutdown()
        core.shutdown()
    return moves


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-time-factor", type=float, default=4.0)
    args = parser.parse_args(argv)
    moves = record(args.real_time_factor)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    doc = {"source": "bench/_record_cgras_paths.py: CGRAS mission on the in-process core",
           "robot_urdf": "urdf/ur10_camera.urdf", "moves": moves}
    OUT.write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    print(f"{len(moves)} paths -> {OUT} ({OUT.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
