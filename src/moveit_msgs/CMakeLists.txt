# Message-only package, wire-compatible with ROS Noetic's moveit_msgs (see package.xml).
cmake_minimum_required(VERSION 3.16)
project(moveit_msgs)

find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation object_recognition_msgs sensor_msgs
             shape_msgs std_msgs trajectory_msgs)

add_message_files(DIRECTORY msg FILES
  AttachedCollisionObject.msg
  BoundingVolume.msg
  CollisionObject.msg
  Constraints.msg
  DisplayTrajectory.msg
  JointConstraint.msg
  MoveItErrorCodes.msg
  OrientationConstraint.msg
  PositionConstraint.msg
  RobotState.msg
  RobotTrajectory.msg
  VisibilityConstraint.msg)

generate_messages(DEPENDENCIES geometry_msgs object_recognition_msgs sensor_msgs shape_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime object_recognition_msgs sensor_msgs shape_msgs std_msgs
               trajectory_msgs)
