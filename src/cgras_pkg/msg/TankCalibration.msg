# The tank's pose as the task scene holds it, and the latest calibration result (report 4.2).
# Published latched by the CGRAS task manager's ROS edge at start and after each new result.
# header.frame_id: the frame tank_pose is given in (the commander's world frame).
Header header
bool calibrated                  # the scene's tank pose comes from a successful calibration
string source                    # where the scene's tank pose comes from: nominal, calibration, ...
string tank_frame                # the frame the commander publishes for the tank
geometry_msgs/Pose tank_pose     # T_world_tank
bool has_result                  # a calibration has run; the fields below describe the latest one
bool success
string reason                    # why it failed ("" on success)
int32[] tag_ids                  # known tags used
int32[] detected_ids             # every tag id detected
float64 reprojection_error_px    # RMS over the corners used; NaN without a pose
TagDetection[] detections        # what the detector saw in the calibration image
string image_path                # the calibration image on disk ("" if not saved)
