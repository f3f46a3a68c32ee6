"""The CGRAS part of the run report (a task_trees.report plug-in: ``cgras.report:plugin``).

Sections, each from the run's bag and folder:

* **Tile mosaic**: the captured tile images (``images/<task id>/tile_<x>_<y>.png`` of the tasks in
  the bag) laid out where the tiles lie in the tank (tank frame x, y from the scene's cell);
* **Calibration**: the tank's tag corners projected into the calibration camera (K and the camera
  frame from the captures' metadata, the camera pose by FK of the bagged joint states at the
  calibration) with the estimated tank pose and with the true one (the sim's), and the detector's
  corners when the calibration message carries them (``cgras_pkg/TankCalibration``); the errors;
* **Range finder**: ``sensor_msgs/Range`` of the range topic over the run, the descents (the
  submerge behaviours) shaded and overlaid, with the stopping thresholds of the scene config.

Targets: the calibration within its tolerance, every tile imaged, the range never under the
scene's ``range_finder.min_distance`` during a descent.
"""
from __future__ import annotations

import json
import math
import pathlib
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from arm_commander.geometry import transforms as tf
from cgras.calibration import POSITION_TOLERANCE_M, ROTATION_TOLERANCE_DEG
from task_trees.report import plots
from task_trees.report.build import plot_section
from task_trees.report.data import Interval, RunData
from task_trees.report.plugins import Plot, Section, Target

__all__ = ["CGRASReport", "plugin", "RANGE_TOPIC", "CALIBRATION_TOPIC"]

RANGE_TOPIC = "sim/range_finder"
CALIBRATION_TOPIC = "tank_calibration"
DESCENT_BEHAVIOUR = "submerge"        # the CGRAS tree's behaviours that descend into the water
# The mission's calibration tolerance when the summary does not record it.
DEFAULT_TOLERANCE = {"position_m": POSITION_TOLERANCE_M, "rotation_deg": ROTATION_TOLERANCE_DEG}


def _scene(data: RunData) -> Any:
    from cgras.scene import CGRASSceneModel
    path = data.summary.get("cgras_scene")
    return CGRASSceneModel.load(path) if path else CGRASSceneModel.load()


def _task_ids(data: RunData) -> List[str]:
    return list(dict.fromkeys(str(r.get("task_id")) for _, r in data.records("task_status") if r.get("task_id")))


def tile_images(data: RunData) -> Dict[Tuple[int, int], Tuple[pathlib.Path, dict]]:
    """(tile_x, tile_y) -> (image, metadata): the latest capture of each tile by the bag's tasks."""
    found: Dict[Tuple[int, int], Tuple[float, pathlib.Path, dict]] = {}
    if data.run_dir is None:
        return {}
    for task_id in _task_ids(data):
        for meta_file in sorted((data.run_dir / "images" / task_id).glob("tile_*.json")):
            try:
                meta = json.loads(meta_file.read_text())
                key = (int(meta["tile"]["tile_x"]), int(meta["tile"]["tile_y"]))
            except (ValueError, KeyError, TypeError):
                continue
            png = meta_file.with_suffix(".png")
            if png.is_file() and (key not in found or meta.get("stamp", 0) >= found[key][0]):
                found[key] = (float(meta.get("stamp", 0)), png, meta)
    return {k: (p, m) for k, (_, p, m) in found.items()}


def _mosaic(data: RunData, scene: Any, out_dir: pathlib.Path) -> Plot:
    import matplotlib.image as mpimg
    from matplotlib.patches import Rectangle
    images = tile_images(data)
    plots.require(len(images), "no tile images of the bag's tasks in the run folder")
    tank = scene.cell.tank
    half = tank.tiles.size / 2
    fig, ax = plots.figure(9.0, 9.0 * tank.inner_size[1] / tank.inner_size[0] + 0.8)
    ix, iy = tank.inner_size
    ax.add_patch(Rectangle((-ix / 2, -iy / 2), ix, iy, fill=False, lw=1.5, ec="#1f77b4", label="tank inner wall"))
    for (tx, ty), (png, _meta) in sorted(images.items()):
        cx, cy, _ = scene.tile_centre_in_tank(tx, ty)
        ax.imshow(mpimg.imread(png), extent=(cx - half, cx + half, cy - half, cy + half))
        ax.text(cx - half, cy + half, f" {tx},{ty}", va="top", fontsize=7, color="w",
                bbox={"fc": "k", "alpha": 0.5, "pad": 1, "lw": 0})
    for tx, ty in scene.tile_indices():
        if (tx, ty) not in images:
            cx, cy, _ = scene.tile_centre_in_tank(tx, ty)
            ax.add_patch(Rectangle((cx - half, cy - half), 2 * half, 2 * half, fill=False, ls="--", ec="r"))
    ax.set_xlim(-ix / 2 - 0.02, ix / 2 + 0.02)
    ax.set_ylim(-iy / 2 - 0.02, iy / 2 + 0.02)
    ax.set_aspect("equal")
    ax.set_xlabel("x in the tank frame [m]")
    ax.set_ylabel("y in the tank frame [m]")
    ax.set_title(f"Tile images where the tiles lie ({len(images)} of {len(scene.tile_indices())} tiles; "
                 "red dashed: not imaged)")
    ax.legend(loc="upper right", fontsize=7)
    return Plot(plots.save(fig, out_dir, "cgras_mosaic.png"), {"tiles": len(images)},
                "Each image is drawn as captured over its tile's square (not re-projected).")


def _pose_of(record: dict) -> Optional[np.ndarray]:
    """T_world_tank of a calibration record (JSON: tank_pose_matrix; typed: tank_pose)."""
    if "tank_pose_matrix" in record:
        return np.asarray(record["tank_pose_matrix"], dtype=float)
    pose = record.get("tank_pose")
    if isinstance(pose, dict):
        p, o = pose["position"], pose["orientation"]
        return tf.pose_to_matrix([p["x"], p["y"], p["z"]], [o["x"], o["y"], o["z"], o["w"]])
    return None


def calibration_result(data: RunData) -> Optional[Tuple[float, dict]]:
    """The latest calibration record with a result (time, record), either message form."""
    found = None
    for t, rec in data.records(CALIBRATION_TOPIC):
        if rec.get("has_result", "success" in rec) and rec.get("success"):
            found = (t, rec)
    return found


def _camera(data: RunData, at: float) -> Optional[Tuple[np.ndarray, np.ndarray, str]]:
    """(K 3x3, T_world_camera, camera frame) at time ``at``: K and the frame from a capture's
    metadata, the pose by FK of the joint state then; None without a capture or a robot config."""
    from arm_commander.planning.robot_config import RobotConfig
    metas = [m for _, m in tile_images(data).values() if "K" in m and "camera_frame" in m]
    if not metas or not data.robot_config or data.positions is None or not len(data.positions):
        return None
    config = RobotConfig.load(data.robot_config)
    model = config.robot_model()
    i = int(np.clip(np.searchsorted(data.positions.t, at), 0, len(data.positions) - 1))
    q = data.positions.values[i, [data.positions.names.index(j) for j in config.joint_names]]
    frame = metas[0]["camera_frame"]
    return np.asarray(metas[0]["K"], dtype=float).reshape(3, 3), model.frame_pose(q, frame), frame


def _project(K: np.ndarray, T_world_camera: np.ndarray, points_world: np.ndarray) -> np.ndarray:
    cam = (np.linalg.inv(T_world_camera) @ np.column_stack([points_world, np.ones(len(points_world))]).T)[:3]
    uv = K @ cam
    return (uv[:2] / uv[2]).T


def _calibration(data: RunData, scene: Any, out_dir: pathlib.Path, table: List[List[Any]]) -> Plot:
    # long: one figure: the projections by the estimate and by the truth, the detections, the table of errors.
    found = calibration_result(data)
    plots.require(0 if found is None else 1, f"no successful calibration on {data.topic(CALIBRATION_TOPIC)}")
    assert found is not None
    t, rec = found
    estimate = _pose_of(rec)
    camera = _camera(data, float(rec.get("stamp") or t))
    plots.require(0 if camera is None or estimate is None else 1,
                  "no camera model for the calibration (no capture metadata with K, or no robot config)")
    assert camera is not None and estimate is not None
    K, T_wc, frame = camera
    truth = scene.cell.tank_true_pose()
    corners = scene.marker_corners_in_tank()
    detections = {int(d["id"]): np.asarray(d["corners_px"], dtype=float).reshape(4, 2)
                  for d in rec.get("detections", []) or []}
    fig, ax = plots.figure(9.0, 7.0)
    counts: Dict[str, int] = {"estimate": 0, "truth": 0, "detected": 0}
    image = _calibration_image(data, rec)
    if image is not None:
        import matplotlib.image as mpimg
        ax.imshow(mpimg.imread(image))
        counts["image"] = 1
    for tag_id, pts in sorted(corners.items()):
        est = _project(K, T_wc, (estimate @ np.column_stack([pts, np.ones(4)]).T)[:3].T)
        tru = _project(K, T_wc, (truth @ np.column_stack([pts, np.ones(4)]).T)[:3].T)
        for uv, style, key in ((est, "b-", "estimate"), (tru, "g--", "truth")):
            closed = np.vstack([uv, uv[:1]])
            ax.plot(closed[:, 0], closed[:, 1], style, lw=1.2, label=f"tag corners by the {key} pose"
                    if tag_id == min(corners) else None)
            counts[key] += 4
        ax.text(*est.mean(axis=0), str(tag_id), fontsize=9, color="b", ha="center", va="center")
        err_truth = float(np.mean(np.linalg.norm(est - tru, axis=1)))
        row: List[Any] = [tag_id, round(err_truth, 3)]
        if tag_id in detections:
            det = detections[tag_id]
            ax.plot(det[:, 0], det[:, 1], "rx", ms=7, label="detected corners" if not counts["detected"] else None)
            counts["detected"] += 4
            row.append(round(float(np.sqrt(np.mean(np.sum((est - det) ** 2, axis=1)))), 3))
        else:
            row.append("not in the message")
        table.append(row)
    w, h = 2 * K[0, 2] + 1, 2 * K[1, 2] + 1
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_aspect("equal")
    ax.set_xlabel("u [px]")
    ax.set_ylabel("v [px]")
    ax.set_title(f"Calibration: tag corners in the {frame} image (camera at the calibration, by FK)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    return Plot(plots.save(fig, out_dir, "cgras_calibration.png"), counts,
                "Blue: the tags' corners projected with the estimated tank pose; green dashed: with the true "
                "pose; red x: the detector's corners (typed calibration messages carry them), over the calibration "
                "image when the message names one that is in the run folder.")


def _calibration_image(data: RunData, rec: dict) -> Optional[pathlib.Path]:
    """The calibration image the message names (absolute, or relative to the run folder), if it is there."""
    name = rec.get("image_path") or ""
    if not name:
        return None
    path = pathlib.Path(name)
    if not path.is_absolute() and data.run_dir is not None:
        path = data.run_dir / path
    return path if path.is_file() else None


def descents(data: RunData) -> List[Interval]:
    """The intervals of the behaviours that descend into the water."""
    return [b for b in data.behaviours if DESCENT_BEHAVIOUR in b.label]


def _ranges(data: RunData) -> Tuple[np.ndarray, np.ndarray]:
    t, r = [], []
    for received, rec in data.records(RANGE_TOPIC):
        stamp = (rec.get("header") or {}).get("stamp") or received
        value = rec.get("range")
        if isinstance(value, (int, float)) and math.isfinite(value):
            t.append(float(stamp))
            r.append(float(value))
    return np.asarray(t), np.asarray(r)


def _range_trace(data: RunData, scene: Any, out_dir: pathlib.Path) -> Plot:
    t, r = _ranges(data)
    plots.require(len(t), f"no sensor_msgs/Range on {data.topic(RANGE_TOPIC)}")
    down = descents(data)
    t0 = data.time_range()[0] if data.time_range() else float(t[0])  # type: ignore[index]
    stop = scene.range_min_distance
    abort = stop + scene.range_stop_allowance
    fig, (ax, ax2) = plots.figure(12.0, 8.0, nrows=2)
    ax.plot(t - t0, r, lw=0.8, color="#1f77b4", label="range")
    for i, d in enumerate(down):
        ax.axvspan(d.start - t0, d.end - t0, color="#ff7f0e", alpha=0.25, label="descent" if i == 0 else None)
    for ax_ in (ax, ax2):
        ax_.axhline(stop, color="#d62728", ls="--", lw=1.0, label=f"min_distance {stop:.3f} m")
        ax_.axhline(abort, color="#9467bd", ls=":", lw=1.0,
                    label=f"aborts below: min_distance + stopping allowance = {abort:.3f} m")
        ax_.grid(alpha=0.3)
    ax.set_xlabel(f"sim time [s] from {t0:.1f} s")
    ax.set_ylabel("range [m]")
    ax.set_title(f"Range finder ({data.topic(RANGE_TOPIC)}) over the run")
    ax.legend(loc="upper right", fontsize=7)
    in_descent = 0
    for d in down:
        m = (t >= d.start) & (t <= d.end)
        in_descent += int(m.sum())
        ax2.plot(t[m] - d.start, r[m], lw=1.0)
    ax2.set_xlabel("time from the start of each descent [s]")
    ax2.set_ylabel("range [m]")
    ax2.set_title(f"The {len(down)} descents overlaid" if down else "No descent in this run")
    ax2.set_ylim(0, max(0.3, abort * 2))
    ax2.legend(loc="upper right", fontsize=7)
    return Plot(plots.save(fig, out_dir, "cgras_range.png"), {"range": len(t), "range_in_descents": in_descent})


class CGRASReport:
    """The CGRAS plug-in (see the module docstring)."""

    name = "CGRAS"

    def cell(self, data: RunData) -> Any:
        """The CGRAS cell description (its tank and pedestals under the end-effector path)."""
        from cgras.cell import cell_description
        return cell_description(_scene(data).cell)

    def sections(self, data: RunData, out_dir: Any) -> List[Section]:
        out_dir = pathlib.Path(out_dir)
        scene = _scene(data)
        cal_table: List[List[Any]] = [["tag", "estimate vs truth [px]", "estimate vs detected (RMS) [px]"]]
        sections = [plot_section("Tile mosaic", [lambda: _mosaic(data, scene, out_dir)],
                                 f"Scene {scene.source}."),
                    plot_section("Calibration", [lambda: _calibration(data, scene, out_dir, cal_table)])]
        found = calibration_result(data)
        if found is not None:
            rec = found[1]
            err = _calibration_error(data, scene)
            info = [["tags used", rec.get("tag_ids")], ["tags detected", rec.get("detected_ids")],
                    ["RMS reprojection error [px]", rec.get("reprojection_error_px")],
                    ["position error vs truth [mm]", round(err[0] * 1000, 3) if err else "-"],
                    ["rotation error vs truth [deg]", round(err[1], 4) if err else "-"],
                    ["source", rec.get("source", "")]]
            sections[1].table = [["", "value"], *info] + ([[""] * 2] + cal_table if len(cal_table) > 1 else [])
        stop = scene.range_min_distance
        sections.append(plot_section("Range finder", [lambda: _range_trace(data, scene, out_dir)],
                                     f"Thresholds from {scene.source}: range_finder.min_distance {stop} m, "
                                     f"reaction_time {scene.range_reaction_time} s."))
        return sections

    def targets(self, data: RunData) -> List[Target]:
        scene = _scene(data)
        out = []
        err = _calibration_error(data, scene)
        tol = data.summary.get("calibration", {}).get("tolerance", DEFAULT_TOLERANCE)
        if err is None:
            out.append(Target("calibration within tolerance", "no successful calibration", False, self.name))
        else:
            ok = err[0] <= tol["position_m"] and err[1] <= tol["rotation_deg"]
            out.append(Target(f"calibration within {tol['position_m'] * 1000:g} mm / {tol['rotation_deg']:g} deg",
                              f"{err[0] * 1000:.2f} mm / {err[1]:.3f} deg", ok, self.name))
        imaged = tile_images(data)
        total = len(scene.tile_indices())
        out.append(Target("every tile imaged", f"{len(imaged)} of {total}", len(imaged) == total, self.name))
        t, r = _ranges(data)
        inside = [r[(t >= d.start) & (t <= d.end)] for d in descents(data)]
        values = np.concatenate(inside) if inside else np.zeros(0)
        if values.size:
            out.append(Target(f"range >= min_distance {scene.range_min_distance} m in descents",
                              f"min {values.min():.3f} m", bool(values.min() >= scene.range_min_distance), self.name))
        else:
            out.append(Target("range-finder readings during descents", "none", False, self.name))
        return out


def _calibration_error(data: RunData, scene: Any) -> Optional[Tuple[float, float]]:
    """(position [m], rotation [deg]) of the latest calibration against the true tank pose."""
    from cgras.calibration import pose_error
    found = calibration_result(data)
    estimate = _pose_of(found[1]) if found else None
    if estimate is None:
        return None
    dp, dr = pose_error(estimate, scene.cell.tank_true_pose())
    return dp, math.degrees(dr)


def plugin() -> CGRASReport:
    """The plug-in object (``cgras.report:plugin``)."""
    return CGRASReport()

