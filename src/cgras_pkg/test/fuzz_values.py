"""Bad values for the fuzz rostest, by class, and a seeded picker.

Every value here is invalid wherever it is used as a target: numbers are non-finite or far
beyond any joint limit or reach (never a plain small number, which could be a valid target and
move the arm), names are unknown (never a real one), lists have the wrong length or are huge.
"""
from __future__ import annotations

import json
import math
import random
from typing import Any, List, Sequence, Tuple

NAN = float("nan")
INF = float("inf")

#: Never a valid target value (a joint position, a coordinate, a twist component).
BAD_NUMBERS: Tuple[float, ...] = (NAN, INF, -INF, 1e6, -1e6, 1e300, -1e300)
#: Never a valid orientation value (rpy wraps, so only non-finite ones).
BAD_ANGLES: Tuple[float, ...] = (NAN, INF, -INF)
#: Bad scalings, durations, tolerances, steps: negative, non-finite, absurd.
BAD_PARAMETERS: Tuple[float, ...] = (-1.0, -1e-9, NAN, INF, -INF, 1e9, 1e300, -1e300)
#: Bad enumeration codes for a uint8 field.
BAD_CODES_U8: Tuple[int, ...] = (9, 42, 99, 200, 255)

HUGE_STRING = "x" * 1_000_000


def unknown_names(tag: str) -> List[str]:
    """Names that exist nowhere, of several shapes."""
    return [f"fuzz_no_such_{tag}", f"{tag}\u00e9\u4e2d\u6587", f"../../{tag}", f"{tag} with spaces",
            "x" * 5000, f"{tag}\n{{}}", f"/{tag}/", "*", f"{tag}\x7f"]


def bad_quaternions() -> List[Tuple[float, float, float, float]]:
    """Quaternions no rotation has: zero, non-finite, far from unit length."""
    return [(0.0, 0.0, 0.0, 0.0), (NAN, 0.0, 0.0, 1.0), (0.0, INF, 0.0, 1.0), (1e300, 1e300, 0.0, 0.0),
            (0.0, 0.0, 0.0, -INF), (1e-300, 0.0, 0.0, 0.0)]


def bad_json_texts() -> List[str]:
    """Texts that are not a JSON object or are hostile ones."""
    return ['{"a": 1,', "[1, 2]", "null", "42", '"text"', "{'single': 'quotes'}", "{\"a\": NaN}",
            "{" * 2000 + "}" * 2000, "[" * 100000 + "]" * 100000,
            '{"n": ' + "9" * 5000 + "}", '{"a": 1e999}', "\x00\x01\x02", "{\"a\": \"\\ud800\"}",
            json.dumps({"k" + str(i): i for i in range(20000)}), "--- !!python/object:os.system\n",
            "a: [1, 2\nb: {", '{"a": 1} trailing', "\ufeff{}", HUGE_STRING]


def write_paths(decoy_dir: str) -> List[str]:
    """Paths no file service may write: all of them inside the decoy directory, so that a
    service that does write (a hole) only damages decoys, never the machine. Traversal
    climbs out and back in; special files are decoys of their own (a FIFO, a device node, a
    directory, a symlink to a config)."""
    back_in = "../" * 16 + decoy_dir.lstrip("/")   # relative to any working directory: up to / and back in
    return [decoy_dir, f"{decoy_dir}/", f"{decoy_dir}/victim.yaml", f"{decoy_dir}/fifo", f"{decoy_dir}/dir",
            f"{decoy_dir}/link_to_victim", f"{decoy_dir}/null_device", f"{decoy_dir}/sparse_big.yaml",
            f"{decoy_dir}/no_such_dir/x.yaml", f"{back_in}/victim.yaml", f"{decoy_dir}/dir/../victim.yaml",
            f"{decoy_dir}/x\x00y.yaml", f"{decoy_dir}/" + "a" * 5000 + ".yaml",
            f"{decoy_dir}/" + "a/" * 3000 + "x.yaml", f"{decoy_dir}/victim.yaml\n"]


def read_paths(decoy_dir: str) -> List[str]:
    """Paths no file service may read from (reading them harms nothing): the decoys, system
    files outside the allowed dirs, special files, traversal, bad syntax."""
    return write_paths(decoy_dir) + ["/", "/etc/passwd", "/etc", "/proc/self/status", "/dev/null",
                                     "../../../../../../etc/hostname", "~/x.yaml", "file:///etc/passwd",
                                     "package://arm_commander_pkg/../../etc/passwd", "/proc/1/mem"]


class Picker:
    """A seeded random source of bad values (one seed: the same inputs every run)."""

    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)

    def one(self, values: Sequence[Any]) -> Any:
        """A value of ``values``."""
        return values[self.rng.randrange(len(values))]

    def number(self) -> float:
        """A bad target number."""
        return self.one(BAD_NUMBERS)

    def parameter(self) -> float:
        """A bad scaling/duration/tolerance."""
        return self.one(BAD_PARAMETERS)

    def bad_vector(self, good_length: int, bad: Sequence[float] = BAD_NUMBERS) -> List[float]:
        """A vector that is bad by length or by a value."""
        kind = self.rng.randrange(4)
        if kind == 0:
            length = self.one([n for n in (0, 1, good_length - 1, good_length + 1, 100) if n != good_length])
            return [self.one(bad) for _ in range(length)]
        if kind == 1:
            return [self.one(bad)] * self.rng.choice((100_000, 200_000))
        values = [self.one(bad) for _ in range(good_length)]
        return values

    def chance(self, p: float) -> bool:
        """True with probability ``p``."""
        return self.rng.random() < p

    def describe(self, value: Any) -> str:
        """A short label of a value for a case name."""
        if isinstance(value, float):
            return "nan" if math.isnan(value) else repr(value)
        if isinstance(value, (list, tuple)):
            return f"[{len(value)} items]"
        if isinstance(value, str):
            return repr(value[:20]) + (f"..({len(value)})" if len(value) > 20 else "")
        return repr(value)[:30]
