"""Behaviour-tree task execution for arm applications (py_trees 2.x)."""
