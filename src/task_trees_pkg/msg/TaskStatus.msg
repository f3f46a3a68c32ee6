# The status of a task of a task manager (report 2.6), published by the task server on its status
# topic (latched) whenever any field but the stamp changes. header.stamp: when (ROS time, sim time
# under use_sim_time); header.frame_id is empty.
Header header
string task_id             # the manager's id of the task ("" for a goal rejected before it became a task)
string name                # the task's class name, e.g. CaptureAllTask
string state               # SUBMITTED, WORKING, SUCCEEDED, FAILED, ABORTED, CANCELLED, GUARD_ABORTED, INVALID, REFUSED
string result              # why it ended as it did ("" while it runs)
string message             # the latest progress message
string running_behaviour   # the tip of the task's branch: the behaviour ticking now ("" when none)
string goal_id             # the actionlib goal id that submitted it ("" when not submitted over actionlib)
TaskProgress progress
