"""What every example shares: the command line, the commander on the chosen core and robot, the
demo site of the robot, and the checks that decide the exit status.

Every example runs as ``python -m arm_commander_examples.<name> [--core inprocess|ros]
[--robot ur10|panda]`` (defaults: inprocess, ur10), headless and in bounded time, and exits 0
only when its moves did what they should (it checks its own results). ``run_example`` does the
common part; an example is a class whose constructor takes ``(arm_commander, site)`` and whose
``run()`` raises :class:`ExampleFailed` (or any exception) when something is not as expected.

As in the published examples the commander is built from a MoveIt group name,
``GeneralCommander('panda_arm')`` (the robot config answering to that name, see
arm_commander.planning.robot_registry), on the chosen core: the in-process core (planning library
+ PyBullet sim in this process, ``core_kind='inprocess'``) or the ROS core (a client of the
commander node of launch/commander.launch, the default; it starts this process's ROS node itself
when the program did not call ``rospy.init_node``).
"""
from __future__ import annotations

import argparse
import atexit
import logging
import math
import shutil
import signal
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.states import GeneralCommanderStates
from arm_commander.geometry import transforms as tf
from arm_commander.validation.config_loader import read_yaml_file

logger = logging.getLogger("arm_commander_examples")
CONFIG_DIR = Path(__file__).resolve().parent / "config"
ROBOTS = ("ur10", "panda")
CORES = ("inprocess", "ros")
#: The examples' cell (one frame with a marker, out of both arms' way), per planning frame.
CELL_FILES = {"ur10": CONFIG_DIR / "examples_cell.yaml", "panda": CONFIG_DIR / "examples_cell_panda.yaml"}
POSITION_TOLERANCE = 0.01      # m: a move ended where it should
ORIENTATION_TOLERANCE = 0.02   # rad


class ExampleFailed(RuntimeError):
    """An example's own check failed: the message says what was expected and what happened."""


@dataclass
class Site:
    """Where the examples work on one robot (config/<robot>_demo.yaml)."""

    robot: str
    start: List[float]                 # xyzrpy in the planning frame
    span: float                        # m
    workspace: List[float]             # min xyz, max xyz
    named_poses: Dict[str, List[float]]
    box: Dict[str, Any]
    sphere: Dict[str, Any]
    robot_config: str = ""
    moveit_group_name: str = ""        # the published construction name (a robot config answers to it)
    controller_manager: str = "controller_manager"   # ROS: the driver's controller manager namespace
    extra: Dict[str, Any] = field(default_factory=dict)

    def offset(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> List[float]:
        """The start position moved by (dx, dy, dz) spans."""
        x, y, z = self.start[:3]
        return [x + dx * self.span, y + dy * self.span, z + dz * self.span]

    def pose(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0, dyaw: float = 0.0) -> List[float]:
        """xyzrpy: the start pose moved by spans and turned by ``dyaw`` rad about the vertical."""
        roll, pitch, yaw = self.start[3:]
        return self.offset(dx, dy, dz) + [roll, pitch, yaw + dyaw]


def load_site(robot: str) -> Site:
    """The demo site of ``robot`` (one of ROBOTS)."""
    if robot not in ROBOTS:
        raise ValueError(f"robot: expected one of {', '.join(ROBOTS)}, got {robot!r}")
    path = CONFIG_DIR / f"{robot}_demo.yaml"
    data = read_yaml_file(str(path), error=ValueError)
    scene = data["scene"]
    return Site(robot=robot, start=[float(v) for v in scene["start"]], span=float(scene["span"]),
                workspace=[float(v) for v in scene["workspace"]],
                named_poses={k: [float(v) for v in vs] for k, vs in scene["named_poses"].items()},
                box=dict(scene["the_box"]), sphere=dict(scene["the_sphere"]),
                robot_config=str(data.get("robot_config", "")),
                moveit_group_name=str(data.get("moveit_group_name", robot)),
                controller_manager=str(data.get("controller_manager", "controller_manager")))


# ---------------------------------------------------------------------------------- robots, cores
def _workspace_robot_configs() -> Path:
    from arm_commander.inprocess.core import default_paths
    return Path(default_paths()["robot_config"]).parent


def robot_config_dirs(site: Site) -> List[str]:
    """Where ``GeneralCommander(site.moveit_group_name)`` finds the robot's config: the
    workspace's config/robots (searched anyway) when it has site.robot_config, else (the Panda) a
    temporary directory with one generated now by the setup assistant from pybullet_data's
    panda.urdf, answering to the site's MoveIt group name."""
    if (_workspace_robot_configs() / site.robot_config).is_file():
        return []
    if site.robot != "panda":
        raise ValueError(f"robot config {_workspace_robot_configs() / site.robot_config} does not exist")
    import pybullet_data

    from arm_commander.planning.setup_assistant import main as setup_assistant
    urdf = Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf"
    folder = tempfile.mkdtemp(prefix="arm_commander_examples_")
    atexit.register(shutil.rmtree, folder, ignore_errors=True)   # the config is read at the core's start
    out = Path(folder) / site.robot_config
    if setup_assistant(["--urdf", str(urdf), "--samples", "1500", "--accel-limits", "10",
                        "--group-names", site.moveit_group_name, "--output", str(out)]) != 0:
        raise RuntimeError(f"the setup assistant could not write a robot config for {urdf}")
    return [folder]


def make_commander(args: argparse.Namespace, site: Site) -> GeneralCommander:
    """The commander of the chosen core (``args.core``) for ``site``'s robot, built as the
    published examples did: ``GeneralCommander(<MoveIt group name>)``."""
    if args.core == "inprocess" and args.robot_config:
        # a robot config file of the user's: the core is built over it
        from arm_commander.inprocess.core import InProcessCore
        core = InProcessCore(args.robot_config, cell=str(CELL_FILES[site.robot]),
                             real_time_factor=args.real_time_factor)
        commander = GeneralCommander(core, name=site.moveit_group_name)
    elif args.core == "inprocess":
        commander = GeneralCommander(site.moveit_group_name, core_kind="inprocess", core_options={
            "robot_config_dirs": robot_config_dirs(site), "cell": str(CELL_FILES[site.robot]),
            "real_time_factor": args.real_time_factor})
    else:
        # the ROS core checks that the commander node drives this robot
        commander = GeneralCommander(site.moveit_group_name, core_options={"commander_ns": args.commander_ns})
    logger.info("GeneralCommander(%r) on the %s core: default velocity scaling %.2f (the robot config's)",
                site.moveit_group_name, args.core, commander.get_scaling()[0])
    if not commander.wait_for_ready_to_move(args.ready_timeout):
        raise ExampleFailed(f"the commander was not ready within {args.ready_timeout:g} s")
    return commander


def parser(description: str) -> argparse.ArgumentParser:
    """The command line every example takes."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--core", choices=CORES, default="inprocess", help="in-process core or the ROS core")
    p.add_argument("--robot", choices=ROBOTS, default="ur10", help="the arm (its demo site and robot config)")
    p.add_argument("--robot-config", default="", help="in-process: a robot config YAML instead of the robot's")
    p.add_argument("--commander-ns", default="commander", help="ros: the commander node's namespace")
    p.add_argument("--real-time-factor", type=float, default=2.0, help="in-process: sim speed (x real time)")
    p.add_argument("--velocity-scaling", type=float, default=0.3, help="fraction of the joint velocity limits")
    p.add_argument("--ready-timeout", type=float, default=60.0, help="s to wait for the commander")
    return p


def prepare(commander: GeneralCommander, site: Site, velocity_scaling: float) -> None:
    """What each example does first: clear what an earlier one left, set the scaling
    explicitly, go to the start pose."""
    commander.abort_move(wait=True)
    if commander.get_commander_state() is not GeneralCommanderStates.READY:
        commander.reset_state()
    commander.reset_world()
    commander.clear_path_constraints()
    for name in commander.list_custom_transforms():
        commander.remove_custom_transform(name)
    commander.set_max_velocity_scaling_factor(velocity_scaling)
    commander.set_max_acceleration_scaling_factor(velocity_scaling)
    expect(commander.move_to_pose(site.start, wait=True), "move to the start pose")
    commander.reset_state()


def run_example(example_cls: Callable[[GeneralCommander, Site], Any], argv: Optional[Sequence[str]] = None,
                description: str = "") -> int:
    """Parse the command line, build the commander, run the example, shut down: 0 if it did
    what it should, 1 if not (the reason logged)."""
    args = parser(description or (example_cls.__doc__ or "").strip().splitlines()[0]).parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    site = load_site(args.robot)
    commander = make_commander(args, site)
    # Ctrl-C stops the arm first, as the published examples' stop() did.
    previous = signal.signal(signal.SIGINT, lambda *_: (commander.abort_move(wait=False), sys.exit(130)))
    try:
        return run_with(example_cls, commander, site, args.velocity_scaling)
    finally:
        signal.signal(signal.SIGINT, previous)
        commander.abort_move(wait=True)
        commander.core.shutdown()


def run_with(example_cls: Callable[[GeneralCommander, Site], Any], commander: GeneralCommander, site: Site,
             velocity_scaling: float = 0.3) -> int:
    """Run one example on an existing commander (the tests share one core): 0 or 1."""
    name = getattr(example_cls, "__name__", str(example_cls))
    try:
        prepare(commander, site, velocity_scaling)
        example_cls(commander, site).run()
    except Exception as exc:  # noqa: BLE001 - an example reports every failure as its exit status
        logger.error("%s failed: %s: %s", name, type(exc).__name__, exc)
        return 1
    logger.info("%s: every move did what it should", name)
    return 0


# ---------------------------------------------------------------------------------- checks
def expect(outcome: Any, what: str, state: GeneralCommanderStates = GeneralCommanderStates.SUCCEEDED) -> Any:
    """``outcome`` (a command's CommandOutcome) ended in ``state``, else ExampleFailed."""
    if outcome is None or outcome.state is not state:
        raise ExampleFailed(f"{what}: expected {state.name}, got {outcome}")
    return outcome


def expect_at(commander: GeneralCommander, xyz: Optional[Sequence[Optional[float]]] = None,
              rpy: Optional[Sequence[float]] = None, what: str = "pose", reference_frame: Optional[str] = None,
              tolerance: float = POSITION_TOLERANCE) -> List[float]:
    """The end-effector is at ``xyz`` (None components not checked) and ``rpy`` in
    ``reference_frame``; returns the pose as xyzrpy."""
    pose = commander.pose_in_frame_as_xyzrpy(reference_frame=reference_frame)
    if xyz is not None:
        for axis, want, got in zip("xyz", xyz, pose[:3], strict=True):
            if want is not None and abs(want - got) > tolerance:
                raise ExampleFailed(f"{what}: {axis} = {got:.4f}, expected {want:.4f} (pose {fmt(pose)})")
    if rpy is not None:
        err = tf.rotation_angle(tf.rpy_to_matrix(pose[3:]), tf.rpy_to_matrix(list(rpy)))
        if err > ORIENTATION_TOLERANCE:
            raise ExampleFailed(f"{what}: orientation {fmt(pose[3:])} is {err:.3f} rad from {fmt(rpy)}")
    return pose


def expect_true(value: Any, what: str) -> None:
    if not value:
        raise ExampleFailed(what)


def expect_raises(error: type, fn: Callable[[], Any], what: str) -> Exception:
    """``fn()`` raises ``error`` (a clear refusal), else ExampleFailed; the exception."""
    try:
        fn()
    except error as exc:
        logger.info("%s: refused as expected: %s", what, exc)
        return exc
    raise ExampleFailed(f"{what}: expected {error.__name__}, nothing was raised")


def fmt(values: Sequence[float]) -> str:
    return "[" + ", ".join(f"{v:.3f}" for v in values) + "]"


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    return math.dist(list(a)[:3], list(b)[:3])


def max_joint_error(got: Sequence[float], want: Sequence[float]) -> float:
    """The largest difference between two joint lists of the same length [rad]."""
    if len(got) != len(want):
        raise ExampleFailed(f"joint lists of different lengths: {list(got)} vs {list(want)}")
    return max(abs(a - b) for a, b in zip(got, want, strict=True))
