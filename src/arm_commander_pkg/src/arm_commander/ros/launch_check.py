"""Checks a launch file runs while it is parsed (``nodes/launch_check`` from a
``<param command="...">`` tag): roslaunch aborts with exit code 1 and prints what the check wrote
to stderr when it fails, before any node starts. roslaunch has no "if this package exists";
this is it.

``package NAME WHY``: NAME must be a ROS package on the package path (its path is printed);
otherwise a message naming NAME, WHY and how to install it. ``choice ARG VALUE CHOICE...``:
VALUE must be one of the choices. ``nonempty ARG VALUE``: VALUE must not be empty.
"""
from __future__ import annotations

import sys
from typing import Dict, List, Optional, Sequence

__all__ = ["check_package", "check_choice", "main", "INSTALL_HINTS"]

#: How to get a package that Debian 12 does not ship.
INSTALL_HINTS: Dict[str, str] = {
    "ur_robot_driver": ("the Universal Robots ROS driver: on ROS Noetic `sudo apt install ros-noetic-ur-robot-driver`, "
                        "or build https://github.com/UniversalRobots/Universal_Robots_ROS_Driver (with "
                        "Universal_Robots_Client_Library and ur_description) in a catkin workspace and source it "
                        "before this one; Debian 12's own ROS packages do not include it"),
}


def check_package(name: str, finder=None) -> Optional[str]:
    """The package's path, or None when it is not installed (``finder(name)``: rospkg's get_path)."""
    if finder is None:
        import rospkg

        finder = rospkg.RosPack().get_path
    try:
        return str(finder(name))
    except Exception:  # rospkg.ResourceNotFound (and a broken package path)
        return None


def missing_package_message(name: str, why: str) -> str:
    hint = INSTALL_HINTS.get(name, f"install the ROS package {name}")
    return (f"{why} needs the ROS package '{name}', which is not installed (not on ROS_PACKAGE_PATH). "
            f"Install {hint}. Or run the simulation instead: robot:=sim.")


def check_choice(arg: str, value: str, choices: Sequence[str]) -> str:
    """"" when ``value`` is one of ``choices``, else the message."""
    if value in choices:
        return ""
    return f"{arg}:={value!r} is not one of {', '.join(choices)}"


def main(argv: List[str]) -> int:
    """Entry point of nodes/launch_check (see the module docstring)."""
    if len(argv) >= 2 and argv[0] == "package":
        why = argv[2] if len(argv) > 2 else "this launch file"
        path = check_package(argv[1])
        if path is None:
            sys.stderr.write(missing_package_message(argv[1], why) + "\n")
            return 1
        print(path)
        return 0
    if len(argv) >= 3 and argv[0] == "choice":
        problem = check_choice(argv[1], argv[2], argv[3:])
        if problem:
            sys.stderr.write(problem + "\n")
            return 1
        print(argv[2])
        return 0
    if len(argv) >= 2 and argv[0] == "nonempty":
        value = argv[2] if len(argv) > 2 else ""
        if not value.strip():
            sys.stderr.write(f"{argv[1]} must be given (e.g. {argv[1]}:=...)\n")
            return 1
        print(value)
        return 0
    sys.stderr.write("usage: launch_check package NAME [WHY] | launch_check choice ARG VALUE CHOICE...\n")
    return 2
