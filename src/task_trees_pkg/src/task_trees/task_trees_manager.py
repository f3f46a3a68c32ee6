"""The published module name `task_trees.task_trees_manager`: the manager base classes and the
task base class with the published interface (see `task_trees.manager.published_manager`,
`published_guarded`, `published_task` and `published_basic`; the README's migration table lists the differences)."""
from task_trees.manager.published_basic import BasicTaskTreesManager
from task_trees.manager.published_guarded import GuardedTaskTreesManager
from task_trees.manager.published_manager import PublishedPriorityBranch, TaskTreesManager
from task_trees.manager.published_task import BasicTask
from task_trees.manager.task import COMPLETION_STATES, TaskStates

__all__ = ["BasicTask", "BasicTaskTreesManager", "COMPLETION_STATES", "GuardedTaskTreesManager",
           "PublishedPriorityBranch", "TaskStates", "TaskTreesManager"]
