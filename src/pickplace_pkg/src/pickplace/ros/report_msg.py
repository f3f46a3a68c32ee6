"""pickplace_pkg/PickReport <-> the ROS-free report (`pickplace.pick_report.pick_report`).

`report_message(report, stamp)` is what the task manager's ROS edge publishes; `report_of_message
(msg)` the report dict back (None for NaN), what the mission runners score.
"""
from __future__ import annotations

import math
from typing import Any, Dict, Optional

import rospy
from geometry_msgs.msg import Vector3
from pickplace_pkg.msg import ObjectOutcome, PickReport

from pickplace.pick_report import REPORT_TOTALS, pick_report

__all__ = ["report_message", "report_of_message"]


def _nan(value: Optional[float]) -> float:
    return math.nan if value is None else float(value)


def _none(value: float) -> Optional[float]:
    return None if not math.isfinite(value) else float(value)


def report_message(report: Dict[str, Any], stamp: Optional[float] = None) -> Any:
    """The PickReport message of a report (header stamp: `stamp` s, default now)."""
    msg = PickReport()
    msg.header.stamp = rospy.Time.from_sec(rospy.get_time() if stamp is None else max(0.0, stamp))
    for row in report["objects"]:
        size = list(row.get("size") or (0.0, 0.0, 0.0))
        msg.objects.append(ObjectOutcome(
            id=int(row["id"]), shape=str(row.get("shape", "")), size=Vector3(*[float(v) for v in size]),
            picked=bool(row["picked"]), placed=bool(row["placed"]), missed=bool(row["missed"]),
            reason=str(row.get("reason") or ""), grasp_attempts=int(row["grasp_attempts"]),
            tracking_error_at_grasp_mm=_nan(row.get("tracking_error_at_grasp_mm")),
            first_seen=float(row.get("first_seen") or 0.0), ended=_nan(row.get("ended"))))
    for key in REPORT_TOTALS:
        setattr(msg, key, int(report[key]))
    return msg


def report_of_message(msg: Any) -> Dict[str, Any]:
    """The report dict of a PickReport message (the totals as the message says them)."""
    rows = [{"id": int(o.id), "detected": True, "picked": o.picked, "placed": o.placed, "missed": o.missed,
             "reason": o.reason, "grasp_attempts": int(o.grasp_attempts),
             "tracking_error_at_grasp_mm": _none(o.tracking_error_at_grasp_mm), "shape": o.shape,
             "size": [o.size.x, o.size.y, o.size.z], "first_seen": o.first_seen, "ended": _none(o.ended)}
            for o in msg.objects]
    report = pick_report(rows)
    report.update({key: int(getattr(msg, key)) for key in REPORT_TOTALS})
    return report
