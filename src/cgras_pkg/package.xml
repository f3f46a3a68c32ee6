<?xml version="1.0"?>
<package format="3">
  <name>cgras_pkg</name>
  <version>0.1.0</version>
  <description>
    The CGRAS underwater-imaging application: tank calibration from AprilTags, tile-by-tile
    image capture, its task scene, condition units, behaviours, tree and task server (module cgras).
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>python3-setuptools</build_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <build_depend>geometry_msgs</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>arm_commander_pkg</exec_depend>
  <exec_depend>task_trees_pkg</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>ur_dashboard_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- opencv-python-headless comes from PyPI (requirements.txt). -->

  <test_depend>rostest</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>tf2_msgs</test_depend>
  <test_depend>rosservice</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>std_srvs</test_depend>
  <test_depend>ur_msgs</test_depend>
</package>
