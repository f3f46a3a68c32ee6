# Latched by the commander node on every change of its frames (scene objects, custom frames):
# what it broadcasts on /tf. Clients use it to know which frames exist right now (tf2 keeps
# removed frames in its cache for a while) and when /tf carries a change (stamp).
uint64 version              # increases with every change
time stamp                  # ROS time of the /tf broadcast that carries this version
string planning_frame
string[] objects            # world objects (parent: planning frame)
string[] attached_objects
string[] attached_links     # the link carrying each attached object
string[] custom_frames
string[] custom_parents
