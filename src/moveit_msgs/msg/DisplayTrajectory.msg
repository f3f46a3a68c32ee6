# What MoveIt's move_group publishes on display_planned_path for its RViz plug-in: the planned
# trajectories of one robot model and the state they start from.
string model_id
RobotTrajectory[] trajectory
RobotState trajectory_start
