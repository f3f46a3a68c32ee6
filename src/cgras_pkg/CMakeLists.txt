cmake_minimum_required(VERSION 3.16)
project(cgras_pkg)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)

catkin_python_setup()

add_message_files(FILES TagDetection.msg TankCalibration.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

# No executables of its own: the task server is task_trees_pkg/task_server with the factory
# cgras.ros.task_factory:build_cgras_task_manager (launch/cgras.launch), and the mission runner
# is `python -m cgras.ros.mission` (make demo). The rostest file test/cgras_mission.test runs
# through tests/test_rostest.py (make test); its test node is found in test/ by rostest.
