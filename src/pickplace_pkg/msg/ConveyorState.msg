# The simulated conveyor: its belt speed and what it has carried.
Header header
float64 speed                    # belt surface speed along its axis [m/s]
bool running
uint32 spawned                   # objects put on the belt so far
uint32 on_belt                   # objects on the belt now
uint32 rejected                  # objects that fell off the belt's end into the reject area
uint32 in_bin                    # objects in the dispose bin
uint32 dropped                   # objects elsewhere (neither belt, bin, reject area nor gripper)
