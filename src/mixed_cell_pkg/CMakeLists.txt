cmake_minimum_required(VERSION 3.16)
project(mixed_cell_pkg)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

# No executables of its own: the mixed cell's mission runner is `python -m mixed_cell.ros.mission`
# (make demo-mixed) on launch/cell_mixed.launch; its tests run through pytest (make test).
