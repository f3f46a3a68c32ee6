"""Example programs of the task_trees behaviours and task manager (see README.md in this folder)."""
