<?xml version="1.0"?>
<package format="3">
  <name>object_recognition_msgs</name>
  <version>0.4.2</version>
  <description>
    Wire-compatible stand-in for ROS Noetic's object_recognition_msgs (which Debian does not
    ship): only ObjectType, the one type moveit_msgs/CollisionObject refers to, with an identical
    definition and md5sum. scripts/setup.sh leaves this package out of the build when the system
    provides object_recognition_msgs.
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <export>
    <architecture_independent/>
  </export>
</package>
