"""Perception on real PyBullet (TinyRenderer) images of a belt with boxes and cylinders at known
poses (perception_scene.py): detection error, velocity, identities, two objects close together,
an object leaving the view or vanishing in it, bad input; the figures are printed (-s)."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from arm_commander.validation.config_loader import ConfigError
from perception_scene import BELT, BeltScene, perception_config
from pickplace.perception import CameraView, Detector, Perception, perception_config_from_mapping
from pickplace.perception.scoring import ObjectTruth, score, truth_from, truths_of, yaw_error

DT = 0.1   # s between frames (a 10 Hz camera)


def truths(scene: BeltScene):
    return [ObjectTruth(o.name, o.shape, o.size, tuple(o.top_centre()), o.yaw) for o in scene.objects.values()]


@pytest.fixture(scope="module")
def scene():
    s = BeltScene()
    yield s
    s.close()


@pytest.fixture()
def empty(scene):
    for name in list(scene.objects):
        scene.remove(name)
    return scene


@pytest.mark.parametrize("tilt_deg", [0.0, 12.0])
def test_detected_poses_sizes_and_shapes_match_the_truth(tilt_deg):
    scene = BeltScene(tilt_deg=tilt_deg)
    try:
        scene.add("box_a", "box", (0.10, 0.06, 0.05), "red", 0.22, 0.12, math.radians(30))
        scene.add("cyl_b", "cylinder", (0.07, 0.07, 0.06), "blue", -0.2, -0.1)
        scene.add("square_c", "box", (0.08, 0.08, 0.04), "green", 0.02, -0.01, math.radians(-20))
        scene.add("box_d", "box", (0.10, 0.06, 0.05), "yellow", -0.3, 0.15, math.radians(100))
        rgb, K, T = scene.render()
        detector = Detector(perception_config().detector)
        view = CameraView(K, T, rgb.shape[1], rgb.shape[0])
        detector.detect(rgb, view)                    # the first frame builds the belt's regions
        start = time.thread_time()
        detections = detector.detect(rgb, view)
        seconds = time.thread_time() - start
        result = score(detections, truths(scene))
        summary = result.summary()
        print(f"\ndetection, tilt {tilt_deg:g} deg: {summary}, {1000 * seconds:.1f} ms CPU for 4 objects")
        assert result.missed == 0 and result.false_positives == 0, summary
        assert summary["position_mm"]["max"] < 3.0, summary
        assert summary["yaw_deg"]["max"] < 1.5, summary
        assert max(abs(d.position[2] - t.position[2]) for d, t in
                   zip(sorted(detections, key=lambda d: d.position[0]),
                       sorted(truths(scene), key=lambda t: t.position[0]), strict=True)) < 1e-9
        by_colour = {d.colour: d for d in detections}
        assert set(by_colour) == {"red", "blue", "green", "yellow"}
        assert (by_colour["blue"].shape, by_colour["blue"].size) == ("cylinder", (0.07, 0.07, 0.06))
        assert (by_colour["green"].shape, by_colour["green"].size) == ("box", (0.08, 0.08, 0.04))
        assert (by_colour["red"].shape, by_colour["red"].size) == ("box", (0.10, 0.06, 0.05))
        assert all(d.confidence > 0.5 for d in detections)
        # the moments' pixel centroid lies where the top face centre projects (side faces shift it a bit)
        for d in detections:
            uv, _ = view.project(np.array([d.position]))
            assert np.hypot(*(uv[0] - d.pixel_centroid)) < 8.0
    finally:
        scene.close()


def test_error_statistics_over_random_poses_with_the_cells_camera():
    """The cell's overhead camera (config/pickplace_cell.yaml: 1.0 m above the belt, 50 deg vertical
    field of view, 640 x 480): seeded random kinds, colours, positions and yaws."""
    from arm_commander.sim.camera import PinholeModel
    from perception_scene import COLOURS, TYPES
    scene = BeltScene(model=PinholeModel(width=640, height=480, vertical_fov_deg=50.0, near=0.1, far=3.0))
    rng = np.random.default_rng(7)
    detector = Detector(perception_config().detector)
    total, seconds = None, []
    try:
        for frame in range(6):
            for name in list(scene.objects):
                scene.remove(name)
            for i, x in enumerate((-0.35, -0.12, 0.12, 0.35)):
                kind = TYPES[int(rng.integers(len(TYPES)))]
                scene.add(f"o{frame}_{i}", kind.shape, kind.size, list(COLOURS)[int(rng.integers(len(COLOURS)))],
                          x + rng.uniform(-0.03, 0.03), rng.uniform(-0.15, 0.15), rng.uniform(-math.pi, math.pi))
            rgb, K, T = scene.render()
            view = CameraView(K, T, rgb.shape[1], rgb.shape[0])
            start = time.thread_time()
            detections = detector.detect(rgb, view)
            seconds.append(time.thread_time() - start)
            result = score(detections, truths(scene))
            total = result if total is None else (total.add(result) or total)
    finally:
        scene.close()
    summary = total.summary()
    print(f"\nrandom poses, cell camera: {summary}; detect {1000 * np.median(seconds[1:]):.1f} ms CPU median "
          f"for 4 objects")
    assert summary["missed"] == 0 and summary["false_positives"] == 0, summary
    assert summary["position_mm"]["max"] < 3.0 and summary["yaw_deg"]["max"] < 2.0, summary


def test_velocity_identity_and_accuracy_while_moving(empty):
    scene = empty
    scene.add("a", "box", (0.10, 0.06, 0.05), "red", -0.3, 0.1, 0.4)
    scene.add("b", "cylinder", (0.07, 0.07, 0.06), "blue", -0.35, -0.1)
    perception = Perception(perception_config())
    velocity = {"a": (0.10, 0.0), "b": (0.10, 0.02)}
    ids, errors = {}, []
    for k in range(14):
        t = k * DT
        scene.place("a", -0.3 + 0.1 * t, 0.1, 0.4 + 0.2 * t)       # turning at 0.2 rad/s too
        scene.place("b", -0.35 + 0.1 * t, -0.1 + 0.02 * t)
        frame = perception.process(*scene.render(), t)
        result = score(frame.objects, truths(scene))
        for e in result.errors:
            if e.estimate_id is not None:
                assert ids.setdefault(e.name, e.estimate_id) == e.estimate_id, f"{e.name} changed id at frame {k}"
                errors.append(e)
    assert set(ids) == {"a", "b"} and len(set(ids.values())) == 2
    by_id = {o.id: o for o in frame.objects}
    for name, (vx, vy) in velocity.items():
        o = by_id[ids[name]]
        assert o.seen and o.state == "tracking" and o.observations == 14
        assert math.hypot(o.velocity[0] - vx, o.velocity[1] - vy) < 0.005, (name, o.velocity)
    assert abs(by_id[ids["a"]].yaw_rate - 0.2) < 0.02
    assert by_id[ids["b"]].yaw_rate == 0.0
    pos = [e.position_mm for e in errors]
    yaw = [e.yaw_deg for e in errors if e.yaw_deg is not None]
    print(f"\nmoving 0.1 m/s: position error median {np.median(pos):.2f} mm, max {max(pos):.2f} mm; yaw error "
          f"median {np.median(yaw):.2f} deg, max {max(yaw):.2f} deg; velocity a {by_id[ids['a']].velocity[:2]}, "
          f"b {by_id[ids['b']].velocity[:2]}; frame time mean {1000 * perception.mean_seconds:.1f} ms wall, "
          f"{1000 * perception.mean_cpu_seconds:.1f} ms CPU, max {1000 * perception.max_seconds:.1f} ms wall")
    assert max(pos) < 3.0 and max(yaw) < 1.5


def test_published_yaw_stays_continuous_through_the_boxes_symmetry(empty):
    scene = empty
    scene.add("a", "box", (0.10, 0.06, 0.05), "red", 0.0, 0.0, math.radians(80))
    perception = Perception(perception_config())
    yaws = []
    for k in range(7):      # 80 deg -> 114 deg at 1 rad/s: the minAreaRect angle folds at 90
        yaw = math.radians(80) + 1.0 * k * DT
        scene.place("a", 0.0, 0.0, yaw)
        objects = perception.process(*scene.render(), k * DT).objects
        if objects:
            yaws.append(objects[0].yaw)
            assert abs(math.remainder(objects[0].yaw - yaw, math.pi)) < math.radians(1.5)
    assert len(yaws) == 6 and float(np.max(np.abs(np.diff(yaws)))) < math.radians(10)
    assert objects[0].yaw == pytest.approx(yaw, abs=math.radians(1.5))      # not folded to -66 deg
    assert objects[0].yaw_rate == pytest.approx(1.0, abs=0.05)


def test_two_objects_close_together_keep_their_own_tracks(empty):
    scene = empty
    # side by side across the belt, 12 mm apart (edge to edge), moving together
    scene.add("left", "box", (0.10, 0.06, 0.05), "red", -0.2, 0.036, 0.0)
    scene.add("right", "box", (0.10, 0.06, 0.05), "red", -0.2, -0.036, 0.0)
    perception = Perception(perception_config())
    ids = {}
    for k in range(8):
        t = k * DT
        scene.place("left", -0.2 + 0.1 * t, 0.036)
        scene.place("right", -0.2 + 0.1 * t, -0.036)
        frame = perception.process(*scene.render(), t)
        assert len(frame.detections) == 2, f"frame {k}: {len(frame.detections)} blobs"
        result = score(frame.objects, truths(scene), match_radius=0.03)
        for e in result.errors:
            if e.estimate_id is not None:
                assert ids.setdefault(e.name, e.estimate_id) == e.estimate_id
                assert e.position_mm < 3.0, e
    assert len(set(ids.values())) == 2 and len(frame.objects) == 2


def test_blobs_that_fit_no_object_kind_are_not_reported(empty):
    scene = empty
    scene.add("plate", "box", (0.25, 0.20, 0.01), "blue", 0.0, 0.0, 0.2)     # no such kind
    scene.add("a", "box", (0.10, 0.06, 0.05), "red", 0.3, 0.1, 0.0)
    rgb, K, T = scene.render()
    view = CameraView(K, T, rgb.shape[1], rgb.shape[0])
    assert [d.colour for d in Detector(perception_config().detector).detect(rgb, view)] == ["red"]
    config = perception_config().detector
    loose = Detector(type(config)(**{**config.__dict__, "report_unmatched": True})).detect(rgb, view)
    plate = next(d for d in loose if d.colour == "blue")
    # measured as if it had a known kind's height (4-6 cm, not its 1 cm): a few per cent small
    assert plate.confidence == 0.0 and plate.measured_size == pytest.approx((0.25, 0.20), rel=0.06)


def test_object_leaving_the_view_is_predicted_then_forgotten_past_the_belt_end(empty):
    scene = empty
    scene.add("a", "box", (0.10, 0.06, 0.05), "yellow", 0.2, 0.0, 0.3)
    perception = Perception(perception_config(coast_time=60.0))
    x = lambda t: 0.2 + 0.2 * t   # noqa: E731 - the object's path
    track_id, t, frame = None, 0.0, None
    for k in range(12):           # 0.2 m/s: leaves the view (|x| > ~0.5 m) after ~1.5 s
        t = k * 0.15
        scene.place("a", x(t), 0.0, 0.3)
        frame = perception.process(*scene.render(), t)
        if frame.objects:
            track_id = track_id or frame.objects[0].id
            assert [o.id for o in frame.objects] == [track_id]
    o = frame.objects[0]
    assert not o.seen and o.state == "coasting"
    assert abs(o.position[0] - x(t)) < 0.01 and abs(o.position[1]) < 0.005, o.position
    # The belt stops: the track, out of view, stops with it.
    perception.set_belt_speed(0.0)
    held = perception.process(*scene.render(), t + 1.0).objects[0].position
    assert abs(held[0] - o.position[0]) < 1e-9     # stopped where it was at the last frame
    # At 0.3 m/s it is carried past the belt's end and forgotten.
    perception.set_belt_speed(0.3)
    ends = [(k, perception.process(*scene.render(), t + 1.0 + k).objects) for k in range(1, 4)]
    assert ends[-1][1] == [] and perception.tracker.lost[-1][0] == track_id
    assert perception.tracker.lost[-1][2] == "left the belt"
    assert BELT.x_max - held[0] < 3 * 0.3


def test_object_vanishing_in_view_is_lost_after_the_missed_frames(empty):
    scene = empty
    scene.add("a", "cylinder", (0.07, 0.07, 0.06), "green", 0.0, 0.05)
    perception = Perception(perception_config(max_missed=2))
    for k in range(3):
        frame = perception.process(*scene.render(), k * DT)
    (track,) = frame.objects
    scene.remove("a")        # picked, or fell off: it is no longer there
    states = [[o.state for o in perception.process(*scene.render(), (3 + k) * DT).objects] for k in range(3)]
    assert states == [["missed"], ["missed"], []]
    assert perception.tracker.lost[-1][0] == track.id and "not seen in 3 frames" in perception.tracker.lost[-1][2]


def test_bad_input_is_refused_with_the_value_named(scene):
    rgb, K, T = scene.render()
    perception = Perception(perception_config())
    with pytest.raises(ValueError, match="K"):
        perception.process(rgb, np.full((3, 3), np.nan), T, 0.0)
    with pytest.raises(ValueError, match="T_world_camera"):
        perception.process(rgb, K, np.eye(3), 0.0)
    with pytest.raises(ValueError, match="uint8"):
        perception.process(rgb.astype(float), K, T, 0.0)
    perception.process(rgb, K, T, 1.0)
    with pytest.raises(ValueError, match="older than the last"):
        perception.process(rgb, K, T, 0.5)
    good = {"detector": {"belt": {"z": 0.8, "x_min": -1, "x_max": 1, "y_min": -0.2, "y_max": 0.2}}}
    assert perception_config_from_mapping(good).detector.belt.z == 0.8
    with pytest.raises(ConfigError, match=r"detector\.belt: belt rectangle x 1\.0\.\.-1\.0"):
        perception_config_from_mapping({"detector": {"belt": {**good["detector"]["belt"], "x_min": 1, "x_max": -1}}})
    with pytest.raises(ConfigError, match=r"tracker: unknown key\(s\) gait"):
        perception_config_from_mapping({**good, "tracker": {"gait": 1}})
    with pytest.raises(ConfigError, match=r"object_types\[0\]: box size \[0\.05, 0\.1, 0\.05\]"):
        perception_config_from_mapping({"detector": {**good["detector"],
                                                     "object_types": [{"shape": "box", "size": [0.05, 0.1, 0.05]}]}})


def test_yaw_error_respects_each_shapes_symmetry():
    box = truth_from("b", "box", (0.1, 0.06, 0.05), [0, 0, 0.025, 0, 0, math.radians(179)])
    assert box.position == pytest.approx((0, 0, 0.05))
    assert math.degrees(yaw_error(math.radians(1), box.yaw, box.yaw_period)) == pytest.approx(2.0)
    assert math.degrees(yaw_error(math.radians(-1), box.yaw, box.yaw_period)) == pytest.approx(0.0, abs=1e-9)
    square = truth_from("s", "box", (0.08, 0.08, 0.04), np.eye(4))
    assert math.degrees(yaw_error(math.radians(89), square.yaw, square.yaw_period)) == pytest.approx(1.0)
    cylinder = truth_from("c", "cylinder", (0.07, 0.07, 0.06), ([0, 0, 0.03], [0, 0, 0, 1]))
    assert yaw_error(1.0, cylinder.yaw, cylinder.yaw_period) is None
    turned = truth_from("t", "box", (0.06, 0.1, 0.05), [0, 0, 0.025, 0, 0, 0.0])   # width > length
    assert turned.size == (0.1, 0.06, 0.05) and turned.yaw == pytest.approx(math.pi / 2)

    class SimTruth:
        def __init__(self, name, where):
            self.name, self.shape, self.size, self.pose, self.where = name, "box", (0.1, 0.06, 0.05), np.eye(4), where
            self.time, self.linear_velocity, self.yaw_rate = 2.0, (0.1, 0.0, 0.0), 0.5
    assert [t.name for t in truths_of([SimTruth("a", "on_belt"), SimTruth("b", "in_bin")])] == ["a"]
    (later,) = truths_of([SimTruth("a", "on_belt")], at=2.02)     # the image came 20 ms after the truth
    assert later.position == pytest.approx((0.002, 0.0, 0.025)) and later.yaw == pytest.approx(0.01)
    result = score([{"id": 7, "position": (0.002, 0.0, 0.05), "yaw": math.pi}], [box, cylinder], match_radius=0.05)
    assert result.summary()["matched"] == 1 and result.missed == 1
    assert result.errors[0].position_mm == pytest.approx(2.0) and result.errors[0].estimate_id == 7


CELL_YAML = """
frame: world
default_robot: ur10_suction
robots:
  ur10_suction: {belt_y: -0.75, belt_top_z: 0.55}
  panda_suction: {belt_y: -0.45, belt_top_z: 0.02}
belt: {x_start: -1.70, length: 2.70, width: 0.40}
spawn:
  kinds:
    - {shape: box, size: [0.06, 0.08, 0.05], mass: 0.15}
    - {shape: cylinder, size: [0.07, 0.07, 0.06], mass: 0.15}
  colours: {red: [0.85, 0.15, 0.12, 1.0]}
"""


def test_config_for_a_cell_takes_the_belt_and_kinds_from_the_cell_yaml(tmp_path):
    from pickplace.perception.from_cell import perception_config_for_cell
    cell = tmp_path / "cell.yaml"
    cell.write_text(CELL_YAML)
    tuning = Path(__file__).resolve().parents[3] / "config" / "pickplace_perception.yaml"
    ur10 = perception_config_for_cell(str(cell), None, str(tuning))
    belt = ur10.detector.belt
    assert (belt.z, belt.x_min, belt.x_max, belt.y_min, belt.y_max) == pytest.approx((0.55, -1.7, 1.0, -0.95, -0.55))
    assert [(k.shape, k.size) for k in ur10.detector.object_types] == [("box", (0.08, 0.06, 0.05)),
                                                                       ("cylinder", (0.07, 0.07, 0.06))]
    assert ur10.detector.palette == {"red": (217, 38, 31)} and ur10.tracker.max_missed == 3
    assert perception_config_for_cell(str(cell), "panda_suction").detector.belt.z == 0.02
    with pytest.raises(ConfigError, match=r"robots: no entry 'kuka' \(known: panda_suction, ur10_suction\)"):
        perception_config_for_cell(str(cell), "kuka")
    bad = tmp_path / "tuning.yaml"
    bad.write_text("detector: {belt: {z: 1}}\n")
    with pytest.raises(ConfigError, match=r"detector\.belt: comes from the cell"):
        perception_config_for_cell(str(cell), None, str(bad))
