"""Joint limits of the controlled joints: position, velocity and effort from the URDF's
<limit> tags, acceleration from the driver configuration (URDF has no acceleration limits)."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Mapping, Sequence, Tuple

import numpy as np


class RobotDescriptionError(ValueError):
    """The URDF cannot be used by the driver (unparsable, joint missing, limit missing)."""


@dataclass(frozen=True)
class JointLimits:
    """Limits of the controlled joints, arrays in the order of `names`.

    Continuous joints have lower = -inf and upper = +inf.
    """

    names: Tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    acceleration: np.ndarray

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of joint `name` in the arrays; KeyError naming the known joints otherwise."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"unknown joint {name!r} (known: {', '.join(self.names)})") from None


def limits_from_urdf(urdf_text: str, joint_names: Sequence[str],
                     acceleration: Mapping[str, float]) -> JointLimits:
    """Read the <limit> of every joint in `joint_names` from `urdf_text`.

    Raises RobotDescriptionError naming the joint when it is absent, not revolute/prismatic/
    continuous, or lacks the velocity/effort (or, unless continuous, lower/upper) attributes.
    """
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"robot description is not valid XML: {exc}") from None
    joints = {j.get("name"): j for j in root.findall("joint")}
    lower, upper, velocity, effort, accel = [], [], [], [], []
    for name in joint_names:
        joint = joints.get(name)
        if joint is None:
            raise RobotDescriptionError(f"joint {name!r} is not in the robot description "
                                        f"(joints there: {', '.join(sorted(k for k in joints if k))})")
        kind = joint.get("type")
        if kind not in ("revolute", "prismatic", "continuous"):
            raise RobotDescriptionError(f"joint {name!r} is {kind!r}; the driver controls "
                                        "revolute, prismatic and continuous joints")
        limit = joint.find("limit")
        if limit is None:
            raise RobotDescriptionError(f"joint {name!r} has no <limit> in the robot description")
        if kind == "continuous":
            lower.append(-math.inf)
            upper.append(math.inf)
        else:
            lower.append(_limit_value(limit, name, "lower"))
            upper.append(_limit_value(limit, name, "upper"))
        velocity.append(_limit_value(limit, name, "velocity"))
        effort.append(_limit_value(limit, name, "effort"))
        accel.append(float(acceleration[name]))
    return JointLimits(tuple(joint_names), np.array(lower), np.array(upper), np.array(velocity),
                       np.array(effort), np.array(accel))


def _limit_value(limit, joint: str, key: str) -> float:
    """The number `key` of a joint's <limit> element, or RobotDescriptionError naming it."""
    text = limit.get(key)
    if text is None:
        raise RobotDescriptionError(f"joint {joint!r}: <limit> lacks {key!r}")
    try:
        value = float(text)
    except ValueError:
        raise RobotDescriptionError(f"joint {joint!r}: <limit {key}={text!r}> is not a number") from None
    return value
