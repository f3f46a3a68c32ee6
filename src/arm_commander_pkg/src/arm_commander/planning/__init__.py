"""Planning library of the general commander (ROS-free): robot model, FK/IK, planning scene and
collision checking, OMPL planning, constraints, cartesian paths and time parameterization.

This package imports no ROS module. Import the submodules directly, e.g.
``from arm_commander.planning.robot_model import RobotModel``; the most used names of the
kinematics and timing part are re-exported here.
"""
from arm_commander.planning.errors import (
                     CollisionError,
                     InvalidInputError,
                     JointLimitError,
                     ModelError,
                     PlanningError,
                     PlanningFailedError,
                     TrajectoryError,
                     UnknownNameError,
                     UnreachableError,
                     UnsupportedKinematicsError,
)
from arm_commander.planning.ik_numeric import IkMode, NumericIkOptions
from arm_commander.planning.kinematics import (
                     IkResult,
                     IkStatus,
                     KinematicsSolver,
                     ik_solutions,
                     solve_ik,
                     solve_orientation_ik,
                     solve_position_ik,
)
from arm_commander.planning.robot_model import RobotModel, check_pose
from arm_commander.planning.time_parameterization import TimingMethod, Trajectory, retime, time_parameterize

__all__ = [
    "CollisionError", "InvalidInputError", "JointLimitError", "ModelError", "PlanningError",
    "PlanningFailedError", "TrajectoryError", "UnknownNameError", "UnreachableError",
    "UnsupportedKinematicsError", "RobotModel", "check_pose", "IkMode", "NumericIkOptions",
    "IkResult", "IkStatus", "KinematicsSolver", "ik_solutions", "solve_ik",
    "solve_orientation_ik", "solve_position_ik", "TimingMethod", "Trajectory", "retime",
    "time_parameterize",
]
