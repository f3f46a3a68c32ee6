"""Conveyor pick-and-place on the platform (report 2.1), using only the public APIs of
`arm_commander` and `task_trees`."""
