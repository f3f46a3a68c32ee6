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

# The compiled batch check of the coal backend (csrc/edge_batch.cpp, loaded by
# arm_commander.planning.collision.edge_batch from devel/lib): built against the coal of the
# workspace's .venv (its cmeel prefix) or of ARM_COMMANDER_COAL_PREFIX; without coal's headers
# it is skipped and the planner checks states from Python, with the same answers.
set(ARM_COMMANDER_COAL_PREFIX "" CACHE PATH "prefix holding include/coal and lib/libcoal.so")
set(_coal_prefix "${ARM_COMMANDER_COAL_PREFIX}")
if(NOT _coal_prefix)
  file(GLOB _coal_prefixes "${CMAKE_SOURCE_DIR}/.venv/lib/python3*/site-packages/cmeel.prefix")
  if(_coal_prefixes)
    list(GET _coal_prefixes 0 _coal_prefix)
  endif()
endif()
find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATH_SUFFIXES eigen3 HINTS "${_coal_prefix}/include")
if(_coal_prefix AND EXISTS "${_coal_prefix}/include/coal/collision.h" AND EXISTS "${_coal_prefix}/lib/libcoal.so"
   AND EIGEN3_INCLUDE_DIR)
  add_library(arm_commander_edge_batch SHARED csrc/edge_batch.cpp)
  set_target_properties(arm_commander_edge_batch PROPERTIES CXX_STANDARD 17 BUILD_RPATH "${_coal_prefix}/lib")
  # Eigen's run-time assertions make it 7x slower: this library is built optimised whatever the build type.
  target_compile_options(arm_commander_edge_batch PRIVATE -O3 -Wno-deprecated-declarations)
  target_compile_definitions(arm_commander_edge_batch PRIVATE NDEBUG)
  target_include_directories(arm_commander_edge_batch SYSTEM PRIVATE "${_coal_prefix}/include" "${EIGEN3_INCLUDE_DIR}")
  target_link_libraries(arm_commander_edge_batch "${_coal_prefix}/lib/libcoal.so")
else()
  message(STATUS "arm_commander_pkg: coal headers not found, the compiled batch check is not built")
endif()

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
