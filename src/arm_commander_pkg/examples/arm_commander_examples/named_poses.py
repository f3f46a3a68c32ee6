#!/usr/bin/env python3
"""Named poses: defined from a config file, moved to, saved, forgotten and loaded again.

    python -m arm_commander_examples.named_poses [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - add_named_pose for each pose of the demo config's scene.named_poses (as the published
      example reads its panda_demo.yaml)
    - list_named_poses, get_named_pose, move_to_named_pose (checked joint by joint)
    - save_named_poses, forget_named_pose, load_named_poses
"""
from __future__ import annotations

import os
import sys
import tempfile

from arm_commander.api.general_commander import GeneralCommander
from arm_commander_examples.common import ExampleFailed, Site, expect, expect_raises, expect_true, logger, run_example

SAVE_FILE = "arm_commander_examples_poses.yaml"


class NamedPosesExample:
    """Named joint-space poses from the demo config."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def _save_path(self) -> tuple[str, str]:
        """Where to save: the commander node writes only inside its named_poses_dirs (default:
        $ROS_HOME/named_poses first; RosCore makes a relative path absolute against this
        process's directory, so the example names the directory); the in-process core writes
        where it is told."""
        if type(self.arm_commander.core).__name__ == "RosCore":
            ros_home = os.environ.get("ROS_HOME") or os.path.expanduser("~/.ros")
            return os.path.join(ros_home, "named_poses", SAVE_FILE), ""
        folder = tempfile.mkdtemp(prefix="arm_commander_examples_")
        return os.path.join(folder, SAVE_FILE), folder

    def run(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        for name, joints in site.named_poses.items():
            arm_commander.add_named_pose(name, joints)
        known = arm_commander.list_named_poses()
        expect_true(set(site.named_poses) <= set(known), f"the config's poses are listed: {known}")
        for name in ("ready", "stow"):
            logger.info("move_to_named_pose: %s", name)
            expect(arm_commander.move_to_named_pose(name, wait=True), f"move_to_named_pose({name!r})")
            self._expect_joints(arm_commander.get_named_pose(name), name)
            arm_commander.reset_state()
        path, folder = self._save_path()
        arm_commander.save_named_poses(path)
        arm_commander.forget_named_pose("ready")
        expect_true("ready" not in arm_commander.list_named_poses(), "forget_named_pose")
        outcome = arm_commander.move_to_named_pose("ready", wait=True)
        if outcome.state.name == "SUCCEEDED":
            raise ExampleFailed(f"a move to a forgotten pose succeeded: {outcome}")
        arm_commander.reset_state()
        loaded = arm_commander.load_named_poses(path)
        expect_true("ready" in loaded and "ready" in arm_commander.list_named_poses(), f"loaded again: {loaded}")
        expect_raises(ValueError, lambda: arm_commander.forget_named_pose("no_such_pose"), "forget an unknown pose")
        if folder:
            os.remove(path)
            os.rmdir(folder)

    def _expect_joints(self, named: dict, what: str, tolerance: float = 0.01) -> None:
        now = self.arm_commander.current_joint_positions()
        worst = max(abs(now[j] - v) for j, v in named.items())
        if worst > tolerance:
            raise ExampleFailed(f"at {what}: a joint is {worst:.4f} rad off ({now} vs {named})")


def main(argv=None) -> int:
    return run_example(NamedPosesExample, argv)


if __name__ == "__main__":
    sys.exit(main())
