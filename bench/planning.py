"""Benchmark of the planning part of the planning library (scene, collision, OMPL, worker).

Setting: the UR10 of urdf/ur10_camera.urdf with the ACM of config/robots/ur10_camera.yaml, in the
CGRAS cell of config/cgras_cell.yaml (floor, tank floor and four walls, tank stand; the pedestal
is a robot link). Figures:

* Searched queries (leading figure): the queries the default planner really searches, planned
  on coal (with the compiled batch check, and from Python without it, the lever's figure) and,
  alternately in the same run, by the same planner on PyBullet checks: the ratio
  of the median planning times (target <= 0.3), medians and p99 (targets 20 ms / 150 ms on
  coal), CPU-time medians (less sensitive to the machine's load), dense re-check failures.
* Collision backends: time per state-validity check (the boolean check the planner calls) for
  coal (through Pinocchio, broad phase + narrow phase; also batched) and a private PyBullet
  DIRECT client, on 3,000 seeded random configurations, split into free and colliding ones,
  plus the planning time of the first queries with each backend. This decides the default.
* Planning: deterministic feasible queries between named configurations and camera poses over,
  around and into the tank: over every tile at hover height with two yaws, submerged over
  every tile, across the tank, out to the side and back home. Goals are PoseGoals (IK goal
  sampling included in the time) except for the named configurations. Success on feasible
  queries (target 100 %), median / p90 / p99 planning time (targets 20 ms / - / 200 ms), path
  length relative to the straight joint-space distance to the reached goal state, returned
  paths failing an independent dense re-check (every state and 0.004 rad interpolation checked
  by PlanningScene.is_state_valid; target 0).
* GIL starvation: how late a 1 ms timer thread of the parent gets while plans run in-process
  and while the same plans run in a PlanningWorker process.
* Trajectory duration of time_parameterize (TOPP-RA) on the planned paths relative to the
  time-optimal reference of bench/kinematics.py (reference_duration, reused, not duplicated).

Run: scripts/with-env.sh python bench/planning.py  (``--levers``: only the table of the searched queries'
levers: planner, resolution, range, certified edges, each against the same options on PyBullet)
"""
from __future__ import annotations

import math
import os
import pathlib
import sys
import threading
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from arm_commander.cell.planning_scene import cell_objects  # noqa: E402
from arm_commander.geometry.transforms import make_transform  # noqa: E402
from arm_commander.planning.kinematics import solve_ik  # noqa: E402
from arm_commander.planning.planner import JointGoal, MotionPlanner, PlannerOptions, PoseGoal  # noqa: E402
from arm_commander.planning.scene import PlanningScene  # noqa: E402
from arm_commander.planning.setup_assistant import RobotConfig  # noqa: E402
from arm_commander.planning.worker import PlanningWorker  # noqa: E402
from benchlib import percentile, print_table, write_result  # noqa: E402
from cgras.cell import cell_description, load_cell  # noqa: E402

CONFIG = ROOT / "config" / "robots" / "ur10_camera.yaml"
CELL = ROOT / "config" / "cgras_cell.yaml"
DOWN = np.diag([1.0, -1.0, -1.0])          # camera looking down
READY = np.array([0.0, -1.9, 1.9, -1.57, -1.57, 0.0])  # camera over the tank's near edge
HOVER = 0.30                                # camera above the tile [m]
SUBMERGED = 0.08                            # below the rim (0.25) and the water surface (0.18)


def build_scene(config, robot, cell, backend="coal"):
    """The robot in the cell: the commander's cell objects without the AprilTag plates."""
    scene = PlanningScene(robot, config.acm(), backend=backend)
    for name, box, pose in cell_objects(cell_description(cell)):
        if not name.startswith("apriltag_"):
            scene.add_object(name, box, pose)
    return scene


def camera_pose(cell, tx, ty, height, yaw=0.0):
    T = cell.tile_centre_in_world(tx, ty).copy()
    c, s = math.cos(yaw), math.sin(yaw)
    T[:3, :3] = DOWN @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T[2, 3] += height
    return T


def make_queries(config, robot, cell, scene):
    """Deterministic (name, start q, goal) triples; starts are IK solutions nearest READY."""
    home = config.named_pose("home")
    tiles = cell.tank.tiles.indices()

    def q_at(T, seed=READY):
        for s in (seed, READY, home):  # the valid IK solution nearest the first seed that has one
            result = solve_ik(robot, T, seed=s, validity_fn=lambda q: scene.is_state_valid(q).valid)
            if result.success:
                return result.q
        return None

    queries = []
    for tx, ty in tiles:                                        # ready -> over each tile
        queries.append((f"ready->hover{tx}{ty}", READY, PoseGoal(camera_pose(cell, tx, ty, HOVER))))
    for k, (tx, ty) in enumerate(tiles):                        # tile -> next tile, turned 90 deg
        nx, ny = tiles[(k + 5) % len(tiles)]
        start = q_at(camera_pose(cell, tx, ty, HOVER))
        queries.append((f"hover{tx}{ty}->hover{nx}{ny}yaw", start,
                        PoseGoal(camera_pose(cell, nx, ny, HOVER, math.pi / 2))))
    for tx, ty in tiles:                                        # down into the water over the tile
        start = q_at(camera_pose(cell, tx, ty, HOVER))
        queries.append((f"hover{tx}{ty}->sub{tx}{ty}", start, PoseGoal(camera_pose(cell, tx, ty, SUBMERGED))))
    for (ax, ay), (bx, by) in [((0, 0), (2, 3)), ((2, 0), (0, 3)), ((0, 3), (2, 0)), ((1, 0), (1, 3)),
                               ((0, 1), (2, 2)), ((2, 3), (0, 0))]:  # across the tank, under water
        start = q_at(camera_pose(cell, ax, ay, SUBMERGED))
        queries.append((f"sub{ax}{ay}->sub{bx}{by}", start, PoseGoal(camera_pose(cell, bx, by, SUBMERGED, math.pi))))
    for tx, ty in tiles[::2]:                                   # submerged -> named configurations
        start = q_at(camera_pose(cell, tx, ty, SUBMERGED))
        queries.append((f"sub{tx}{ty}->home", start, JointGoal(home)))
        queries.append((f"sub{tx}{ty}->ready", start, JointGoal(READY)))
    side = [make_transform((0.3, 0.75, 0.9), DOWN), make_transform((0.3, -0.75, 0.9), DOWN),
            make_transform((-0.6, 0.3, 1.2), DOWN), make_transform((0.1, -0.6, 1.5), DOWN)]
    for k, T in enumerate(side):                                # around the tank: to the side, behind
        queries.append((f"ready->side{k}", READY, PoseGoal(T)))
        queries.append((f"side{k}->sub11", q_at(T, home), PoseGoal(camera_pose(cell, 1, 1, SUBMERGED))))
    infeasible = [name for name, start, _ in queries if start is None]
    return [q for q in queries if q[1] is not None], infeasible


# ----------------------------------------------------------------------------------------------

def bench_backends(config, robot, cell, queries):
    rng = np.random.default_rng(7)
    states = np.array([robot.random_configuration(rng) for _ in range(3000)])
    out = {}
    for name in ("coal", "pybullet"):
        scene = build_scene(config, robot, cell, name)
        flags = np.array([scene.in_collision(q) for q in states])  # labels, and a warm-up
        t0 = time.perf_counter()
        for q in states:
            scene.in_collision(q)
        per_state = (time.perf_counter() - t0) / len(states)
        free = states[~flags]
        t0 = time.perf_counter()
        for q in free:
            scene.in_collision(q)
        per_free = (time.perf_counter() - t0) / len(free)
        colliding = states[flags]
        t0 = time.perf_counter()
        for q in colliding:
            scene.in_collision(q)
        per_colliding = (time.perf_counter() - t0) / len(colliding)
        t0 = time.perf_counter()
        assert scene.first_collision(free) == -1
        per_batch = (time.perf_counter() - t0) / len(free)
        t0 = time.perf_counter()
        for q in states[:300]:
            scene.is_state_valid(q)
        per_named = (time.perf_counter() - t0) / 300
        planner = MotionPlanner(scene)
        times = [planner.plan(start, goal).planning_time for _, start, goal in queries[:24]]
        out[name] = {"check_us": per_state * 1e6, "check_free_us": per_free * 1e6,
                     "check_colliding_us": per_colliding * 1e6, "batch_free_us": per_batch * 1e6,
                     "is_state_valid_with_names_us": per_named * 1e6,
                     "colliding_fraction": float(np.mean(flags)),
                     "plan_median_ms_first24": percentile(times, 50) * 1e3,
                     "plan_p90_ms_first24": percentile(times, 90) * 1e3}
    return out


def bench_searched(config, robot, cell, scene, queries, repeats=5):
    """The queries the default planner really searches (no straight joint path), planned on coal
    (the default discrete motion checks, and with the edge certifier of planning/edge_certify.py)
    and, alternately with them in the same run, by the same planner on PyBullet checks (the
    baseline): wall and CPU time per plan, their ratios, the checks per motion, and the coal
    paths' dense re-check."""
    baseline = build_scene(config, robot, cell, "pybullet")
    # The same coal checks from Python (a broad phase per state; the fallback without the
    # compiled batch check of planning/collision/edge_batch.py): what that lever gives.
    python_checked = build_scene(config, robot, cell)
    python_checked.backend.edge_batch = None  # stays off: this scene's bodies do not change
    planners = {"coal": MotionPlanner(scene),
                "coal_certified": MotionPlanner(scene, PlannerOptions(certify_edges=True)),
                "coal_python": MotionPlanner(python_checked),
                "pybullet": MotionPlanner(baseline)}
    searched = [(n, s, g) for n, s, g in queries if planners["coal"].plan(s, g).method == "planner"]
    wall: dict = {name: [] for name in planners}
    cpu: dict = {name: [] for name in planners}
    ok: dict = {name: 0 for name in planners}
    checks: dict = {name: [] for name in planners}
    paths = []
    for _, start, goal in searched:
        for _ in range(repeats):
            for name, planner in planners.items():  # alternately: all see the same load
                c0 = time.process_time()
                result = planner.plan(start, goal)
                cpu[name].append(time.process_time() - c0)
                wall[name].append(result.planning_time)
                checks[name].append(planner.last_check_stats())
                ok[name] += bool(result.success)
                if name.startswith("coal") and result.success:
                    paths.append((name, result.path))
    failed = {name: sum(dense_failures(scene, p) for n, p in paths if n == name) for name in planners}
    out = {"queries": [n for n, _, _ in searched], "repeats": repeats,
           "dense_recheck_failures": failed["coal"] + failed["coal_python"],
           "dense_recheck_failures_certified": failed["coal_certified"]}
    for name in planners:
        plans = max(1, len(wall[name]))
        motions = sum(c["motions"] for c in checks[name])
        exact, clear, own = (sum(c[k] for c in checks[name]) for k in ("exact_states", "clear_checks", "self_states"))
        out[name] = {"success_rate": ok[name] / plans, "validator": checks[name][0]["validator"],
                     **{f"{k}_ms": percentile(wall[name], q) * 1e3 for k, q in (("median", 50), ("p90", 90),
                                                                                ("p99", 99))},
                     "cpu_median_ms": percentile(cpu[name], 50) * 1e3, "cpu_p99_ms": percentile(cpu[name], 99) * 1e3,
                     "motions_per_plan": motions / plans, "exact_states_per_plan": exact / plans,
                     "checks_per_motion": (exact + clear + own) / max(1, motions),
                     "exact_states_per_motion": exact / max(1, motions),
                     "clear_checks_per_motion": clear / max(1, motions),
                     "self_states_per_motion": own / max(1, motions)}
    p = out["pybullet"]
    out["compiled_batch_check"] = scene.backend.edge_batch is not None
    for name in ("coal", "coal_certified", "coal_python"):
        c = out[name]
        c["ratio_median"] = c["median_ms"] / p["median_ms"]
        c["ratio_p99"] = c["p99_ms"] / p["p99_ms"]
        c["ratio_cpu_median"] = c["cpu_median_ms"] / p["cpu_median_ms"]
    out["ratio_median"], out["ratio_p99"] = out["coal"]["ratio_median"], out["coal"]["ratio_p99"]
    out["ratio_cpu_median"] = out["coal"]["ratio_cpu_median"]
    return out


#: The levers of the searched queries compared by ``--levers``: (change, coal options, baseline
#: options); the baseline is the same planner on PyBullet checks, with the same options.
LEVERS = (("default (RRTConnect, discrete checks)", {}),
          ("certified edges (planning/edge_certify.py)", {"certify_edges": True}),
          ("search resolution 0.1 rad (0.05)", {"resolution": 0.1}),
          ("planner_range 2.0 rad (1.0)", {"planner_range": 2.0}),
          ("planner_range 0.5 rad (1.0)", {"planner_range": 0.5}),
          ("RRT", {"planner": "RRT"}),
          ("LBKPIECE1 (lazy motion checks)", {"planner": "LBKPIECE1"}))


def bench_levers(config, robot, cell, scene, queries, repeats=3):
    """Per lever, the searched queries planned on coal and, alternately, on PyBullet checks with
    the same options: median, p99, their ratios, exact states per plan."""
    baseline = build_scene(config, robot, cell, "pybullet")
    default = MotionPlanner(scene)
    searched = [(s, g) for _, s, g in queries if default.plan(s, g).method == "planner"]
    rows = []
    for change, options in LEVERS:
        coal = MotionPlanner(scene, PlannerOptions(**options))
        other = MotionPlanner(baseline, PlannerOptions(**{k: v for k, v in options.items() if k != "certify_edges"}))
        times: dict = {"coal": [], "pybullet": []}
        states, ok = [], 0
        for start, goal in searched:
            for _ in range(repeats):
                result = coal.plan(start, goal)
                times["coal"].append(result.planning_time)
                states.append(coal.last_check_stats()["exact_states"])
                ok += bool(result.success)
                times["pybullet"].append(other.plan(start, goal).planning_time)
        c, p = times["coal"], times["pybullet"]
        rows.append({"change": change, "median_ms": percentile(c, 50) * 1e3, "p99_ms": percentile(c, 99) * 1e3,
                     "ratio_median": percentile(c, 50) / percentile(p, 50),
                     "ratio_p99": percentile(c, 99) / percentile(p, 99),
                     "exact_states_per_plan": float(np.mean(states)), "success_rate": ok / max(1, len(c))})
    return rows


def print_levers(rows) -> None:
    print_table("planning levers (searched queries; ratio: coal / same options on PyBullet checks)", [
        (r["change"], f"{r['median_ms']:.1f}", f"{r['p99_ms']:.1f}", f"{r['ratio_median']:.3f}",
         f"{r['ratio_p99']:.3f}", f"{r['exact_states_per_plan']:.0f}", f"{r['success_rate']:.2f}") for r in rows],
        headers=("change", "median ms", "p99 ms", "ratio", "p99 ratio", "exact states/plan", "success"))


def dense_failures(scene, path, step=0.004):
    for a, b in zip(path[:-1], path[1:], strict=False):
        n = max(1, int(math.ceil(float(np.max(np.abs(b - a))) / step)))
        for t in np.linspace(0.0, 1.0, n + 1):
            if not scene.is_state_valid(a + t * (b - a)).valid:
                return 1
    return 0


def bench_planning(scene, queries, repeats=3):
    planner = MotionPlanner(scene)
    planner.plan(*queries[0][1:])  # warm-up (imports, IK solver cache)
    rows = []
    for name, start, goal in queries:
        times = []
        for _ in range(repeats):  # OMPL is randomised: each query is planned `repeats` times
            result = planner.plan(start, goal)
            times.append(result.planning_time)
            rows.append((name, result))
    results = [r for _, r in rows]
    ok = [r for r in results if r.success]
    ratios, searched_ratios = [], []
    for r in ok:
        straight = float(np.linalg.norm(r.path[-1] - r.path[0]))
        if straight > 1e-6:
            ratios.append(r.path_length() / straight)
            if r.method == "planner":
                searched_ratios.append(ratios[-1])
    failures = sum(dense_failures(scene, r.path) for r in ok)
    times = [r.planning_time for r in results]
    failed = sorted({f"{n}: {r.reason}" for n, r in rows if not r.success})
    return {
        "queries": len(queries), "plans": len(results), "repeats": repeats,
        "success_rate": len(ok) / len(results),
        "median_ms": percentile(times, 50) * 1e3, "p90_ms": percentile(times, 90) * 1e3,
        "p99_ms": percentile(times, 99) * 1e3, "max_ms": max(times) * 1e3,
        "direct_fraction": sum(r.method == "direct" for r in ok) / max(1, len(ok)),
        "planner_median_ms": percentile([r.planning_time for r in ok if r.method == "planner"], 50) * 1e3,
        "path_length_ratio_median": percentile(ratios, 50), "path_length_ratio_p90": percentile(ratios, 90),
        "path_length_ratio_max": max(ratios) if ratios else math.nan,
        "path_length_ratio_searched_median": percentile(searched_ratios, 50),
        "path_length_ratio_searched_max": max(searched_ratios) if searched_ratios else math.nan,
        "dense_recheck_failures": failures, "repaired_segments": sum(r.repaired_segments for r in ok),
        "failures": failed,
    }, [r for r in ok]


def timer_lateness(run, period=0.001):
    """Run ``run()`` while a thread sleeps ``period`` in a loop; lateness of its wake-ups."""
    late, stop = [], threading.Event()

    def ticker():
        while not stop.is_set():
            t0 = time.perf_counter()
            time.sleep(period)
            late.append(time.perf_counter() - t0 - period)

    thread = threading.Thread(target=ticker, daemon=True)
    thread.start()
    time.sleep(0.05)
    late.clear()
    t0 = time.perf_counter()
    run()
    elapsed = time.perf_counter() - t0
    stop.set()
    thread.join()
    return {"max_ms": max(late) * 1e3, "p99_ms": percentile(late, 99) * 1e3, "median_ms": percentile(late, 50) * 1e3,
            "mean_ms": float(np.mean(late)) * 1e3, "ticks": len(late), "ticks_if_never_late": elapsed / period,
            "run_s": elapsed}


def bench_starvation(config, robot, scene, queries):
    """1 ms timer lateness while the same plans run in-process and in a worker process."""
    searched = [(s, g) for _, s, g in queries if MotionPlanner(scene).plan(s, g).method == "planner"]
    # Plus a search that cannot succeed (the upper arm cannot swing down past the pedestal), cut
    # at 1 s: the longest stretch the planner holds the process.
    blocked = READY.copy()
    blocked[1] += 2 * math.pi
    planner = MotionPlanner(scene)

    def in_process():
        for start, goal in searched:
            planner.plan(start, goal)
        planner.plan(READY, JointGoal(blocked), time_limit=1.0)

    worker = PlanningWorker(robot, scene)
    try:
        worker.plan(*searched[0])  # warm-up

        def in_worker():
            for start, goal in searched:
                worker.plan(start, goal)
            worker.plan(READY, JointGoal(blocked), time_limit=1.0)

        idle = timer_lateness(lambda: time.sleep(1.5))
        local = timer_lateness(in_process)
        remote = timer_lateness(in_worker)
    finally:
        worker.close()
    return {"searched_queries": len(searched), "python_switch_interval_ms": sys.getswitchinterval() * 1e3,
            "idle": idle, "in_process": local, "worker": remote}


def bench_durations(robot, paths, limit=20):
    from arm_commander.planning.time_parameterization import time_parameterize
    from kinematics import reference_duration  # bench/kinematics.py, the kinematics engineer's reference

    ratios = []
    for path in paths[:limit]:
        trajectory = time_parameterize(robot, path)
        ratios.append(trajectory.duration / reference_duration(path, robot.velocity_limits,
                                                               robot.acceleration_limits, n_grid=5000))
    return {"paths": len(ratios), "median_ratio": percentile(ratios, 50), "max_ratio": max(ratios)}


def main():
    config = RobotConfig.load(CONFIG)
    robot = config.robot_model()
    cell = load_cell(CELL)
    scene = build_scene(config, robot, cell)
    queries, infeasible = make_queries(config, robot, cell, scene)
    if "--levers" in sys.argv[1:]:  # only the levers table (about a minute)
        rows = bench_levers(config, robot, cell, scene, queries)
        write_result("planning_levers", {"levers": rows, "load": os.getloadavg()})
        print_levers(rows)
        return
    searched = bench_searched(config, robot, cell, scene, queries)
    backends = bench_backends(config, robot, cell, queries)
    planning, paths = bench_planning(scene, queries)
    planning["queries_dropped_start_not_valid"] = infeasible
    starvation = bench_starvation(config, robot, scene, queries)
    durations = bench_durations(robot, [p.path for p in paths if len(p.path) > 2] + [p.path for p in paths])
    figures = {"searched_queries": searched, "collision_backends": backends, "default_backend": scene.backend_name,
               "planning": planning,
               "timer_starvation_1ms": starvation, "trajectory_duration_vs_optimal": durations}
    write_result("planning", figures)
    c, p = backends["coal"], backends["pybullet"]
    sc, sp, sx = searched["coal"], searched["pybullet"], searched["coal_certified"]
    print_table("planning", [
        ("searched queries: coal / same planner on PyBullet checks, median", searched["ratio_median"], "<= 0.3"),
        ("  p99 ratio / CPU-time median ratio", f"{searched['ratio_p99']:.3f} / {searched['ratio_cpu_median']:.3f}",
         None),
        ("  compiled batch check (edge_batch) on / off (Python broad phase per state): median ratio",
         f"{'on' if searched['compiled_batch_check'] else 'NOT BUILT'}: {sc['ratio_median']:.3f} / "
         f"{searched['coal_python']['ratio_median']:.3f} ({searched['coal_python']['median_ms']:.1f} ms)", None),
        ("  with certified edges: median / p99 / CPU ratio",
         f"{sx['ratio_median']:.3f} / {sx['ratio_p99']:.3f} / {sx['ratio_cpu_median']:.3f}", None),
        ("searched: validator, checks per motion (coal / certified / pybullet)",
         f"{sc['validator']} {sc['checks_per_motion']:.1f} / {sx['validator']} {sx['checks_per_motion']:.1f} "
         f"(exact {sx['exact_states_per_motion']:.1f}, clear {sx['clear_checks_per_motion']:.1f}, "
         f"self {sx['self_states_per_motion']:.1f}) / {sp['checks_per_motion']:.1f}", None),
        ("searched: exact states per plan (coal / certified / pybullet)",
         f"{sc['exact_states_per_plan']:.0f} / {sx['exact_states_per_plan']:.0f} / {sp['exact_states_per_plan']:.0f}",
         None),
        ("searched queries median / p99, certified edges [ms]", f"{sx['median_ms']:.1f} / {sx['p99_ms']:.1f}", None),
        (f"searched queries ({len(searched['queries'])} x{searched['repeats']}) median coal / pybullet [ms]",
         f"{sc['median_ms']:.1f} / {sp['median_ms']:.1f}", "<= 20 (coal)"),
        ("searched queries p99 coal / pybullet [ms]", f"{sc['p99_ms']:.1f} / {sp['p99_ms']:.1f}", "<= 150 (coal)"),
        ("searched queries CPU median coal / pybullet [ms]", f"{sc['cpu_median_ms']:.1f} / {sp['cpu_median_ms']:.1f}",
         None),
        ("searched queries success coal / pybullet", f"{sc['success_rate']:.3f} / {sp['success_rate']:.3f}", "1.0"),
        ("searched paths failing dense re-check (discrete coal, batch + Python)", searched["dense_recheck_failures"],
         "0"),
        ("  certified edges (opt-in)", searched["dense_recheck_failures_certified"], None),
        ("check per state, coal [us]", c["check_us"], None),
        ("  free / colliding / batched free", f"{c['check_free_us']:.1f} / {c['check_colliding_us']:.1f} / "
                                              f"{c['batch_free_us']:.1f}", None),
        ("check per state, pybullet [us]", p["check_us"], None),
        ("  free / colliding", f"{p['check_free_us']:.1f} / {p['check_colliding_us']:.1f}", None),
        ("plan median, 24 queries, coal / pybullet [ms]",
         f"{c['plan_median_ms_first24']:.1f} / {p['plan_median_ms_first24']:.1f}", None),
        ("feasible queries (x repeats)", f"{planning['queries']} (x{planning['repeats']})", ">= 50"),
        ("success rate", planning["success_rate"], "1.0"),
        ("planning time median [ms]", planning["median_ms"], "<= 20"),
        ("planning time p90 [ms]", planning["p90_ms"], None),
        ("planning time p99 [ms]", planning["p99_ms"], "<= 200"),
        ("direct (straight joint path) share", planning["direct_fraction"], None),
        ("path length / straight, median", planning["path_length_ratio_median"], None),
        ("path length / straight, p90", planning["path_length_ratio_p90"], None),
        ("path length / straight, searched paths median / max",
         f"{planning['path_length_ratio_searched_median']:.3f} / "
         f"{planning['path_length_ratio_searched_max']:.3f}", None),
        ("paths failing dense re-check", planning["dense_recheck_failures"], "0"),
        ("1 ms timer max lateness idle [ms]", starvation["idle"]["max_ms"], None),
        ("1 ms timer max lateness, in-process plan [ms]", starvation["in_process"]["max_ms"], None),
        ("1 ms timer max lateness, worker plan [ms]", starvation["worker"]["max_ms"], None),
        ("1 ms timer p99 lateness in-process / worker [ms]",
         f"{starvation['in_process']['p99_ms']:.2f} / {starvation['worker']['p99_ms']:.2f}", None),
        ("1 ms timer mean lateness idle / in-process / worker [ms]",
         f"{starvation['idle']['mean_ms']:.2f} / {starvation['in_process']['mean_ms']:.2f} / "
         f"{starvation['worker']['mean_ms']:.2f}", None),
        ("TOPP-RA duration / optimal, median", durations["median_ratio"], None),
        ("TOPP-RA duration / optimal, max", durations["max_ratio"], "<= 1.05"),
    ])
    if planning["failures"]:
        print("failed:", *planning["failures"], sep="\n  ")


if __name__ == "__main__":
    main()
