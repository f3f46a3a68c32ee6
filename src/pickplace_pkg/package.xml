<?xml version="1.0"?>
<package format="3">
  <name>pickplace_pkg</name>
  <version>0.1.0</version>
  <description>
    Conveyor pick-and-place (report 2.1): a belt carrying objects past an overhead camera, a
    suction gripper driven through the robot's digital I/O, perception with tracking, moving
    targets, its task tree and task server (module pickplace). Uses only the public APIs of
    arm_commander and task_trees.
  </description>
  <maintainer email="dev@example.com">Platform developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>python3-setuptools</build_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <build_depend>geometry_msgs</build_depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>arm_commander_pkg</exec_depend>
  <exec_depend>task_trees_pkg</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- opencv-python-headless comes from PyPI (requirements.txt). -->

  <test_depend>rostest</test_depend>
  <test_depend>actionlib_msgs</test_depend>
</package>
