"""rviz:=true in the application launch files (issue 15 item 4), read by roslaunch's own loader
(no master): off by default; on, it adds RViz with the application's configuration and the
status_marker node, in the arm's namespace. The configurations use only displays of RViz's
default plug-in (the one Debian's rviz ships), so they load without MoveIt or other plug-ins;
test_cgras_rviz_ros.py loads cgras.rviz in RViz for real."""
import pathlib
import sys
import xml.etree.ElementTree as ET

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLUGINS = pathlib.Path("/usr/share/rviz/plugin_description.xml")

roslaunch_config = pytest.importorskip("roslaunch.config")


def _config(launch: str, *args: str):
    saved = sys.argv
    sys.argv = ["roslaunch", *args]
    try:
        return roslaunch_config.load_config_default([str(ROOT / "launch" / launch)], None, verbose=False)
    finally:
        sys.argv = saved


@pytest.mark.parametrize("launch, config", [("cgras.launch", "cgras.rviz"), ("pickplace.launch", "pickplace.rviz")])
def test_rviz_arg_adds_rviz_with_the_config_and_the_status_marker(launch, config):
    assert not {"rviz", "status_marker"} & {n.name for n in _config(launch).nodes}
    loaded = _config(launch, "rviz:=true")
    nodes = {n.name: n for n in loaded.nodes}
    rviz = nodes["rviz"]
    assert (rviz.package, rviz.type) == ("rviz", "rviz")
    flag, path = rviz.args.split()[:2]
    assert flag == "-d" and pathlib.Path(path).resolve() == ROOT / "config" / "rviz" / config
    assert nodes["status_marker"].package == "task_trees_pkg"
    params = {name: p.value for name, p in loaded.params.items()}
    assert params["/status_marker/status_topic"] == "task_status"
    check = {n.name: n for n in _config(launch, "rviz:=true", "rviz_viewer:=rviz_check").nodes}["rviz"]
    assert (check.package, check.type) == ("arm_commander_pkg", "rviz_check")


def _display_classes(displays):
    for d in displays:
        yield d["Class"]
        yield from _display_classes(d.get("Displays", []))


@pytest.mark.skipif(not PLUGINS.is_file(), reason="needs Debian's rviz (scripts/setup.sh)")
@pytest.mark.parametrize("config", sorted((ROOT / "config" / "rviz").glob("*.rviz")), ids=lambda p: p.name)
def test_configs_use_only_rviz_default_displays(config):
    known = {c.get("name") for c in ET.parse(PLUGINS).getroot().iter("class")}
    manager = yaml.safe_load(config.read_text())["Visualization Manager"]
    classes = set(_display_classes(manager["Displays"]))
    assert classes and classes <= known, sorted(classes - known)
    assert manager["Global Options"]["Fixed Frame"] == "world"
