"""``python -m task_trees.report BAG_OR_RUN_DIR [-o OUT] [--plugin module:attr ...]``: see
:mod:`task_trees.report.ros.cli` (the command reads a bag, so it lives at the ROS edge)."""
import sys

if __name__ == "__main__":
    from task_trees.report.ros.cli import main
    sys.exit(main())
