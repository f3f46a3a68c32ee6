"""Shared main() of the commander's rostest test nodes: run a pytest module in this process (the
ROS node of the test) and write pytest's JUnit XML where rostest asks for it
(``--gtest_output=xml:<file>``), so rostest and tests/test_rostest.py see every test case.

Not a test node itself (imported by rostest_commander_*.py).
"""
import os
import shlex
import sys


def junit_path(argv):
    """The result file rostest passes as --gtest_output=xml:<path> (None when run by hand)."""
    for arg in argv:
        if arg.startswith("--gtest_output=xml:"):
            return arg[len("--gtest_output=xml:"):]
    return None


def run_pytest_node(module_file: str, node_name: str, argv) -> int:
    """Init the ROS node ``node_name``, run pytest on ``module_file``; pytest's exit code.

    Extra pytest arguments: the private parameter ``~pytest_args`` (e.g. ``-k cancel``), and by
    hand (no rostest) the command-line arguments that are not ROS remappings."""
    import pytest
    import rospy

    rospy.init_node(node_name, anonymous=True)
    args = [os.path.abspath(module_file), "-p", "no:cacheprovider", "-o", "junit_family=xunit1",
            "-W", "ignore::DeprecationWarning"]
    args += shlex.split(rospy.get_param("~pytest_args", "") or "")
    xml = junit_path(argv)
    if xml:
        os.makedirs(os.path.dirname(xml) or ".", exist_ok=True)
        args.append(f"--junitxml={xml}")
    else:
        args += [a for a in argv if ":=" not in a]
    code = pytest.main(args)
    rospy.signal_shutdown(f"{node_name} done")
    return int(code)


if __name__ == "__main__":  # pragma: no cover
    sys.exit("rostest_commander_runner.py is a helper of the commander's rostest nodes, not a test node")
