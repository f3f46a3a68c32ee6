"""``file://`` and ``package://<package>/<path>`` resource URLs as file paths (mesh files).

A ROS package is found through rospkg when it is importable (the ROS installation's index),
else by scanning the directories of ``ROS_PACKAGE_PATH`` for a ``package.xml`` naming it. The
path inside the package may not leave the package directory. Only the URL is translated: the
caller's own file checks (regular file, size bound) still apply to the result.
"""
from __future__ import annotations

import os
import re
from typing import List, Optional, Type

__all__ = ["resolve_resource_path", "package_directory"]

#: How deep below a ROS_PACKAGE_PATH entry a package.xml is looked for.
SCAN_DEPTH = 4
_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")


def _scan(root: str, depth: int) -> List[str]:
    """Directories under ``root`` (to ``depth`` levels) holding a package.xml."""
    out: List[str] = []
    if not os.path.isdir(root):
        return out
    if os.path.isfile(os.path.join(root, "package.xml")):
        return [root]            # catkin does not look inside a package for more packages
    if depth == 0 or os.path.isfile(os.path.join(root, "CATKIN_IGNORE")):
        return out
    try:
        entries = sorted(os.scandir(root), key=lambda e: e.name)
    except OSError:
        return out
    for entry in entries:
        if entry.is_dir(follow_symlinks=False) and not entry.name.startswith("."):
            out += _scan(entry.path, depth - 1)
    return out


def _package_name(package_dir: str) -> Optional[str]:
    try:
        with open(os.path.join(package_dir, "package.xml"), encoding="utf-8") as fh:
            match = _NAME.search(fh.read(65536))
    except OSError:
        return None
    return match.group(1) if match else None


def package_directory(name: str, *, error: Type[Exception] = ValueError) -> str:
    """The directory of ROS package ``name`` (rospkg, else ROS_PACKAGE_PATH), or ``error`` naming it."""
    try:
        import rospkg  # the ROS installation's package index; optional
    except ImportError:
        rospkg = None
    if rospkg is not None:
        try:
            return rospkg.RosPack().get_path(name)
        except rospkg.ResourceNotFound:
            pass  # ROS_PACKAGE_PATH below may still know it (rospkg caches its index)
    searched = [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    for root in searched:
        for candidate in _scan(root, SCAN_DEPTH):
            if _package_name(candidate) == name:
                return candidate
    raise error(f"package://{name}/: unknown ROS package {name!r} (not found by rospkg nor on "
                f"ROS_PACKAGE_PATH={os.pathsep.join(searched) or '(empty)'})")


def resolve_resource_path(path: str, what: str = "path", *, error: Type[Exception] = ValueError) -> str:
    """A file path for ``path``: a plain path unchanged, ``file://<abs path>`` stripped, and
    ``package://<package>/<relative path>`` inside that package's directory."""
    if not isinstance(path, str) or not path:
        raise error(f"{what}: expected a file path or a file:// or package:// URL, got {path!r}")
    if path.startswith("file://"):
        rest = path[len("file://"):]
        if rest.startswith("localhost/"):
            rest = rest[len("localhost"):]
        if not rest.startswith("/"):
            raise error(f"{what} {path!r}: a file:// URL needs an absolute path (file:///dir/file.stl)")
        return rest
    if path.startswith("package://"):
        package, _, relative = path[len("package://"):].partition("/")
        if not package or not relative:
            raise error(f"{what} {path!r}: expected package://<package>/<path inside the package>")
        root = os.path.realpath(package_directory(package, error=error))
        full = os.path.realpath(os.path.join(root, relative))
        if os.path.commonpath([root, full]) != root:
            raise error(f"{what} {path!r}: the path leaves the package directory {root}")
        return full
    if re.match(r"^[A-Za-z][A-Za-z0-9+.-]*://", path):
        raise error(f"{what} {path!r}: unsupported URL scheme (use a file path, file:// or package://)")
    return path
