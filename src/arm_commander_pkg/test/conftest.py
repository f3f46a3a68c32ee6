"""Fixtures shared by the planning tests: the UR10 of config/robots/ur10_camera.yaml and the CGRAS
cell of config/cgras_cell.yaml as planning-scene obstacles.

The cell's collision parts come from the commander's ``cell_objects`` (one implementation for
tests, bench and commander) without the AprilTag plates: floor, tank stand, tank floor and the
four tank walls (``tank_wall_x_pos`` is the +x wall).
"""
from __future__ import annotations

from pathlib import Path

import pytest

from arm_commander.cell.planning_scene import cell_objects
from arm_commander.planning.scene import PlanningScene
from arm_commander.planning.setup_assistant import RobotConfig
from cgras.cell import cell_description, load_cell

REPO = Path(__file__).resolve().parents[3]


def add_cell_boxes(scene, cell):
    """Add the cell's boxes (no AprilTag plates) to ``scene``; returns ``scene``."""
    for name, box, pose in cell_objects(cell_description(cell)):
        if not name.startswith("apriltag_"):
            scene.add_object(name, box, pose)
    return scene


@pytest.fixture(scope="module")
def config():
    return RobotConfig.load(REPO / "config" / "robots" / "ur10_camera.yaml")


@pytest.fixture(scope="module")
def robot(config):
    return config.robot_model()


@pytest.fixture(scope="module")
def cell():
    return load_cell(REPO / "config" / "cgras_cell.yaml")


@pytest.fixture(scope="module")
def make_cell_scene(config, robot, cell):
    """``make_cell_scene(backend="coal")``: a new PlanningScene of the robot in the cell."""
    def make(backend="coal"):
        return add_cell_boxes(PlanningScene(robot, config.acm(), backend=backend), cell)
    return make


@pytest.fixture()
def scene(make_cell_scene):
    return make_cell_scene()
