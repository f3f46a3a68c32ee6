"""Perception on the simulated cell itself: the conveyor plug-in carries spawned objects under the
cell's overhead camera (SimDriver.capture_camera), the perception configured from the cell YAML
tracks them, scored against the conveyor's true_objects() at each image's time.

Needs the sim part (pickplace.conveyor, SimDriver.capture_camera); skipped until it is merged."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

conveyor_module = pytest.importorskip("pickplace.conveyor")

from arm_commander.sim.config import SimDriverConfig  # noqa: E402
from arm_commander.sim.driver import SimDriver  # noqa: E402
from pickplace.cell import cell_description  # noqa: E402
from pickplace.perception import Perception  # noqa: E402
from pickplace.perception.from_cell import perception_config_for_cell  # noqa: E402
from pickplace.perception.scoring import score, truths_of  # noqa: E402

REPO = Path(__file__).resolve().parents[3]
UR10 = REPO / "urdf" / "ur10_suction.urdf"
SPEED = 0.2


def test_objects_carried_by_the_belt_are_tracked_under_the_cells_camera():
    driver = SimDriver(SimDriverConfig(), UR10.read_text(), cell=cell_description(""), urdf_dir=str(UR10.parent))
    try:
        conveyor = next(p for p in driver.plugins if isinstance(p, conveyor_module.Conveyor))
        conveyor.set_spawn_interval(0)
        conveyor.set_speed(SPEED)
        spec = driver.fixed_camera_specs()["overhead_camera"]
        assert spec.parent in ("", "world"), spec.parent      # its pose is then the world pose
        T_camera = spec.pose_in_parent()
        perception = Perception(perception_config_for_cell(str(REPO / "config" / "pickplace_cell.yaml"), None,
                                                           str(REPO / "config" / "pickplace_perception.yaml")))
        under_camera = spec.pose[0] - conveyor.settings.x_start
        for dx, lateral, yaw in ((-0.40, 0.06, 0.7), (-0.22, -0.08, -1.2)):
            conveyor.spawn(kind=None, x=under_camera + dx, lateral=lateral, yaw=yaw)
        driver.run_for(0.5)                                  # dropped onto the belt, carried
        ids, total, frame = {}, None, None
        for _ in range(15):
            future = driver.capture_camera("overhead_camera")
            driver.run_for(0.004)
            image = future.result(timeout=10.0)
            frame = perception.process(image.rgb, np.asarray(image.model.K()).reshape(3, 3), T_camera, image.time)
            result = score([o for o in frame.objects if o.seen], truths_of(conveyor.true_objects(), at=image.time),
                           match_radius=0.04)
            result.errors = [e for e in result.errors if e.estimate_id is not None]
            for e in result.errors:
                assert ids.setdefault(e.name, e.estimate_id) == e.estimate_id, f"{e.name} changed its id"
            total = result if total is None else (total.add(result) or total)
            driver.run_for(0.1 - 0.004)
        summary = total.summary()
        print(f"\nsim camera, belt {SPEED} m/s: {summary}; {1000 * perception.mean_cpu_seconds:.1f} ms CPU per frame")
        assert len(ids) == 2 and len(set(ids.values())) == 2 and summary["false_positives"] == 0, (ids, summary)
        assert summary["matched"] >= 2 * 13, summary
        # ~1.9 mm of it is the renderer's half-pixel offset from the published K (see the report)
        assert summary["position_mm"]["max"] < 4.0 and summary["yaw_deg"]["max"] < 2.0, summary
        for o in frame.objects:
            assert abs(o.velocity[0] - SPEED) < 0.006 and abs(o.velocity[1]) < 0.006, o
    finally:
        driver.close()
