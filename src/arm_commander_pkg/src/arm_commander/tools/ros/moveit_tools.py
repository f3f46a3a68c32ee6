"""``arm_commander.tools.moveit_tools`` returning genuine moveit_msgs (same names and arguments),
and the code maps built from the genuine MoveItErrorCodes and GoalStatus classes."""
from __future__ import annotations

import functools

from actionlib_msgs.msg import GoalStatus
from moveit_msgs.msg import MoveItErrorCodes

from arm_commander.tools import moveit_tools as _free
from arm_commander.tools.ros.messages import to_message

ToolInputError = _free.ToolInputError
create_code_to_string_map = _free.create_code_to_string_map
_BUILDERS = ("create_path_orientation_constraint", "create_path_joint_constraint",
             "create_position_constraint_on_link_orientation", "create_position_constraint",
             "create_position_constraint_from_bbox")
__all__ = ["ToolInputError", "create_code_to_string_map", "MOVEIT_ERROR_CODE_MAP", "GOAL_STATUS_MAP", *_BUILDERS]


def _returning_messages(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return to_message(fn(*args, **kwargs))
    return wrapper


for _name in _BUILDERS:
    globals()[_name] = _returning_messages(getattr(_free, _name))

MOVEIT_ERROR_CODE_MAP = create_code_to_string_map(MoveItErrorCodes)
GOAL_STATUS_MAP = create_code_to_string_map(GoalStatus)
