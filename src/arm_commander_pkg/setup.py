"""Installs the Python package `arm_commander` and its subpackages (catkin_python_setup), and the
example programs `arm_commander_examples` (examples/arm_commander_examples, `python -m ...`)."""
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import find_packages, setup

setup(**generate_distutils_setup(
    packages=find_packages("src") + ["arm_commander_examples"],
    package_dir={"": "src", "arm_commander_examples": "examples/arm_commander_examples"}))
