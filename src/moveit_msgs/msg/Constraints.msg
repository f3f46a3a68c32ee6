# Motion planning constraints that hold all at once (a path or goal satisfies every entry).
string name

JointConstraint[] joint_constraints
PositionConstraint[] position_constraints
OrientationConstraint[] orientation_constraints
VisibilityConstraint[] visibility_constraints
