"""The published ``arm_commander.tools.rospkg_tools``: resource URIs to local paths and file URIs.

:class:`PackageFile` keeps the published class and method names (called on the class:
``PackageFile.resolve_to_path(uri)``); the work is the kernel's
:func:`arm_commander.validation.package_paths.resolve_resource`, which finds packages on
``ROS_PACKAGE_PATH`` without ROS.

Deliberate differences: ``package://name/...`` resolves the package by its name (the published
joined each ROS package path entry with ``name/...``, which finds only packages whose folder is
named as the package and sits directly in an entry; that search is still tried first for
relative paths); errors are :class:`~arm_commander.validation.package_paths.ResourcePathError`
(a ValueError) naming the value, where the published raised a bare Exception.
"""
from __future__ import annotations

from typing import Optional, Sequence

from arm_commander.validation.package_paths import ResourcePathError, resolve_resource

__all__ = ["PackageFile", "ResourcePathError"]


class PackageFile:
    """Conversions of a ``file://`` / ``package://`` URI or a path (absolute or package relative)."""

    @staticmethod
    def resolve_to_file_uri(uri_or_path: str, search_path: Optional[Sequence[str]] = None) -> str:
        """``file://`` + the absolute local path of ``uri_or_path``."""
        if uri_or_path is None:
            raise ResourcePathError("resolve_to_file_uri: uri_or_path is None")
        return "file://" + resolve_resource(uri_or_path, search_path)

    @staticmethod
    def resolve_to_file_or_http_uri(uri_or_path: str, search_path: Optional[Sequence[str]] = None) -> str:
        """An ``http(s)://`` URI unchanged, anything else as :meth:`resolve_to_file_uri`."""
        if isinstance(uri_or_path, str) and uri_or_path.startswith(("http://", "https://")):
            return uri_or_path
        return PackageFile.resolve_to_file_uri(uri_or_path, search_path)

    @staticmethod
    def resolve_to_path(uri_or_path: str, search_path: Optional[Sequence[str]] = None) -> str:
        """The absolute local path of ``uri_or_path``."""
        if uri_or_path is None:
            raise ResourcePathError("resolve_to_path: uri_or_path is None")
        return resolve_resource(uri_or_path, search_path)
