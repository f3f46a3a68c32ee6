"""The published task_trees constructor signatures, accepted by our behaviours (migration aid).

A behaviour class may declare, in its own body,

* ``published_aliases = {"target_xyz": "position", ...}``: published keyword -> ours;
* ``published_positional = ("arm_commander", "scene", "target_xyz", ...)``: the published
  positional parameters after ``(name, condition_fn, condition_policy)``, by their published names.

`install(cls)` (called for every ConditionalBehaviour subclass) wraps the ``__init__`` (its own or
the inherited one) of a class that declares either, so that a published construction line works unchanged:
``DoMoveXYZ('down', True, None, gc, scene, ['positions.low', f])`` or
``DoMoveXYZ('down', condition_policy=..., arm_commander=gc, target_xyz=...)``. Aliases are
inherited (merged along the MRO); the positional order belongs to the class that declares it,
so a subclass with a signature of its own is never reinterpreted. Giving a value twice (the
published and our keyword, or positionally and by keyword) is a TypeError naming both.

It also checks the published hook names (`check_hooks`): ``update_if_true`` is honoured on
plain conditional behaviours; on commander behaviours it never ran in the published package
either, so defining it there is a TypeError naming ``update_when_ready``.
"""
from __future__ import annotations

import functools
from typing import Any, Callable

_WRAPPED = "__published_signature__"
FIXED_POSITIONAL = 3   # name, condition_fn, policy: the same order in both packages


def aliases_of(cls: type) -> dict[str, str]:
    """The published -> our keyword table of `cls`, merged along its MRO (subclass wins)."""
    merged: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        merged.update(klass.__dict__.get("published_aliases", {}) or {})
    return merged


def translate(cls: type, args: tuple, kwargs: dict) -> tuple[tuple, dict]:
    """The arguments of a published construction of `cls` in our names (new tuple and dict)."""
    kwargs = dict(kwargs)
    positional = cls.__dict__.get("published_positional")
    if positional is not None and len(args) > FIXED_POSITIONAL:
        extra = args[FIXED_POSITIONAL:]
        if len(extra) > len(positional):
            raise TypeError(f"{cls.__name__}() takes at most {FIXED_POSITIONAL + len(positional)} positional "
                            f"arguments (name, condition_fn, condition_policy, {', '.join(positional)}), "
                            f"got {len(args)}")
        for published_name, value in zip(positional, extra, strict=False):
            if published_name in kwargs:
                raise TypeError(f"{cls.__name__}() got multiple values for '{published_name}'")
            kwargs[published_name] = value
        args = args[:FIXED_POSITIONAL]
    for published_name, ours in aliases_of(cls).items():
        if published_name in kwargs:
            if ours in kwargs:
                raise TypeError(f"{cls.__name__}() got '{published_name}' (the published name) and '{ours}' "
                                f"(ours) for the same parameter: give one")
            kwargs[ours] = kwargs.pop(published_name)
    return args, kwargs


def install(cls: type) -> None:
    """Wrap ``cls.__init__`` if `cls` declares a published signature in its own body."""
    declares = "published_aliases" in cls.__dict__ or "published_positional" in cls.__dict__
    if not declares or getattr(cls.__dict__.get("__init__"), _WRAPPED, None) is cls:
        return
    init = cls.__dict__.get("__init__", cls.__init__)  # type: ignore[misc]  # none of its own: the inherited one

    @functools.wraps(init)
    def __init__(self: Any, *args: Any, **kwargs: Any) -> None:
        args, kwargs = translate(cls, args, kwargs)
        init(self, *args, **kwargs)

    setattr(__init__, _WRAPPED, cls)
    cls.__init__ = __init__  # type: ignore[misc]


def check_hooks(cls: type, *, commander: Callable[[type], bool]) -> None:
    """Refuse hook combinations that would silently not run (see the module text)."""
    if "update_if_true" not in cls.__dict__:
        return
    if commander(cls):
        raise TypeError(f"{cls.__name__}.update_if_true() would never run: a commander behaviour issues its "
                        f"command in update_when_ready() (as in the published ConditionalCommanderBehaviour)")
    if "update_when_satisfied" in cls.__dict__:
        raise TypeError(f"{cls.__name__} defines both update_if_true() (the published name) and "
                        f"update_when_satisfied() (ours): define one")
