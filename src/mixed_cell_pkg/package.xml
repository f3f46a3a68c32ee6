<?xml version="1.0"?>
<package format="3">
  <name>mixed_cell_pkg</name>
  <version>0.1.0</version>
  <description>
    A cell of two applications side by side in one world: one UR10 doing CGRAS on its tank while
    another does the conveyor pick-and-place, each with its own commander and task server on one
    master (module mixed_cell: the mission of both arms).
  </description>
  <maintainer email="dev@example.com">CGRAS developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>python3-setuptools</build_depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>arm_commander_pkg</exec_depend>
  <exec_depend>task_trees_pkg</exec_depend>
  <exec_depend>cgras_pkg</exec_depend>
  <exec_depend>pickplace_pkg</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>rostest</test_depend>
</package>
