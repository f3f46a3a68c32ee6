"""Blackboard keys of a task manager, relative to the manager's namespace `/<manager_name>`.

Each task manager owns one namespace, so two managers (two arms) in one process never share a
key: manager `arm1` keeps its current task at `/arm1/task`, manager `arm2` at `/arm2/task`.
Behaviours learn the namespace at setup (`setup(blackboard_namespace='/arm1')`) or from their
constructor, and read these keys through py_trees blackboard Clients bound to it.
"""
from __future__ import annotations

import re

TASK = "task"            # the Task the tree is working on (or the last one it finished)
SCENE = "scene"          # the task scene model (TaskSceneModel) used to resolve logical names
ESTOP = "estop"          # truthy while an emergency stop is asserted (written by a node or an app)

ROOT_NAMESPACE = "/"
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def namespace_for(manager_name: str) -> str:
    """The blackboard namespace of a manager: `/<manager_name>`. Rejects names py_trees can't use."""
    if not isinstance(manager_name, str) or not _NAME_RE.match(manager_name):
        raise ValueError(f"task manager name {manager_name!r} must be an identifier "
                         f"(letters, digits, '_', not starting with a digit): it names the "
                         f"blackboard namespace '/<name>'")
    return "/" + manager_name


def absolute(namespace: str, key: str) -> str:
    """The absolute blackboard name of `key` in `namespace`, e.g. ('/arm1', 'task') -> '/arm1/task'."""
    return namespace.rstrip("/") + "/" + key


def check_namespace(namespace: str) -> str:
    """A namespace given directly: '/' (the root, the published task_trees layout) or
    '/<identifier>'. Returns it; raises ValueError naming a bad one."""
    if namespace == ROOT_NAMESPACE:
        return namespace
    if not isinstance(namespace, str) or not namespace.startswith("/") or not _NAME_RE.match(namespace[1:]):
        raise ValueError(f"blackboard namespace {namespace!r} must be '/' or '/<identifier>'")
    return namespace
