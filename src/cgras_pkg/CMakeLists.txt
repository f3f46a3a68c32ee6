cmake_minimum_required(VERSION 3.16)
project(cgras_pkg)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

# No executables of its own: the task server is task_trees_pkg/task_server with the factory
# cgras.ros_task_factory:build_cgras_task_manager (launch/cgras.launch); the mission runner is
# `python -m cgras.ros_mission` (make demo).

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  catkin_install_python(PROGRAMS test/rostest_cgras_mission.py
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  add_rostest(test/cgras_mission.test)
endif()
