"""Installs the Python package `cgras` (catkin_python_setup)."""
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["cgras"], package_dir={"": "src"}))
