<?xml version="1.0"?>
<package format="3">
  <name>task_trees_pkg</name>
  <version>0.1.0</version>
  <description>
    Task execution on py_trees 2.x for any arm application: conditional behaviours, the
    commander behaviour library, design-pattern helpers, the task manager, the task scene
    model and an actionlib task server (module task_trees).
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>python3-setuptools</build_depend>

  <depend>actionlib_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>arm_commander_pkg</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- py_trees 2.x comes from PyPI (requirements.txt). -->

  <!-- graphviz (the dot program) renders tree snapshots as PNG; it is a Debian package of
       scripts/apt-packages.txt, not a rosdep key, so it is not listed here. -->

  <test_depend>rostest</test_depend>
  <test_depend>control_msgs</test_depend>
</package>
