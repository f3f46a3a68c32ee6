"""Condition forms: every accepted form, AND of lists, readable text, malformed forms rejected."""
import copy

import numpy as np
import pytest

from task_trees.behaviours.conditions import Condition, ConditionEvaluationError, ConditionFormError, describe_condition


class Robot:
    def __init__(self):
        self.region = "work"
        self.z = 1.2
        self.calls = []

    def in_a_region(self, logical_region):
        self.calls.append(("in_a_region", logical_region))
        return self.region == logical_region

    def at_hover_level(self):
        self.calls.append(("at_hover_level",))
        return abs(self.z - 1.2) < 1e-6

    def is_timeout(self, time_lapse, now=0):
        return now > time_lapse


@pytest.mark.parametrize("form, expected", [(True, True), (False, False), (np.bool_(True), True)])
def test_bool_constants(form, expected):
    assert Condition(form).evaluate() is expected


def test_callable_is_called_without_arguments():
    robot = Robot()
    cond = Condition(robot.at_hover_level)
    assert cond.evaluate() is True
    robot.z = 1.0
    assert cond.evaluate() is False


def test_dict_fn_passes_keyword_arguments():
    robot = Robot()
    assert Condition({"_fn": robot.in_a_region, "logical_region": "work"}).evaluate() is True
    assert Condition({"_fn": robot.in_a_region, "logical_region": "tank"}).evaluate() is False
    assert robot.calls == [("in_a_region", "work"), ("in_a_region", "tank")]


def test_dict_not_fn_negates():
    robot = Robot()
    assert Condition({"_not_fn": robot.in_a_region, "logical_region": "tank"}).evaluate() is True
    assert Condition({"_not_fn": robot.in_a_region, "logical_region": "work"}).evaluate() is False


def test_list_is_and_with_bools_and_nesting_and_short_circuit():
    robot = Robot()
    form = [True, {"_fn": robot.in_a_region, "logical_region": "work"}, [robot.at_hover_level, True]]
    assert Condition(form).evaluate() is True
    robot.calls.clear()
    # False first: the later predicates are not called (later terms may rely on earlier ones)
    assert Condition((False, robot.at_hover_level)).evaluate() is False
    assert robot.calls == []
    robot.z = 0.5
    assert Condition(form).evaluate() is False


def test_callers_dict_is_not_mutated_and_is_reusable():
    robot = Robot()
    form = {"_fn": robot.is_timeout, "time_lapse": 10}
    snapshot = copy.copy(form)
    first = Condition(form)
    second = Condition(form)
    assert form == snapshot
    assert first.evaluate() is False and second.evaluate() is False
    # the compiled form keeps its own copy of the keyword arguments
    form["time_lapse"] = -1
    assert first.evaluate() is False


def test_describe_reads_like_the_report_table():
    robot = Robot()
    form = [{"_fn": robot.in_a_region, "logical_region": "work"}, robot.at_hover_level,
            {"_not_fn": robot.is_timeout, "time_lapse": 40}, True]
    assert describe_condition(form) == (
        "in_a_region(logical_region='work') and at_hover_level() and not is_timeout(time_lapse=40) and True")
    assert describe_condition(False) == "False"


@pytest.mark.parametrize("form, fragment", [
    ({"_fn": lambda: True, "_not_fn": lambda: True}, "both '_fn' and '_not_fn'"),
    ({"time_lapse": 3}, "neither '_fn' nor '_not_fn'"),
    ({"_fn": "at_hover_level"}, "['_fn']: expected a callable, got 'at_hover_level'"),
    ({"_fn": lambda: True, "_nfn": 1}, "unknown reserved key '_nfn'"),
    (3, "unexpected condition form 3 (int)"),
    ("True", "unexpected condition form 'True' (str)"),
    (None, "unexpected condition form None"),
    ([], "empty condition list"),
    ([True, {"_fn": 5}], "condition_fn[1]['_fn']: expected a callable, got 5"),
])
def test_malformed_forms_are_rejected_naming_the_problem(form, fragment):
    with pytest.raises(ConditionFormError) as info:
        Condition(form, owner="DoMoveNamedPose 'move_home'")
    assert fragment in str(info.value)
    assert "DoMoveNamedPose 'move_home'" in str(info.value)


def test_keyword_arguments_that_the_predicate_cannot_take_are_rejected_at_build_time():
    robot = Robot()
    with pytest.raises(ConditionFormError, match="is_timeout\\(\\) cannot be called"):
        Condition({"_fn": robot.is_timeout, "time_laps": 10})
    with pytest.raises(ConditionFormError, match="in_a_region\\(\\) cannot be called with no arguments"):
        Condition(robot.in_a_region)


def test_a_predicate_returning_a_non_bool_is_an_evaluation_error():
    cond = Condition(lambda: None)
    with pytest.raises(ConditionEvaluationError, match="returned None"):
        cond.evaluate()


def test_one_term_and_several_terms_evaluate_alike():
    robot = Robot()
    robot.z = 0.5
    one = Condition(robot.at_hover_level)
    several = Condition([True, robot.at_hover_level])
    assert one.evaluate() is several.evaluate()
    robot.z = 0.0
    assert one.evaluate() is several.evaluate()
    assert Condition(lambda: np.bool_(True)).evaluate() is True
    assert Condition({"_not_fn": lambda: np.bool_(True)}).evaluate() is False


def test_description_of_a_mutable_argument_follows_its_value():
    # Descriptions of constant arguments are kept (feedback on every tick); one of a list is not.
    regions = ["work"]
    cond = Condition([{"_fn": lambda names: True, "names": regions}, {"_fn": lambda n: True, "n": 3}])
    assert cond.describe() == "<lambda>(names=['work']) and <lambda>(n=3)"
    regions.append("home")
    assert cond.describe() == "<lambda>(names=['work', 'home']) and <lambda>(n=3)"
    fixed = Condition({"_fn": lambda n, name: True, "n": 3, "name": "a"})
    assert fixed.describe() == fixed.describe() == "<lambda>(n=3, name='a')"


def test_a_subclass_overriding_evaluate_keeps_its_override():
    class Inverted(Condition):
        def evaluate(self) -> bool:
            return not super().evaluate()

    assert Inverted(True).evaluate() is False
    assert Inverted([True, False]).evaluate() is True
