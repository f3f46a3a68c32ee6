"""The base of the move library: reference frame, task scene, path constraints, compositional targets.

`MoveBehaviour` is a ConditionalCommanderBehaviour with

* `reference_frame`: a frame name, None (the commander's default) or a function;
* `scene=`: the task scene model to resolve logical names with (default: the one on the task
  manager's blackboard, looked up at tick time);
* `constraint_fn=`: a function returning path constraints (one or a list) added to the commander
  just before the command is issued; they are cleared when the behaviour ends (terminate);
* `compute_physical_target(...)`: the published compositional target resolution;
* `plan_ahead=`: whether the move may be planned while the move before it executes
  (`task_trees.behaviours.plan_ahead`): None (default) when its condition is constant and its
  targets have no function, True when its functions and condition are pure reads of the state, False never.

`SceneConditionalCommanderBehaviour` is the published name of this base, with the published
positional order ``(name, condition_fn, condition_policy, arm_commander, scene, reference_frame)``.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Callable, Optional, Sequence, Union

from task_trees.behaviours import binding
from task_trees.behaviours.base import ConditionalCommanderBehaviour, Policy
from task_trees.behaviours.conditions import Condition, ConditionForm

Frame = Union[None, str, Any]   # a frame name, None (the commander's default) or a function
_ABSENT = object()
# Our scene model's table of each kind of logical name (TaskSceneModel.<table>, .<method>()).
_KIND_TABLES = {"position": "positions", "rotation": "rotations", "pose": "poses", "named_pose": "named_poses"}


class MoveBehaviour(ConditionalCommanderBehaviour):
    """Common parts of the move library (see the module text).

    Returns what ConditionalCommanderBehaviour returns; `update_when_ready` is the subclass's.
    """

    published_positional: tuple[str, ...] = ("arm_commander", "scene", "reference_frame")

    def __init__(self, name: str, condition_fn: Union[ConditionForm, Condition] = True,
                 policy: Optional[Policy] = None, *, arm_commander: Any, reference_frame: Frame = None,
                 scene: Any = None, constraint_fn: Optional[Callable[[], Any]] = None,
                 namespace: Optional[str] = None, ready_timeout: float = 10.0,
                 plan_ahead: Optional[bool] = None) -> None:
        super().__init__(name, condition_fn, policy, arm_commander=arm_commander, namespace=namespace,
                         ready_timeout=ready_timeout)
        if plan_ahead is not None and not isinstance(plan_ahead, bool):
            raise TypeError(f"{type(self).__name__} '{name}': plan_ahead: expected None, True or False, "
                            f"got {plan_ahead!r}")
        self.plan_ahead = plan_ahead
        if not (reference_frame is None or isinstance(reference_frame, str) or binding.is_function(reference_frame)):
            raise TypeError(f"{self._what('reference_frame')}: expected a frame name, None or a function, "
                            f"got {reference_frame!r}")
        if scene is not None and not callable(getattr(scene, "query_config", None)):
            raise TypeError(f"{self._what('scene')}: expected a task scene model (with query_config), got {scene!r}")
        if constraint_fn is not None and not binding.is_function(constraint_fn):
            raise TypeError(f"{self._what('constraint_fn')}: expected a function returning path constraints, "
                            f"got {constraint_fn!r}")
        self.reference_frame = reference_frame
        self.the_scene = scene            # the published attribute name
        self.constraint_fn = constraint_fn
        self._constraints_added = False
        self._parameters: dict[str, Any] = {}

    def _what(self, parameter: str) -> str:
        return f"{type(self).__name__} '{self.name}': {parameter}"

    def _param(self, key: str, value: Any) -> Any:
        self._parameters[key] = value
        return value

    def resolve_frame(self) -> Optional[str]:
        frame = binding.evaluate(self.reference_frame)
        if frame is not None and not isinstance(frame, str):
            raise ValueError(f"{self._what('reference_frame')}: expected a frame name, got {frame!r}")
        return frame

    def _bind_reference_frame(self, reference_frame: Frame) -> Optional[str]:
        """The published helper: the frame now (a function is called)."""
        return binding.evaluate(reference_frame)

    def describe_parameters(self) -> dict[str, str]:
        described = {k: binding.describe(v) for k, v in self._parameters.items()}
        if self.reference_frame is not None:
            described["reference_frame"] = binding.describe(self.reference_frame)
        if self.constraint_fn is not None:
            described["constraint_fn"] = binding.describe(self.constraint_fn)
        return described

    # -- the task scene ----------------------------------------------------------------------
    def scene_or_none(self) -> Any:
        """The scene given at construction, else the one on the manager's blackboard, or None."""
        return self.the_scene if self.the_scene is not None else super().scene_or_none()

    def _scene_lookup(self, method: str) -> Callable[[str], Any]:
        """A lookup function for logical names, bound to the scene at use time: a name of the
        kind's table (scene.positions, ...) or else any configuration key path (query_config)."""
        def lookup(name: str) -> Any:
            scene = self.scene()
            table = getattr(scene, _KIND_TABLES.get(method, ""), None)
            if isinstance(table, Mapping) and name in table:
                return getattr(scene, method)(name)
            value = scene.query_config(name, _ABSENT)
            if value is _ABSENT:
                finder = getattr(scene, method, None)
                if callable(finder):
                    return finder(name)   # raises, naming the known names of the kind
                return scene.query_config(name)
            return value
        return lookup

    def compute_physical_target(self, composite_target: Any, logical_lookup_fn: Optional[Callable] = None,
                                default_target: Optional[Sequence] = None) -> Optional[list]:
        """The published resolution of a compositional 3-vector target (see binding.compose);
        logical names go through `logical_lookup_fn`, else through the task scene."""
        if composite_target is None:
            return None if default_target is None else list(default_target)
        lookup = logical_lookup_fn if logical_lookup_fn is not None else self._scene_lookup("position")
        return binding.compose(composite_target, lookup, 3, self._what("target"), default_target)

    def _check_constant(self, value: Any, lengths: Sequence[int], what: str, allow_none: bool = True) -> None:
        if value is None:
            raise ValueError(f"{self._what(what)}: a target is required")
        if not isinstance(value, str) and not binding.is_function(value):
            binding.float_list(value, lengths, self._what(what), allow_none=allow_none)

    def _current_pose(self, frame: Optional[str]) -> list[float]:
        return list(self.arm_commander.pose_in_frame_as_xyzrpy(reference_frame=frame))

    # -- path constraints of constraint_fn ---------------------------------------------------
    def add_constraints(self) -> None:
        """Add what `constraint_fn()` returns (one constraint or a list) to the commander."""
        if self.constraint_fn is None:
            return
        constraints = self.constraint_fn()
        if constraints is None:
            return
        items = constraints if isinstance(constraints, (list, tuple)) else [constraints]
        self._constraints_added = True
        for constraint in items:
            self.arm_commander.add_path_constraints(constraint)

    def terminate(self, new_status: Any) -> None:
        """After the base (abort on interruption): clear the constraints of `constraint_fn`,
        whatever the end (SUCCESS, FAILURE, interrupted), so the next move does not inherit them."""
        super().terminate(new_status)
        if self._constraints_added:
            self._constraints_added = False
            try:
                self.arm_commander.clear_path_constraints()
            except Exception as exc:  # noqa: BLE001 - terminate must not raise into the tree
                self.record_failure(f"clearing the path constraints failed: {type(exc).__name__}: {exc}")


class SceneConditionalCommanderBehaviour(MoveBehaviour):
    """The published base of scene-aware commander behaviours (same as MoveBehaviour)."""

    published_positional: tuple[str, ...] = ("arm_commander", "scene", "reference_frame")
