"""The run report's generic plots (matplotlib, Agg: no display needed).

Every function draws from plain data (:mod:`task_trees.report.data`), writes one PNG into
``out_dir`` and returns a :class:`~task_trees.report.plugins.Plot` with the number of points each
series drew. A plot without data is refused with :class:`EmptyPlotError` (the report then says
so instead of showing empty axes). Plug-ins draw their own figures with :func:`figure` and
:func:`save` so that every picture of a report looks alike.
"""
from __future__ import annotations

import pathlib
from typing import Any, Dict, List, Optional, Sequence, Tuple

import matplotlib

matplotlib.use("Agg")   # before pyplot: no display, same pictures everywhere
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from task_trees.report.data import Interval, JointLimits, Series  # noqa: E402
from task_trees.report.plugins import Plot  # noqa: E402

__all__ = ["EmptyPlotError", "figure", "save", "require", "joint_positions", "joint_velocities", "ee_path_3d",
           "ee_top_view", "timeline", "Footprint", "OUTCOME_COLOURS"]

DPI = 100
OUTCOME_COLOURS = {"SUCCEEDED": "#2ca02c", "READY": "#98df8a", "BUSY": "#1f77b4", "ABORTED": "#d62728",
                   "FAILED": "#d62728", "ERROR": "#d62728", "GUARD_ABORTED": "#d62728", "INVALID": "#ff9896",
                   "REFUSED": "#ff9896", "CANCELLED": "#ff7f0e", "PREEMPTED": "#ff7f0e", "RUNNING": "#7f7f7f",
                   "NO RESULT": "#7f7f7f", "UNKNOWN": "#c7c7c7"}

#: A cell object seen from above: name, polygon (k x 2, world x y), z range, RGBA.
Footprint = Tuple[str, np.ndarray, Tuple[float, float], Tuple[float, float, float, float]]


class EmptyPlotError(ValueError):
    """The data for a plot is empty (the message says which)."""


def require(count: int, what: str) -> None:
    """EmptyPlotError naming ``what`` unless ``count`` > 0."""
    if count <= 0:
        raise EmptyPlotError(f"no data: {what}")


def figure(width_in: float = 10.0, height_in: float = 5.0, **kwargs: Any) -> Tuple[Any, Any]:
    """A new figure and axes (``plt.subplots`` arguments)."""
    return plt.subplots(figsize=(width_in, height_in), dpi=DPI, **kwargs)


def save(fig: Any, out_dir: pathlib.Path, name: str) -> str:
    """Write ``fig`` as ``out_dir/name`` (PNG), close it; the path as given."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out_dir / name, dpi=DPI)
    plt.close(fig)
    return str(out_dir / name)


def _time_axis(t: np.ndarray, t0: float) -> np.ndarray:
    return np.asarray(t, dtype=float) - t0


def _joint_plot(series: Optional[Series], limits: Optional[JointLimits], out_dir: pathlib.Path, name: str,
                which: int, ylabel: str, title: str, t0: float) -> Plot:
    if series is None or not len(series):
        raise EmptyPlotError("no joint states")
    n = len(series.names)
    fig, axes = figure(10.0, 1.7 * n + 0.6, nrows=n, sharex=True, squeeze=False)
    counts: Dict[str, int] = {}
    t = _time_axis(series.t, t0)
    for j, joint in enumerate(series.names):
        ax = axes[j, 0]
        y = series.values[:, j]
        finite = np.isfinite(y)
        ax.plot(t[finite], y[finite], lw=1.2, color="#1f77b4", label=joint)
        counts[joint] = int(finite.sum())
        lim = limits.of(joint) if limits is not None else None
        if lim is not None:
            lo, hi = (lim[0], lim[1]) if which == 0 else (-lim[2], lim[2])
            for v in (lo, hi):
                ax.axhline(v, color="#d62728", ls="--", lw=0.9)
            # The limits are drawn, the axis zoomed to the data: wide limits would flatten the motion.
            span = max(float(np.ptp(y[finite])) if finite.any() else 0.0, 1e-3)
            lo_d, hi_d = (float(np.min(y[finite])), float(np.max(y[finite]))) if finite.any() else (lo, hi)
            ax.set_ylim(max(lo, lo_d - 0.3 * span) - 0.02 * span, min(hi, hi_d + 0.3 * span) + 0.02 * span)
            ax.text(1.0, 1.0, f"limits ±{lim[2]:.2f}" if which else f"limits [{lo:.2f}, {hi:.2f}]",
                    transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="#d62728")
        ax.set_ylabel(f"{joint}\n{ylabel}", fontsize=8)
        ax.grid(alpha=0.3)
    require(sum(counts.values()), title)
    axes[-1, 0].set_xlabel(f"sim time [s] from {t0:.1f} s")
    axes[0, 0].set_title(title + (" (red dashed: limits, axis zoomed to the motion)" if limits else ""))
    return Plot(save(fig, out_dir, name), counts)


def joint_positions(positions: Optional[Series], limits: Optional[JointLimits], out_dir: pathlib.Path,
                    t0: float = 0.0) -> Plot:
    """Each joint's position against sim time, its limits drawn."""
    return _joint_plot(positions, limits, out_dir, "joint_positions.png", 0, "[rad]", "Joint positions", t0)


def joint_velocities(velocities: Optional[Series], limits: Optional[JointLimits], out_dir: pathlib.Path,
                     t0: float = 0.0) -> Plot:
    """Each joint's velocity against sim time, its velocity limits drawn."""
    return _joint_plot(velocities, limits, out_dir, "joint_velocities.png", 1, "[rad/s]", "Joint velocities", t0)


def _footprint_patches(ax: Any, footprints: Sequence[Footprint]) -> int:
    from matplotlib.patches import Polygon
    for name, poly, _z, rgba in footprints:
        colour = tuple(rgba[:3]) + (0.35,)
        ax.add_patch(Polygon(poly, closed=True, facecolor=colour, edgecolor="k", lw=0.6))
        c = poly.mean(axis=0)
        ax.text(c[0], c[1], name, fontsize=6, ha="center", va="center", alpha=0.7)
    return len(footprints)


def ee_top_view(ee: Optional[Series], footprints: Sequence[Footprint], out_dir: pathlib.Path, link: str = "",
                frame: str = "world") -> Plot:
    """The end-effector path seen from above (x-y), over the cell objects' footprints."""
    if ee is None or not len(ee):
        raise EmptyPlotError("no end-effector path")
    fig, ax = figure(7.0, 7.0)
    near = _near(footprints, ee.values)
    drawn = _footprint_patches(ax, near)
    ax.plot(ee.values[:, 0], ee.values[:, 1], color="0.6", lw=0.5, zorder=2)
    sc = ax.scatter(ee.values[:, 0], ee.values[:, 1], c=ee.t - ee.t[0], s=3, cmap="viridis", zorder=3)
    ax.plot(ee.values[0, 0], ee.values[0, 1], "go", ms=7, label="start", zorder=4)
    ax.plot(ee.values[-1, 0], ee.values[-1, 1], "rs", ms=7, label="end", zorder=4)
    fig.colorbar(sc, ax=ax, label="sim time from start [s]", shrink=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [m] ({frame})")
    ax.set_ylabel(f"y [m] ({frame})")
    ax.set_title(f"End-effector path, top view ({link})" + (f", {drawn} cell objects" if drawn else ""))
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return Plot(save(fig, out_dir, "ee_top_view.png"), {"ee_path": len(ee), "cell_objects": drawn})


def ee_path_3d(ee: Optional[Series], footprints: Sequence[Footprint], out_dir: pathlib.Path, link: str = "",
               frame: str = "world") -> Plot:
    """The end-effector path in 3D, the cell objects' footprints at their top."""
    if ee is None or not len(ee):
        raise EmptyPlotError("no end-effector path")
    fig = plt.figure(figsize=(8.0, 7.0), dpi=DPI)
    ax = fig.add_subplot(projection="3d")
    near = _near(footprints, ee.values)
    for _name, poly, z, rgba in near:
        closed = np.vstack([poly, poly[:1]])
        ax.plot(closed[:, 0], closed[:, 1], np.full(len(closed), z[1]), color=tuple(rgba[:3]), lw=1.0)
    p = ee.values
    ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.0, color="#1f77b4", label=f"{link} path")
    ax.scatter(*p[0], color="g", s=30, label="start")
    ax.scatter(*p[-1], color="r", marker="s", s=30, label="end")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    _equal_3d(ax, np.vstack([p] + [np.column_stack([f[1], np.full(len(f[1]), f[2][1])]) for f in near]))
    ax.set_title(f"End-effector path in 3D ({frame})" + ("; object outlines at their top" if near else ""))
    ax.legend(loc="upper left", fontsize=8)
    return Plot(save(fig, out_dir, "ee_path_3d.png"), {"ee_path": len(ee), "cell_objects": len(near)})


def _near(footprints: Sequence[Footprint], points: np.ndarray, margin: float = 0.5) -> List[Footprint]:
    """The footprints that touch the path's box grown by ``margin`` and are not much larger than
    it (a floor would hide the path's scale)."""
    lo, hi = points[:, :2].min(axis=0) - margin, points[:, :2].max(axis=0) + margin
    size = float(np.max(hi - lo))
    out = []
    for fp in footprints:
        poly = fp[1]
        if np.any(poly.max(axis=0) < lo) or np.any(poly.min(axis=0) > hi):
            continue
        if float(np.max(np.ptp(poly, axis=0))) > 1.5 * size:
            continue
        out.append(fp)
    return out


def _equal_3d(ax: Any, pts: np.ndarray) -> None:
    centre = (pts.max(axis=0) + pts.min(axis=0)) / 2
    r = float(np.max(pts.max(axis=0) - pts.min(axis=0))) / 2 or 0.1
    ax.set_xlim(centre[0] - r, centre[0] + r)
    ax.set_ylim(centre[1] - r, centre[1] + r)
    ax.set_zlim(centre[2] - r, centre[2] + r)


def _colour(iv: Interval, palette: Dict[str, Any]) -> Any:
    if iv.lane == "behaviour":
        if iv.label not in palette:
            palette[iv.label] = plt.get_cmap("tab20")(len(palette) % 20)
        return palette[iv.label]
    return OUTCOME_COLOURS.get(iv.outcome, "#9467bd")


def timeline(lanes: Sequence[Tuple[str, Sequence[Interval]]], out_dir: pathlib.Path, t0: float = 0.0) -> Plot:
    """A Gantt chart: one row per lane (tasks, running behaviour, commander state, commands), each
    interval a bar coloured by its outcome (behaviours: by name), labelled where it is wide enough."""
    lanes = [(name, list(items)) for name, items in lanes if items]
    require(sum(len(items) for _, items in lanes), "tasks, behaviours or commands")
    fig, ax = figure(15.0, max(0.75 * len(lanes) + 1.6, 4.5))
    t_all = [x for _, items in lanes for i in items for x in (i.start, i.end)]
    span = (max(t_all) - min(t_all)) or 1.0
    palette: Dict[str, Any] = {}
    counts: Dict[str, int] = {}
    for row, (name, items) in enumerate(lanes):
        y = len(lanes) - 1 - row
        for iv in items:
            width = max(iv.duration, span * 0.002)
            ax.barh(y, width, left=iv.start - t0, height=0.7, color=_colour(iv, palette), edgecolor="k", lw=0.3)
            fits = int(iv.duration / span * 1100 / 4.5)   # characters of 6 pt that fit the bar (about 1100 px wide)
            if fits >= 6:
                text = iv.label if len(iv.label) <= fits else iv.label[:fits - 1] + "…"
                ax.text(iv.start - t0 + width / 2, y, text, ha="center", va="center", fontsize=6, clip_on=True)
        counts[name] = len(items)
    ax.set_yticks(range(len(lanes)))
    ax.set_yticklabels([f"{n} ({len(items)})" for n, items in reversed(lanes)], fontsize=8)
    ax.set_xlabel(f"sim time [s] from {t0:.1f} s")
    ax.set_title("Tasks, running behaviour, commander state and commands (colour: outcome)")
    from matplotlib.patches import Patch
    used = sorted({i.outcome for _, items in lanes for i in items if i.lane != "behaviour"} & set(OUTCOME_COLOURS))
    outcome_legend = ax.legend(handles=[Patch(color=OUTCOME_COLOURS[o], label=o) for o in used],
                               loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, title="outcome",
                               title_fontsize=7)
    if palette:
        ax.add_artist(outcome_legend)
        names = list(palette)[:20]
        ax.legend(handles=[Patch(color=palette[n], label=n[:32]) for n in names], loc="upper left",
                  bbox_to_anchor=(1.005, 0.55 if len(lanes) > 3 else 0.3), fontsize=6, ncol=1 + len(names) // 12,
                  title="behaviour" + (f" (first 20 of {len(palette)})" if len(palette) > 20 else ""),
                  title_fontsize=7)
    ax.grid(axis="x", alpha=0.3)
    return Plot(save(fig, out_dir, "timeline.png"), counts)
