"""A live progress line for programs that follow tasks (task_client, the mission runners), ROS-free.

`format_progress(...)` is one line: ``<label> <task> <STATE> <progress> [<running behaviour>]
<elapsed> s``. `ProgressLine(stream)` shows a sequence of such lines:

* on a terminal (``stream.isatty()``) one line rewritten in place: carriage return, the text,
  clear to the end of the line (ANSI ``ESC [ K``), cut to the terminal's width; `end()` finishes
  it with a newline so that the next output starts on a line of its own, and `clear()` wipes it
  before other output (the caller redraws with the next `show`);
* otherwise (a log file, a pipe) plain lines: one per change of what the line says (the elapsed
  time alone is no change), at most one per `min_interval` s: a change within it is held back
  and written at the next `show` after it, or by `end()`. A log never gets more than a few lines
  a second, and the last state is never lost.
"""
from __future__ import annotations

import shutil
import threading
import time
from typing import Any, Callable, Optional, TextIO

__all__ = ["format_progress", "ProgressLine", "CLEAR_TO_EOL"]

CLEAR_TO_EOL = "\x1b[K"
DEFAULT_WIDTH = 120


def format_progress(task: str, state: str = "", progress: str = "", running: str = "",
                    elapsed: Optional[float] = None, label: str = "", extra: str = "") -> str:
    """``[label] task STATE progress [running] extra (elapsed s)``; empty parts are left out."""
    parts = [label, task, state, progress, f"[{running}]" if running else "", extra,
             f"{elapsed:.1f} s" if elapsed is not None else ""]
    return " ".join(p for p in parts if p)


class ProgressLine:
    """One live line on a terminal, plain throttled lines elsewhere (see the module docstring).

    Thread-safe: several threads may `show` (e.g. one per arm). `clock` is for tests (wall s)."""

    def __init__(self, stream: TextIO, *, min_interval: float = 0.5, tty: Optional[bool] = None,
                 width: Optional[int] = None, clock: Callable[[], float] = time.monotonic) -> None:
        if not min_interval >= 0:
            raise ValueError(f"ProgressLine: min_interval must be >= 0 s, got {min_interval!r}")
        self.stream = stream
        self.tty = _isatty(stream) if tty is None else bool(tty)
        self.min_interval = float(min_interval)
        self.width = width
        self._clock = clock
        self._lock = threading.Lock()
        self._shown = ""         # the live line on the terminal ("" when none)
        self._key = ""           # what the last plain line said (without the elapsed time)
        self._written_at = -float("inf")
        self._pending: Optional[str] = None
        self._pending_key = ""

    def show(self, text: str, key: Optional[str] = None) -> None:
        """Show `text`. `key` is what counts as a change for plain lines (default: the text;
        give the text without its elapsed time)."""
        key = text if key is None else key
        with self._lock:
            if self.tty:
                self._draw(text)
                return
            now = self._clock()
            if key == self._key:
                return
            if now - self._written_at < self.min_interval:
                self._pending = text
                self._pending_key = key
                return
            self._write_plain(text, key, now)

    def clear(self) -> None:
        """Wipe the live line (terminal) so that other output can be printed; no-op otherwise."""
        with self._lock:
            if self.tty and self._shown:
                self.stream.write("\r" + CLEAR_TO_EOL)
                self.stream.flush()
                self._shown = ""

    def end(self) -> None:
        """Finish: the live line stays with a newline after it; a held-back plain line is written."""
        with self._lock:
            if self.tty:
                if self._shown:
                    self.stream.write("\n")
                    self.stream.flush()
                    self._shown = ""
            elif self._pending is not None:
                self._write_plain(self._pending, self._pending_key, self._clock())
            self._key = ""

    def flush_pending(self) -> None:
        """Write a held-back plain line once `min_interval` has passed (call it while polling)."""
        with self._lock:
            if not self.tty and self._pending is not None and self._clock() - self._written_at >= self.min_interval:
                self._write_plain(self._pending, self._pending_key, self._clock())

    # -- internals -----------------------------------------------------------------------
    def _draw(self, text: str) -> None:
        width = self.width or _terminal_width(self.stream)
        line = text.replace("\n", " ")
        if len(line) >= width:
            line = line[:max(1, width - 2)] + "…"
        if line == self._shown:
            return
        self.stream.write("\r" + line + CLEAR_TO_EOL)
        self.stream.flush()
        self._shown = line

    def _write_plain(self, text: str, key: str, now: float) -> None:
        self.stream.write(text.replace("\n", " ") + "\n")
        self.stream.flush()
        self._key, self._written_at, self._pending = key, now, None


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):   # no isatty, or a closed file
        return False


def _terminal_width(stream: Any) -> int:
    try:
        import os
        return os.get_terminal_size(stream.fileno()).columns or DEFAULT_WIDTH
    except (AttributeError, OSError, ValueError):
        return shutil.get_terminal_size((DEFAULT_WIDTH, 24)).columns
