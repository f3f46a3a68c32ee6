"""The pick-and-place part of the run report (a task_trees.report plug-in: ``pickplace.report:plugin``).

From the bagged pick report (``pick_report``: typed ``pickplace_pkg/PickReport`` or the older JSON
in ``std_msgs/String``; the latest message holds every object's record):

* **Objects**: one row per object (shape, picked, placed, missed and why, grasp attempts,
  tracking error at grasp) and a bar chart of the outcomes;
* **Tracking error at grasp**: per grasped object, the tip's distance to the moving object's
  grasp pose when the gripper closed [mm].

Targets: every object the mission asked for placed (summary.json ``objects``, else every object
seen), none missed.
"""
from __future__ import annotations

import math
import pathlib
from typing import Any, List, Optional

import numpy as np

from task_trees.report import plots
from task_trees.report.build import plot_section
from task_trees.report.data import RunData
from task_trees.report.plugins import Plot, Section, Target

__all__ = ["PickPlaceReport", "plugin", "REPORT_TOPIC", "objects_of"]

REPORT_TOPIC = "pick_report"


def _latest(data: RunData) -> Optional[dict]:
    records = data.records(REPORT_TOPIC)
    return records[-1][1] if records else None


def _number(value: Any) -> Optional[float]:
    return float(value) if isinstance(value, (int, float)) and math.isfinite(value) else None


def objects_of(data: RunData) -> List[dict]:
    """The objects of the latest pick report, either message form, as plain rows."""
    report = _latest(data) or {}
    rows = []
    for o in report.get("objects", []):
        size = o.get("size")
        if isinstance(size, dict):
            size = [size.get("x"), size.get("y"), size.get("z")]
        rows.append({"id": int(o.get("id", -1)), "shape": o.get("shape", ""), "size": size or [],
                     "picked": bool(o.get("picked")), "placed": bool(o.get("placed")),
                     "missed": bool(o.get("missed")), "reason": str(o.get("reason", "")),
                     "grasp_attempts": int(o.get("grasp_attempts", 0)),
                     "error_mm": _number(o.get("tracking_error_at_grasp_mm"))})
    return sorted(rows, key=lambda r: r["id"])


def _outcome(row: dict) -> str:
    if row["placed"]:
        return "placed"
    if row["missed"]:
        return "missed"
    return "picked, not placed" if row["picked"] else "open"


def _outcome_bars(rows: List[dict], out_dir: pathlib.Path) -> Plot:
    plots.require(len(rows), f"no objects in the pick report ({REPORT_TOPIC})")
    colours = {"placed": "#2ca02c", "missed": "#d62728", "picked, not placed": "#ff7f0e", "open": "#7f7f7f"}
    fig, (ax, ax2) = plots.figure(11.0, 4.0, ncols=2, gridspec_kw={"width_ratios": [1, 2]})
    counts = {k: sum(1 for r in rows if _outcome(r) == k) for k in colours}
    shown = {k: v for k, v in counts.items() if v}
    ax.bar(list(shown), list(shown.values()), color=[colours[k] for k in shown])
    ax.set_ylabel("objects")
    ax.set_title(f"Outcomes of {len(rows)} objects")
    ids = [str(r["id"]) for r in rows]
    ax2.bar(ids, [r["grasp_attempts"] for r in rows], color=[colours[_outcome(r)] for r in rows])
    ax2.set_xlabel("object (track id)")
    ax2.set_ylabel("grasp attempts")
    ax2.set_title("Grasp attempts per object (colour: outcome)")
    for a in (ax, ax2):
        a.grid(axis="y", alpha=0.3)
    return Plot(plots.save(fig, out_dir, "pickplace_outcomes.png"), {"objects": len(rows)})


def _tracking_error(rows: List[dict], out_dir: pathlib.Path) -> Plot:
    grasped = [r for r in rows if r["error_mm"] is not None]
    plots.require(len(grasped), "no object with a tracking error at grasp (none was grasped)")
    fig, ax = plots.figure(9.0, 4.0)
    values = [r["error_mm"] for r in grasped]
    ax.bar([str(r["id"]) for r in grasped], values, color="#1f77b4")
    ax.axhline(float(np.mean(values)), color="k", ls="--", lw=1.0, label=f"mean {np.mean(values):.2f} mm")
    ax.set_xlabel("object (track id)")
    ax.set_ylabel("tracking error at grasp [mm]")
    ax.set_title("Tip to the moving object's grasp pose when the gripper closed")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return Plot(plots.save(fig, out_dir, "pickplace_tracking_error.png"), {"grasped": len(grasped)})


class PickPlaceReport:
    """The pick-and-place plug-in (see the module docstring)."""

    name = "pick-and-place"

    def cell(self, data: RunData) -> Any:
        """The conveyor cell's description (belt, bin, pedestal under the end-effector path)."""
        from pickplace.cell import cell_description
        return cell_description()

    def sections(self, data: RunData, out_dir: Any) -> List[Section]:
        out_dir = pathlib.Path(out_dir)
        rows = objects_of(data)
        table: List[List[Any]] = [["object", "shape", "outcome", "reason", "grasp attempts",
                                   "tracking error at grasp [mm]"]]
        table += [[r["id"], r["shape"], _outcome(r), r["reason"], r["grasp_attempts"],
                   "-" if r["error_mm"] is None else round(r["error_mm"], 2)] for r in rows]
        report = _latest(data) or {}
        totals = ", ".join(f"{k} {report[k]}" for k in ("detected", "picked", "placed", "missed", "grasp_attempts")
                           if k in report)
        return [plot_section("Objects", [lambda: _outcome_bars(rows, out_dir)],
                             f"The latest pick report on {data.topic(REPORT_TOPIC)}: {totals}." if totals else "",
                             table=table if rows else None),
                plot_section("Tracking error at grasp", [lambda: _tracking_error(rows, out_dir)])]

    def targets(self, data: RunData) -> List[Target]:
        rows = objects_of(data)
        wanted = data.summary.get("objects")
        wanted = int(wanted) if isinstance(wanted, int) and wanted > 0 else len(rows)
        placed = sum(1 for r in rows if r["placed"])
        missed = [r["id"] for r in rows if r["missed"]]
        return [Target("every object placed", f"{placed} of {wanted}", bool(wanted) and placed >= wanted, self.name),
                Target("no object missed", f"missed {missed}" if missed else "none", not missed, self.name)]


def plugin() -> PickPlaceReport:
    """The plug-in object (``pickplace.report:plugin``)."""
    return PickPlaceReport()

