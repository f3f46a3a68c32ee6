# Top-level CMake file of the catkin workspace. The repository root is the source space
# (catkin_make --source .), so build/ and devel/ land beside src/. catkin finds packages by
# scanning for package.xml; the Makefile puts a CATKIN_IGNORE into .venv/ (whose PyPI
# packages ship package.xml files of their own) and into the output folders.
cmake_minimum_required(VERSION 3.16)
project(cgras_workspace)
set(CATKIN_TOPLEVEL TRUE)
# catkin's own toplevel.cmake does the same: the flag makes catkinConfig include all.cmake,
# and it must be unset again before the packages call find_package(catkin COMPONENTS ...).
set(CATKIN_TOPLEVEL_FIND_PACKAGE TRUE)
find_package(catkin REQUIRED NO_POLICY_SCOPE)
unset(CATKIN_TOPLEVEL_FIND_PACKAGE)
catkin_workspace()
