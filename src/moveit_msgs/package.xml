<?xml version="1.0"?>
<package format="3">
  <name>moveit_msgs</name>
  <version>0.11.4</version>
  <description>
    Wire-compatible stand-in for ROS Noetic's moveit_msgs 0.11.4 (which Debian does not ship):
    the path-constraint types (Constraints and its parts), MoveItErrorCodes and the planned-path
    display (DisplayTrajectory, RobotTrajectory, RobotState, AttachedCollisionObject,
    CollisionObject), with identical definitions and md5sums. scripts/setup.sh leaves this package out of the build when the
    system provides moveit_msgs.
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>object_recognition_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>message_runtime</exec_depend>

  <export>
    <architecture_independent/>
  </export>
</package>
