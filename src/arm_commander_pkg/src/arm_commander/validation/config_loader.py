"""One config loader for every typed configuration of the workspace (driver parameters, robot
configs, cell descriptions, task scenes): dataclasses describe the format, this module reads
it.

A config class is a plain dataclass. Field types drive the conversion (``bool``, ``int``,
``float``, ``str``, ``Optional[X]``, ``Tuple[X, ...]``/fixed tuples, ``List[X]``,
``Dict[str, X]``, nested dataclasses, ``Enum``, ``Literal[...]``, ``Any``); field metadata
made by :func:`spec` adds bounds. A class may define ``check(self)`` raising ``ValueError`` for
rules across fields; its message is reported with the file and key path like every other
error.

Every error is a :class:`ConfigError` (or the caller's subclass) whose text starts with the
source (file name) and the key path, e.g.
``config/robot.yaml: joints.names[2]: expected a string, got 5``.
"""
from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from pathlib import Path
from typing import Any, Mapping, Optional, Type, TypeVar, Union

import yaml

from arm_commander.validation.checks import is_number, short_repr
from arm_commander.validation.safe_files import read_regular_bytes

__all__ = ["ConfigError", "spec", "from_mapping", "read_yaml_file", "load_yaml", "key_path"]

T = TypeVar("T")


class ConfigError(ValueError):
    """A config file or mapping that cannot be used; the message names the source and key path."""


def spec(default: Any = dataclasses.MISSING, *, default_factory: Any = dataclasses.MISSING,
         positive: bool = False, non_negative: bool = False, minimum: Optional[float] = None,
         maximum: Optional[float] = None, unit_interval: bool = False, non_empty: bool = False,
         key: Optional[str] = None, doc: str = "") -> Any:
    """A dataclass field with checks for the loader.

    ``positive``/``non_negative``/``minimum``/``maximum``/``unit_interval`` apply to a number
    and to every number of a tuple or list; ``non_empty`` to strings, lists and mappings;
    ``key`` is the YAML key when it differs from the field name.
    """
    meta = {"positive": positive, "non_negative": non_negative, "minimum": minimum,
            "maximum": maximum, "unit_interval": unit_interval, "non_empty": non_empty,
            "key": key, "doc": doc}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def key_path(prefix: str, key: Union[str, int]) -> str:
    """``prefix.key`` (or ``prefix[key]`` for an index)."""
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else str(key)


class _Ctx:
    def __init__(self, source: str, error: Type[Exception]):
        self.source = source
        self.error = error

    def fail(self, path: str, message: str) -> Exception:
        return self.error(f"{self.source}: {path or '(top level)'}: {message}")


def from_mapping(cls: Type[T], data: Any, *, source: str = "<dict>", path: str = "",
                 error: Type[Exception] = ConfigError) -> T:
    """An instance of the dataclass ``cls`` from ``data`` (a mapping, e.g. parsed YAML).

    Unknown keys, missing required keys, wrong types and values outside a field's bounds raise
    ``error`` naming ``source`` and the key path. Missing optional keys take the field default.
    """
    return _build(cls, data, path, _Ctx(source, error))


def _build(cls: Any, data: Any, path: str, ctx: _Ctx) -> Any:
    if not isinstance(data, Mapping):
        raise ctx.fail(path, f"expected a mapping, got {short_repr(data)}")
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if f.init]
    by_key = {(f.metadata.get("key") or f.name): f for f in fields}
    unknown = sorted(str(k) for k in data if k not in by_key)
    if unknown:
        raise ctx.fail(path, f"unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(by_key))})")
    values = {}
    for key, f in by_key.items():
        where = key_path(path, key)
        if key in data:
            values[f.name] = _convert(data[key], hints[f.name], where, ctx, f.metadata)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ctx.fail(where, "missing required key")
    try:
        obj = cls(**values)
        check = getattr(obj, "check", None)
        if callable(check):
            check()
    except ConfigError:
        raise
    except (ValueError, TypeError) as exc:
        raise ctx.fail(path, str(exc)) from None
    return obj


def _convert(value: Any, tp: Any, where: str, ctx: _Ctx, meta: Mapping[str, Any]) -> Any:
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if origin in (Union, types.UnionType):
        return _union(value, typing.get_args(tp), where, ctx, meta)
    if origin is typing.Literal:
        if value not in typing.get_args(tp):
            raise ctx.fail(where, f"expected one of {list(typing.get_args(tp))}, got {short_repr(value)}")
        return value
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, where, ctx)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return _enum(value, tp, where, ctx)
    if tp in (bool, int, float, str):
        return _scalar(value, tp, where, ctx, meta)
    if origin in (tuple, list):
        return _sequence(value, origin, typing.get_args(tp), where, ctx, meta)
    if origin in (dict, Mapping, typing.Mapping) or tp is dict:
        return _mapping(value, typing.get_args(tp), where, ctx, meta)
    raise ctx.fail(where, f"unsupported field type {tp!r}")  # a mistake in the config class


def _union(value: Any, args: tuple, where: str, ctx: _Ctx, meta: Mapping[str, Any]) -> Any:
    if value is None and type(None) in args:
        return None
    rest = [a for a in args if a is not type(None)]
    if len(rest) == 1:
        return _convert(value, rest[0], where, ctx, meta)
    for a in rest:
        try:
            return _convert(value, a, where, ctx, meta)
        except ctx.error:
            continue
    raise ctx.fail(where, f"expected one of {rest}, got {short_repr(value)}")


def _scalar(value: Any, tp: type, where: str, ctx: _Ctx, meta: Mapping[str, Any]) -> Any:
    if tp is bool:
        if not isinstance(value, bool):
            raise ctx.fail(where, f"expected true or false, got {short_repr(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ctx.fail(where, f"expected an integer, got {short_repr(value)}")
        return int(_bounded(value, where, ctx, meta))
    if tp is float:
        return _bounded(_number(value, where, ctx), where, ctx, meta)
    if not isinstance(value, str):
        raise ctx.fail(where, f"expected a string, got {short_repr(value)}")
    if meta.get("non_empty") and not value:
        raise ctx.fail(where, "must not be empty")
    return value


def _mapping(value: Any, args: tuple, where: str, ctx: _Ctx, meta: Mapping[str, Any]) -> dict:
    if not isinstance(value, Mapping):
        raise ctx.fail(where, f"expected a mapping, got {short_repr(value)}")
    if meta.get("non_empty") and not value:
        raise ctx.fail(where, "must not be empty")
    vt = args[1] if len(args) == 2 else Any
    return {str(k): _convert(v, vt, key_path(where, str(k)), ctx, meta) for k, v in value.items()}


def _sequence(value: Any, origin: Any, args: tuple, where: str, ctx: _Ctx, meta: Mapping[str, Any]) -> Any:
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise ctx.fail(where, f"expected a list, got {short_repr(value)}")
    if meta.get("non_empty") and not value:
        raise ctx.fail(where, "must not be empty")
    if origin is tuple and args and args[-1] is not Ellipsis:
        if len(value) != len(args):
            raise ctx.fail(where, f"expected {len(args)} values, got {short_repr(value)}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_convert(v, a, key_path(where, i), ctx, meta) for i, (v, a) in pairs)
    et = args[0] if args else Any
    items = [_convert(v, et, key_path(where, i), ctx, meta) for i, v in enumerate(value)]
    return tuple(items) if origin is tuple else items


def _enum(value: Any, tp: Type[enum.Enum], where: str, ctx: _Ctx) -> enum.Enum:
    for member in tp:
        if value == member.value or (isinstance(value, str) and value.lower() == member.name.lower()):
            return member
    raise ctx.fail(where, f"expected one of {[m.value for m in tp]}, got {short_repr(value)}")


def _number(value: Any, where: str, ctx: _Ctx) -> float:
    if not is_number(value):
        raise ctx.fail(where, f"expected a number, got {short_repr(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ctx.fail(where, f"expected a finite number, got {short_repr(value)}")
    return v


def _bounded(v: float, where: str, ctx: _Ctx, meta: Mapping[str, Any]) -> float:
    if meta.get("positive") and not v > 0:
        raise ctx.fail(where, f"must be > 0, got {v!r}")
    if meta.get("non_negative") and not v >= 0:
        raise ctx.fail(where, f"must be >= 0, got {v!r}")
    if meta.get("unit_interval") and not 0.0 <= v <= 1.0:
        raise ctx.fail(where, f"must be in [0, 1], got {v!r}")
    lo, hi = meta.get("minimum"), meta.get("maximum")
    if lo is not None and v < lo:
        raise ctx.fail(where, f"must be >= {lo!r}, got {v!r}")
    if hi is not None and v > hi:
        raise ctx.fail(where, f"must be <= {hi!r}, got {v!r}")
    return v


#: Largest config file read (a YAML config is a few kB; a bigger file is a mistake).
MAX_CONFIG_BYTES = 16 * 1024 * 1024


def read_yaml_file(path: Union[str, Path], *, error: Type[Exception] = ConfigError, what: str = "config") -> Any:
    """The parsed YAML of a regular file at ``path``.

    Refuses FIFOs, devices and directories (a read from a FIFO would block), files over
    :data:`MAX_CONFIG_BYTES`, unreadable files and malformed YAML, with ``error`` naming the
    path as given.
    """
    source = str(path)
    raw = read_regular_bytes(source, max_bytes=MAX_CONFIG_BYTES, what=what, error=error)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{source}: cannot read {what}: {exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{source}: malformed YAML: {exc}") from None


def load_yaml(cls: Type[T], path: Union[str, Path], *, error: Type[Exception] = ConfigError) -> T:
    """``from_mapping(cls, <the YAML at path>)`` with the path as the source of every error."""
    data = read_yaml_file(path, error=error)
    return from_mapping(cls, data, source=str(path), error=error)
