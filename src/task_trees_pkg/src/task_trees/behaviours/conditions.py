"""Condition forms of conditional behaviours (report section 5.6), compiled once, evaluated per tick.

A condition form is one of:

* a bool constant: ``True`` / ``False``;
* a callable taking no arguments and returning a bool: ``self.at_hover_level``;
* a dict with exactly one of ``'_fn'`` (the predicate) or ``'_not_fn'`` (the negated predicate),
  every other key being a keyword argument of the predicate:
  ``{'_fn': self.in_a_region, 'logical_region': 'work'}``;
* a list or tuple of any of these (nested lists included), combined with logical AND.

`Condition` compiles a form into an immutable tuple of `Predicate` terms. The caller's objects
are never mutated: a dict is read, its keyword arguments are copied, so the same dict can be
handed to several behaviours. Malformed forms raise `ConditionFormError` at construction, naming
the offending part, so a typo in a tree builder fails when the tree is built, not mid-task.
"""
from __future__ import annotations

import functools
import inspect
import types
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

FN_KEY = "_fn"
NOT_FN_KEY = "_not_fn"
RESERVED_KEYS = (FN_KEY, NOT_FN_KEY)

ConditionForm = Union[bool, Callable[..., Any], Mapping[str, Any], Sequence[Any]]


class ConditionFormError(ValueError):
    """A condition form that cannot be compiled; the message names the offending part."""


class ConditionEvaluationError(RuntimeError):
    """A predicate raised or returned something that is not a truth value."""


def callable_name(fn: Callable[..., Any]) -> str:
    """A readable name of a callable: `name`, `Class.method`'s `method`, `partial(name)`."""
    if isinstance(fn, functools.partial):
        return callable_name(fn.func)
    name = getattr(fn, "__name__", None)
    if name is None:
        name = type(fn).__name__
    return name


def _format_value(value: Any) -> str:
    if callable(value):
        return callable_name(value)
    return repr(value)


#: Argument types whose repr() never changes (a condition's description of them is kept).
_FIXED_TEXT_TYPES = (bool, int, float, complex, str, bytes, type(None))


@dataclass(frozen=True)
class Predicate:
    """One term of a condition: a constant, or a predicate call with fixed keyword arguments."""

    constant: Optional[bool] = None
    fn: Optional[Callable[..., Any]] = None
    kwargs: Mapping[str, Any] = field(default_factory=lambda: types.MappingProxyType({}))
    negate: bool = False
    # A plain dict of the keyword arguments for the call (evaluated on every tick: unpacking a
    # dict is cheaper than unpacking the read-only mapping proxy, which is what callers see).
    _call_kwargs: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_call_kwargs", dict(self.kwargs))

    def evaluate(self) -> bool:
        """The truth value of this term now. Raises ConditionEvaluationError on a bad result."""
        fn = self.fn
        if fn is None:
            return bool(self.constant)
        kwargs = self._call_kwargs
        result = fn(**kwargs) if kwargs else fn()
        if result is True or result is False:   # the common case, without the isinstance check
            value = result
        elif isinstance(result, (bool, np.bool_)):
            value = bool(result)
        else:
            # None usually means a predicate that forgot its return statement: say so, do not
            # silently treat it as False.
            raise ConditionEvaluationError(
                f"condition {self.describe()} returned {result!r} ({type(result).__name__}), "
                f"expected a bool")
        return not value if self.negate else value

    @property
    def has_fixed_description(self) -> bool:
        """True when describe() cannot change: every argument is a number, a string, a bool,
        None or a callable (described by its name)."""
        return all(isinstance(v, _FIXED_TEXT_TYPES) or callable(v) for v in self._call_kwargs.values())

    def describe(self) -> str:
        """Readable text: `True`, `f()`, `f(a=1)`, `not f(a=1)`."""
        if self.fn is None:
            return repr(bool(self.constant))
        args = ", ".join(f"{k}={_format_value(v)}" for k, v in self.kwargs.items())
        call = f"{callable_name(self.fn)}({args})"
        return f"not {call}" if self.negate else call


class Condition:
    """A compiled condition form: the AND of its predicate terms.

    `evaluate()` short-circuits on the first false term, so later terms may rely on earlier ones
    (e.g. `[self.fixture_known, self.in_fixture]`).
    """

    def __init__(self, form: ConditionForm = True, *, owner: str = "") -> None:
        self._owner = owner
        terms: list[Predicate] = []
        self._compile(form, terms, path="condition_fn")
        self.terms: tuple[Predicate, ...] = tuple(terms)
        self._description: Optional[str] = None
        if len(self.terms) == 1 and type(self).evaluate is Condition.evaluate:
            # One term (the usual case): its evaluate is this condition's, one call less per tick
            # (not when a subclass overrides evaluate: the instance attribute would hide it).
            self.evaluate = self.terms[0].evaluate  # type: ignore[method-assign]

    # -- compilation -------------------------------------------------------------------------
    def _error(self, path: str, problem: str) -> ConditionFormError:
        where = f"{self._owner}: " if self._owner else ""
        return ConditionFormError(f"{where}{path}: {problem}")

    def _compile(self, form: Any, terms: list[Predicate], path: str) -> None:
        if isinstance(form, (bool, np.bool_)):
            terms.append(Predicate(constant=bool(form)))
        elif isinstance(form, Mapping):
            terms.append(self._compile_dict(form, path))
        elif isinstance(form, (list, tuple)):
            if len(form) == 0:
                raise self._error(path, "empty condition list (use True for an unconditional behaviour)")
            for i, item in enumerate(form):
                self._compile(item, terms, f"{path}[{i}]")
        elif callable(form):
            self._check_signature(form, {}, path)
            terms.append(Predicate(fn=form))
        else:
            raise self._error(path, f"unexpected condition form {form!r} ({type(form).__name__}); "
                                    f"expected a bool, a callable, a dict with '_fn' or '_not_fn', "
                                    f"or a list of these")

    def _compile_dict(self, form: Mapping[str, Any], path: str) -> Predicate:
        has_fn, has_not_fn = FN_KEY in form, NOT_FN_KEY in form
        if has_fn and has_not_fn:
            raise self._error(path, f"dict has both '{FN_KEY}' and '{NOT_FN_KEY}'; give exactly one")
        if not has_fn and not has_not_fn:
            raise self._error(path, f"dict has neither '{FN_KEY}' nor '{NOT_FN_KEY}' "
                                    f"(keys: {', '.join(map(repr, form.keys())) or 'none'})")
        key = FN_KEY if has_fn else NOT_FN_KEY
        fn = form[key]
        if not callable(fn):
            raise self._error(f"{path}['{key}']", f"expected a callable, got {fn!r} ({type(fn).__name__})")
        kwargs: dict[str, Any] = {}
        for k, v in form.items():
            if k in RESERVED_KEYS:
                continue
            if not isinstance(k, str):
                raise self._error(path, f"keyword argument name {k!r} is not a string")
            if k.startswith("_"):
                # A key like '_nfn' is almost certainly a misspelt reserved key, not an argument.
                raise self._error(path, f"unknown reserved key {k!r} (known: {', '.join(RESERVED_KEYS)})")
            kwargs[k] = v
        self._check_signature(fn, kwargs, f"{path}['{key}']")
        return Predicate(fn=fn, kwargs=types.MappingProxyType(kwargs), negate=not has_fn)

    def _check_signature(self, fn: Callable[..., Any], kwargs: Mapping[str, Any], path: str) -> None:
        """Reject, at build time, keyword arguments the predicate cannot take."""
        try:
            signature = inspect.signature(fn)
        except (TypeError, ValueError):
            return  # builtins without signature metadata: checked at call time instead
        try:
            signature.bind(**kwargs)
        except TypeError as exc:
            raise self._error(path, f"{callable_name(fn)}() cannot be called with "
                                    f"{dict(kwargs) or 'no arguments'}: {exc}") from None

    # -- use ---------------------------------------------------------------------------------
    def evaluate(self) -> bool:
        """True when every term is true. Exceptions of predicates propagate to the caller."""
        # A plain loop, not all(<generator>): this runs on every activation of every behaviour.
        for term in self.terms:
            if not term.evaluate():
                return False
        return True

    @property
    def is_constant_true(self) -> bool:
        """True for the unconditional form (`True`, or a list of only True constants)."""
        return all(t.fn is None and t.constant for t in self.terms)

    def describe(self) -> str:
        """Readable text of the condition, terms joined with ' and '."""
        if self._description is not None:
            return self._description
        text = " and ".join(term.describe() for term in self.terms)
        # Kept when no argument's text can change (the feedback of a false condition asks for it
        # on every activation); an argument such as a list is described afresh each time.
        if all(term.has_fixed_description for term in self.terms):
            self._description = text
        return text

    def __repr__(self) -> str:
        return f"Condition({self.describe()})"


def describe_condition(form: ConditionForm) -> str:
    """Readable text of a condition form (compiles it, so malformed forms raise)."""
    if isinstance(form, Condition):
        return form.describe()
    return Condition(form).describe()


def as_condition(form: Union[ConditionForm, Condition], *, owner: str = "") -> Condition:
    """A Condition from a form, or the Condition itself (they are immutable, so sharing is safe)."""
    if isinstance(form, Condition):
        return form
    return Condition(form, owner=owner)
