"""rviz_check: RViz (librviz, Debian's python3-rviz bindings) with a configuration, reporting the
status of every display and a screenshot, for tests and for checking a configuration by hand.

It opens the same main window the ``rviz`` executable opens (``rviz::VisualizationFrame``,
initialised with the configuration as ``rviz -d CONFIG`` is) and polls each display's status list
("Status: Ok", "Status: Warn", "Status: Error", with one entry per topic, frame, ...). Once every
enabled display has been Ok for ``--settle`` s (counted once the file ``--after`` exists, when given),
or at ``--timeout`` (wall seconds), it grabs the
screen (a PNG), writes ``report.json`` (per display: name, class, level and its status entries;
``all_ok``; the screenshot's path) into ``--report-dir`` and keeps running as RViz would, unless
``--exit`` is given (then its exit code is 0 only if every display was Ok).

    rosrun arm_commander_pkg rviz_check -d config/rviz/my_cell.rviz --report-dir /tmp/rv --exit

Needs an X display (DISPLAY; Xvfb on a headless machine).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import signal
import sys
import time
from typing import Dict, List, Optional

__all__ = ["display_statuses", "main", "LEVELS"]

LEVELS = ("Ok", "Warn", "Error")
POLL_S = 0.5


def _status_of(display) -> Dict[str, object]:
    """Name, class, level and status entries of one display (a display without a status list has
    reported nothing wrong: Ok)."""
    level, entries = "Ok", {}
    for i in range(display.numChildren()):
        child = display.childAt(i)
        name = str(child.getName()) if child is not None else ""
        if name.startswith("Status:"):
            level = name.split(":", 1)[1].strip()
            for j in range(child.numChildren()):
                entry = child.childAt(j)
                entries[str(entry.getName())] = str(entry.getValue())
            break
    return {"name": str(display.getName()), "class": str(display.getClassId()), "level": level,
            "enabled": bool(display.isEnabled()), "entries": entries}


def display_statuses(group) -> List[Dict[str, object]]:
    """The status of every display of a DisplayGroup, groups flattened."""
    out: List[Dict[str, object]] = []
    for i in range(group.numDisplays()):
        display = group.getDisplayAt(i)
        sub = group.getGroupAt(i)
        out.extend(display_statuses(sub) if sub is not None else [_status_of(display)])
    return out


class _Check:
    """The polling loop over a shown VisualizationFrame."""

    def __init__(self, app, frame, args) -> None:
        self.app, self.frame, self.args = app, frame, args
        self.start = time.monotonic()
        self.ok_since: Optional[float] = None
        self.reported = False
        self.all_ok = False

    def poll(self) -> None:
        if self.reported:
            return
        statuses = [s for s in display_statuses(self.frame.getManager().getRootDisplayGroup()) if s["enabled"]]
        now = time.monotonic()
        started = not self.args.after or os.path.exists(self.args.after)
        ok = started and bool(statuses) and all(s["level"] == "Ok" for s in statuses)
        self.ok_since = (self.ok_since or now) if ok else None
        settled = ok and now - self.ok_since >= self.args.settle
        if settled or now - self.start >= self.args.timeout:
            self.all_ok = ok
            self.report(statuses, now - self.start)

    def report(self, statuses, elapsed: float) -> None:
        self.reported = True
        out = pathlib.Path(self.args.report_dir)
        out.mkdir(parents=True, exist_ok=True)
        shot = out / "rviz_screenshot.png"
        screen = self.app.primaryScreen()
        saved = bool(screen.grabWindow(0).save(str(shot), "PNG"))  # the X screen: the GL view included
        report = {"config": os.path.abspath(self.args.display_config), "all_ok": self.all_ok,
                  "elapsed_s": round(elapsed, 2), "displays": statuses,
                  "screenshot": str(shot) if saved else ""}
        tmp = out / "report.json.tmp"
        tmp.write_text(json.dumps(report, indent=2))
        tmp.replace(out / "report.json")    # a reader never sees half a report
        print(f"rviz_check: {'every display Ok' if self.all_ok else 'not every display Ok'} after "
              f"{elapsed:.1f} s; report in {out / 'report.json'}", flush=True)
        if self.args.exit:
            self.app.exit(0 if self.all_ok else 1)


def _parse(argv: List[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="rviz_check", description=__doc__.split("\n\n")[0])
    parser.add_argument("-d", "--display-config", required=True, help="the .rviz configuration")
    parser.add_argument("--report-dir", required=True, help="where report.json and rviz_screenshot.png go")
    parser.add_argument("--timeout", type=float, default=60.0, help="wall s before reporting anyway")
    parser.add_argument("--settle", type=float, default=2.0, help="wall s every display must stay Ok")
    parser.add_argument("--after", default="", help="settle only once this file exists (the caller's scene is set)")
    parser.add_argument("--exit", action="store_true", help="exit after the report")
    parser.add_argument("--size", default="1280x800", help="window size WIDTHxHEIGHT")
    # roslaunch appends __name:= and __log:= arguments
    return parser.parse_args([a for a in argv if not a.startswith("__")])


def main(argv: Optional[List[str]] = None) -> int:
    """The rviz_check program (see the module docstring)."""
    args = _parse(sys.argv[1:] if argv is None else argv)
    if not os.path.isfile(args.display_config):
        print(f"rviz_check: no such configuration file {args.display_config!r}", file=sys.stderr)
        return 2
    width, height = (int(v) for v in args.size.lower().split("x"))
    from python_qt_binding.QtCore import QTimer
    from python_qt_binding.QtWidgets import QApplication
    from rviz import bindings as rviz

    app = QApplication([sys.argv[0]])
    frame = rviz.VisualizationFrame()
    frame.setSplashPath("")
    frame.initialize(os.path.abspath(args.display_config))
    frame.resize(width, height)
    frame.show()
    # Qt's loop runs no Python signal handler by itself: the poll timer gives it a turn, so
    # roslaunch's SIGINT ends the window at once instead of after its SIGTERM grace period.
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: app.quit())
    check = _Check(app, frame, args)
    timer = QTimer()
    timer.timeout.connect(check.poll)
    timer.start(int(POLL_S * 1000))
    code = app.exec_()
    return code if args.exit else 0
