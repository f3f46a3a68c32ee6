"""Parameter binding: constants, logical names through the scene, functions at tick time, None filling."""
import numpy as np
import pytest

from task_trees.behaviours import binding
from task_trees.scene.model import SceneLookupError, TaskSceneModel

SCENE = TaskSceneModel({"positions": {"hover": [None, None, 1.2]}, "rotations": {"alpha": [-3.14, 0, 0]}})


def test_constants_names_and_functions():
    assert binding.resolve([0.5, 0.0, None], SCENE.position, "position") == [0.5, 0.0, None]
    assert binding.resolve("hover", SCENE.position, "position") == [None, None, 1.2]
    chosen = {"name": "alpha"}
    bound = lambda: chosen["name"]   # noqa: E731 - a function returning a logical name
    assert binding.resolve(bound, SCENE.rotation, "rotation") == [-3.14, 0.0, 0.0]
    chosen["name"] = "beta"          # evaluated afresh at each use
    with pytest.raises(SceneLookupError, match="unknown rotation 'beta'"):
        binding.resolve(bound, SCENE.rotation, "rotation")
    with pytest.raises(ValueError, match="logical name 'hover' given but there is nothing to resolve it with"):
        binding.resolve("hover", None, "position")


def test_fill_none_makes_a_new_list_each_time():
    target = SCENE.position("hover")
    first = binding.fill_none(target, [1.0, 2.0, 3.0], "position")
    second = binding.fill_none(target, [4.0, 5.0, 6.0], "position")
    assert (first, second) == ([1.0, 2.0, 1.2], [4.0, 5.0, 1.2])
    assert target == [None, None, 1.2] and SCENE.position("hover") == [None, None, 1.2]


def test_float_list_checks_shape_and_elements():
    assert binding.float_list(np.array([1, 2, 3]), (3,), "xyz") == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match=r"pose: expected 6 or 7 values, got 2: \[1, 2\]"):
        binding.float_list([1, 2], (6, 7), "pose")
    with pytest.raises(ValueError, match=r"xyz\[1\]: expected a finite number or None, got nan"):
        binding.float_list([1, float("nan"), 3], (3,), "xyz")
    with pytest.raises(ValueError, match=r"twist\[0\]: None is not allowed here"):
        binding.float_list([None] * 6, (6,), "twist", allow_none=False)
    with pytest.raises(ValueError, match="joint_pose: expected 1 to 63 values"):
        binding.float_list([0.0] * 64, range(1, 64), "joint_pose")
    with pytest.raises(ValueError, match="expected a list of 3 numbers, got 'abc'"):
        binding.float_list("abc", (3,), "xyz")


def test_describe():
    def query_logical_pose_of_task():
        return "home"

    assert binding.describe(query_logical_pose_of_task) == "query_logical_pose_of_task()"
    assert binding.describe("home") == "'home'"
    assert binding.is_function(query_logical_pose_of_task) and not binding.is_function("home")
