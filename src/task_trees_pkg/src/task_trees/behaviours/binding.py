"""Build-time and tick-tock-time binding of behaviour parameters (report sections 2.5 and 5.5).

A target parameter of a behaviour is one of

* a constant (`'home'`, `[0.5, 0.0, None]`): build-time binding;
* a logical name (a `str`) resolved through the task scene model when the behaviour runs;
* a function of no arguments, called when the behaviour runs (tick-tock-time binding); it may
  return a constant or a logical name.

Nothing is cached across runs: every activation resolves afresh, and partial targets (`None`
components) are completed from the current values at that moment into a *new* list.
"""
from __future__ import annotations

import math
from numbers import Real
from typing import Any, Callable, Iterable, Optional, Sequence

from task_trees.behaviours.conditions import callable_name


def is_function(value: Any) -> bool:
    """True for a tick-time bound parameter (a callable that is not a class or a string)."""
    return callable(value) and not isinstance(value, (str, bytes, type))


def evaluate(value: Any) -> Any:
    """The value of a parameter now: the function's result, or the constant itself."""
    return value() if is_function(value) else value


def describe(value: Any) -> str:
    """Readable text of a parameter for tables: `f()` for functions, repr otherwise."""
    if is_function(value):
        return f"{callable_name(value)}()"
    return repr(value)


def _is_number(x: Any) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool) and math.isfinite(float(x))


def _lengths_text(lengths: Sequence[int]) -> str:
    if isinstance(lengths, range) and len(lengths) > 2:
        return f"{lengths[0]} to {lengths[-1]}"
    return " or ".join(map(str, lengths))


def float_list(value: Any, lengths: Iterable[int], what: str, *, allow_none: bool = True) -> list[Optional[float]]:
    """A new list of floats (None kept where allowed) from a sequence of numbers; raises
    ValueError naming `what` and the value when the shape or an element is wrong."""
    if not isinstance(lengths, range):
        lengths = tuple(lengths)
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence,)) and not hasattr(value, "tolist"):
        raise ValueError(f"{what}: expected a list of {_lengths_text(lengths)} numbers, got {value!r}")
    items = list(value.tolist() if hasattr(value, "tolist") else value)
    if len(items) not in lengths:
        raise ValueError(f"{what}: expected {_lengths_text(lengths)} values, got {len(items)}: {value!r}")
    result: list[Optional[float]] = []
    for i, x in enumerate(items):
        if x is None:
            if not allow_none:
                raise ValueError(f"{what}[{i}]: None is not allowed here (in {value!r})")
            result.append(None)
        elif _is_number(x):
            result.append(float(x))
        else:
            raise ValueError(f"{what}[{i}]: expected a finite number{' or None' if allow_none else ''}, "
                             f"got {x!r} (in {value!r})")
    return result


def fill_none(values: Sequence[Optional[float]], current: Sequence[float], what: str) -> list[float]:
    """A new list: `values` with each None replaced by the same component of `current`."""
    if len(current) < len(values):
        raise ValueError(f"{what}: the current value {list(current)!r} has fewer than {len(values)} components")
    return [float(current[i]) if v is None else float(v) for i, v in enumerate(values)]


def resolve(value: Any, lookup: Optional[Callable[[str], Any]], what: str) -> Any:
    """Evaluate a parameter and resolve a logical name through `lookup` (e.g. scene.position)."""
    value = evaluate(value)
    if isinstance(value, str):
        if lookup is None:
            raise ValueError(f"{what}: logical name {value!r} given but there is nothing to resolve it with")
        return lookup(value)
    return value


# -- compositional (merged) targets: the published task_trees form ------------------------------
MAX_REFERENCE_DEPTH = 8   # a logical name may name another (scene key 'rotation: rotations.alpha')


def is_vector(value: Any, length: int) -> bool:
    """True for a list/tuple of `length` items, each a number or None (a partial physical target)."""
    return (isinstance(value, (list, tuple)) and len(value) == length
            and all(x is None or (isinstance(x, Real) and not isinstance(x, bool)) for x in value))


def _items(target: Any, length: int) -> list:
    """The items of a composite: a single vector, name or function is a composite of one."""
    if isinstance(target, (list, tuple)) and not is_vector(target, length):
        if not target:
            raise ValueError("an empty composite target")
        return list(target)
    return [target]


def physical(item: Any, lookup: Optional[Callable[[str], Any]], length: int, what: str) -> list[Optional[float]]:
    """One composite item as a new vector: a function is called, a logical name is looked up
    (a name that resolves to another name is followed, at most MAX_REFERENCE_DEPTH times)."""
    value = evaluate(item)
    seen: list[str] = []
    while isinstance(value, str):
        if lookup is None:
            raise ValueError(f"{what}: logical name {value!r} given but there is no scene to resolve it with")
        if value in seen or len(seen) >= MAX_REFERENCE_DEPTH:
            raise ValueError(f"{what}: logical names refer to each other without end: {' -> '.join(seen + [value])}")
        seen.append(value)
        value = lookup(value)
    return float_list(value, (length,), what)


def compose(target: Any, lookup: Optional[Callable[[str], Any]], length: int, what: str,
            default: Optional[Sequence[Optional[float]]] = None) -> list[Optional[float]]:
    """Resolve a compositional target at tick time (the published `compute_physical_target`).

    `target` is a vector ([x, None, z]), a logical name, a function returning either, or a list
    of these, e.g. ``['positions.default_z', random_xy]``. Each item is resolved; every
    component is taken from the first item that gives it (not None), then from `default`.
    Components nobody gives stay None. Returns a new list.
    """
    target = evaluate(target)
    items = _items(target, length)
    if default is not None:
        items.append(list(default))
    merged: list[Optional[float]] = [None] * length
    for i, item in enumerate(items):
        vector = physical(item, lookup, length, what if len(items) == 1 else f"{what}[{i}]")
        merged = [m if m is not None else v for m, v in zip(merged, vector, strict=True)]
    return merged


def check_composite(value: Any, length: int, what: str) -> None:
    """Construction-time check of a compositional target: constant vectors must be well formed,
    names and functions are resolved later; anything else is a ValueError naming it."""
    if value is None:
        raise ValueError(f"{what}: a target is required")
    if isinstance(value, (list, tuple)) and not is_vector(value, length) and value and all(
            isinstance(v, (list, tuple, str)) or is_function(v) for v in value):
        for i, item in enumerate(value):
            if isinstance(item, (list, tuple)):
                float_list(item, (length,), f"{what}[{i}]")
        return
    if not isinstance(value, str) and not is_function(value):
        float_list(value, (length,), what)
