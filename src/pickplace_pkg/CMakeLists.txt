cmake_minimum_required(VERSION 3.16)
project(pickplace_pkg)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)

catkin_python_setup()

add_message_files(FILES DetectedObject.msg DetectedObjects.msg ConveyorState.msg ObjectOutcome.msg PickReport.msg)
add_service_files(FILES SetConveyorSpeed.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

# The mission runner is `python -m pickplace.ros.mission` (make demo-pickplace); the task server
# is task_trees_pkg/task_server with this package's task factory (launch/pickplace.launch).

catkin_install_python(PROGRAMS
  nodes/perception
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
