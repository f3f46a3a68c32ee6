"""ConditionalBehaviour: policies (explicit and from the parent), once-per-activation conditions,
exceptions turned into FAILURE and recorded."""
import py_trees
import pytest
from py_trees.common import Access, Status

from task_trees.behaviours.base import ConditionalBehaviour, Policy
from task_trees.manager import blackboard_keys as keys
from task_trees.manager.task import Task
from task_trees_testing import Work, tick


def test_true_condition_runs_the_action():
    b = Work("w", True, ticks=1)
    assert tick(b) == Status.RUNNING
    assert tick(b) == Status.SUCCESS
    assert b.activations == 1


@pytest.mark.parametrize("policy, expected", [(Policy.SUCCESS_IF_FALSE, Status.SUCCESS),
                                              (Policy.FAILURE_IF_FALSE, Status.FAILURE),
                                              (ConditionalBehaviour.FAILURE_IF_FALSE, Status.FAILURE)])
def test_explicit_policy_when_false(policy, expected):
    b = Work("w", False, policy, ticks=1)
    assert tick(b) == expected
    assert b.activations == 0


def test_default_policy_in_a_sequence_skips_the_step():
    skipped = Work("skipped", False, ticks=0)
    after = Work("after", True, ticks=0)
    seq = py_trees.composites.Sequence("seq", memory=True, children=[skipped, after])
    assert tick(seq) == Status.SUCCESS
    assert skipped.resolved_policy is Policy.SUCCESS_IF_FALSE
    assert (skipped.activations, after.activations) == (0, 1)


def test_default_policy_in_a_selector_tries_the_next_option():
    not_mine = Work("not_mine", False, ticks=0)
    fallback = Work("fallback", True, ticks=0)
    sel = py_trees.composites.Selector("sel", memory=True, children=[not_mine, fallback])
    assert tick(sel) == Status.SUCCESS
    assert not_mine.resolved_policy is Policy.FAILURE_IF_FALSE
    assert (not_mine.status, fallback.activations) == (Status.FAILURE, 1)


def test_default_policy_looks_through_decorators_and_explicit_policy_wins():
    guarded = Work("guarded", False, ticks=0)
    explicit = Work("explicit", False, Policy.SUCCESS_IF_FALSE, ticks=0)
    sel = py_trees.composites.Selector("sel", memory=True, children=[
        py_trees.decorators.PassThrough("pass", guarded), explicit])
    assert tick(sel) == Status.SUCCESS
    assert guarded.resolved_policy is Policy.FAILURE_IF_FALSE
    assert explicit.resolved_policy is Policy.SUCCESS_IF_FALSE and explicit.status == Status.SUCCESS


def test_condition_is_evaluated_once_per_activation():
    calls = []

    def cond():
        calls.append(1)
        return True

    b = Work("w", cond, ticks=3)
    seq = py_trees.composites.Sequence("seq", memory=True, children=[b])
    assert tick(seq, 3) == Status.RUNNING
    assert len(calls) == 1
    assert tick(seq) == Status.SUCCESS
    assert len(calls) == 1
    tick(seq)   # a new activation
    assert len(calls) == 2


def test_same_condition_dict_on_two_behaviours():
    state = {"region": "work"}

    def in_a_region(logical_region):
        return state["region"] == logical_region

    form = {"_fn": in_a_region, "logical_region": "work"}
    a, b = Work("a", form, ticks=0), Work("b", form, ticks=0)
    seq = py_trees.composites.Sequence("seq", memory=True, children=[a, b])
    assert tick(seq) == Status.SUCCESS
    assert form == {"_fn": in_a_region, "logical_region": "work"}
    assert (a.activations, b.activations) == (1, 1)


def test_policy_of_wrong_type_is_rejected_with_a_hint():
    class LooksLikeACommander:
        def get_commander_state(self):
            return None

    with pytest.raises(TypeError, match="pass arm_commander= by keyword"):
        Work("w", True, LooksLikeACommander())
    with pytest.raises(TypeError, match="policy must be"):
        Work("w", True, "FAILURE")


def _task_on_blackboard(namespace):
    client = py_trees.blackboard.Client(name="test_writer", namespace=namespace)
    client.register_key(key=keys.TASK, access=Access.WRITE)
    task = Task("T")
    client.set(keys.TASK, task)
    return client, task


def test_exception_in_condition_gives_failure_and_is_recorded_on_the_task():
    client, task = _task_on_blackboard("/cond_exc")

    def broken():
        raise ValueError("sensor offline")

    b = Work("w", [True, broken], ticks=0)
    seq = py_trees.composites.Sequence("seq", memory=True, children=[b])
    for node in seq.iterate():
        node.setup(blackboard_namespace="/cond_exc")
    tree = py_trees.trees.BehaviourTree(seq)
    tree.tick()   # must not raise
    assert b.status == Status.FAILURE and seq.status == Status.FAILURE
    assert "exception in condition: ValueError: sensor offline" in b.failure_message
    assert task.last_error == "w: exception in condition: ValueError: sensor offline"
    client.unset(keys.TASK)
    client.unregister()


def test_exception_in_action_gives_failure_and_is_recorded():
    class Faulty(ConditionalBehaviour):
        def update_when_satisfied(self):
            return {}["missing"]

    b = Faulty("faulty", True, namespace="/action_exc")
    client, task = _task_on_blackboard("/action_exc")
    assert tick(b) == Status.FAILURE
    assert "exception in action: KeyError" in b.failure_message
    assert task.last_error.startswith("faulty: exception in action: KeyError")
    client.unset(keys.TASK)
    client.unregister()


def test_no_blackboard_task_still_records_on_the_behaviour():
    def broken():
        raise RuntimeError("x")

    b = Work("alone", broken)
    assert tick(b) == Status.FAILURE
    assert b.failure_message == "exception in condition: RuntimeError: x"


def test_default_policy_follows_a_new_parent():
    # The default policy is remembered per parent; moving the behaviour to another composite
    # (or under a decorator whose parent changes) must give the new parent's policy.
    moved = Work("moved", False, ticks=0)
    seq = py_trees.composites.Sequence("seq", memory=False, children=[moved])
    assert tick(seq) == Status.SUCCESS and moved.resolved_policy is Policy.SUCCESS_IF_FALSE
    seq.remove_child(moved)
    sel = py_trees.composites.Selector("sel", memory=False, children=[moved])
    assert tick(sel) == Status.FAILURE and moved.resolved_policy is Policy.FAILURE_IF_FALSE

    wrapped = Work("wrapped", False, ticks=0)
    deco = py_trees.decorators.PassThrough("pass", wrapped)
    first = py_trees.composites.Selector("first", memory=False, children=[deco])
    assert tick(first) == Status.FAILURE and wrapped.resolved_policy is Policy.FAILURE_IF_FALSE
    first.remove_child(deco)
    second = py_trees.composites.Sequence("second", memory=False, children=[deco])
    assert tick(second) == Status.SUCCESS and wrapped.resolved_policy is Policy.SUCCESS_IF_FALSE


def test_explicit_policy_set_after_construction_wins_over_the_remembered_default():
    b = Work("b", False, ticks=0)
    sel = py_trees.composites.Selector("sel", memory=False, children=[b])
    assert tick(sel) == Status.FAILURE
    b.policy = Policy.SUCCESS_IF_FALSE
    assert tick(sel) == Status.SUCCESS and b.resolved_policy is Policy.SUCCESS_IF_FALSE
