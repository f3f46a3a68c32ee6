"""Installs the Python package `arm_commander` (catkin_python_setup)."""
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["arm_commander"], package_dir={"": "src"}))
