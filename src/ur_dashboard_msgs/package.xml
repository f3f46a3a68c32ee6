<?xml version="1.0"?>
<package format="3">
  <name>ur_dashboard_msgs</name>
  <version>2.1.5</version>
  <description>
    Wire-compatible stand-in for the ur_dashboard_msgs of ROS Noetic's Universal_Robots_ROS_Driver
    (definitions as released since 2.1.0, unchanged through 2.4.1)
    (which Debian does not ship): robot mode, safety mode, program state, the SetMode action and the
    dashboard services, with identical definitions and md5sums. The dashboard's trigger-style
    services (play, stop, power_on, brake_release, unlock_protective_stop, close_safety_popup, ...)
    use std_srvs/Trigger upstream and so need no type here. scripts/setup.sh leaves this package
    out of the build when the system provides ur_dashboard_msgs.
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>

  <export>
    <architecture_independent/>
  </export>
</package>
