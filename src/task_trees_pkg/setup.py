"""Installs the Python package `task_trees` and its subpackages (catkin_python_setup), and the
example programs `task_trees_examples` (examples/task_trees_examples, `python -m ...`)."""
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import find_packages, setup

setup(**generate_distutils_setup(
    packages=find_packages("src") + ["task_trees_examples"],
    package_dir={"": "src", "task_trees_examples": "examples/task_trees_examples"}))
