"""The published module name `task_trees.states`: `TaskStates` and `COMPLETION_STATES`.

Ours include CANCELLED as a completion state (published: a transient state before ABORTED), and
the members' values are their names (published: small integers); compare members, not values."""
from task_trees.manager.task import COMPLETION_STATES, TaskStates

__all__ = ["COMPLETION_STATES", "TaskStates"]
