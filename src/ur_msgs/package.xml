<?xml version="1.0"?>
<package format="3">
  <name>ur_msgs</name>
  <version>1.3.4</version>
  <description>
    Wire-compatible stand-in for ROS Noetic's ur_msgs 1.3.4 (which Debian does not ship): the
    Universal Robots I/O, payload and speed-slider types used by ur_robot_driver, with identical
    definitions and md5sums. scripts/setup.sh leaves this package out of the build when the
    system provides ur_msgs.
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>

  <export>
    <architecture_independent/>
  </export>
</package>
