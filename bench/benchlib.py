"""Shared helpers of the benchmarks: percentiles, the JSON result file and a summary table.

Each benchmark is a module bench/<name>.py with a `main()` that measures, then calls
`write_result(name, figures)` and `print_table(name, rows)`. `make bench` runs them all
(bench/run_all.py); one can also run `scripts/with-env.sh python bench/<name>.py`.
"""
from __future__ import annotations

import json
import math
import pathlib
import platform
import time
from typing import Iterable, Sequence

RESULTS_DIR = pathlib.Path(__file__).resolve().parent / "results"


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100) by linear interpolation; NaN for no values."""
    data = sorted(values)
    if not data:
        return math.nan
    pos = (len(data) - 1) * q / 100.0
    lo, hi = math.floor(pos), math.ceil(pos)
    return data[lo] + (data[hi] - data[lo]) * (pos - lo)


def write_result(name: str, figures: dict) -> pathlib.Path:
    """Write bench/results/<name>.json with the figures plus when and where they were taken."""
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    doc = {
        "benchmark": name,
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": {"node": platform.node(), "python": platform.python_version(),
                    "processor": platform.processor() or platform.machine()},
        "figures": figures,
    }
    path = RESULTS_DIR / f"{name}.json"
    path.write_text(json.dumps(doc, indent=2, sort_keys=False) + "\n")
    return path


def print_table(name: str, rows: Iterable[tuple], headers=("figure", "value", "target")) -> None:
    """Print a fixed-width table of (figure, value, target) rows under the benchmark's name."""
    rows = [tuple("" if c is None else (f"{c:.4g}" if isinstance(c, float) else str(c)) for c in r)
            for r in rows]
    widths = [max(len(str(h)), *(len(r[i]) for r in rows)) if rows else len(str(h))
              for i, h in enumerate(headers)]
    line = "  ".join("-" * w for w in widths)
    print(f"\n== {name} ==")
    print("  ".join(str(h).ljust(w) for h, w in zip(headers, widths, strict=False)))
    print(line)
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=False)))
