<?xml version="1.0"?>
<package format="3">
  <name>arm_commander_pkg</name>
  <version>0.1.0</version>
  <description>
    Robot layer and general commander of the workspace: the PyBullet UR10 driver node with
    FollowJointTrajectory semantics, the ROS-free planning library (Pinocchio, OMPL), the
    MoveIt-like commander node and the GeneralCommander Python API (module arm_commander).
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>python3-setuptools</build_depend>

  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>controller_manager_msgs</exec_depend>
  <exec_depend>ur_msgs</exec_depend>
  <exec_depend>ur_dashboard_msgs</exec_depend>
  <exec_depend>moveit_msgs</exec_depend>  <!-- arm_commander.tools.ros -->
  <exec_depend>shape_msgs</exec_depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>genpy</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>  <!-- state_publisher:=robot_state_publisher -->
  <exec_depend>rosbag</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rviz</exec_depend>  <!-- nodes/rviz_check: librviz through python3-rviz -->
  <exec_depend>python_qt_binding</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pybullet, pin (Pinocchio), ompl and toppra come from PyPI (requirements.txt). -->

  <test_depend>rostest</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>tf2_msgs</test_depend>
</package>
