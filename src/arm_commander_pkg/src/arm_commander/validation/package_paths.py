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

:func:`resolve_resource_path` is the stricter form the scene's mesh files use: a plain path is
left as it is (the caller's file checks apply), a ``package://`` path may not leave its package,
and the package is found through rospkg first when it is importable.
"""
from __future__ import annotations

import os
import re
from typing import Dict, List, Optional, Sequence, Tuple, Type

from arm_commander.validation.checks import short_repr

__all__ = ["ResourcePathError", "ros_package_path", "find_package", "resolve_resource",
           "package_directory", "resolve_resource_path"]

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


def package_directory(name: str, *, error: Type[Exception] = ValueError) -> str:
    """The directory of ROS package ``name`` (rospkg's index when importable, else
    ``ROS_PACKAGE_PATH``), or ``error`` naming it."""
    try:
        import rospkg  # the ROS installation's package index; optional
    except ImportError:
        rospkg = None
    if rospkg is not None:
        try:
            return str(rospkg.RosPack().get_path(name))
        except rospkg.ResourceNotFound:
            pass  # ROS_PACKAGE_PATH below may still know it (rospkg caches its index)
    folder = find_package(name)
    if folder is None:
        raise error(f"package://{name}/: unknown ROS package {name!r} (not found by rospkg nor on "
                    f"ROS_PACKAGE_PATH={os.pathsep.join(ros_package_path()) or '(empty)'})")
    return folder


def resolve_resource_path(path: str, what: str = "path", *, error: Type[Exception] = ValueError) -> str:
    """A file path for ``path``: a plain path unchanged, ``file://<abs path>`` stripped, and
    ``package://<package>/<relative path>`` inside that package's directory (never outside it)."""
    if not isinstance(path, str) or not path:
        raise error(f"{what}: expected a file path or a file:// or package:// URL, got {short_repr(path)}")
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
