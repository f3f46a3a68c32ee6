"""The ROS edge of ``arm_commander.tools``: the published tool functions returning genuine ROS
messages (geometry_msgs, moveit_msgs, ...), for programs that publish what the tools build."""
