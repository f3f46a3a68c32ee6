"""The run report command: ``run_report BAG_OR_RUN_DIR [-o OUT] [--plugin module:attr ...]``.

Reads the bag (a bag file, or a run folder with mission.bag and its summary.json), loads the
plug-ins the run names (summary.json ``report_plugins``) and those given with ``--plugin``, and
writes the report (default: ``report.html`` in the run folder). Exit code 0 when the report was
written (whether or not the mission met its targets: the page says), 2 when it could not be.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
from typing import Callable, List, Optional, Sequence

from task_trees.report.build import ReportResult, build_report
from task_trees.report.data import ReportDataError
from task_trees.report.plugins import PluginError, load_plugins

__all__ = ["make_report", "main"]


def make_report(path: pathlib.Path, out: Optional[pathlib.Path] = None, plugins: Sequence[str] = (), *,
                namespace: str = "", robot_config: str = "", summary: Optional[dict] = None,
                files_dir: Optional[pathlib.Path] = None, log: Callable[[str], None] = lambda s: None) -> ReportResult:
    """Build the report of the bag or run folder ``path`` (see the module docstring); raises
    ReportDataError / PluginError naming what is wrong. ``files_dir``: where the run's files
    (images, ...) are, when not beside the bag (one arm's folder of a multi-arm run)."""
    from task_trees.report.ros.bag_data import read_run
    data = read_run(pathlib.Path(path), namespace=namespace, robot_config=robot_config, summary=summary)
    if files_dir is not None:
        data.run_dir = pathlib.Path(files_dir)
    specs: List[str] = [str(s) for s in data.summary.get("report_plugins", [])] + list(plugins)
    loaded = load_plugins(specs)
    out = pathlib.Path(out) if out else (data.run_dir or pathlib.Path(data.source).parent) / "report.html"
    result = build_report(data, out.resolve(), loaded)
    log(f"run report: {result.html} ({len(result.sections)} sections, "
        f"{sum(len(s.plots) for s in result.sections)} plots; targets "
        f"{'met' if result.met else 'NOT met'})" + (f"; errors: {result.errors}" if result.errors else ""))
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="run_report", description=__doc__.splitlines()[0])
    parser.add_argument("path", help="a bag file or a run folder (runs/<timestamp>)")
    parser.add_argument("-o", "--output", default="", help="the HTML file (default: RUN_DIR/report.html)")
    parser.add_argument("--plugin", action="append", default=[], metavar="MODULE:ATTR",
                        help="a report plug-in to add to the run's own (repeatable)")
    parser.add_argument("--namespace", default="", help="the arm's namespace in a multi-arm bag, e.g. arm1")
    parser.add_argument("--robot-config", default="",
                        help="robot config name or file (default: summary.json robot_config, else by the joints)")
    args = parser.parse_args(argv)
    try:
        make_report(pathlib.Path(args.path), pathlib.Path(args.output) if args.output else None, args.plugin,
                    namespace=args.namespace, robot_config=args.robot_config, log=print)
    except (ReportDataError, PluginError, OSError) as exc:
        print(f"run_report: error: {exc}", file=sys.stderr)
        return 2
    return 0


