"""Helpers with the names of the published ``arm_commander.tools`` modules, ROS-free.

* :mod:`.moveit_tools`: path-constraint builders (moveit_msgs look-alikes that
  ``GeneralCommander.add_path_constraints`` accepts), MoveItErrorCodes / GoalStatus code maps;
* :mod:`.pose_tools`: pose list / Pose / PoseStamped conversions and comparisons;
* :mod:`.rospkg_tools`: ``PackageFile`` (``package://`` and ``file://`` URIs to paths);
* :mod:`.messages`: the look-alike message classes they return.

The same functions returning genuine ROS messages (to publish them) are in
:mod:`arm_commander.tools.ros` (``moveit_tools``, ``pose_tools``).
"""
