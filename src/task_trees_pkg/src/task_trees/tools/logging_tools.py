"""The task_trees logger (the published `task_trees.tools.logging_tools`).

`logger` is the logging.Logger named "task_trees", with a coloured one-line format on stderr
(added once, at import); it propagates, so applications and tests configure and capture it like
any logger.
"""
from __future__ import annotations

import logging
import time
from typing import Optional

LOGGER_NAME = "task_trees"
_COLOURS = {logging.DEBUG: "\x1b[36;20m", logging.INFO: "\x1b[38;20m", logging.WARNING: "\x1b[33;20m",
            logging.ERROR: "\x1b[31;20m", logging.CRITICAL: "\x1b[31;1m"}
_RESET = "\x1b[0m"


class CustomFormatter(logging.Formatter):
    """'[LEVEL] [unix time]: message', coloured by level."""

    def __init__(self) -> None:
        super().__init__("[%(levelname)s] [%(created)16f]: %(message)s")

    def format(self, record: logging.LogRecord) -> str:
        return f"{_COLOURS.get(record.levelno, '')}{super().format(record)}{_RESET}"


def init_logger(level: int = logging.INFO) -> logging.Logger:
    """The task_trees logger, with its stream handler added on the first call."""
    the_logger = logging.getLogger(LOGGER_NAME)
    the_logger.setLevel(level)
    if not any(getattr(h, "_task_trees", False) for h in the_logger.handlers):
        handler = logging.StreamHandler()
        handler.setFormatter(CustomFormatter())
        handler._task_trees = True  # type: ignore[attr-defined]
        the_logger.addHandler(handler)
    return the_logger


logger = init_logger()


def spin(timeout: Optional[float] = None, period: float = 1.0) -> None:
    """Sleep in `period` steps for `timeout` s (None: until interrupted), as the published spin()."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while deadline is None or time.monotonic() < deadline:
        time.sleep(period if deadline is None else max(0.0, min(period, deadline - time.monotonic())))
