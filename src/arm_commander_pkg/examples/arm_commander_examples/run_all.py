#!/usr/bin/env python3
"""Every GeneralCommander example in one process on one commander (one core start).

    python -m arm_commander_examples.run_all [--core inprocess|ros] [--robot ur10|panda] [--only NAME ...]

Exit status 0 only if every example did what it should; the summary lists each one's result
and wall time.
"""
from __future__ import annotations

import logging
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

from arm_commander_examples.collision import CollisionExample
from arm_commander_examples.common import load_site, logger, make_commander, parser, run_with
from arm_commander_examples.display_info import DisplayInfoExample
from arm_commander_examples.frame_moves import FrameMovesExample
from arm_commander_examples.moving_target import MovingTargetExample
from arm_commander_examples.multi_moves import MultiMovesExample
from arm_commander_examples.named_poses import NamedPosesExample
from arm_commander_examples.servo_and_reset import ServoAndResetExample
from arm_commander_examples.simple_moves import SimpleMovesExample

EXAMPLES: Dict[str, Any] = {
    "display_info": DisplayInfoExample,
    "simple_moves": SimpleMovesExample,
    "multi_moves": MultiMovesExample,
    "frame_moves": FrameMovesExample,
    "collision": CollisionExample,
    "named_poses": NamedPosesExample,
    "servo_and_reset": ServoAndResetExample,
    "moving_target": MovingTargetExample,
}


def run_examples(commander: Any, site: Any, names: Sequence[str], velocity_scaling: float) -> List[tuple]:
    """(name, exit status, wall seconds) of each example run on ``commander``."""
    results = []
    for name in names:
        t0 = time.monotonic()
        status = run_with(EXAMPLES[name], commander, site, velocity_scaling)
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
        results = run_examples(commander, site, args.only or list(EXAMPLES), args.velocity_scaling)
    finally:
        commander.abort_move(wait=True)
        commander.core.shutdown()
    for name, status, seconds in results:
        logger.info("%-16s %s  %.1f s", name, "ok" if status == 0 else "FAILED", seconds)
    return 0 if all(status == 0 for _, status, _ in results) else 1


if __name__ == "__main__":
    sys.exit(main())
