"""The geometry and validation kernel: number/vector/name checks, the pose parser and the
dataclass-driven config loader."""
import dataclasses
import enum
import math
import os
from typing import Dict, List, Literal, Optional, Tuple

import numpy as np
import pytest

from arm_commander.geometry import transforms as tf
from arm_commander.geometry.poses import check_transform, parse_pose, pose_matrix, unit_quaternion
from arm_commander.validation.checks import (
    check_name,
    finite_float,
    finite_matrix,
    finite_vector,
    optional_float,
    short_repr,
    unique_names,
)
from arm_commander.validation.config_loader import ConfigError, from_mapping, load_yaml, read_yaml_file, spec


class MyError(ValueError):
    pass


# ------------------------------------------------------------------ checks
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), True, "1", None, [1.0]])
def test_finite_float_refuses(bad):
    with pytest.raises(MyError, match="speed"):
        finite_float(bad, "speed", error=MyError)


def test_finite_float_bounds():
    assert finite_float(np.float32(0.5), "s", minimum=0, maximum=1) == 0.5
    for kw, v in (({"positive": True}, 0.0), ({"non_negative": True}, -1e-9), ({"maximum": 1.0}, 1.5),
                  ({"minimum": 2.0}, 1.0)):
        with pytest.raises(ValueError, match="s:"):
            finite_float(v, "s", **kw)
    assert optional_float(None, "s") is None


def test_finite_vector():
    assert finite_vector([1, 2, 3], 3, "v").tolist() == [1.0, 2.0, 3.0]
    for bad in ([1, 2], [1, 2, math.nan], "abc", None, [[1, 2, 3]], [1, True, 3], ["1", 2, 3]):
        with pytest.raises(ValueError, match="v:"):
            finite_vector(bad, 3, "v")
    assert finite_vector([1.0] * 5, None, "v").shape == (5,)


def test_finite_matrix():
    assert finite_matrix([[1, 2], [3, 4]], (2, 2), "m").tolist() == [[1.0, 2.0], [3.0, 4.0]]
    assert finite_matrix(np.zeros((5, 3), dtype=np.float32), (None, 3), "m").shape == (5, 3)
    for bad in ([[1, 2], [3]], [[1, True]], [["1", 2]], "ab", None, [1, 2]):
        with pytest.raises(MyError, match=r"m: not a numeric \(2 x 2\) array"):
            finite_matrix(bad, (2, 2), "m", error=MyError)
    for bad, shape in ((np.zeros((2, 3)), (None, 2)), (np.zeros(2), (None, 2)), (np.zeros((3, 2)), (2, 2))):
        wanted = r"\(m x 2\)" if shape[0] is None else r"\(2 x 2\)"
        with pytest.raises(MyError, match=rf"m: expected an {wanted} array, got shape"):
            finite_matrix(bad, shape, "m", error=MyError)
    with pytest.raises(ValueError, match="with m >= 1, got shape"):
        finite_matrix(np.zeros((0, 2)), (None, 2), "m", min_rows=1)
    nan = [[0.0, 0.0], [0.0, math.nan], [math.inf, 0.0]]
    with pytest.raises(ValueError, match=r"waypoint 1 joint 1 is nan \(2 non-finite"):
        finite_matrix(nan, (None, 2), "path", labels=("waypoint", "joint"))
    with pytest.raises(ValueError, match="row 1 column 1"):
        finite_matrix(np.array(nan), (3, 2), "m")


def test_names():
    assert unique_names(["a", "b"], "joints", known=["a", "b", "c"]) == ["a", "b"]
    with pytest.raises(ValueError, match="'a' is named more than once"):
        unique_names(["a", "b", "a"], "joints")
    with pytest.raises(ValueError, match="unknown name 'z'"):
        unique_names(["z"], "joints", known=["a"])
    with pytest.raises(ValueError, match="non-empty string"):
        check_name("", "name")
    with pytest.raises(ValueError, match="longer than"):
        check_name("x" * 1000, "name")


def test_short_repr_cuts_huge_values():
    text = short_repr(list(range(1_000_000)))
    assert len(text) < 300 and "characters" in text
    assert short_repr(np.zeros(10_000)).startswith("array(shape=(10000,)")
    with pytest.raises(ValueError) as exc:
        finite_vector(["x"] * 1_000_000, 3, "v")
    assert len(str(exc.value)) < 400


# ------------------------------------------------------------------ poses
def test_parse_pose_formats_agree():
    T = tf.xyzrpy_to_matrix([0.1, 0.2, 0.3, 0.4, -0.5, 0.6])
    p, q = tf.matrix_to_pose(T)
    for value in (T, list(T[:3, 3]) + [0.4, -0.5, 0.6], list(p) + list(q)):
        got, frame = parse_pose(value)
        assert frame is None and np.allclose(got, T, atol=1e-12)

    @dataclasses.dataclass
    class V:
        x: float
        y: float
        z: float
        w: float = 1.0

    @dataclasses.dataclass
    class P:
        position: V
        orientation: V

    @dataclasses.dataclass
    class H:
        frame_id: str

    @dataclasses.dataclass
    class S:
        header: H
        pose: P

    stamped = S(H("table"), P(V(*p), V(*q)))
    got, frame = parse_pose(stamped)
    assert frame == "table" and np.allclose(got, T)


def test_parse_pose_errors_name_the_argument():
    for bad in (None, [1, 2, 3], [math.nan] * 6, [0, 0, 0, 0, 0, 0, 0], "pose", np.eye(3)):
        with pytest.raises(MyError, match="target"):
            parse_pose(bad, "target", error=MyError)
    with pytest.raises(ValueError, match="unit length"):
        pose_matrix([0, 0, 0, 0, 0, 0, 2.0], quaternion_norm_tolerance=1e-2)
    assert np.allclose(pose_matrix([0, 0, 0, 0, 0, 0, 2.0])[:3, :3], np.eye(3))


def test_check_transform_projects_within_tolerance_and_refuses_beyond():
    T = np.eye(4)
    T[0, 1] = 5e-7
    out = check_transform(T)
    assert np.allclose(out[:3, :3].T @ out[:3, :3], np.eye(3), atol=1e-12)
    T[0, 1] = 1e-3
    with pytest.raises(ValueError, match="proper rotation"):
        check_transform(T)
    M = np.eye(4)
    M[3, 0] = 1.0
    with pytest.raises(ValueError, match="last row"):
        check_transform(M)
    with pytest.raises(ValueError, match="zero norm"):
        unit_quaternion([0, 0, 0, 0], "q")


# ------------------------------------------------------------------ config loader
class Mode(enum.Enum):
    FAST = "fast"
    SAFE = "safe"


@dataclasses.dataclass
class Inner:
    gain: float = spec(1.0, positive=True)
    names: Tuple[str, ...] = ()


@dataclasses.dataclass
class Top:
    count: int
    inner: Inner = dataclasses.field(default_factory=Inner)
    rgba: Tuple[float, float, float, float] = spec((1.0, 1.0, 1.0, 1.0), unit_interval=True)
    label: Optional[str] = None
    table: Dict[str, float] = dataclasses.field(default_factory=dict)
    items: List[Inner] = dataclasses.field(default_factory=list)
    mode: Mode = Mode.SAFE
    kind: Literal["a", "b"] = "a"
    low: float = 0.0
    high: float = 1.0

    def check(self):
        if self.low >= self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")


def test_from_mapping_builds_typed_values():
    top = from_mapping(Top, {"count": 3, "inner": {"gain": 2, "names": ["a"]}, "table": {"j": 1},
                             "items": [{"gain": 0.5}], "mode": "fast", "kind": "b"})
    assert top.inner == Inner(2.0, ("a",)) and top.table == {"j": 1.0} and top.items == [Inner(0.5)]
    assert top.mode is Mode.FAST and top.kind == "b" and isinstance(top.inner.gain, float)


@pytest.mark.parametrize("data, where", [
    ({"count": 1.5}, "f.yaml: count: expected an integer"),
    ({}, "f.yaml: count: missing required key"),
    ({"count": 1, "inner": {"gain": -1}}, "f.yaml: inner.gain: must be > 0"),
    ({"count": 1, "rgba": [1, 1, 1]}, "f.yaml: rgba: expected 4 values"),
    ({"count": 1, "rgba": [1, 1, 1, 2]}, "f.yaml: rgba[3]: must be in [0, 1]"),
    ({"count": 1, "typo": 2}, "unknown key(s) typo"),
    ({"count": 1, "inner": {"names": [1]}}, "f.yaml: inner.names[0]: expected a string"),
    ({"count": 1, "items": [{"gain": "x"}]}, "f.yaml: items[0].gain: expected a number"),
    ({"count": 1, "mode": "turbo"}, "f.yaml: mode: expected one of"),
    ({"count": 1, "kind": "c"}, "f.yaml: kind: expected one of"),
    ({"count": 1, "low": 2.0}, "low (2.0) must be below high"),
    ({"count": True}, "f.yaml: count: expected an integer"),
    ([1, 2], "expected a mapping"),
])
def test_from_mapping_errors_name_source_and_key_path(data, where):
    with pytest.raises(ConfigError) as exc:
        from_mapping(Top, data, source="f.yaml")
    assert where in str(exc.value)


def test_read_yaml_file_refuses_what_is_not_a_regular_yaml_file(tmp_path):
    good = tmp_path / "c.yaml"
    good.write_text("count: 2\n")
    assert load_yaml(Top, good).count == 2
    bad = tmp_path / "bad.yaml"
    bad.write_text("count: [1,\n")
    with pytest.raises(ConfigError, match="bad.yaml: malformed YAML"):
        read_yaml_file(bad)
    with pytest.raises(ConfigError, match="not a regular file"):
        read_yaml_file(tmp_path)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="not a regular file"):
        read_yaml_file(fifo)
    with pytest.raises(ConfigError, match="cannot read"):
        read_yaml_file(tmp_path / "missing.yaml")
