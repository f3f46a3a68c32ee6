"""Safe access to files named by a caller (a service request, a goal, a config): the path is
confined to configured directories, reads take regular, size-bounded files only, and writes are
atomic and never leave a temporary file behind.

* :class:`AllowedDirs` resolves a caller's path (symlinks and ``..`` resolved with
  ``os.path.realpath`` *before* the check; a relative path resolves inside the first allowed
  directory) and refuses anything that ends up outside every allowed directory.
* :func:`read_regular_bytes` opens without blocking (a FIFO would block an ``open`` for reading),
  refuses what is not a regular file (FIFO, device such as ``/dev/null``, directory, socket) on
  the opened descriptor, so a swap between a check and the open cannot slip a FIFO in, and
  refuses files over a size bound.
* :func:`atomic_write` writes a temporary file in the target's own directory, fsyncs it and
  ``os.replace``-s it over the target: a reader sees the old file or the new one, never a part.
  The temporary file is removed on every failure (``try``/``finally``). An existing target must
  be a regular file, and it is replaced only if the caller's ``overwrite`` says so (``False``:
  never, ``True``: any regular file, or a function deciding from the existing file, e.g. "it is a
  file we wrote").

Residual race: a local user who can write inside an allowed directory can still swap a
directory for a symlink between the check and the write; the allowed directories are meant to be
owned by the robot's account. ROS-free; errors are ``error`` (``ValueError`` by default) naming
the path as given and what was wrong.
"""
from __future__ import annotations

import errno
import os
import stat
import tempfile
from typing import Callable, Iterable, Optional, Sequence, Tuple, Type, Union

from arm_commander.validation.checks import short_repr

__all__ = ["AllowedDirs", "read_regular_bytes", "atomic_write", "file_kind", "split_dirs", "MAX_READ_BYTES",
           "MAX_PATH_CHARS"]

#: Default bound of :func:`read_regular_bytes` (configs, pose lists: kilobytes in practice).
MAX_READ_BYTES = 10 * 1024 * 1024
#: Longest path accepted from a caller (Linux's PATH_MAX).
MAX_PATH_CHARS = 4096

Overwrite = Union[bool, Callable[[str], bool]]


def file_kind(mode: int) -> str:
    """A readable name of the file type in ``mode`` (for error texts)."""
    for test, name in ((stat.S_ISREG, "regular file"), (stat.S_ISDIR, "directory"), (stat.S_ISFIFO, "FIFO"),
                       (stat.S_ISCHR, "character device"), (stat.S_ISBLK, "block device"),
                       (stat.S_ISSOCK, "socket"), (stat.S_ISLNK, "symbolic link")):
        if test(mode):
            return name
    return "special file"


def _inside(path: str, directory: str) -> bool:
    try:
        return os.path.commonpath([path, directory]) == directory
    except ValueError:  # different drives (not on Linux) or mixed absolute/relative
        return False


class AllowedDirs:
    """The directories (and single files) a caller's path may resolve into.

    ``dirs``: the allowed directories, in order; relative ones resolve against the working
    directory now, ``~`` expands; each is resolved with realpath (it need not exist yet).
    ``files``: single files allowed besides (e.g. a configured default file elsewhere).
    """

    def __init__(self, dirs: Iterable[str], *, files: Iterable[str] = ()) -> None:
        self.dirs: Tuple[str, ...] = tuple(dict.fromkeys(
            os.path.realpath(os.path.expanduser(os.fspath(d))) for d in dirs if d))
        self.files: Tuple[str, ...] = tuple(dict.fromkeys(
            os.path.realpath(os.path.expanduser(os.fspath(f))) for f in files if f))

    def __repr__(self) -> str:
        return f"AllowedDirs({list(self.dirs)}, files={list(self.files)})"

    def describe(self) -> str:
        parts = [f"the directories {list(self.dirs)}"] if self.dirs else []
        if self.files:
            parts.append(f"the files {list(self.files)}")
        return " and ".join(parts) or "nothing (no directory is configured)"

    def resolve(self, path: object, *, what: str = "file", error: Type[Exception] = ValueError) -> str:
        """The real path of ``path`` if it lies in an allowed directory (or is an allowed file);
        else ``error`` naming the path, what it resolves to and the allowed directories."""
        if not isinstance(path, (str, os.PathLike)):
            raise error(f"{what}: {short_repr(path)} is not a path")
        text = os.fspath(path)
        if not isinstance(text, str) or not text:
            raise error(f"{what}: {short_repr(path)} is not a path")
        if len(text) > MAX_PATH_CHARS or "\x00" in text:
            raise error(f"{what}: {short_repr(text)} is not a usable path (over {MAX_PATH_CHARS} characters "
                        "or a NUL byte)")
        if not os.path.isabs(text):
            if not self.dirs:
                raise error(f"{what} {short_repr(text)}: a relative path needs an allowed directory; allowed: "
                            f"{self.describe()}")
            text = os.path.join(self.dirs[0], text)
        real = os.path.realpath(text)
        if real in self.files or any(_inside(real, d) and real != d for d in self.dirs):
            return real
        shown = "" if real == os.path.normpath(os.fspath(path)) else f" (resolves to {real!r})"
        raise error(f"{what} {short_repr(os.fspath(path))}{shown} is outside the allowed places: {self.describe()}")

    def root_of(self, real: str) -> Optional[str]:
        """The allowed directory holding the resolved path ``real`` (None for an allowed file)."""
        for d in self.dirs:
            if _inside(real, d):
                return d
        return None


def read_regular_bytes(path: Union[str, "os.PathLike[str]"], *, max_bytes: int = MAX_READ_BYTES,
                       what: str = "file", error: Type[Exception] = ValueError) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes``; ``error`` for a FIFO, a
    device, a directory, a missing or unreadable file or one over the bound. Never blocks on a
    FIFO (opened non-blocking, checked on the descriptor)."""
    source = os.fspath(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(source, flags)
    except OSError as exc:
        raise error(f"{source}: cannot read {what}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{source}: cannot read {what}: a {file_kind(st.st_mode)}, not a regular file")
        if st.st_size > max_bytes:
            raise error(f"{source}: cannot read {what}: {st.st_size} bytes is over the {max_bytes} byte limit")
        chunks, total = [], 0
        while True:      # the size may grow after fstat: read at most one byte past the bound
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > max_bytes:
                raise error(f"{source}: cannot read {what}: over the {max_bytes} byte limit")
        return b"".join(chunks)
    except OSError as exc:
        raise error(f"{source}: cannot read {what}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def _check_target(path: str, overwrite: Overwrite, what: str, error: Type[Exception]) -> Optional[int]:
    """The mode bits to keep if ``path`` exists and may be replaced; None if it does not exist."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise error(f"{what} {path!r}: cannot write: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {path!r}: cannot write: it is a {file_kind(st.st_mode)}, not a regular file; "
                    "nothing written")
    allowed = overwrite(path) if callable(overwrite) else bool(overwrite)
    if not allowed:
        raise error(f"{what} {path!r}: exists and is not a file this writer may replace; nothing written "
                    "(remove it or choose another name)")
    return stat.S_IMODE(st.st_mode)


def atomic_write(path: Union[str, "os.PathLike[str]"], data: Union[str, bytes], *, overwrite: Overwrite = False,
                 what: str = "file", error: Type[Exception] = ValueError, make_dirs: bool = False,
                 mode: int = 0o644, allowed: Optional[AllowedDirs] = None) -> str:
    """Write ``data`` (str: UTF-8) to ``path`` atomically; returns the path written.

    ``overwrite``: an existing target is replaced only if True or if the function returns True
    for it (and only if it is a regular file). ``make_dirs``: create missing parent directories.
    ``allowed``: if given, ``path`` is resolved and confined by it first (and re-checked after the
    temporary file exists). Every failure raises ``error`` and leaves neither a temporary file
    nor a changed target.
    """
    target = allowed.resolve(path, what=what, error=error) if allowed is not None else os.fspath(path)
    payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    directory, base = os.path.split(os.path.abspath(target))
    if not base or base in (".", ".."):
        raise error(f"{what} {target!r}: not a file name")
    keep_mode = _check_target(target, overwrite, what, error)
    tmp: Optional[str] = None
    try:
        if make_dirs:
            os.makedirs(directory, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=".tmp", dir=directory)
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode if keep_mode is None else keep_mode)
        if allowed is not None and allowed.resolve(target, what=what, error=error) != target:
            raise error(f"{what} {target!r}: its directory changed while writing; nothing written")
        os.replace(tmp, target)
        tmp = None
        _fsync_dir(directory)
    except OSError as exc:
        raise error(f"{what} {target!r}: cannot write: {exc.strerror or exc}; nothing written") from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
    return target


def _fsync_dir(directory: str) -> None:
    """Make the rename durable; best effort (some file systems refuse a directory fsync)."""
    try:
        fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.EBADF, errno.ENOTSUP):
            raise
    finally:
        os.close(fd)


def split_dirs(value: Union[str, Sequence[str]]) -> Tuple[str, ...]:
    """Directories of a parameter: a list, or one string separated by ``os.pathsep`` (``:``)
    like ``ROS_PACKAGE_PATH``; ``~`` and ``$VAR`` expand; empty entries are dropped."""
    items = value.split(os.pathsep) if isinstance(value, str) else list(value)
    return tuple(os.path.expanduser(os.path.expandvars(str(v).strip())) for v in items if str(v).strip())
