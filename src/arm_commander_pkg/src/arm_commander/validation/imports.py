"""``module:attr`` specs: how configs and parameters name Python factories and plug-ins."""
from __future__ import annotations

import importlib
import re
from typing import Any, Type

__all__ = ["is_import_spec", "import_spec"]

_SPEC = re.compile(r"[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*")


def is_import_spec(value: Any) -> bool:
    """Whether ``value`` reads like ``package.module:attr`` (a file path does not)."""
    return isinstance(value, str) and _SPEC.fullmatch(value) is not None


def import_spec(spec: str, what: str = "object", *, error: Type[Exception] = ValueError) -> Any:
    """The attribute named by ``spec`` (``module:attr``, attr may be dotted); ``error`` naming it."""
    if not is_import_spec(spec):
        raise error(f"{what} {spec!r}: expected 'package.module:attribute'")
    module_name, attr = spec.split(":", 1)
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise error(f"{what} {spec!r}: cannot import {module_name!r}: {exc}") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise error(f"{what} {spec!r}: {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    return obj
