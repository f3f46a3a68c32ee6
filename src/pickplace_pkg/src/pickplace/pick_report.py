"""The pick-and-place task manager's report (ROS-free): every object's outcome and the totals.

`pick_report(records)` is the content of the latched report topic (pickplace_pkg/PickReport,
built from it by `pickplace.ros.task_factory`) and what the mission runners read back from it:
``{"objects": [ObjectRecord.as_dict(), ...], "detected", "picked", "placed", "missed",
"grasp_attempts"}``. A tracking error at grasp and an end time are None while unknown (NaN on
the topic).
"""
from __future__ import annotations

from typing import Any, Dict, Iterable

__all__ = ["pick_report", "REPORT_TOTALS"]

#: The totals of a report, in the message's order.
REPORT_TOTALS = ("detected", "picked", "placed", "missed", "grasp_attempts")


def pick_report(records: Iterable[Any]) -> Dict[str, Any]:
    """The report of the target book's records (`pickplace.targets.ObjectRecord`, or their
    dicts as `as_dict()` gives them)."""
    rows = [r if isinstance(r, dict) else r.as_dict() for r in records]
    return {"objects": rows, "detected": len(rows), "picked": sum(1 for r in rows if r["picked"]),
            "placed": sum(1 for r in rows if r["placed"]), "missed": sum(1 for r in rows if r["missed"]),
            "grasp_attempts": sum(int(r["grasp_attempts"]) for r in rows)}
