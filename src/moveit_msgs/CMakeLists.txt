# Message-only package, wire-compatible with ROS Noetic's moveit_msgs (see package.xml).
cmake_minimum_required(VERSION 3.16)
project(moveit_msgs)

find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation shape_msgs std_msgs)

add_message_files(DIRECTORY msg FILES
  BoundingVolume.msg
  Constraints.msg
  JointConstraint.msg
  MoveItErrorCodes.msg
  OrientationConstraint.msg
  PositionConstraint.msg
  VisibilityConstraint.msg)

generate_messages(DEPENDENCIES geometry_msgs shape_msgs std_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime shape_msgs std_msgs)
