"""Resource locations as ROS writes them (``package://``, ``file://``, package-relative paths),
resolved to local files without ROS: the packages are found on ``ROS_PACKAGE_PATH`` the way
rospack finds them (a folder holding a ``package.xml``, named by its ``<name>``; folders with a
``CATKIN_IGNORE`` and hidden folders are skipped; a package's sub-folders are not searched).

Accepted (:func:`resolve_resource`):

* ``file:///abs/path`` and ``file://localhost/abs/path``; an absolute path;
* ``package://<package>/<path inside it>``;
* a relative path: first as the published arm_commander did (each ``ROS_PACKAGE_PATH`` entry
  joined with it), then with its first component as a package name.

``http(s)://`` and other schemes are refused. Every error is a :class:`ResourcePathError`
naming the value.
"""
from __future__ import annotations

import os
import re
from typing import Dict, List, Optional, Sequence, Tuple

from arm_commander.validation.checks import short_repr

__all__ = ["ResourcePathError", "ros_package_path", "find_package", "resolve_resource"]

#: Depth of folders searched below each ROS_PACKAGE_PATH entry (workspaces nest packages a few deep).
MAX_DEPTH = 6
_MANIFEST_BYTES = 65536
_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")
_index_cache: Dict[Tuple[str, ...], Dict[str, str]] = {}


class ResourcePathError(ValueError):
    """A resource location that cannot be resolved to a local file; the message names it."""


def ros_package_path(search_path: Optional[Sequence[str]] = None) -> List[str]:
    """The folders packages are searched in: ``search_path`` or ``ROS_PACKAGE_PATH``'s entries."""
    if search_path is None:
        search_path = [p for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    return [os.path.abspath(p) for p in search_path if os.path.isdir(p)]


def _manifest_name(folder: str) -> str:
    try:
        with open(os.path.join(folder, "package.xml"), "rb") as f:
            text = f.read(_MANIFEST_BYTES).decode("utf-8", "replace")
    except OSError:
        return os.path.basename(folder)
    match = _NAME.search(text)
    return match.group(1) if match else os.path.basename(folder)


def _crawl(root: str, depth: int, index: Dict[str, str]) -> None:
    if os.path.isfile(os.path.join(root, "CATKIN_IGNORE")):
        return
    if os.path.isfile(os.path.join(root, "package.xml")):
        index.setdefault(_manifest_name(root), root)
        return
    if depth >= MAX_DEPTH:
        return
    try:
        entries = sorted(os.scandir(root), key=lambda e: e.name)
    except OSError:
        return
    for entry in entries:
        if entry.is_dir() and not entry.name.startswith("."):
            _crawl(entry.path, depth + 1, index)


def find_package(name: str, search_path: Optional[Sequence[str]] = None) -> Optional[str]:
    """The folder of package ``name`` (the first found along the search path), or None."""
    roots = tuple(ros_package_path(search_path))
    index = _index_cache.get(roots)
    if index is None or (name in index and not os.path.isdir(index[name])):
        index = {}
        for root in roots:
            _crawl(root, 0, index)
        _index_cache[roots] = index
    return index.get(name)


def _existing_file(path: str, value: str) -> str:
    if not os.path.isfile(path):
        raise ResourcePathError(f"{short_repr(value)}: no such file {path!r}")
    return path


def _relative(path: str, value: str, search_path: Optional[Sequence[str]]) -> str:
    for root in ros_package_path(search_path):
        candidate = os.path.join(root, path)
        if os.path.isfile(candidate):
            return candidate
    package, _, rest = path.partition("/")
    folder = find_package(package, search_path) if rest else None
    if folder is not None and os.path.isfile(os.path.join(folder, rest)):
        return os.path.join(folder, rest)
    raise ResourcePathError(f"{short_repr(value)}: no file found by prepending the ROS package path "
                            f"{ros_package_path(search_path)} or a package folder")


def resolve_resource(uri_or_path: str, search_path: Optional[Sequence[str]] = None) -> str:
    """The absolute local path of a resource location (see the module docstring)."""
    if not isinstance(uri_or_path, str):
        raise ResourcePathError(f"resource: expected a path or URI string, got {short_repr(uri_or_path)}")
    value = uri_or_path
    if value.startswith("file://localhost/"):
        path = value[len("file://localhost"):]
    elif value.startswith("file://"):
        path = value[len("file://"):]
    elif value.startswith("package://"):
        package, _, rest = value[len("package://"):].partition("/")
        folder = find_package(package, search_path) if package else None
        if folder is None:
            raise ResourcePathError(f"{short_repr(value)}: package {package!r} not found on the ROS package path "
                                    f"{ros_package_path(search_path)}")
        return _existing_file(os.path.join(folder, rest), value)
    elif value.startswith(("http://", "https://")):
        raise ResourcePathError(f"{short_repr(value)}: http and https resources are not supported")
    elif "://" in value:
        raise ResourcePathError(f"{short_repr(value)}: unsupported URI scheme")
    else:
        path = value
    if not path:
        raise ResourcePathError(f"{short_repr(value)}: empty path")
    if os.path.isabs(path):
        return path
    return _relative(path, value, search_path)
