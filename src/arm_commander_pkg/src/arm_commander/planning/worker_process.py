"""The planning worker's process, started as ``python -m arm_commander.planning.worker_process``.

multiprocessing's ``spawn`` (and ``forkserver``) re-import the parent's ``__main__`` module in the
child; a script that builds a commander at module level (no ``if __name__ == "__main__":``, as
the published examples are written) then builds one again in the worker, whose own worker start
fails, and the parent's start ends in PlanningWorkerError. A plain subprocess running this module
imports only the planning library.

The protocol is the multiprocessing one without its start machinery: a
``multiprocessing.connection.Connection`` over a socket pair (pickled messages; the first one is
``(spec, snapshot, options)``), and the cancel flag is one byte of a shared file mapping (no
lock: a worker killed while polling it leaves nothing held). Both descriptors are inherited
(``pass_fds``) and named on the command line.
"""
from __future__ import annotations

import mmap
import os
import socket
import subprocess
import sys
import tempfile
from multiprocessing.connection import Connection
from typing import Optional, Sequence, Tuple

__all__ = ["MappedFlag", "ProcessHandle", "start_worker_process", "main"]


class MappedFlag:
    """A flag in one byte of an unlinked temporary file mapped by both processes."""

    def __init__(self, fd: Optional[int] = None) -> None:
        if fd is None:
            with tempfile.TemporaryFile() as f:
                f.write(b"\0")
                f.flush()
                fd = os.dup(f.fileno())
        self.fd = fd
        self._map = mmap.mmap(fd, 1)

    def set(self) -> None:
        self._map[0] = 1

    def clear(self) -> None:
        self._map[0] = 0

    def is_set(self) -> bool:
        return self._map[0] != 0


class ProcessHandle:
    """A ``subprocess.Popen`` with the ``multiprocessing.Process`` calls the worker uses."""

    def __init__(self, popen: subprocess.Popen) -> None:
        self._popen = popen

    @property
    def pid(self) -> int:
        return self._popen.pid

    @property
    def exitcode(self) -> Optional[int]:
        return self._popen.poll()

    def is_alive(self) -> bool:
        return self._popen.poll() is None

    def kill(self) -> None:
        if self.is_alive():
            self._popen.kill()

    def join(self, timeout: Optional[float] = None) -> None:
        try:
            self._popen.wait(timeout)
        except subprocess.TimeoutExpired:
            pass


def start_worker_process(first_message: tuple, flag: MappedFlag) -> Tuple[Connection, ProcessHandle]:
    """Start the worker process, send it ``first_message``; (the parent's end of the pipe, the
    process). The child gets the parent's ``sys.path`` (as multiprocessing's spawn does)."""
    parent_end, child_end = socket.socketpair()
    # A process-wide socket.setdefaulttimeout (rospy sets 60 s) makes new sockets non-blocking at
    # the descriptor; the child shares that open file, and its first empty read would then fail
    # with EAGAIN, which it takes for the parent's end. Connection needs blocking descriptors.
    parent_end.setblocking(True)
    child_end.setblocking(True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    try:
        popen = subprocess.Popen([sys.executable, "-m", "arm_commander.planning.worker_process",
                                  str(child_end.fileno()), str(flag.fd)],
                                 pass_fds=(child_end.fileno(), flag.fd), env=env, stdin=subprocess.DEVNULL)
    finally:
        child_end.close()
    conn = Connection(parent_end.detach())
    conn.send(first_message)
    return conn, ProcessHandle(popen)


def main(argv: Sequence[str]) -> int:
    """The child: read ``(spec, snapshot, options)`` and serve requests until told to stop."""
    os.set_blocking(int(argv[0]), True)     # see start_worker_process
    conn = Connection(int(argv[0]))
    flag = MappedFlag(int(argv[1]))
    try:
        spec, snapshot, options = conn.recv()
    except (EOFError, OSError):
        return 1
    from arm_commander.planning.worker import _worker_main

    _worker_main(conn, flag, spec, snapshot, options)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
