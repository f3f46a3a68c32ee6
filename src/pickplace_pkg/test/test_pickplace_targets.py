"""The pick-and-place scene and the target book (no robot): loading and its errors, the belt-driven
prediction of objects out of the camera's view, lost and fallen objects, and which objects the
tree may pick when (reachable in time, out of reach, too late)."""
from __future__ import annotations

import math
from dataclasses import replace

import pytest

from pickplace.context import PickContext
from pickplace.scene import PickPlaceScene, SceneConfigError
from pickplace.targets import Observation, ObservedObject, TargetBook, region_interval


class Recorded:
    """Observations recorded beforehand, handed out as a perception source would."""

    def __init__(self) -> None:
        self.observation = None

    def latest(self):
        return self.observation

    def see(self, stamp, *objects):
        self.observation = Observation(stamp, tuple(objects))


class Belt:
    def __init__(self, speed):
        self.speed = speed

    def belt_speed(self):
        return self.speed


def obj(i, x, y, z=0.6, v=0.1):
    return ObservedObject(i, (x, y, z), 0.2, (v, 0.0, 0.0), (0.08, 0.06, 0.05))


@pytest.fixture
def rig():
    scene = PickPlaceScene.load_default(robot="ur10_suction")
    clock = [0.0]
    source, belt = Recorded(), Belt(0.1)
    book = TargetBook(scene, source, belt, lambda: clock[0])
    context = PickContext(None, scene, book, lambda: clock[0])
    return scene, clock, source, belt, book, context


def test_scene_per_robot_and_errors(tmp_path):
    ur10 = PickPlaceScene.load_default(robot="ur10_suction")
    panda = PickPlaceScene.load_default(robot="panda_suction")
    assert ur10.settings.ready_pose != panda.settings.ready_pose
    # The Panda overrides only the pick timing it names; the rest of its timing is the UR10's.
    assert (panda.settings.timing.approach_time, panda.settings.timing.pick_time) != (
        ur10.settings.timing.approach_time, ur10.settings.timing.pick_time)
    assert replace(panda.settings.timing, approach_time=ur10.settings.timing.approach_time,
                   pick_time=ur10.settings.timing.pick_time) == ur10.settings.timing
    bad = tmp_path / "scene.yaml"
    bad.write_text("ready_pose: [0, 0, 1, 0, 0, 0]\ndispose_pose: [0, 0, 1, 0, 0, 0]\n"
                   "pick_region: [0, 1, 0, 1]\nperception_region: [0, 1, 0, 1]\ntiming: {grasp_timeout: -1}\n")
    with pytest.raises(SceneConfigError, match=r"scene.yaml: timing.grasp_timeout"):
        PickPlaceScene.load(str(bad))
    bad.write_text("ready_pos: [0, 0, 1, 0, 0, 0]\n")
    with pytest.raises(SceneConfigError, match=r"ready_pos: unknown key"):
        PickPlaceScene.load(str(bad))


def test_region_interval():
    assert region_interval((0.0, 0.0), (0.1, 0.0), (1.0, 2.0, -1.0, 1.0)) == pytest.approx((10.0, 20.0))
    assert region_interval((0.0, 5.0), (0.1, 0.0), (1.0, 2.0, -1.0, 1.0)) is None     # beside the region
    assert region_interval((1.5, 0.0), (0.0, 0.0), (1.0, 2.0, -1.0, 1.0)) == (-math.inf, math.inf)
    assert region_interval((3.0, 0.0), (0.1, 0.0), (1.0, 2.0, -1.0, 1.0)) is None     # past it


def test_prediction_follows_the_belt_out_of_view(rig):
    scene, clock, source, belt, book, _ = rig
    source.see(0.0, obj(1, -1.0, -0.75))
    book.update(0.0)
    clock[0] = 5.0
    book.update(5.0)                       # out of view since x = -0.62: coasting with the belt
    assert book.state_at(1)[0][0] == pytest.approx(-0.5)
    belt.speed = 0.0                       # the belt stops: so does the prediction
    clock[0] = 8.0
    book.update(8.0)
    assert book.state_at(1)[0][0] == pytest.approx(-0.5)
    belt.speed = 0.2
    clock[0] = 9.0
    book.update(9.0)
    assert book.state_at(1)[0][0] == pytest.approx(-0.3)
    assert book.get(1).frame == "object_1"


def test_lost_in_view_and_gone_past_the_end(rig):
    scene, clock, source, belt, book, _ = rig
    source.see(0.0, obj(1, -1.5, -0.75), obj(2, 0.95, -0.75))
    book.update(0.0)
    for t in (0.3, 0.6, 1.0):              # newer images without them
        source.see(t)
        clock[0] = t
        book.update(t)
    assert not book.is_trackable(1) and "lost: not seen" in book.get(1).record.missed
    assert not book.is_trackable(2) and "fell off the belt's end" in book.get(2).record.missed
    assert book.handled_since(0.0) == 2
    source.see(1.1, obj(1, -1.4, -0.75))   # seen again: it was not lost after all
    book.update(1.1)
    assert book.is_trackable(1) and not book.get(1).record.handled


def test_classify_pick_wait_skip(rig):
    scene, clock, source, belt, book, context = rig
    timing = scene.settings.timing
    source.see(0.0, obj(1, -0.9, -0.75), obj(2, -0.4, -0.75), obj(3, -0.9, -0.40), obj(4, 0.7, -0.75))
    book.update(0.0)
    verdict = {i: context.classify(book.get(i))[0] for i in (1, 2, 3, 4)}
    assert verdict == {1: "wait", 2: "pick", 3: "skip", 4: "skip"}
    assert "out of reach" in context.classify(book.get(3))[1]
    assert "unreachable in time" in context.classify(book.get(4))[1]
    # Object 1 enters the region 3 s from now; it is pickable from the entry lead before that.
    clock[0] = 3.0 - timing.entry_lead + 0.01
    book.update(clock[0])
    assert context.classify(book.get(1))[0] == "pick"
