# A robot's state: joint positions (and velocities / efforts when known), multi-DOF joints and the
# objects attached to its links.
sensor_msgs/JointState joint_state
sensor_msgs/MultiDOFJointState multi_dof_joint_state
AttachedCollisionObject[] attached_collision_objects
# true: only what differs from the receiver's current state
bool is_diff
