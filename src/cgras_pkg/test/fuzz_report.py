"""The fuzz rostest's bookkeeping: per-interface counts, the failing inputs, the summary table
(written to stdout, the summary file and $ROS_HOME), and the decoy files bad paths aim at."""
from __future__ import annotations

import os
import pathlib
import stat
import sys
from dataclasses import dataclass, field
from typing import Dict, List

from fuzz_rig import Answer, Case


@dataclass
class Row:
    """The counts of one interface."""

    inputs: int = 0
    rejected: int = 0
    errors: int = 0
    max_seconds: float = 0.0
    total_seconds: float = 0.0
    failures: List[str] = field(default_factory=list)


class Report:
    """Counts per interface and the failures, with the case label and what went wrong."""

    def __init__(self, summary_path: str) -> None:
        self.rows: Dict[str, Row] = {}
        self.summary_path = summary_path

    def add(self, case: Case, answer: Answer) -> None:
        """Count one input."""
        row = self.rows.setdefault(case.interface, Row())
        row.inputs += 1
        row.rejected += int(answer.answered and answer.rejected)
        row.max_seconds = max(row.max_seconds, answer.seconds)
        row.total_seconds += answer.seconds
        if answer.problems:
            row.errors += 1
            row.failures.append(f"{case.interface} [{case.label}]: " + "; ".join(p[:400] for p in answer.problems))

    def total(self) -> int:
        """Inputs sent in all."""
        return sum(r.inputs for r in self.rows.values())

    def failures(self) -> List[str]:
        """Every failing input, by interface."""
        return [f for r in self.rows.values() for f in r.failures]

    def table(self) -> str:
        """The summary table."""
        width = max([len(k) for k in self.rows] + [9])
        lines = [f"{'interface':<{width}}  inputs  rejected  errors  max answer s  sum s", "-" * (width + 47)]
        for name, r in sorted(self.rows.items()):
            lines.append(f"{name:<{width}}  {r.inputs:6d}  {r.rejected:8d}  {r.errors:6d}  {r.max_seconds:12.3f}"
                         f"  {r.total_seconds:5.0f}")
        t = self.rows.values()
        lines.append("-" * (width + 47))
        lines.append(f"{'total':<{width}}  {sum(r.inputs for r in t):6d}  {sum(r.rejected for r in t):8d}  "
                     f"{sum(r.errors for r in t):6d}  {max([r.max_seconds for r in t] + [0.0]):12.3f}"
                     f"  {sum(r.total_seconds for r in t):5.0f}")
        return "\n".join(lines)

    def write(self, excluded: Dict[str, str], uncovered: List[str]) -> None:
        """Print the table and write it (with the failures) to the summary file and $ROS_HOME."""
        text = self.table() + "\n\nnot fuzzed: " + "; ".join(f"{k} ({v})" for k, v in excluded.items())
        text += "\nuncovered interfaces: " + (", ".join(uncovered) or "none")
        text += "\n\nfailing inputs:\n" + ("\n".join(self.failures()) or "none") + "\n"
        print(text, flush=True)
        sys.stdout.flush()
        targets = [self.summary_path] if self.summary_path else []
        targets.append(os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "fuzz_summary.txt"))
        for path in targets:
            try:
                pathlib.Path(path).parent.mkdir(parents=True, exist_ok=True)
                pathlib.Path(path).write_text(text)
            except OSError as exc:
                print(f"cannot write {path}: {exc}", file=sys.stderr)


def make_decoys(root: pathlib.Path) -> None:
    """Files the bad paths aim at; none of them may change: a config, a FIFO, a directory, a
    symlink to the config, a device node (as root), a large sparse file. Bad paths to write
    never point anywhere else, so a service that writes where it must not only damages these."""
    (root / "victim.yaml").write_text("robot: precious\nnot: a named pose list\n")
    os.mkfifo(root / "fifo")
    (root / "dir").mkdir()
    (root / "link_to_victim").symlink_to(root / "victim.yaml")
    try:
        os.mknod(root / "null_device", 0o666 | stat.S_IFCHR, os.makedev(1, 3))   # a decoy /dev/null
    except PermissionError:
        os.mkfifo(root / "null_device")
    with open(root / "sparse_big.yaml", "wb") as fh:
        fh.truncate(64 * 1024 * 1024)
