"""ROS-free look-alikes of the ROS messages the published tools return.

Same class names, field names, field order and constants as geometry_msgs, std_msgs,
shape_msgs, moveit_msgs and actionlib_msgs, so code written against the published
``arm_commander.tools`` (``c.constraint_region.primitives[0].dimensions``,
``MoveItErrorCodes.SUCCESS``) runs unchanged without ROS. The commander (both cores) reads them
like the genuine messages; :func:`arm_commander.tools.ros.messages.to_message` turns any of
them into the genuine message where one has to be published.

The pose types are those of the commander API (:mod:`arm_commander.api.poses`), which both
cores already return.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List

from arm_commander.api.poses import Header, Point, Pose, PoseStamped, Quaternion

__all__ = ["Header", "Point", "Quaternion", "Pose", "PoseStamped", "Vector3", "Transform", "TransformStamped",
           "PointStamped", "SolidPrimitive", "MeshTriangle", "Mesh", "BoundingVolume", "JointConstraint",
           "PositionConstraint", "OrientationConstraint", "VisibilityConstraint", "Constraints",
           "MoveItErrorCodes", "GoalStatus"]


# ------------------------------------------------------------------ geometry_msgs
@dataclass
class Vector3:
    """geometry_msgs/Vector3."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass
class Transform:
    """geometry_msgs/Transform."""

    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped:
    """geometry_msgs/TransformStamped: ``transform`` places ``child_frame_id`` in ``header.frame_id``."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class PointStamped:
    """geometry_msgs/PointStamped."""

    header: Header = field(default_factory=Header)
    point: Point = field(default_factory=Point)


# ------------------------------------------------------------------ shape_msgs
@dataclass
class SolidPrimitive:
    """shape_msgs/SolidPrimitive: ``type`` one of the shape constants, ``dimensions`` indexed by the
    dimension constants (a BOX: full lengths along its x, y, z)."""

    BOX = 1
    SPHERE = 2
    CYLINDER = 3
    CONE = 4
    BOX_X = 0
    BOX_Y = 1
    BOX_Z = 2
    SPHERE_RADIUS = 0
    CYLINDER_HEIGHT = 0
    CYLINDER_RADIUS = 1
    CONE_HEIGHT = 0
    CONE_RADIUS = 1

    type: int = 0
    dimensions: List[float] = field(default_factory=list)


@dataclass
class MeshTriangle:
    """shape_msgs/MeshTriangle (indices into the mesh's vertices)."""

    vertex_indices: List[int] = field(default_factory=lambda: [0, 0, 0])


@dataclass
class Mesh:
    """shape_msgs/Mesh."""

    triangles: List[MeshTriangle] = field(default_factory=list)
    vertices: List[Point] = field(default_factory=list)


# ------------------------------------------------------------------ moveit_msgs
@dataclass
class BoundingVolume:
    """moveit_msgs/BoundingVolume: a union of primitives and meshes, each at its pose."""

    primitives: List[SolidPrimitive] = field(default_factory=list)
    primitive_poses: List[Pose] = field(default_factory=list)
    meshes: List[Mesh] = field(default_factory=list)
    mesh_poses: List[Pose] = field(default_factory=list)


@dataclass
class JointConstraint:
    """moveit_msgs/JointConstraint: [position - tolerance_below, position + tolerance_above]."""

    joint_name: str = ""
    position: float = 0.0
    tolerance_above: float = 0.0
    tolerance_below: float = 0.0
    weight: float = 0.0


@dataclass
class PositionConstraint:
    """moveit_msgs/PositionConstraint: ``link_name``'s point inside ``constraint_region``
    (in ``header.frame_id``)."""

    header: Header = field(default_factory=Header)
    link_name: str = ""
    target_point_offset: Vector3 = field(default_factory=Vector3)
    constraint_region: BoundingVolume = field(default_factory=BoundingVolume)
    weight: float = 0.0


@dataclass
class OrientationConstraint:
    """moveit_msgs/OrientationConstraint: ``link_name`` within per-axis tolerances of ``orientation``."""

    XYZ_EULER_ANGLES = 0
    ROTATION_VECTOR = 1

    header: Header = field(default_factory=Header)
    orientation: Quaternion = field(default_factory=Quaternion)
    link_name: str = ""
    absolute_x_axis_tolerance: float = 0.0
    absolute_y_axis_tolerance: float = 0.0
    absolute_z_axis_tolerance: float = 0.0
    parameterization: int = 0
    weight: float = 0.0


@dataclass
class VisibilityConstraint:
    """moveit_msgs/VisibilityConstraint (carried for completeness; the commander refuses it)."""

    SENSOR_Z = 0
    SENSOR_Y = 1
    SENSOR_X = 2

    target_radius: float = 0.0
    target_pose: PoseStamped = field(default_factory=PoseStamped)
    cone_sides: int = 0
    sensor_pose: PoseStamped = field(default_factory=PoseStamped)
    max_view_angle: float = 0.0
    max_range_angle: float = 0.0
    sensor_view_direction: int = 0
    weight: float = 0.0


@dataclass
class Constraints:
    """moveit_msgs/Constraints: every entry holds at once."""

    name: str = ""
    joint_constraints: List[JointConstraint] = field(default_factory=list)
    position_constraints: List[PositionConstraint] = field(default_factory=list)
    orientation_constraints: List[OrientationConstraint] = field(default_factory=list)
    visibility_constraints: List[VisibilityConstraint] = field(default_factory=list)


@dataclass
class MoveItErrorCodes:
    """moveit_msgs/MoveItErrorCodes (Noetic, 0.11.4): ``val`` is one of the constants."""

    SUCCESS = 1
    FAILURE = 99999
    PLANNING_FAILED = -1
    INVALID_MOTION_PLAN = -2
    MOTION_PLAN_INVALIDATED_BY_ENVIRONMENT_CHANGE = -3
    CONTROL_FAILED = -4
    UNABLE_TO_AQUIRE_SENSOR_DATA = -5
    TIMED_OUT = -6
    PREEMPTED = -7
    START_STATE_IN_COLLISION = -10
    START_STATE_VIOLATES_PATH_CONSTRAINTS = -11
    START_STATE_INVALID = -26
    GOAL_IN_COLLISION = -12
    GOAL_VIOLATES_PATH_CONSTRAINTS = -13
    GOAL_CONSTRAINTS_VIOLATED = -14
    GOAL_STATE_INVALID = -27
    UNRECOGNIZED_GOAL_TYPE = -28
    INVALID_GROUP_NAME = -15
    INVALID_GOAL_CONSTRAINTS = -16
    INVALID_ROBOT_STATE = -17
    INVALID_LINK_NAME = -18
    INVALID_OBJECT_NAME = -19
    FRAME_TRANSFORM_FAILURE = -21
    COLLISION_CHECKING_UNAVAILABLE = -22
    ROBOT_STATE_STALE = -23
    SENSOR_INFO_STALE = -24
    COMMUNICATION_FAILURE = -25
    CRASH = -29
    ABORT = -30
    NO_IK_SOLUTION = -31

    val: int = 0


@dataclass
class GoalStatus:
    """actionlib_msgs/GoalStatus (the status constants; ``goal_id`` is left out)."""

    PENDING = 0
    ACTIVE = 1
    PREEMPTED = 2
    SUCCEEDED = 3
    ABORTED = 4
    REJECTED = 5
    PREEMPTING = 6
    RECALLING = 7
    RECALLED = 8
    LOST = 9

    status: int = 0
    text: str = ""
