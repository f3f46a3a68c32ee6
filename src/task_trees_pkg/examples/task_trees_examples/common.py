"""What the task_trees examples share: the command line and commander of arm_commander_examples,
the task scene of the robot (in the published YAML format), and running a subclassed task
manager to the end of its tasks.
"""
from __future__ import annotations

import logging
import signal
import sys
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

from arm_commander_examples.common import ExampleFailed, Site, load_site, make_commander, parser, prepare
from task_trees.scene.published_format import TaskScene

logger = logging.getLogger("task_trees_examples")
CONFIG_DIR = Path(__file__).resolve().parent / "config"
TASK_TIMEOUT = 120.0   # s: the longest a task of the examples may take


def task_scene_path(robot: str) -> Path:
    return CONFIG_DIR / f"task_scene_{robot}.yaml"


def load_task_scene(robot: str) -> TaskScene:
    """The robot's task scene, read from its file in the published format (the published
    ``Scene(path)``): queried as 'named_poses.stow', 'positions.start', ...; each sub-scene's
    link is a scene object and a reference frame."""
    return TaskScene(str(task_scene_path(robot)))


def expect_task(task: Any, what: str, state_name: str = "SUCCEEDED") -> None:
    """``task`` completes in ``state_name`` within TASK_TIMEOUT, else ExampleFailed. (The
    published programs wait without a timeout, ``task.wait_for_completion()``; that works here
    too, but an example must end in bounded time.)"""
    task.wait_for_completion(timeout=TASK_TIMEOUT)
    if not task.state.is_complete:
        raise ExampleFailed(f"{what}: task {task} did not complete within {TASK_TIMEOUT:g} s")
    if task.state.name != state_name:
        raise ExampleFailed(f"{what}: task ended {task.state.name}, expected {state_name}: {task.result}")
    logger.info("%s: task %s", what, task.state.name)


def run_manager_example(example: Callable[[Any, Site], Any], argv: Optional[Sequence[str]] = None,
                        description: str = "") -> int:
    """Parse the command line, build the commander, run ``example(commander, site)`` (which
    builds a task manager, submits its tasks and checks them), shut down: 0 or 1."""
    args = parser(description).parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    site = load_site(args.robot)
    commander = make_commander(args, site)
    previous = signal.signal(signal.SIGINT, lambda *_: (commander.abort_move(wait=False), sys.exit(130)))
    try:
        return run_manager_with(example, commander, site, args.velocity_scaling)
    finally:
        signal.signal(signal.SIGINT, previous)
        commander.abort_move(wait=True)
        commander.core.shutdown()


def run_manager_with(example: Callable[[Any, Site], Any], commander: Any, site: Site,
                     velocity_scaling: float = 0.3) -> int:
    """Run one manager example on an existing commander: 0 or 1."""
    name = getattr(example, "__name__", str(example))
    try:
        prepare(commander, site, velocity_scaling)
        example(commander, site)
    except Exception as exc:  # noqa: BLE001 - an example reports every failure as its exit status
        logger.error("%s failed: %s: %s", name, type(exc).__name__, exc)
        return 1
    logger.info("%s: every task did what it should", name)
    return 0
