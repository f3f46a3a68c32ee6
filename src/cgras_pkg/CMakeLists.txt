cmake_minimum_required(VERSION 3.16)
project(cgras_pkg)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

# No executables of its own: the task server is task_trees_pkg/task_server with the factory
# cgras.ros.task_factory:build_cgras_task_manager (launch/cgras.launch), and the mission runner
# is `python -m cgras.ros.mission` (make demo). The rostest file test/cgras_mission.test runs
# through tests/test_rostest.py (make test); its test node is found in test/ by rostest.
