# All I/O of the controller box, as ur_robot_driver publishes it on io_states.
Digital[] digital_in_states
Digital[] digital_out_states
Digital[] flag_states
Analog[] analog_in_states
Analog[] analog_out_states
