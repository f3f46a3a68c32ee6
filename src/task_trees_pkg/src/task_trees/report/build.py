"""Builds the run report from :class:`~task_trees.report.data.RunData` and plug-ins.

Writes ``report.html`` (self-contained, images linked relatively), its PNGs in ``<name>/`` beside
it (``report/`` for ``report.html``), and ``report.json``: every section with its plots and the
points each series drew, the targets, and what failed. A plug-in that raises is reported in its
section and in ``errors``; the rest of the report is still written.
"""
from __future__ import annotations

import json
import os
import pathlib
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, List, Optional, Sequence, Tuple

from task_trees.report import plots
from task_trees.report.data import RunData
from task_trees.report.html import render
from task_trees.report.plugins import ReportPlugin, Section, Target
from task_trees.report.tree_section import tree_section

__all__ = ["build_report", "ReportResult", "generic_sections", "summary_targets", "plot_section"]


@dataclass
class ReportResult:
    """Where the report went and what it holds."""

    html: pathlib.Path
    json: pathlib.Path
    sections: List[Section] = field(default_factory=list)
    targets: List[Target] = field(default_factory=list)
    errors: List[str] = field(default_factory=list)

    @property
    def met(self) -> bool:
        return all(t.met for t in self.targets)


def plot_section(title: str, draws: Sequence[Callable[[], Any]], text: str = "",
                 table: Optional[List[Any]] = None) -> Section:
    """A section of the plots ``draws`` make; one without data becomes an empty section saying so."""
    section = Section(title, text=text, table=table)
    missing = []
    for draw in draws:
        try:
            section.plots.append(draw())
        except plots.EmptyPlotError as exc:
            missing.append(str(exc))
    if not section.plots:
        section.empty = True
        section.text = "; ".join(missing) + (f". {text}" if text else "")
    elif missing:
        section.text = (text + " " if text else "") + "(" + "; ".join(missing) + ")"
    return section


def _t0(data: RunData) -> float:
    span = data.time_range()
    return span[0] if span else 0.0


def _footprints(data: RunData, plugins: Sequence[ReportPlugin]) -> list:
    from task_trees.report.cell_view import footprints
    out: list = []
    for plugin in plugins:
        cell_of = getattr(plugin, "cell", None)
        if callable(cell_of):
            cell = cell_of(data)
            if cell is not None:
                out += footprints(cell)
    return out


def generic_sections(data: RunData, img: pathlib.Path, plugins: Sequence[ReportPlugin] = ()) -> List[Section]:
    """The arm's and the tasks' sections: joints, end-effector path, timeline, behaviour tree."""
    t0 = _t0(data)
    lim = data.limits.source if data.limits else "no joint limits found"
    sections = [
        plot_section("Joint positions", [lambda: plots.joint_positions(data.positions, data.limits, img, t0)],
                     f"From the bagged joint states; limits: {lim}."),
        plot_section("Joint velocities", [lambda: plots.joint_velocities(data.velocities, data.limits, img, t0)],
                     "The joint states' velocities; the dashed lines are the velocity limits."),
    ]
    fps = _footprints(data, plugins) if data.ee_path is not None else []
    sections.append(plot_section(
        "End-effector path",
        [lambda: plots.ee_path_3d(data.ee_path, fps, img, data.ee_link, data.ee_frame),
         lambda: plots.ee_top_view(data.ee_path, fps, img, data.ee_link, data.ee_frame)],
        f"{data.ee_link or 'the end-effector link'} in {data.ee_frame or 'the base frame'}, by forward "
        "kinematics of the bagged joint states" + (f"; {len(fps)} cell objects with an outline" if fps else "")))
    lanes = [("tasks", data.tasks), ("behaviour", data.behaviours), ("commander", data.commander)]
    for lane in dict.fromkeys(c.lane for c in data.commands):
        lanes.append((lane, [c for c in data.commands if c.lane == lane]))
    rows: List[Any] = [["task", "outcome", "start [s]", "duration [s]", "result"]]
    rows += [[i.label, i.outcome, round(i.start - t0, 2), round(i.duration, 2), i.detail[:200]] for i in data.tasks]
    cmd_rows: List[Any] = [["command", "count", "outcomes"]]
    for lane, items in lanes[3:]:
        outcomes: dict = {}
        for c in items:
            outcomes[c.outcome] = outcomes.get(c.outcome, 0) + 1
        cmd_rows.append([lane, len(items), ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))])
    timeline = plot_section("Timeline", [lambda: plots.timeline(lanes, img, t0)],
                            "Tasks from the task status topic, the running behaviour it reports, the commander's "
                            "state (BUSY while a move, servo or track goal of it runs) and every command with its "
                            "outcome (commander action goals and results, the driver's trajectory goals).",
                            table=rows if data.tasks else None)
    if len(cmd_rows) > 1:
        timeline.table = (timeline.table or []) + [[""] * 5] + [r + [""] * 2 for r in cmd_rows]
    sections.append(timeline)
    sections.append(tree_section(data.run_dir, data.namespace))
    return sections


def summary_targets(summary: dict) -> List[Target]:
    """The targets every mission summary (task_trees.ros.mission_runner) can say: every task
    succeeded, no protective stop, no node died, no error."""
    if not summary:
        return []
    out = []
    tasks = summary.get("tasks", [])
    if "mission" in summary:
        ok = [t for t in tasks if t.get("state") == "SUCCEEDED"]
        out.append(Target("every task of the mission SUCCEEDED", f"{len(ok)} of {len(summary['mission'])}",
                          len(ok) == len(summary["mission"]) and bool(summary["mission"]), "summary.json"))
    if "protective_stops" in summary:
        n = len(summary["protective_stops"])
        out.append(Target("no protective stop", str(n), n == 0, "summary.json"))
    if "node_events" in summary:
        deaths = [e for e in summary["node_events"] if e.get("event") in ("died", "exited")]
        out.append(Target("no node died", str(len(deaths)), not deaths, "summary.json"))
    errors = [e for e in summary.get("errors", []) if not str(e).startswith("run report:")]
    out.append(Target("no mission error", "; ".join(map(str, errors))[:300] or "none", not errors, "summary.json"))
    return out


def _plugin_part(plugin: ReportPlugin, data: RunData, img: pathlib.Path,
                 errors: List[str]) -> Tuple[List[Section], List[Target]]:
    name = getattr(plugin, "name", type(plugin).__name__)
    try:
        sections = list(plugin.sections(data, img))
    except Exception as exc:  # a plug-in's failure is reported, the rest of the report still written
        errors.append(f"plug-in {name}: sections: {type(exc).__name__}: {exc}")
        sections = [Section(f"{name}: failed", text=traceback.format_exc(limit=4), empty=True)]
    try:
        targets = list(plugin.targets(data))
    except Exception as exc:
        errors.append(f"plug-in {name}: targets: {type(exc).__name__}: {exc}")
        targets = [Target(f"{name}: its targets", f"{type(exc).__name__}: {exc}", False, name)]
    return sections, targets


def build_report(data: RunData, out_html: pathlib.Path, plugins: Sequence[ReportPlugin] = (),
                 title: str = "") -> ReportResult:
    """Write the report of ``data`` to ``out_html`` (see the module docstring)."""
    out_html = pathlib.Path(out_html)
    img = out_html.parent / out_html.stem
    img.mkdir(parents=True, exist_ok=True)
    for old in img.glob("*.png"):
        old.unlink()   # pictures of an earlier build of this report would be listed as this one's
    errors: List[str] = []
    groups: List[Tuple[str, List[Section]]] = [("", generic_sections(data, img, plugins))]
    targets = summary_targets(data.summary)
    for plugin in plugins:
        sections, plugin_targets = _plugin_part(plugin, data, img, errors)
        groups.append((getattr(plugin, "name", ""), sections))
        targets += plugin_targets
    met = all(t.met for t in targets)
    said = f"{'MET' if met else 'NOT MET'}: {sum(t.met for t in targets)} of {len(targets)} targets met"
    verdict = (met and not errors, said + (f"; {len(errors)} report errors" if errors else ""))
    name = title or f"Run report: {data.run_dir.name if data.run_dir else pathlib.Path(data.source).name}"
    notes = [f"bag: {data.source}"] + list(data.notes)
    out_html.write_text(render(name, verdict, targets, groups, str(out_html.parent), notes))
    sections = [s for _, ss in groups for s in ss]
    record = {"html": out_html.name, "bag": data.source, "met": met, "errors": errors, "notes": notes,
              "targets": [vars(t) for t in targets],
              "sections": [{"title": s.title, "empty": s.empty, "text": s.text,
                            "plots": [{"path": pathlib.Path(os.path.relpath(p.path, out_html.parent)).as_posix(),
                                       "series": p.series, "points": p.points} for p in s.plots]}
                           for s in sections]}
    out_json = out_html.with_suffix(".json")
    out_json.write_text(json.dumps(record, indent=2) + "\n")
    return ReportResult(out_html, out_json, sections, targets, errors)
