<?xml version="1.0"?>
<package format="3">
  <name>control_msgs</name>
  <version>1.5.2</version>
  <description>
    Wire-compatible stand-in for ROS Noetic's control_msgs 1.5.2 (which Debian does not ship):
    the subset of its types this workspace uses, with identical definitions and md5sums.
    scripts/setup.sh leaves this package out of the build when the system provides control_msgs.
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <exec_depend>message_runtime</exec_depend>

  <export>
    <architecture_independent/>
  </export>
</package>
