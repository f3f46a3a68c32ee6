"""JSON text from outside (a goal's parameters, a service's string) parsed within documented bounds.

``json.loads`` alone is not safe on untrusted text: nesting of a few thousand brackets raises
RecursionError, an integer of more than 4,300 digits raises ValueError (Python's int-string
limit), and a megabyte-sized text costs its parse and its echo. :func:`parse_json` checks the
size in bytes and the nesting depth *before* parsing (one linear scan, no recursion) and the
digit count of every integer *while* parsing (json's ``parse_int`` hook gets the digits before
they become an int); it refuses NaN and Infinity (not JSON) and numbers that overflow a float.
Every refusal is ``error`` naming the bound it broke, never a RecursionError or ValueError from
deep inside the parser.
"""
from __future__ import annotations

import json
import math
import re
from typing import Any, Type

from arm_commander.validation.checks import short_repr

__all__ = ["MAX_JSON_BYTES", "MAX_JSON_DEPTH", "MAX_JSON_INT_DIGITS", "parse_json", "json_depth"]

#: Longest JSON text accepted, in UTF-8 bytes (64 KiB: far above any task's parameters).
MAX_JSON_BYTES = 65536
#: Deepest nesting of arrays/objects (32 levels; json.loads fails near 1,000).
MAX_JSON_DEPTH = 32
#: Most digits of one integer (a 64-bit integer has at most 20; Python refuses 4,300).
MAX_JSON_INT_DIGITS = 100

# A JSON string literal (escapes included), removed before counting brackets.
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_BRACKET = re.compile(r"[\[\]{}]")


def json_depth(text: str) -> int:
    """Deepest bracket nesting of ``text`` (brackets inside strings ignored), without parsing."""
    depth = deepest = 0
    for match in _BRACKET.finditer(_STRING.sub('""', text)):
        if match.group() in "[{":
            depth += 1
            deepest = max(deepest, depth)
        else:
            depth = max(0, depth - 1)
    return deepest


def parse_json(text: str, name: str, *, error: Type[Exception] = ValueError, max_bytes: int = MAX_JSON_BYTES,
               max_depth: int = MAX_JSON_DEPTH, max_int_digits: int = MAX_JSON_INT_DIGITS) -> Any:
    """The value of the JSON ``text``, or ``error`` naming ``name``, the bound and (cut) the text."""
    if not isinstance(text, str):
        raise error(f"{name}: expected JSON text, got {short_repr(text)}")
    size = len(text.encode("utf-8", errors="surrogatepass"))
    if size > max_bytes:
        raise error(f"{name}: {size} bytes of JSON, more than the maximum of {max_bytes} bytes")
    depth = json_depth(text)
    if depth > max_depth:
        raise error(f"{name}: JSON nested {depth} levels deep, more than the maximum of {max_depth} levels")

    def parse_int(digits: str) -> int:
        count = len(digits.lstrip("-"))
        if count > max_int_digits:
            raise error(f"{name}: an integer of {count} digits, more than the maximum of {max_int_digits} "
                        f"digits: {short_repr(digits, 40)}")
        return int(digits)

    def parse_float(literal: str) -> float:
        value = float(literal)
        if not math.isfinite(value):
            raise error(f"{name}: the number {short_repr(literal, 40)} is out of range")
        return value

    def parse_constant(constant: str) -> Any:
        raise error(f"{name}: {constant} is not a JSON number")

    try:
        return json.loads(text, parse_int=parse_int, parse_float=parse_float, parse_constant=parse_constant)
    except json.JSONDecodeError as exc:
        start = max(0, exc.pos - 20)
        raise error(f"malformed {name}: {exc.msg} at line {exc.lineno} column {exc.colno} "
                    f"(near {text[start:exc.pos + 20]!r}) in {short_repr(text)}") from None
    except RecursionError:  # the depth scan makes this unreachable; kept so that it never escapes
        raise error(f"{name}: JSON nested too deeply") from None
