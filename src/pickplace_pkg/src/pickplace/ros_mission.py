"""`python -m pickplace.ros_mission`: the name the issue gives the mission runner.

The runner lives with the other ROS edges in :mod:`pickplace.ros.mission` (also
`python -m pickplace.ros.mission`, what `make demo-pickplace` runs); this module imports it
only when run, so importing it pulls in no ROS.
"""
import sys

if __name__ == "__main__":
    from pickplace.ros.mission import main

    sys.exit(main())
