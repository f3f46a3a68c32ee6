"""Checks of user input that every layer shares: finite numbers, vectors, names.

Every check returns the clean value or raises ``error`` (``ValueError`` by default, or any
subclass the caller's layer uses, e.g. ``InvalidInputError`` or ``TargetError``) with a message
that names the argument and echoes the bad value, cut to a readable length.
"""
from __future__ import annotations

import math
import numbers
from typing import Any, Iterable, Optional, Sequence, Tuple, Type

import numpy as np

__all__ = ["short_repr", "short_text", "is_number", "finite_float", "optional_float", "finite_vector",
           "finite_matrix", "is_sequence", "check_name", "unique_names", "rgba_colour"]

#: Longest echo of a bad value in an error message (a 1M-element list must not become a 5 MB text).
ECHO_LIMIT = 200


def short_repr(value: Any, limit: int = ECHO_LIMIT) -> str:
    """``repr(value)`` cut to ``limit`` characters (with the total length when cut)."""
    if isinstance(value, np.ndarray) and value.size > 64:
        text = f"array(shape={value.shape}, dtype={value.dtype})"
    else:
        text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


#: Longest reason text a rejection or error reply carries (a message naming values cut by short_repr).
TEXT_LIMIT = 1000


def short_text(text: Any, limit: int = TEXT_LIMIT) -> str:
    """``str(text)`` cut to ``limit`` characters (with the total length when cut): for reasons that
    are already messages (no quotes added, unlike :func:`short_repr`)."""
    text = str(text)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def is_number(value: Any) -> bool:
    """True for real numbers (Python, numpy), False for bool and everything else."""
    return not isinstance(value, bool) and isinstance(value, (numbers.Real, np.floating, np.integer))


def is_sequence(value: Any) -> bool:
    """True for lists, tuples and numpy arrays (not for strings or bytes)."""
    return isinstance(value, (list, tuple, np.ndarray)) and not isinstance(value, (str, bytes))


def finite_float(value: Any, name: str, *, error: Type[Exception] = ValueError,
                 positive: bool = False, non_negative: bool = False,
                 minimum: Optional[float] = None, maximum: Optional[float] = None) -> float:
    """``value`` as a finite float within the given bounds, or ``error`` naming ``name``.

    Bools are refused (``True`` is not a speed). ``minimum``/``maximum`` are inclusive.
    """
    if not is_number(value):
        raise error(f"{name}: expected a number, got {short_repr(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise error(f"{name}: expected a finite number, got {short_repr(value)}")
    if positive and v <= 0.0:
        raise error(f"{name}: must be > 0, got {v:g}")
    if non_negative and v < 0.0:
        raise error(f"{name}: must be >= 0, got {v:g}")
    if minimum is not None and v < minimum:
        raise error(f"{name}: must be >= {minimum:g}, got {v:g}")
    if maximum is not None and v > maximum:
        raise error(f"{name}: must be <= {maximum:g}, got {v:g}")
    return v


def optional_float(value: Any, name: str, *, error: Type[Exception] = ValueError, **bounds: Any) -> Optional[float]:
    """None stays None; anything else goes through :func:`finite_float`."""
    return None if value is None else finite_float(value, name, error=error, **bounds)


def finite_vector(value: Any, length: Optional[int], name: str, *,
                  error: Type[Exception] = ValueError, what: str = "numbers") -> np.ndarray:
    """``value`` as a 1-D float array of ``length`` finite entries (any length when None)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise error(f"{name}: expected {length if length is not None else 'a list of'} {what}, "
                    f"got {short_repr(value)}")
    # Element by element: np.asarray(dtype=float) would take True for 1.0 and "2" for 2.0.
    if isinstance(value, np.ndarray):
        ok = value.dtype.kind in "fiu"
    else:
        ok = is_sequence(value) and all(is_number(v) for v in value)
    try:
        if not ok:
            raise TypeError("not numbers")
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{name}: expected {length if length is not None else 'a list of'} {what}, "
                    f"got {short_repr(value)}") from None
    if arr.ndim != 1 or (length is not None and arr.shape[0] != length):
        raise error(f"{name}: expected {length if length is not None else 'a list of'} {what}, "
                    f"got {short_repr(value)}")
    if not np.all(np.isfinite(arr)):
        raise error(f"{name}: expected finite numbers, got {short_repr(value)}")
    return arr


def rgba_colour(value: Any, name: str = "rgba", *, error: Type[Exception] = ValueError
                ) -> Optional[Tuple[float, float, float, float]]:
    """A display colour: None stays None, else 4 finite numbers (red, green, blue, alpha) each
    in [0, 1] as a tuple, or ``error`` naming ``name`` and the value."""
    if value is None:
        return None
    arr = finite_vector(value, 4, name, error=error, what="numbers [r, g, b, a]")
    if np.any(arr < 0.0) or np.any(arr > 1.0):
        raise error(f"{name}: every component of [r, g, b, a] must be in [0, 1], got {short_repr(value)}")
    return (float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3]))


def finite_matrix(value: Any, shape: Tuple[Optional[int], Optional[int]], name: str, *,
                  error: Type[Exception] = ValueError, min_rows: int = 0,
                  labels: Tuple[str, str] = ("row", "column")) -> np.ndarray:
    """``value`` as a 2-D float array of finite entries, e.g. a path of joint configurations.

    ``shape`` is (rows, columns), None meaning any number along that axis (at least
    ``min_rows`` rows). Entries are checked as in :func:`finite_vector` (no bools, no numeric
    strings). The first non-finite entry is named by its position, with ``labels`` for the axes
    (e.g. ``("waypoint", "joint")``).
    """
    rows, cols = shape
    wanted = f"({'m' if rows is None else rows} x {'n' if cols is None else cols})"
    if isinstance(value, np.ndarray) and value.dtype.kind != "O":
        ok = value.dtype.kind in "fiu"
    else:
        ok = is_sequence(value) and all(is_sequence(row) and all(is_number(v) for v in row) for row in value)
    try:
        if not ok:
            raise TypeError("not numbers")
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # ValueError: ragged rows
        raise error(f"{name}: not a numeric {wanted} array: {short_repr(value)}") from None
    if arr.ndim != 2 or (rows is not None and arr.shape[0] != rows) or \
            (cols is not None and arr.shape[1] != cols) or arr.shape[0] < min_rows:
        least = f" with m >= {min_rows}" if min_rows and rows is None else ""
        raise error(f"{name}: expected an {wanted} array{least}, got shape {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if len(bad):
        i, j = bad[0]
        raise error(f"{name}: {labels[0]} {i} {labels[1]} {j} is {arr[i, j]} ({len(bad)} non-finite value(s))")
    return arr


def check_name(value: Any, name: str, *, error: Type[Exception] = ValueError,
               known: Optional[Iterable[str]] = None, max_length: int = 256) -> str:
    """A non-empty string (of at most ``max_length`` characters), optionally one of ``known``."""
    if not isinstance(value, str) or not value.strip():
        raise error(f"{name}: expected a non-empty string, got {short_repr(value)}")
    if len(value) > max_length:
        raise error(f"{name}: longer than {max_length} characters: {short_repr(value)}")
    if known is not None:
        known = list(known)
        if value not in known:
            shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            raise error(f"{name}: unknown name {short_repr(value)} (known: {shown})")
    return value


def unique_names(values: Sequence[Any], name: str, *, error: Type[Exception] = ValueError,
                 known: Optional[Iterable[str]] = None) -> list[str]:
    """A list of distinct non-empty names (each one of ``known`` when given).

    Raises ``error`` naming the first duplicate: a joint named twice in one command must never
    reach the driver with "the last value wins".
    """
    if not is_sequence(values):
        raise error(f"{name}: expected a list of names, got {short_repr(values)}")
    known_list = list(known) if known is not None else None
    out: list[str] = []
    seen: set[str] = set()
    for i, v in enumerate(values):
        n = check_name(v, f"{name}[{i}]", error=error, known=known_list)
        if n in seen:
            raise error(f"{name}: {n!r} is named more than once")
        seen.add(n)
        out.append(n)
    return out
