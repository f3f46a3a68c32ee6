"""Report plug-ins: the application's part of a run report.

A plug-in is any object with

* ``name`` (str): its heading in the report;
* ``sections(data, out_dir) -> list[Section]``: its sections, the images written under ``out_dir``
  (the report's image folder); a section without data says so in ``text`` and has no image;
* ``targets(data) -> list[Target]``: what the mission had to achieve and whether it did (the
  summary table at the top of the report);
* optionally ``cell(data)``: the cell description (an ``arm_commander.cell`` CellDescription, read
  by attribute) whose objects are drawn under the end-effector path.

A run names its plug-ins as ``module:attr`` specs (summary.json ``report_plugins``, or
``--plugin``); ``attr`` is the plug-in object or a callable without arguments returning one.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, List, Optional, Protocol, Sequence, runtime_checkable

__all__ = ["Section", "Target", "Plot", "ReportPlugin", "load_plugin", "load_plugins", "PluginError"]


class PluginError(ValueError):
    """A plug-in spec that does not name a plug-in (the message names the spec)."""


@dataclass
class Plot:
    """One picture of a section: its file (relative to the report's folder) and how many data
    points each of its series drew (the test's evidence that nothing was drawn empty)."""

    path: str
    series: dict = field(default_factory=dict)   # series name -> points drawn
    caption: str = ""

    @property
    def points(self) -> int:
        return sum(self.series.values())


@dataclass
class Section:
    """One section of the report: a title, its plots, an optional table (header row first) and
    text (what it shows, or why it shows nothing)."""

    title: str
    plots: List[Plot] = field(default_factory=list)
    table: Optional[List[Any]] = None   # rows (lists), the header row first
    text: str = ""
    empty: bool = False   # no data for it in this run (text says which)


@dataclass
class Target:
    """One line of the summary table: what was to be achieved, the value reached, whether it was met."""

    target: str
    value: str
    met: bool
    source: str = ""


@runtime_checkable
class ReportPlugin(Protocol):
    """See the module docstring."""

    name: str

    def sections(self, data: Any, out_dir: Any) -> List[Section]:
        ...

    def targets(self, data: Any) -> List[Target]:
        ...


def load_plugin(spec: str) -> ReportPlugin:
    """The plug-in named by ``module:attr``; PluginError naming the spec when it is not one."""
    if not isinstance(spec, str) or spec.count(":") != 1 or not all(spec.split(":")):
        raise PluginError(f"report plug-in {spec!r}: expected 'module:attr'")
    module_name, attr = spec.split(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise PluginError(f"report plug-in {spec!r}: cannot import {module_name}: {exc}") from exc
    try:
        obj = getattr(module, attr)
    except AttributeError as exc:
        raise PluginError(f"report plug-in {spec!r}: {module_name} has no {attr!r}") from exc
    if not isinstance(obj, ReportPlugin) and callable(obj):
        try:
            obj = obj()
        except Exception as exc:  # a factory that cannot make the plug-in: say which and why
            raise PluginError(f"report plug-in {spec!r}: calling {attr}() failed: {type(exc).__name__}: {exc}") from exc
    if not isinstance(obj, ReportPlugin):
        raise PluginError(f"report plug-in {spec!r}: {type(obj).__name__} lacks name, sections() and targets()")
    return obj


def load_plugins(specs: Sequence[str]) -> List[ReportPlugin]:
    """Each spec's plug-in, in order, without repeats."""
    return [load_plugin(s) for s in dict.fromkeys(specs)]
