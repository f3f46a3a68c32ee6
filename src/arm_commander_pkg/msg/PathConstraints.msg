# Constraints every state of a planned or cartesian path must satisfy (all at once).
JointConstraint[] joints
OrientationConstraint[] orientations
PositionConstraint[] positions
