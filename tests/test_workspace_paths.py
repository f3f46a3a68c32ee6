"""The paths modules compute from their own location (the repository root, default configs,
launch files) exist: a module moved to another folder depth must not silently point elsewhere
(`make demo` once looked for src/launch/cgras.launch)."""
import importlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

PATHS = [
    ("arm_commander.workspace_venv", "REPO_ROOT"),
    ("arm_commander.inprocess.core", "_ROOT"),
    ("cgras.cell", "DEFAULT_CELL_CONFIG"),
    ("cgras.ros.mission", "ROOT"),
    ("cgras.ros.mission", "CGRAS_LAUNCH"),
    ("cgras.ros.mission", "CELL_CONFIG"),
    ("pickplace.ros.mission", "ROOT"),
    ("pickplace.ros.mission", "PICKPLACE_LAUNCH"),
]


@pytest.mark.parametrize("module, name", PATHS, ids=[f"{m}.{n}" for m, n in PATHS])
def test_module_paths_exist(module, name):
    path = pathlib.Path(getattr(importlib.import_module(module), name)).resolve()
    assert path.exists(), f"{module}.{name} = {path} does not exist"
    assert path == ROOT or ROOT in path.parents, f"{module}.{name} = {path} is outside the repository"


def test_root_constants_are_the_repository():
    for module, name in PATHS:
        if name.endswith("ROOT"):
            assert pathlib.Path(getattr(importlib.import_module(module), name)).resolve() == ROOT, (module, name)


def test_default_robot_paths_exist():
    from arm_commander.inprocess.core import default_paths
    for key, path in default_paths().items():
        assert pathlib.Path(path).is_file(), (key, path)
