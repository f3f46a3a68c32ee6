# A trajectory of a robot: its single-DOF joints and (empty for an arm) its multi-DOF joints.
trajectory_msgs/JointTrajectory joint_trajectory
trajectory_msgs/MultiDOFJointTrajectory multi_dof_joint_trajectory
