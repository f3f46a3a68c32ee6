#!/usr/bin/env python3
"""Frame moves: targets in other reference frames (a scene object's, custom transforms, a cell
frame), pose queries in any frame, and moving frames.

    python -m arm_commander_examples.frame_moves [--core inprocess|ros] [--robot ur10|panda]

It demonstrates:
    - a collision object (box) as a reference frame: move_to_position(..., reference_frame='area_1')
    - add_custom_transform / update_custom_transform_pose / list_custom_transforms /
      remove_custom_transform, and the same relative target in two frames
    - rotate_to_orientation and move_displacement in a custom frame
    - pose_in_frame, pose_in_frame_as_xyzq / _as_xyzrpy and transform_pose between frames
    - list_cell_frames / set_cell_frame_pose: what hangs on a cell frame follows it
"""
from __future__ import annotations

import math
import sys

from arm_commander.api.general_commander import GeneralCommander
from arm_commander.api.poses import PoseStamped
from arm_commander_examples.common import ExampleFailed, Site, distance, expect, expect_at, expect_true, run_example


class FrameMovesExample:
    """Moves and queries in object frames, custom frames and a cell frame."""

    def __init__(self, arm_commander: GeneralCommander, site: Site) -> None:
        self.arm_commander = arm_commander
        self.site = site

    def run(self) -> None:
        self.object_frame()
        self.custom_frames()
        self.queries()
        self.cell_frame()

    def object_frame(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        # a thin box below the start acts as the reference frame area_1
        area = site.offset(0, 0, -2)
        arm_commander.add_box_to_scene("area_1", [2 * site.span, 2 * site.span, 0.01], xyz=area, rpy=[0, 0, 0])
        height = 2 * site.span
        for dx, dy in ((0.0, 0.0), (-0.5, -0.5), (0.5, 0.5)):
            target = [dx * site.span, dy * site.span, height]
            expect(arm_commander.move_to_position(*target, reference_frame="area_1", wait=True),
                   f"move_to_position({target}, reference_frame='area_1')")
            expect_at(arm_commander, target, what="in area_1", reference_frame="area_1")
            arm_commander.reset_state()
        arm_commander.remove_object("area_1")

    def custom_frames(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        # two frames: one at the start, one beside it turned by 90 degrees
        arm_commander.add_custom_transform("frame_a", site.offset(0, 0, 0), [0, 0, 0])
        arm_commander.add_custom_transform("frame_b", site.offset(0, 1, 0), [0, 0, math.pi / 2])
        expect_true(set(arm_commander.list_custom_transforms()) >= {"frame_a", "frame_b"}, "both frames listed")
        relative = [0.5 * site.span, 0.0, 0.0]
        for frame in ("frame_a", "frame_b"):
            expect(arm_commander.move_to_position(*relative, reference_frame=frame, wait=True), f"move in {frame}")
            expect_at(arm_commander, relative, what=f"in {frame}", reference_frame=frame)
            arm_commander.reset_state()
        # in frame_b, x is the world's y: the same relative target is 90 degrees round
        world_b = arm_commander.pose_in_frame_as_xyzrpy()
        expect_at(arm_commander, site.offset(0, 1.5, 0), what="frame_b's x in the world")
        # a displacement along frame_b's x axis, and a rotation expressed in frame_b
        expect(arm_commander.move_displacement(dx=-0.5 * site.span, reference_frame="frame_b", wait=True),
               "move_displacement in frame_b")
        expect_at(arm_commander, [0, 0, 0], what="origin of frame_b", reference_frame="frame_b")
        arm_commander.reset_state()
        rpy_b = arm_commander.pose_in_frame_as_xyzrpy(reference_frame="frame_b")[3:]
        expect(arm_commander.rotate_to_orientation(yaw=rpy_b[2] + 0.3, reference_frame="frame_b", wait=True),
               "rotate_to_orientation in frame_b")
        arm_commander.reset_state()
        # moving frame_a moves the targets given in it
        arm_commander.update_custom_transform_pose("frame_a", xyz=site.offset(0, 0, 1))
        expect(arm_commander.move_to_position(0, 0, 0, reference_frame="frame_a", wait=True), "move in the moved frame")
        expect_at(arm_commander, site.offset(0, 0, 1), what="origin of the moved frame_a")
        arm_commander.reset_state()
        arm_commander.remove_custom_transform("frame_b")
        arm_commander.remove_custom_transform("frame_a")
        expect_true(not {"frame_a", "frame_b"} & set(arm_commander.list_custom_transforms()), "frames removed")
        if distance(world_b, site.start) < 1e-6:
            raise ExampleFailed("frame_b's move did not leave the start")

    def queries(self) -> None:
        arm_commander, site = self.arm_commander, self.site
        arm_commander.add_custom_transform("frame_q", site.offset(0, 0, 0), [0, 0, math.pi / 2])
        stamped = arm_commander.pose_in_frame(reference_frame="frame_q")
        expect_true(isinstance(stamped, PoseStamped) and stamped.header.frame_id == "frame_q",
                    f"pose_in_frame gives a PoseStamped in frame_q, got {stamped}")
        xyzq = arm_commander.pose_in_frame_as_xyzq()
        expect_true(len(xyzq) == 7 and abs(sum(q * q for q in xyzq[3:]) - 1.0) < 1e-6, f"xyzq {xyzq}")
        # the current pose, expressed in frame_q by transform_pose, is what pose_in_frame says
        # (to 0.1 mm: each query reads the latest joint state of the arm at rest)
        in_world = arm_commander.pose_in_frame_as_xyzrpy()
        in_q = arm_commander.transform_pose(in_world, "frame_q")
        direct = arm_commander.pose_in_frame_as_xyzrpy(reference_frame="frame_q")
        expect_true(distance(in_q, direct) < 1e-4, f"transform_pose {in_q} == pose_in_frame {direct}")
        back = arm_commander.transform_pose(stamped, arm_commander.get_world_reference_frame())
        expect_true(distance(back.pose.as_xyzrpy(), in_world) < 1e-4,
                    f"transform_pose of a PoseStamped back: {back} vs {in_world}")
        arm_commander.remove_custom_transform("frame_q")

    def cell_frame(self) -> None:
        arm_commander = self.arm_commander
        frames = arm_commander.list_cell_frames()
        if "example_mount" not in frames:
            raise ExampleFailed(f"the examples' cell frame example_mount is missing (cell frames: {frames})")
        before = arm_commander.get_object_pose_as_xyzrpy("example_marker")
        mount = arm_commander.transform_pose([0, 0, 0, 0, 0, 0], arm_commander.get_world_reference_frame(),
                                             "example_mount")
        moved = [mount[0], mount[1] + 0.1, mount[2], 0.0, 0.0, 0.3]
        arm_commander.set_cell_frame_pose("example_mount", moved)
        after = arm_commander.get_object_pose("example_marker").as_xyzrpy()
        expect_true(abs(after[1] - before[1] - 0.1) < 1e-6, f"the marker followed its frame: {before} -> {after}")
        arm_commander.set_cell_frame_pose("example_mount", list(mount))   # put it back


def main(argv=None) -> int:
    return run_example(FrameMovesExample, argv)


if __name__ == "__main__":
    sys.exit(main())
