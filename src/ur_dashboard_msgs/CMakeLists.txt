# Message-only package, wire-compatible with ROS Noetic's ur_dashboard_msgs (see package.xml).
cmake_minimum_required(VERSION 3.16)
project(ur_dashboard_msgs)

find_package(catkin REQUIRED COMPONENTS actionlib_msgs message_generation std_msgs)

add_message_files(DIRECTORY msg FILES
  ProgramState.msg
  RobotMode.msg
  SafetyMode.msg)

add_service_files(DIRECTORY srv FILES
  AddToLog.srv
  GetLoadedProgram.srv
  GetProgramState.srv
  GetRobotMode.srv
  GetSafetyMode.srv
  IsInRemoteControl.srv
  IsProgramRunning.srv
  IsProgramSaved.srv
  Load.srv
  Popup.srv
  RawRequest.srv)

add_action_files(DIRECTORY action FILES
  SetMode.action)

generate_messages(DEPENDENCIES actionlib_msgs std_msgs)

catkin_package(CATKIN_DEPENDS actionlib_msgs message_runtime std_msgs)
