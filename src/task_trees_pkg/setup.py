"""Installs the Python package `task_trees` (catkin_python_setup)."""
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["task_trees"], package_dir={"": "src"}))
