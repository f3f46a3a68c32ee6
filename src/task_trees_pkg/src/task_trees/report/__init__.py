"""Run reports: a run's bag as plots and tables in one HTML page (issue 15).

``python -m task_trees.report BAG_OR_RUN_DIR`` (also ``rosrun task_trees_pkg run_report``) writes
``report.html`` beside the bag (``-o`` elsewhere), its pictures in ``report/`` and ``report.json``
(what each plot drew). The mission runner builds it at the end of every run.

* :mod:`.data`: the run as plain arrays and records, and the timeline derived from them;
* :mod:`.ros.bag_data`: a bag into that data (rosbag, no master); :mod:`.ros.robot_data`: the
  robot config it was recorded with (joint limits, FK of the end-effector path);
* :mod:`.plots` (matplotlib, Agg), :mod:`.cell_view`, :mod:`.html`, :mod:`.build`: the generic
  sections (joints, end-effector path, timeline, the targets table) and the page;
* :mod:`.plugins`: the applications' sections and targets (``module:attr``, named by the run's
  summary.json ``report_plugins``).
"""
