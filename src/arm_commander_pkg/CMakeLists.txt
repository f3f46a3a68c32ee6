cmake_minimum_required(VERSION 3.16)
project(arm_commander_pkg)

find_package(catkin REQUIRED COMPONENTS
  message_generation actionlib_msgs geometry_msgs sensor_msgs std_msgs trajectory_msgs)

catkin_python_setup()

add_message_files(FILES JointTolerance.msg RobotStatus.msg
  # commander node
  SceneObject.msg NamedPose.msg CustomFrame.msg JointConstraint.msg OrientationConstraint.msg
  PositionConstraint.msg PathConstraints.msg MoveTarget.msg FrameRegistry.msg ServoTwist.msg
  EndEffectorCommand.msg TrackTarget.msg)
add_service_files(FILES CaptureImage.srv
  # commander node
  AddSceneObject.srv MoveSceneObject.srv RemoveSceneObject.srv ListSceneObjects.srv
  GetSceneObject.srv AttachSceneObject.srv DetachSceneObject.srv SetWorkspaceWalls.srv
  ListNamedPoses.srv AddNamedPose.srv RemoveNamedPose.srv SaveNamedPoses.srv LoadNamedPoses.srv
  AddCustomFrame.srv UpdateCustomFrame.srv RemoveCustomFrame.srv ListCustomFrames.srv GetFramePose.srv
  SetCellFramePose.srv
  ComputeFK.srv ComputeIK.srv CheckStateValidity.srv GetRobotInfo.srv
  ListEndEffectorCommands.srv SetEndEffector.srv GetEndEffectorState.srv
  # workspace_arbiter (shared-workspace planning)
  ReserveMotion.srv ReleaseMotion.srv GetWorkspaceObstacles.srv)
add_action_files(FILES FollowJointTrajectory.action
  # commander node
  Move.action Servo.action Track.action)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs sensor_msgs std_msgs trajectory_msgs)

# Loopback by default: ROS_IP=127.0.0.1 unless ROS_IP/ROS_HOSTNAME is set, and ROS_ETC_DIR =
# etc/ros (a roscore.xml starting our Python rosout). README: "Network exposure".
catkin_add_env_hooks(50.arm_commander_loopback SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

catkin_package(CATKIN_DEPENDS message_runtime actionlib_msgs geometry_msgs sensor_msgs std_msgs
  trajectory_msgs)

catkin_install_python(PROGRAMS
  nodes/sim_driver
  nodes/commander_node
  nodes/workspace_arbiter
  nodes/rviz_check
  nodes/setup_assistant
  nodes/launch_check
  nodes/rosout
  nodes/state_publisher
  nodes/bag_recorder
  nodes/prefixed_urdf
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY etc DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
