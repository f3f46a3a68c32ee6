cmake_minimum_required(VERSION 3.16)
project(task_trees_pkg)

find_package(catkin REQUIRED COMPONENTS message_generation actionlib_msgs std_msgs)

catkin_python_setup()

add_message_files(FILES TaskProgress.msg TaskStatus.msg)
add_action_files(FILES Task.action)
generate_messages(DEPENDENCIES actionlib_msgs std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime actionlib_msgs std_msgs)

catkin_install_python(PROGRAMS
  nodes/task_server
  nodes/task_client
  nodes/status_marker
  nodes/run_report
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
