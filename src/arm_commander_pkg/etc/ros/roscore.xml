<!--
  ROS core of this workspace (found through ROS_ETC_DIR, set by the env hook
  env-hooks/50.arm_commander_loopback.sh.em; roslaunch's get_roscore_filename reads
  $ROS_ETC_DIR/roscore.xml). The same as Debian's /etc/ros/roscore.xml but for the rosout
  node: arm_commander_pkg's Python rosout (subscribes /rosout, publishes /rosout_agg, writes
  rosout.log in the run's log directory) binds to loopback when ROS_IP is 127.0.0.1, where
  Debian's C++ rosout keeps its XML-RPC server on 0.0.0.0. `roscore`, roslaunch and rostest
  all start the core from this file.
  -->
<launch>
  <group ns="/">
    <param name="rosversion" command="rosversion roslaunch" />
    <param name="rosdistro" command="rosversion -d" />
    <node pkg="arm_commander_pkg" type="rosout" name="rosout" respawn="true"/>
  </group>
</launch>
