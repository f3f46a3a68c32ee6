"""The catkin workspace: three packages that build, import and declare real dependencies."""
import ast
import importlib.util
import pathlib
import subprocess

import pytest
from catkin_pkg.package import parse_package

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = {"arm_commander_pkg": "arm_commander", "task_trees_pkg": "task_trees", "cgras_pkg": "cgras",
            "pickplace_pkg": "pickplace", "mixed_cell_pkg": "mixed_cell"}
# Dependencies that are system (rosdep-style) keys, not ROS packages rospack can find.
SYSTEM_KEYS = {"python3-numpy", "python3-yaml", "python3-setuptools"}


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_package_manifest_dependencies_exist(package):
    manifest = parse_package(str(ROOT / "src" / package / "package.xml"))
    assert manifest.name == package
    deps = {d.name for d in manifest.build_depends + manifest.exec_depends + manifest.buildtool_depends
            + manifest.test_depends}
    assert deps, f"{package}: package.xml declares no dependencies"
    for dep in sorted(deps - SYSTEM_KEYS):
        proc = subprocess.run(["rospack", "find", dep], capture_output=True, text=True, timeout=60)
        # Debian ships a few ROS packages (std_srvs) without a manifest, as Python modules only.
        found = proc.returncode == 0 or importlib.util.find_spec(dep) is not None
        assert found, f"{package}/package.xml depends on {dep!r}, which is neither a ROS package nor a module"


@pytest.mark.parametrize("package,module", sorted(PACKAGES.items()))
def test_python_package_imports_from_devel_space(package, module):
    mod = __import__(module)
    # catkin's devel space holds a redirecting __init__ whose __path__ points at the source.
    source = ROOT / "src" / package / "src" / module
    assert any(pathlib.Path(p).resolve() == source for p in mod.__path__), (
        f"{module} imports from {list(mod.__path__)}, not from {source}")


def test_generated_interfaces_import():
    from arm_commander_pkg.msg import FollowJointTrajectoryAction, JointTolerance, RobotStatus  # noqa: F401
    from arm_commander_pkg.srv import CaptureImage  # noqa: F401
    from task_trees_pkg.msg import TaskAction  # noqa: F401
    assert RobotStatus.PROTECTIVE_STOP == 1


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_python_imports_are_declared(package):
    """Every ROS package a package's Python code imports is declared in its package.xml."""
    manifest = parse_package(str(ROOT / "src" / package / "package.xml"))
    declared = {d.name for d in manifest.build_depends + manifest.exec_depends} | {package}
    # Test nodes may also use what the manifest declares for tests only.
    declared_for_tests = declared | {d.name for d in manifest.test_depends}
    ros_packages = set(subprocess.run(["rospack", "list-names"], capture_output=True, text=True,
                                      timeout=60).stdout.split())
    missing = set()
    for py in list((ROOT / "src" / package).rglob("*.py")) + list((ROOT / "src" / package / "nodes").glob("*")):
        if not py.is_file():
            continue
        text = py.read_text(errors="replace")
        try:
            tree = ast.parse(text)
        except SyntaxError as exc:
            pytest.fail(f"{py}: {exc}")
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                allowed = declared_for_tests if "test" in py.relative_to(ROOT / "src" / package).parts else declared
                if top in ros_packages and top not in allowed:
                    missing.add(f"{py.relative_to(ROOT)} imports {top}")
    assert not missing, f"{package}/package.xml lacks dependencies: " + "; ".join(sorted(missing))


# The wire-compatible message packages (issue 12): message-only, no Python of their own.
MESSAGE_PACKAGES = ("control_msgs", "controller_manager_msgs", "moveit_msgs", "object_recognition_msgs",
                    "ur_dashboard_msgs", "ur_msgs")


@pytest.mark.parametrize("package", MESSAGE_PACKAGES)
def test_message_package_manifest_declares_what_its_definitions_use(package):
    base = ROOT / "src" / package
    manifest = parse_package(str(base / "package.xml"))
    assert manifest.name == package
    build = {d.name for d in manifest.build_depends}
    run = {d.name for d in manifest.exec_depends}
    assert "message_generation" in build and "message_runtime" in run
    used = set()
    for definition in [*base.glob("msg/*.msg"), *base.glob("srv/*.srv"), *base.glob("action/*.action")]:
        for line in definition.read_text().splitlines():
            field_type = line.split("#")[0].split()[:1]
            if field_type and "/" in field_type[0]:
                used.add(field_type[0].split("/")[0])
            elif field_type and field_type[0] == "Header":
                used.add("std_msgs")
        if definition.suffix == ".action":
            used |= {"actionlib_msgs", "std_msgs"}
    used.discard(package)
    assert used <= build & run, f"{package}/package.xml lacks dependencies: {sorted(used - (build & run))}"
    for dep in sorted(build | run):
        proc = subprocess.run(["rospack", "find", dep], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, f"{package}/package.xml depends on {dep!r}, which rospack cannot find"
