"""Simulation core of the PyBullet UR10 driver (ROS-free except the `ros_*` modules).

Modules, bottom to top:

- `config`         typed parameters of the driver (`SimDriverConfig`), from a dict / YAML
- `joint_limits`   position / velocity / effort limits from the URDF, acceleration from config
- `trajectory`     ROS-free trajectory and tolerance types
- `validation`     checks of a commanded trajectory (names, lengths, numbers, times, limits)
- `interpolation`  linear / cubic / quintic spline segments between trajectory points
- `stop_ramp`      deceleration to rest within per-joint acceleration limits
- `tolerances`     path / goal tolerance resolution and checks (control_msgs semantics)
- `motion`         the reference the joints follow: trajectory, stop ramp or hold, and outcomes
- `safety`         NORMAL / PROTECTIVE_STOP / ESTOP latch and its reset rules
- `world`          the PyBullet world: robot, stepping, joint motors and measurements
- `cell_bodies`    PyBullet bodies of a cell description (one static body per object)
- `plugins`        sim plug-ins: application effects after the world is built and on camera images
- `contacts`       protective-stop contact detection (robot vs cell, non-adjacent self pairs)
- `range_finder`   ray-cast distance sensor
- `camera`         pinhole camera model (K, P) and rendering (plug-ins post-process the image)
- `pacing`         sim time against wall time by a real-time factor
- `driver`         `SimDriver`: the fixed-step loop tying it all together, thread-safe requests
- `ros_node`, `ros_convert`   the thin ROS wrapper (the only modules here that import rospy)
"""
