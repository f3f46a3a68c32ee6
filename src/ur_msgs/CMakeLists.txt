# Message-only package, wire-compatible with ROS Noetic's ur_msgs (see package.xml).
cmake_minimum_required(VERSION 3.16)
project(ur_msgs)

find_package(catkin REQUIRED COMPONENTS geometry_msgs message_generation std_msgs)

add_message_files(DIRECTORY msg FILES
  Analog.msg
  Digital.msg
  IOStates.msg
  MasterboardDataMsg.msg
  RobotModeDataMsg.msg
  RobotStateRTMsg.msg
  ToolDataMsg.msg)

add_service_files(DIRECTORY srv FILES
  SetIO.srv
  SetPayload.srv
  SetSpeedSliderFraction.srv)

generate_messages(DEPENDENCIES geometry_msgs std_msgs)

catkin_package(CATKIN_DEPENDS geometry_msgs message_runtime std_msgs)
