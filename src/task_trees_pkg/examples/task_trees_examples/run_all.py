#!/usr/bin/env python3
"""Every task_trees example in one process on one commander (one core start).

    python -m task_trees_examples.run_all [--core inprocess|ros] [--robot ur10|panda] [--only NAME ...]

Exit status 0 only if every example did what it should.
"""
from __future__ import annotations

import logging
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

from arm_commander_examples.common import load_site, make_commander, parser
from task_trees_examples.common import logger, run_manager_with
from task_trees_examples.guarded_manager import guarded_manager_example
from task_trees_examples.move_behaviours import move_behaviours_example
from task_trees_examples.priority_manager import priority_manager_example
from task_trees_examples.priority_manager_published import published_priority_example

EXAMPLES: Dict[str, Any] = {
    "move_behaviours": move_behaviours_example,
    "priority_manager": priority_manager_example,
    "priority_manager_published": published_priority_example,
    "guarded_manager": guarded_manager_example,
}
DEFAULT = tuple(EXAMPLES)


def run_examples(commander: Any, site: Any, names: Sequence[str], velocity_scaling: float) -> List[tuple]:
    """(name, exit status, wall seconds) of each example run on ``commander``."""
    results = []
    for name in names:
        t0 = time.monotonic()
        status = run_manager_with(EXAMPLES[name], commander, site, velocity_scaling)
        results.append((name, status, time.monotonic() - t0))
    return results


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = parser(__doc__.strip().splitlines()[0])
    p.add_argument("--only", nargs="*", choices=sorted(EXAMPLES), default=None, help="run only these")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    site = load_site(args.robot)
    commander = make_commander(args, site)
    try:
        results = run_examples(commander, site, args.only or DEFAULT, args.velocity_scaling)
    finally:
        commander.abort_move(wait=True)
        commander.core.shutdown()
    for name, status, seconds in results:
        logger.info("%-28s %s  %.1f s", name, "ok" if status == 0 else "FAILED", seconds)
    return 0 if all(status == 0 for _, status, _ in results) else 1


if __name__ == "__main__":
    sys.exit(main())
