"""The run report as one self-contained HTML page (inline style, images linked relatively)."""
from __future__ import annotations

import html
import os
from typing import Any, List, Sequence, Tuple

from task_trees.report.plugins import Section, Target

__all__ = ["render"]

STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1400px; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-top: 0.6em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; } .met { color: #1a7f37; font-weight: bold; } .unmet { color: #c62828; font-weight: bold; }
.empty { color: #8a6d3b; background: #fcf8e3; padding: 0.5em; } img { max-width: 100%; border: 1px solid #ddd; }
.note { color: #555; font-size: 0.85em; } .verdict { font-size: 1.2em; padding: 0.4em 0.8em; display: inline-block; }
nav a { margin-right: 1em; }
"""


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return html.escape(str(value))


def _table(rows: Sequence[Sequence[Any]]) -> str:
    if not rows:
        return ""
    head, *body = rows
    out = ["<table><tr>" + "".join(f"<th>{_cell(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{_cell(v)}</td>" for v in row) + "</tr>" for row in body]
    return "\n".join(out) + "</table>"


def _targets(targets: Sequence[Target]) -> str:
    if not targets:
        return "<p class='empty'>No targets: neither the summary nor a plug-in names one.</p>"
    rows = []
    for t in targets:
        verdict = "<span class='met'>met</span>" if t.met else "<span class='unmet'>NOT met</span>"
        rows.append(f"<tr><td>{_cell(t.target)}</td><td>{_cell(t.value)}</td><td>{verdict}</td>"
                    f"<td class='note'>{_cell(t.source)}</td></tr>")
    return ("<table><tr><th>target</th><th>value</th><th>met</th><th>from</th></tr>\n" + "\n".join(rows)
            + "</table>")


def _anchor(title: str) -> str:
    return "s-" + "".join(c if c.isalnum() else "-" for c in title.lower())


def _section(section: Section, html_dir: str) -> str:
    out = [f"<h2 id='{_anchor(section.title)}'>{html.escape(section.title)}</h2>"]
    if section.empty:
        out.append(f"<p class='empty'>{html.escape(section.text or 'No data for this section in this run.')}</p>")
    elif section.text:
        out.append(f"<p>{html.escape(section.text)}</p>")
    for plot in section.plots:
        rel = os.path.relpath(plot.path, html_dir).replace(os.sep, "/")
        out.append(f"<figure><img src='{html.escape(rel)}' alt='{html.escape(section.title)}'>"
                   + (f"<figcaption class='note'>{html.escape(plot.caption)}</figcaption>" if plot.caption else "")
                   + "</figure>")
    if section.table:
        out.append(_table(section.table))
    return "\n".join(out)


def render(title: str, verdict: Tuple[bool, str], targets: Sequence[Target],
           groups: Sequence[Tuple[str, List[Section]]], html_dir: str, notes: Sequence[str] = ()) -> str:
    """The page: the title and verdict, the targets table, then each group's sections (a group is
    the generic part or one plug-in), then the notes on where the data came from."""
    ok, text = verdict
    nav = " ".join(f"<a href='#{_anchor(s.title)}'>{html.escape(s.title)}</a>" for _, ss in groups for s in ss)
    body = [f"<h1>{html.escape(title)}</h1>",
            f"<p class='verdict {'met' if ok else 'unmet'}'>{html.escape(text)}</p>",
            f"<nav>{nav}</nav>", "<h2 id='s-targets'>Targets</h2>", _targets(targets)]
    for group, sections in groups:
        if group:
            body.append(f"<p class='note'>— {html.escape(group)} —</p>")
        body += [_section(s, html_dir) for s in sections]
    if notes:
        body.append("<h2>Where the data came from</h2><ul class='note'>"
                    + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    return ("<!DOCTYPE html>\n<html><head><meta charset='utf-8'>"
            f"<title>{html.escape(title)}</title><style>{STYLE}</style></head>\n<body>\n"
            + "\n".join(body) + "\n</body></html>\n")
