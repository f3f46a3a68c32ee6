cmake_minimum_required(VERSION 3.16)
project(arm_commander_pkg)

find_package(catkin REQUIRED COMPONENTS
  message_generation actionlib_msgs geometry_msgs sensor_msgs std_msgs trajectory_msgs)

catkin_python_setup()

add_message_files(FILES JointTolerance.msg RobotStatus.msg)
add_service_files(FILES CaptureImage.srv)
add_action_files(FILES FollowJointTrajectory.action)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs sensor_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS message_runtime actionlib_msgs geometry_msgs sensor_msgs std_msgs
  trajectory_msgs)

catkin_install_python(PROGRAMS
  nodes/sim_driver
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
