"""The mixed cell in one PyBullet world without ROS: arm1 (the camera UR10 at (0, 2.4), CGRAS
tank) and arm2 (the suction UR10 at the origin, conveyor) from config/mixed_cell.yaml. The
world's plug-ins (belt, water) run once; the suction cup is arm2's alone, on arm2's I/O. Real
PyBullet, stepped unpaced."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from arm_commander.cell import CellDescriptionError
from arm_commander.cell.compose import CellPart, cell_description, compose_cells
from arm_commander.sim.config import SimDriverConfig
from arm_commander.sim.multi import MultiRobotSim, RobotSpec
from arm_commander.sim.safety import SafetyMode
from arm_commander.sim.suction import SuctionGripper
from cgras.cell import load_cell
from cgras.water import WaterPlugin
from pickplace.conveyor import Conveyor

REPO = Path(__file__).resolve().parents[3]
MIXED = REPO / "config" / "mixed_cell.yaml"
URDFS = {"arm1": REPO / "urdf" / "mixed" / "arm1_ur10_camera.urdf",
         "arm2": REPO / "urdf" / "mixed" / "arm2_ur10_suction.urdf"}
FUN_SET_DIGITAL_OUT = 1


@pytest.fixture(scope="module")
def cell():
    return cell_description(str(MIXED))


@pytest.fixture(scope="module")
def sim(cell):
    from arm_commander.validation.config_loader import read_yaml_file
    camera_config = SimDriverConfig.from_mapping(read_yaml_file(str(REPO / "config" / "sim_driver.yaml")) or {},
                                                 "sim_driver.yaml")
    specs = [RobotSpec("arm1", camera_config, URDFS["arm1"].read_text(), str(URDFS["arm1"].parent), prefix="arm1_"),
             RobotSpec("arm2", SimDriverConfig(), URDFS["arm2"].read_text(), str(URDFS["arm2"].parent),
                       prefix="arm2_")]
    s = MultiRobotSim(specs, cell=cell)
    next(p for p in s.drivers["arm1"].plugins if isinstance(p, Conveyor)).set_spawn_interval(0)
    s.run_for(0.05)
    yield s
    s.close()


def _of(driver, kind):
    return [p for p in driver.plugins if isinstance(p, kind)]


def test_the_composition_holds_both_cells_once(cell):
    summary = cell.summary()
    assert {"belt_frame", "bin", "tank"} <= set(summary["frames"])
    assert summary["objects"].count("floor") == 1 and {"belt", "tank_floor", "water"} <= set(summary["objects"])
    assert cell.sim_plugins == ("pickplace.conveyor:conveyor_plugin", "arm_commander.sim.suction:suction_plugin",
                                "cgras.water:water_plugin")
    # The CGRAS side stands where its own cell file says (the tank moved with arm1 by y = 2.4).
    tank = load_cell(REPO / "config" / "mixed_cgras_cell.yaml").tank
    assert cell.frame_pose("tank")[:3, 3] == pytest.approx(list(tank.nominal_pose[:3]))
    assert cell.frame_pose("tank")[1, 3] == pytest.approx(2.4)


def test_clashing_and_unknown_names_are_refused(cell):
    with pytest.raises(CellDescriptionError, match="frame 'belt_frame' is in both .*rename it"):
        compose_cells([CellPart(cell), CellPart(cell)])
    from arm_commander.cell import CellBuilder
    floor = CellBuilder("world").box("floor", (1.0, 1.0, 0.02)).build(source="extra.yaml")
    with pytest.raises(CellDescriptionError, match="object 'floor' is in both .*mixed_cell.yaml and extra.yaml"):
        compose_cells([CellPart(cell), CellPart(floor)])
    assert "floor" in compose_cells([CellPart(cell, exclude=("floor",)), CellPart(floor)]).summary()["objects"]
    with pytest.raises(CellDescriptionError, match=r"exclude \['no_such_thing'\]"):
        compose_cells([CellPart(cell, exclude=("no_such_thing",))])
    with pytest.raises(CellDescriptionError, match="no parts"):
        compose_cells([])


def test_bad_composition_files_name_the_problem(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("parts:\n  - cell: no_such_module.cell:cell_description\n    arg: x.yaml\n")
    with pytest.raises(CellDescriptionError, match=r"parts\[0\]"):
        cell_description(str(bad))
    bad.write_text("parts: [{cel: pickplace.cell:cell_description}]\n")
    with pytest.raises(CellDescriptionError, match="cel"):
        cell_description(str(bad))
    with pytest.raises(CellDescriptionError, match="composition YAML"):
        cell_description("")


def test_world_plugins_once_the_suction_cup_only_on_its_robot(sim):
    arm1, arm2 = sim.drivers["arm1"], sim.drivers["arm2"]
    # One belt and one water for the world, both arms see the same instances.
    assert len(_of(arm1, Conveyor)) == len(_of(arm2, Conveyor)) == 1
    assert _of(arm1, Conveyor)[0] is _of(arm2, Conveyor)[0]
    assert _of(arm1, WaterPlugin)[0] is _of(arm2, WaterPlugin)[0]
    # The suction cup is arm2's: arm1 has none (it has no cup link).
    assert _of(arm1, SuctionGripper) == [] and len(_of(arm2, SuctionGripper)) == 1
    assert arm1.robot_plugin_specs == arm2.robot_plugin_specs == ("arm_commander.sim.suction:suction_plugin",)


def test_the_belt_is_driven_once_per_step(sim):
    conveyor = _of(sim.drivers["arm1"], Conveyor)[0]
    future = conveyor.spawn(x=0.3, lateral=0.0, yaw=0.0)
    sim.run_for(0.5)                        # the object lands and takes the belt's speed
    name = future.result(timeout=5)
    x0 = next(o for o in conveyor.true_objects() if o.name == name).pose[0, 3]
    sim.run_for(1.0)
    x1 = next(o for o in conveyor.true_objects() if o.name == name).pose[0, 3]
    assert x1 - x0 == pytest.approx(conveyor.speed() * 1.0, rel=0.15)     # not twice: one drive per physics step


def test_the_cup_works_on_arm2s_io_only(sim):
    arm1, arm2 = sim.drivers["arm1"], sim.drivers["arm2"]
    cup = _of(arm2, SuctionGripper)[0]
    conveyor = _of(arm1, Conveyor)[0]
    future = conveyor.spawn(x=1.5, lateral=0.0, yaw=0.0)
    sim.run_for(0.05)
    body = next(b for b, n in arm2.world.body_names.items() if n == future.result(timeout=5))
    c = sim.client
    # The object just under arm2's cup lip (its top face 1 mm below the tool frame, z down).
    tip, rotation = arm2.world.link_pose("arm2_suction_tip")
    half = c.getAABB(body)[1][2] - c.getBasePositionAndOrientation(body)[0][2]
    centre = np.asarray(tip) + rotation[:, 2] * (0.001 + half)
    attempts = cup.attempts
    assert arm1.set_io(FUN_SET_DIGITAL_OUT, 0, 1.0)[0]       # arm1's valve: nothing happens at arm2's cup
    c.resetBasePositionAndOrientation(body, centre.tolist(), [0, 0, 0, 1])
    sim.run_for(0.01)
    assert cup.attempts == attempts and cup.held is None and not arm2.io.digital_in[0]
    assert arm2.set_io(FUN_SET_DIGITAL_OUT, 0, 1.0)[0]
    c.resetBasePositionAndOrientation(body, centre.tolist(), [0, 0, 0, 1])
    sim.run_for(0.05)
    assert cup.attempts == attempts + 1
    assert cup.held is not None and cup.held.body == body and cup.held.name == future.result()
    assert arm2.io.digital_in[0] and not arm1.io.digital_in[0]
    assert arm2.set_io(FUN_SET_DIGITAL_OUT, 0, 0.0)[0] and arm1.set_io(FUN_SET_DIGITAL_OUT, 0, 0.0)[0]
    sim.run_for(0.05)
    assert cup.held is None and not arm2.io.digital_in[0]
    # The object at arm2's cup is no protective stop (the cup is compliant), and the held body
    # has the spawned object's name for arm2 too (one world, one set of body names).
    assert arm1.status.mode is SafetyMode.NORMAL and arm2.status.mode is SafetyMode.NORMAL
    assert arm2.world.body_names[body] == arm1.world.body_names[body] == future.result()
