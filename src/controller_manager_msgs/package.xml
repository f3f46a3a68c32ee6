<?xml version="1.0"?>
<package format="3">
  <name>controller_manager_msgs</name>
  <version>0.20.0</version>
  <description>
    Wire-compatible stand-in for ROS Noetic's controller_manager_msgs 0.20.0 (ros_control; Debian
    does not ship it): controller states, statistics and the controller manager's services, with
    identical definitions and md5sums. scripts/setup.sh leaves this package out of the build when
    the system provides controller_manager_msgs.
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>

  <export>
    <architecture_independent/>
  </export>
</package>
