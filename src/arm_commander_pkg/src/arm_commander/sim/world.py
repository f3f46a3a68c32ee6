"""The PyBullet world of the driver: the robot from its URDF, the cell, fixed-step physics.

The joints are driven by PyBullet's POSITION_CONTROL motors with a velocity feed-forward. The
motor solves for the next velocity v' = velocity_gain * v_target + position_gain *
(q_target - q) / dt (bounded by the joint's effort limit); with the target position taken
at the *start* of the step and the target velocity at its end, the measured position after
the step lands on the reference with an error of order 1e-5 rad, and the arm still pushes
against obstacles with no more than its rated torques (a reset-based kinematic drive would pass
through the cell's objects).
"""
from __future__ import annotations

import functools
import math
import os
import re
import tempfile
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

from arm_commander.sim.joint_limits import RobotDescriptionError


@dataclass(frozen=True)
class JointMeasurement:
    """Measured joint positions (rad), velocities (rad/s) and motor efforts (N m)."""

    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def resolve_package_uris(urdf_text: str, resolver: Optional[Callable[[str], str]]) -> str:
    """Replace package://<pkg>/ by the package's directory (resolver(pkg)); text unchanged
    when there is no such URI. Raises RobotDescriptionError naming an unresolvable package."""
    packages = sorted(set(re.findall(r"package://([^/\"']+)/", urdf_text)))
    if not packages:
        return urdf_text
    if resolver is None:
        raise RobotDescriptionError(f"robot description refers to package(s) {packages} but no "
                                    "package resolver was given")
    for pkg in packages:
        try:
            path = resolver(pkg)
        except Exception as exc:  # the resolver's own error type (rospkg) is not ours to import
            raise RobotDescriptionError(f"cannot find package {pkg!r} used by the robot description: {exc}") from None
        urdf_text = urdf_text.replace(f"package://{pkg}/", path.rstrip("/") + "/")
    return urdf_text


def resolve_relative_paths(urdf_text: str, urdf_dir: Optional[str]) -> str:
    """Make relative ``filename="..."`` paths absolute against `urdf_dir` (the URDF is loaded
    from a temporary copy); ``package://<dir>/`` where `urdf_dir`/<dir> exists is resolved the
    same way (PyBullet's own convention, e.g. the Panda of pybullet_data). Unchanged when
    `urdf_dir` is None."""
    if urdf_dir is None:
        return urdf_text
    base = os.path.abspath(urdf_dir)

    def package(match):
        pkg = match.group(1)
        return os.path.join(base, pkg) + "/" if os.path.isdir(os.path.join(base, pkg)) else match.group(0)

    urdf_text = re.sub(r"package://([^/\"']+)/", package, urdf_text)

    def relative(match):
        path = match.group(2)
        if os.path.isabs(path) or "://" in path:
            return match.group(0)
        return f"{match.group(1)}{os.path.join(base, path)}{match.group(3)}"

    return re.sub(r"""(filename\s*=\s*["'])([^"']+)(["'])""", relative, urdf_text)


def open_client(physics_dt: float, gravity: Sequence[float] = (0.0, 0.0, -9.81), gui: bool = False) -> BulletClient:
    """A PyBullet client with the driver's fixed step and gravity."""
    c = BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
    c.setTimeStep(float(physics_dt))
    c.setGravity(*gravity)
    # A fixed step: no substeps, so one stepSimulation() is exactly physics_dt.
    c.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1)
    return c


class SimWorld:
    """PyBullet client with the robot loaded; other bodies are added by the cell builder.

    Not thread-safe (PyBullet is not): one thread uses it.
    """

    def __init__(self, urdf_text: str, joint_names: Sequence[str], physics_dt: float,
                 gravity: Sequence[float] = (0.0, 0.0, -9.81), gui: bool = False,
                 package_resolver: Optional[Callable[[str], str]] = None,
                 self_collision: bool = True, urdf_dir: Optional[str] = None,
                 client: Optional[BulletClient] = None):
        """`client`: a shared PyBullet client (several robots in one world, `sim/multi.py`):
        its owner sets the time step and gravity and disconnects it; `close()` leaves it alone."""
        self.owns_client = client is None
        self.client = open_client(physics_dt, gravity, gui) if client is None else client
        self.client_id = self.client._client
        self._bind_hot_calls()
        self.physics_dt = float(physics_dt)
        c = self.client
        text = resolve_package_uris(resolve_relative_paths(urdf_text, urdf_dir), package_resolver)
        flags = c.URDF_USE_INERTIA_FROM_FILE
        if self_collision:
            flags |= c.URDF_USE_SELF_COLLISION
        with tempfile.TemporaryDirectory(prefix="sim_driver_urdf_") as tmp:
            path = os.path.join(tmp, "robot.urdf")
            with open(path, "w") as f:
                f.write(text)
            try:
                self.robot = c.loadURDF(path, useFixedBase=True, flags=flags)
            except pybullet.error as exc:
                raise RobotDescriptionError(f"PyBullet cannot load the robot description: {exc}") from None
        self.robot_name = c.getBodyInfo(self.robot)[1].decode()
        self.base_link_name = c.getBodyInfo(self.robot)[0].decode()
        self.link_index: Dict[str, int] = {self.base_link_name: -1}
        self.parent_index: Dict[int, int] = {}
        self.fixed_joint_child: Dict[int, bool] = {}
        joint_index: Dict[str, int] = {}
        for i in range(c.getNumJoints(self.robot)):
            info = c.getJointInfo(self.robot, i)
            joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
            self.parent_index[i] = info[16]
            self.fixed_joint_child[i] = info[2] == c.JOINT_FIXED
        self.link_name = {i: n for n, i in self.link_index.items()}
        missing = [n for n in joint_names if n not in joint_index]
        if missing:
            raise RobotDescriptionError(f"joint(s) {missing} not found by PyBullet in the robot description")
        self.joint_names = tuple(joint_names)
        self.joints = [joint_index[n] for n in joint_names]
        self.max_forces = [c.getJointInfo(self.robot, j)[10] for j in self.joints]
        for link in range(-1, c.getNumJoints(self.robot)):
            # Bullet's default link damping would bias the tracking; the motors do the damping.
            # Friction anchors stop the stick-slip chatter of a link held pressed against the
            # cell after a protective stop (mm/s jitter otherwise, never "at rest").
            c.changeDynamics(self.robot, link, linearDamping=0.0, angularDamping=0.0, frictionAnchor=1)
        # Bodies other than the robot, by id: name for contact messages ("table", "floor", ...).
        self.body_names: Dict[int, str] = {}
        # Other robots in a shared world, by id: name for contact messages ("arm2/arm2_wrist_3_link").
        # Not in body_names: the contact monitor's filters for the fixed part of this robot must
        # not hide the other robot's moving links.
        self.robot_names: Dict[int, str] = {}
        self.prefix = ""    # the robot's link prefix in a shared world (robot plug-ins resolve links with it)
        self.hidden_in_renders: List[Tuple[int, int, Tuple[float, ...]]] = []

    # ------------------------------------------------------------------ bodies

    def add_body_name(self, body_id: int, name: str) -> None:
        """Name a non-robot body for contact messages."""
        self.body_names[int(body_id)] = name

    def add_robot_name(self, body_id: int, name: str) -> None:
        """Name another robot of a shared world for contact messages (``name/link``)."""
        self.robot_names[int(body_id)] = name

    def body_label(self, body_id: int, link: int) -> str:
        """Readable name of (body, link): a robot link name, ``robot/link`` of another robot, or
        the cell body's name."""
        if body_id == self.robot:
            return self.link_name.get(link, f"link {link}")
        if body_id in self.robot_names:
            info = self.client.getBodyInfo(body_id)[0] if link < 0 else self.client.getJointInfo(body_id, link)[12]
            return f"{self.robot_names[body_id]}/{info.decode()}"
        name = self.body_names.get(body_id, f"body {body_id}")
        if link >= 0:
            link_name = self.client.getJointInfo(body_id, link)[12].decode()
            return f"{name}/{link_name}"
        return name

    def hide_in_renders(self, body_id: int) -> None:
        """Make a visual-only body (the water surface) invisible to the camera, which tints
        the image instead: the tiny renderer draws translucent surfaces opaque."""
        for shape in self.client.getVisualShapeData(body_id):
            self.hidden_in_renders.append((body_id, shape[1], tuple(shape[7])))

    # ------------------------------------------------------------------ joints

    def reset_joints(self, positions: Sequence[float]) -> None:
        """Teleport the joints to `positions` at rest (start-up only)."""
        for j, q in zip(self.joints, positions, strict=False):
            self.client.resetJointState(self.robot, j, float(q), 0.0)

    def _bind_hot_calls(self) -> None:
        """The calls of every step bound to this client once: BulletClient looks each attribute
        up again (getattr, inspect, functools.partial) on every access, a fifth of the loop's
        Python time otherwise."""
        cid = self.client_id
        self._set_motors = functools.partial(pybullet.setJointMotorControlArray, physicsClientId=cid)
        self._step_physics = functools.partial(pybullet.stepSimulation, physicsClientId=cid)
        self._joint_states = functools.partial(pybullet.getJointStates, physicsClientId=cid)
        self.contact_points = functools.partial(pybullet.getContactPoints, physicsClientId=cid)
        self._gains: Tuple[float, float, List[float], List[float]] = (math.nan, math.nan, [], [])

    def command(self, positions, velocities, position_gain: float, velocity_gain: float) -> None:
        """Set the joint motors' targets for the next step (see the module docstring)."""
        gains = self._gains
        if gains[0] != position_gain or gains[1] != velocity_gain:
            n = len(self.joints)
            gains = self._gains = (position_gain, velocity_gain, [position_gain] * n, [velocity_gain] * n)
        self._set_motors(
            self.robot, self.joints, pybullet.POSITION_CONTROL,
            targetPositions=np.asarray(positions, float).tolist(),
            targetVelocities=np.asarray(velocities, float).tolist(),
            positionGains=gains[2], velocityGains=gains[3], forces=self.max_forces)

    def step(self) -> None:
        """Advance the physics by one fixed step."""
        self._step_physics()

    def measure(self) -> JointMeasurement:
        """Joint positions, velocities and applied motor torques after the last step."""
        states = self._joint_states(self.robot, self.joints)
        return JointMeasurement(np.array([s[0] for s in states]), np.array([s[1] for s in states]),
                                np.array([s[3] for s in states]))

    def link_pose(self, link_name: str) -> Tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation matrix (3, 3) of a robot link's URDF frame."""
        try:
            link = self.link_index[link_name]
        except KeyError:
            raise KeyError(f"unknown link {link_name!r} (links: {', '.join(sorted(self.link_index))})") from None
        c = self.client
        if link == -1:
            pos, orn = c.getBasePositionAndOrientation(self.robot)
        else:
            state = c.getLinkState(self.robot, link, computeForwardKinematics=True)
            pos, orn = state[4], state[5]
        return np.array(pos), np.array(c.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def close(self) -> None:
        """Disconnect the PyBullet client (unless it is shared: its owner does)."""
        if not self.owns_client:
            return
        try:
            self.client.disconnect()
        except pybullet.error:
            pass
