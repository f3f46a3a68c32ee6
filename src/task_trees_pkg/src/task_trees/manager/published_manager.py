"""`TaskTreesManager` and `GuardedTaskTreesManager`: the published base classes applications
subclass, as a thin layer over our `TaskManager` (one engine: its tree skeleton, tick thread,
task lifecycle and latching global guard).

A published subclass runs unchanged::

    class MyManager(TaskTreesManager):
        def __init__(self, arm_commander, spin_period_ms=10):
            super().__init__(arm_commander)
            self._set_initialize_branch(self.create_init_branch())
            self._add_priority_branch(self.create_timeout_branch())
            self._add_task_branch(self.create_move_branch(), MoveTask)
            self._install_bt_and_spin(self.bt, spin_period_ms)

The tree is OUR skeleton (`task_trees.manager.tree_skeleton`), not the published one, on purpose:

* root: a Selector re-evaluated every tick (published: a memory Sequence). A priority branch is
  wrapped (`PublishedPriorityBranch`) so that its published statuses keep their meaning: SUCCESS
  (done, or skipped because its condition was false) lets the tasks run, RUNNING holds them back.
  Unlike the published tree, a priority branch that becomes active while a task WORKS pre-empts
  it (the task ends ABORTED, a warning names the branch); the published tree let the task finish
  first. A branch that did its work while a task waited steps aside until that task completes (the
  published interleaving, so a branch whose condition stays true does not abort every task).
  A FAILED priority branch lets the tasks run (published: held them back; a warning says so).
* `the_blackboard` is a py_trees Client in the manager's namespace, '/' by default as published
  (the task is the root key `task`); `name=` gives a manager its own namespace `/<name>`.
* a submitted task appears on the blackboard at the next tick (published: at once);
* `bt` is a placeholder until `_install_bt_and_spin(self.bt, ...)`, then our BehaviourTree.
"""
from __future__ import annotations

import logging
import shutil
import signal
import threading
import time
from typing import Any, Callable, Iterator, Optional

import py_trees
from py_trees.common import Access, Status

from arm_commander.validation.checks import finite_float, short_repr
from task_trees.manager.published_task import warn_once
from task_trees.manager.task import ACTIVE_STATES, Task, TaskStates
from task_trees.manager.task_manager import TaskManager, TaskRefused
from task_trees.manager.tree_skeleton import SubtreeSource

_log = logging.getLogger("task_trees.published")


class _TreeNotInstalled:
    """`bt` before `_install_bt_and_spin`: our tree is built from the added branches at install."""

    def __repr__(self) -> str:
        return "<behaviour tree: built by _install_bt_and_spin(self.bt, ...)>"


class PublishedPriorityBranch(py_trees.decorators.Decorator):
    """A published priority branch in our root Selector: SUCCESS -> FAILURE (the Selector goes on
    to the lower branches, as the published root Sequence did after a SUCCESS), RUNNING stays
    RUNNING (holds the tasks back, pre-empting a working task: logged), FAILURE stays FAILURE
    (the published tree held the tasks back: logged once). A lone behaviour is put in a memory
    Sequence so its default condition policy is the published one (SUCCESS if false).

    Interleaving as published: a branch that did work (was RUNNING) and completed while a task
    is SUBMITTED or WORKING steps aside until that task completes, so a branch whose condition
    stays true (a timeout) alternates with the tasks instead of pre-empting each one. A branch
    that was idle (its condition false, completing in one tick) is evaluated on every tick and
    pre-empts a task once its condition becomes true.
    """

    def __init__(self, branch: py_trees.behaviour.Behaviour, current_task: Callable[[], Optional[Task]]) -> None:
        if not isinstance(branch, py_trees.composites.Composite):
            branch = py_trees.composites.Sequence(f"{branch.name}_branch", memory=True, children=[branch])
        super().__init__(name=f"priority_{branch.name}", child=branch)
        self._current_task = current_task
        self._yield_to: Optional[Task] = None

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        waiting_for = self._yield_to
        if waiting_for is not None and waiting_for.get_state() in ACTIVE_STATES:
            self.feedback_message = f"stepped aside for task {waiting_for.id}"
            self.stop(Status.FAILURE)
            yield self
            return
        self._yield_to = None
        yield from super().tick()

    def update(self) -> Status:
        status = self.decorated.status
        if status in (Status.SUCCESS, Status.FAILURE) and self.status == Status.RUNNING:
            task = self._current_task()
            if task is not None and task.get_state() in ACTIVE_STATES:
                self._yield_to = task
        if status == Status.SUCCESS:
            return Status.FAILURE
        if status == Status.FAILURE:
            warn_once(f"priority-failure-{id(self)}", "priority branch '%s' FAILED: our root lets the task "
                      "branches run (the published TaskTreesManager's root Sequence held them back)",
                      self.decorated.name)
        elif status == Status.RUNNING and self.status != Status.RUNNING:
            task = self._current_task()
            if task is not None and task.get_state() is TaskStates.WORKING:
                _log.warning("priority branch '%s' became active and pre-empts task %s (it ends ABORTED; "
                             "the published TaskTreesManager let a running task finish first)",
                             self.decorated.name, task.id)
        return status


class TaskTreesManager:
    """The published task trees manager base class (see the module docstring).

    `arm_commander` is required. Ours, by keyword: `name` (a blackboard namespace `/<name>`
    instead of the published root), `scene` (our task scene model on the blackboard),
    `handle_sigint` (published: SIGINT shuts the manager down and exits; installed only from the
    main thread over Python's default handler, restored by `shutdown()`).
    """

    def __init__(self, arm_commander: Any, *, name: Optional[str] = None, scene: Any = None,
                 handle_sigint: bool = True) -> None:
        if arm_commander is None:
            raise ValueError(f"{type(self).__name__}: arm_commander is required (got None)")
        self.arm_commander = arm_commander
        manager_name = name if name is not None else "task_trees_manager"
        self.task_manager = TaskManager(manager_name, tick_rate_hz=100.0, arm_commander=arm_commander,
                                        scene=scene, estop=self._estop_source(),
                                        namespace=None if name is not None else "/")
        self.the_blackboard = py_trees.blackboard.Client(name=f"{type(self).__name__}_{manager_name}",
                                                         namespace=self.task_manager.namespace)
        self.the_blackboard.register_key(key="task", access=Access.WRITE)
        self.bt: Any = _TreeNotInstalled()
        self.to_shutdown = False
        self.num_initialize_branch = 0
        self.num_priority_branch = 0
        self._shutdown_event = threading.Event()
        self._sigint_installed = False
        self.task_manager.add_tick_hooks(before=self._call_pre_tick_handler, after=self._call_post_tick_handler)
        if handle_sigint:
            self._install_sigint()

    # -- hooks for subclasses (published names) ----------------------------------------------------
    def _estop_source(self) -> Optional[Callable[[], bool]]:
        """The e-stop source of our TaskManager (True = asserted); none for the unguarded manager."""
        return None

    def _pre_tick_handler(self, tree: Any) -> None:
        """Called in the tick thread before each tick (published hook; override, must not block)."""

    def _post_tick_handler(self, tree: Any) -> None:
        """Called in the tick thread after each tick (published hook; override, must not block)."""

    def _call_pre_tick_handler(self) -> None:
        self._pre_tick_handler(self.task_manager.tree)

    def _call_post_tick_handler(self) -> None:
        self._post_tick_handler(self.task_manager.tree)

    def _task_branch_guard(self) -> tuple:
        """(extra guard condition, trip state) of every task branch; none for the unguarded manager."""
        return True, None

    # -- building (published names) -------------------------------------------------------------
    def _set_initialize_branch(self, branch: SubtreeSource) -> None:
        """The branch run once before anything else (published: a OneShot; ours RunOnce). Once only."""
        if self.num_initialize_branch > 0:
            raise ValueError(f"{type(self).__name__}._set_initialize_branch: the initialization branch is "
                             f"set already (once only, as published)")
        self.task_manager.set_init_branch(branch)
        self.num_initialize_branch = 1

    def _add_priority_branch(self, branch: py_trees.behaviour.Behaviour) -> None:
        """A priority branch below the previous ones (see PublishedPriorityBranch)."""
        if not isinstance(branch, py_trees.behaviour.Behaviour):
            raise TypeError(f"{type(self).__name__}._add_priority_branch: expected a py_trees behaviour or "
                            f"composite, got {short_repr(branch)}")
        self.num_priority_branch += 1
        wrapped = PublishedPriorityBranch(branch, lambda: self.task_manager.current_task)
        self.task_manager.add_priority_branch(wrapped.name, wrapped)

    def _add_task_branch(self, branch: SubtreeSource, task_class: Optional[type] = None) -> None:
        """The branch run for tasks of `task_class` (a subclass of BasicTask / Task), matched by
        the class name. Published `task_class=None` (a branch with its own task checks) is not
        supported: our skeleton does the checks, so it needs the class."""
        if task_class is None:
            raise ValueError(f"{type(self).__name__}._add_task_branch: task_class is required here (the published "
                             f"manager accepted None for a branch with its own task checks; ours adds them)")
        if not (isinstance(task_class, type) and issubclass(task_class, Task)):
            raise TypeError(f"{type(self).__name__}._add_task_branch: task_class must be a subclass of "
                            f"BasicTask, got {short_repr(task_class)}")
        condition, trip_state = self._task_branch_guard()
        self.task_manager.register_task(task_class.__name__, branch, guard_condition=condition,
                                        guard_trip_state=trip_state)

    def _install_bt_and_spin(self, bt: Any, spin_period_ms: float = 10, startup_wait_sec: float = 3.0) -> None:
        """Build our tree from the added branches and start ticking every `spin_period_ms` in a
        thread, after waiting `startup_wait_sec` (published defaults). Pass `self.bt`."""
        if bt is None:
            raise ValueError(f"{type(self).__name__}._install_bt_and_spin: bt is None (pass self.bt)")
        if bt is not self.bt:
            raise ValueError(f"{type(self).__name__}._install_bt_and_spin: pass self.bt; our manager builds "
                             f"its tree from the branches added with _set_initialize_branch, "
                             f"_add_priority_branch and _add_task_branch, got {short_repr(bt)}")
        period = finite_float(spin_period_ms, "spin_period_ms", error=ValueError, minimum=1.0, maximum=10000.0)
        wait = finite_float(startup_wait_sec, "startup_wait_sec", error=ValueError, non_negative=True,
                            maximum=600.0)
        self.task_manager.tick_period = period / 1000.0
        if wait > 0:
            time.sleep(wait)
        self.task_manager.start()
        # Published: the key 'task' exists only once a task was submitted (programs test
        # exists('task') before reading it); our manager starts with it set to None.
        self.the_blackboard.unset("task")
        self.bt = self.task_manager.tree

    # -- running ---------------------------------------------------------------------------------
    def spin(self) -> None:
        """Block until the manager shuts down (published), checking every second."""
        if not self.task_manager.running and not self.to_shutdown:
            _log.warning("%s.spin(): the tree is not ticking (call _install_bt_and_spin first)", type(self).__name__)
            return
        while not self._shutdown_event.wait(1.0):
            if not self.task_manager.running:
                break

    def shutdown(self) -> None:
        """Stop the tree (aborting a running command; an active task ends ABORTED), then abort
        the commander's move waiting for it (published) and release `spin()`."""
        stopped = self.task_manager.shutdown()
        if not stopped:
            _log.error("%s.shutdown(): the tick thread did not stop in time", type(self).__name__)
        try:
            self.arm_commander.abort_move(wait=True)
        except Exception as exc:  # noqa: BLE001 - shutting down must get through a faulty commander
            _log.error("%s.shutdown(): abort_move failed: %s: %s", type(self).__name__, type(exc).__name__, exc)
        self.to_shutdown = True
        self._shutdown_event.set()
        self._restore_sigint()

    def stop(self, *args: Any, **kwargs: Any) -> None:
        """The SIGINT handler (published): shut down and exit."""
        _log.warning("%s: SIGINT received, shutting the task trees manager down", type(self).__name__)
        self.shutdown()
        raise SystemExit(0)

    def _install_sigint(self) -> None:
        if threading.current_thread() is threading.main_thread() \
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, self.stop)
            self._sigint_installed = True

    def _restore_sigint(self) -> None:
        if self._sigint_installed and threading.current_thread() is threading.main_thread():
            if signal.getsignal(signal.SIGINT) == self.stop:
                signal.signal(signal.SIGINT, signal.default_int_handler)
            self._sigint_installed = False

    # -- tasks -----------------------------------------------------------------------------------
    def submit_task(self, the_task: Task) -> bool:
        """Submit a task; True if accepted. A refusal returns False (published) with our reason
        logged (ours, `TaskManager.submit_task`, raises TaskRefused)."""
        if not isinstance(the_task, Task):
            raise TypeError(f"{type(self).__name__}.submit_task: expected a BasicTask, got {short_repr(the_task)}")
        try:
            self.task_manager.submit_task(the_task)
        except TaskRefused as exc:
            _log.error("%s.submit_task(%s) refused: %s", type(self).__name__, the_task.id, exc)
            return False
        return True

    def get_submitted_task(self) -> Optional[Task]:
        """The task last submitted, or None."""
        return self.task_manager.current_task

    # -- the scene (published helpers, over the published Scene interface) ---------------------
    def _define_named_poses(self, the_scene: Any) -> None:
        """Add the scene's named poses (published `get_named_poses_of_root_as_dict()`) to the commander."""
        for name, joints in _scene_call(the_scene, "get_named_poses_of_root_as_dict").items():
            self.arm_commander.add_named_pose(name, joints)

    def _define_links(self, the_scene: Any, link_type: Any = None, include_list: Optional[list] = None,
                      ignore_list: Optional[list] = None) -> None:
        """Add the scene's collision objects (box, sphere, object) to the commander's scene."""
        types = None if link_type is None else (link_type if isinstance(link_type, list) else [link_type])
        for scene_name in _scene_call(the_scene, "list_scene_names"):
            link = the_scene.get_link_of_scene(scene_name)
            if link is None or (types is not None and link.type not in types) \
                    or (include_list is not None and scene_name not in include_list) \
                    or scene_name in (ignore_list or []):
                continue
            if link.type == "box":
                self.arm_commander.add_box_to_scene(scene_name, link.dimensions, link.xyz, link.rpy, link.parent_frame)
            elif link.type == "sphere":
                self.arm_commander.add_sphere_to_scene(scene_name, link.dimensions, link.xyz, link.parent_frame)
            elif link.type == "object":
                self.arm_commander.add_object_to_scene(scene_name, link.model_file, link.dimensions, link.xyz,
                                                       link.rpy, link.parent_frame)
            else:
                _log.warning("_define_links: scene object %r has an unknown type %r (skipped)", scene_name, link.type)

    def _define_custom_frames(self, the_scene: Any, include_list: Optional[list] = None,
                              ignore_list: Optional[list] = None) -> None:
        """Add the scene's frames as custom transforms of the commander."""
        for frame_name in _scene_call(the_scene, "list_frame_names"):
            if (include_list is not None and frame_name not in include_list) or frame_name in (ignore_list or []):
                continue
            link = the_scene.get_link_of_frame(frame_name)
            self.arm_commander.add_custom_transform(frame_name, link.xyz, link.rpy, link.parent_frame)

    # -- views -----------------------------------------------------------------------------------
    def display_tree(self, branch: Optional[py_trees.behaviour.Behaviour] = None,
                     target_directory: Optional[str] = None, max_width: Optional[float] = 2000) -> dict:
        """Write the tree (or `branch`) as dot, ascii, a table and, with graphviz, the whole tree
        as SVG and PNGs of its parts at most `max_width` px wide (None: one PNG) with an html
        index, into `target_directory` (default: the current directory); returns the paths."""
        from task_trees.views import display  # the views are needed only here
        root = branch if branch is not None else self.task_manager.build().root
        return display.snapshot(root, target_directory or ".", png=shutil.which("dot") is not None,
                                max_width=max_width)


def _scene_call(scene: Any, method: str) -> Any:
    function = getattr(scene, method, None)
    if not callable(function):
        raise TypeError(f"expected a task scene with the published Scene interface ({method}()), "
                        f"got {short_repr(scene)}")
    return function()
