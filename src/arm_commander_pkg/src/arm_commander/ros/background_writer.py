"""A thread that does a node's file writes, so that subscriber callbacks never wait on a disk.

``put(item)`` never blocks: when ``queue_size`` items are already waiting the item is dropped
and counted (``dropped``). ``close()`` writes what is queued, then calls ``finish``.
Used by the rosout node (rosout.log) and the bag recorder.
"""
from __future__ import annotations

import queue
import threading
from typing import Any, Callable

_STOP = object()


class BackgroundWriter:
    """Calls ``write(item)`` for each queued item in its own thread; ``flush()`` when the queue
    runs empty; ``finish()`` once at the end."""

    def __init__(self, write: Callable[[Any], None], queue_size: int, *,
                 flush: Callable[[], None] = lambda: None, finish: Callable[[], None] = lambda: None,
                 name: str = "background_writer"):
        self.dropped = 0
        self.errors: list = []
        self._write, self._flush, self._finish = write, flush, finish
        self._queue: "queue.Queue[Any]" = queue.Queue(maxsize=max(1, int(queue_size)))
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def put(self, item: Any) -> None:
        """Queue one item (dropped and counted when the queue is full)."""
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            self.dropped += 1

    def close(self, timeout: float = 10.0) -> None:
        """Write what is queued and finish (waits at most about ``timeout`` s)."""
        try:
            self._queue.put(_STOP, timeout=timeout)
        except queue.Full:
            pass
        self._thread.join(timeout)

    def _run(self) -> None:
        try:
            while True:
                item = self._queue.get()
                if item is _STOP:
                    break
                try:
                    self._write(item)
                except (OSError, ValueError) as exc:   # a full disk: keep the node alive, report once
                    if len(self.errors) < 10:
                        self.errors.append(f"{type(exc).__name__}: {exc}")
                if self._queue.empty():
                    self._flush()
        finally:
            self._finish()
