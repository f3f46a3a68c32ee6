# One collision object of the commander's planning scene.
uint8 BOX = 1
uint8 SPHERE = 2
uint8 CYLINDER = 3
uint8 MESH = 4
string name
uint8 type
# BOX: [x, y, z] full edge lengths; SPHERE: [radius]; CYLINDER: [radius, length] (axis = z); MESH: []
float64[] dimensions
string mesh_path            # MESH: a file path (absolute, or package://pkg/path)
float64[] mesh_scale        # MESH: [sx, sy, sz]; empty = [1, 1, 1]
bool convex                 # MESH: collide with the convex hull (faster, conservative)
# Pose of the object's centre in pose.header.frame_id (empty = the scene frame). The frame may be
# any frame the commander knows: the scene frame, a robot link, a custom frame or another object.
# In list answers world objects are given in the scene frame, attached ones in attached_link.
geometry_msgs/PoseStamped pose
string attached_link        # list answers: the link carrying the object ("" = a world object)
string[] touch_links       # links an attached object may touch (answers)
bool baseline               # answers: part of the cell config (not removed by the clear service)
float64[] rgba              # display colour [r, g, b, a], each in [0, 1] (markers); empty = the default
