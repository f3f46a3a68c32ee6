# Timing statistics of one controller of the controller manager.
string name
string type
time timestamp                       # when these statistics were taken
bool running
duration max_time                    # longest update so far
duration mean_time                   # mean update time over a sliding window
duration variance_time               # its variance over the same window
int32 num_control_loop_overruns
time time_last_control_loop_overrun
