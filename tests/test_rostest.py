"""Runs every rostest file of the workspace (src/<pkg>/test/*.test) as one pytest test each.

rostest (in XML mode) starts its own ROS master on a free port, launches the nodes of the .test file and the
<test> nodes, and writes JUnit XML results. pytest reports each .test file as one test, so that
`make test` ends with a single summary line for all tests; a failing file shows the failing
test cases and the tail of rostest's output.
"""
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET

import pytest

from arm_commander.ros.session import loopback_env

ROOT = pathlib.Path(__file__).resolve().parents[1]
TEST_FILES = sorted(ROOT.glob("src/*/test/*.test"))


def _failures(results_dir: pathlib.Path):
    """Names and messages of failed or errored test cases in rostest's JUnit files."""
    found = []
    for xml_file in results_dir.rglob("*.xml"):
        try:
            tree = ET.parse(xml_file)
        except ET.ParseError as exc:
            found.append(f"{xml_file.name}: unreadable result file ({exc})")
            continue
        for case in tree.iter("testcase"):
            for bad in list(case.findall("failure")) + list(case.findall("error")):
                text = (bad.get("message") or "") + "\n" + (bad.text or "")
                found.append(f"{case.get('classname')}.{case.get('name')}: {text.strip()[:2000]}")
    return found


def _count_cases(results_dir: pathlib.Path) -> int:
    return sum(1 for f in results_dir.rglob("*.xml") for _ in ET.parse(f).iter("testcase"))


@pytest.mark.ros
@pytest.mark.parametrize("test_file", TEST_FILES, ids=[f"{p.parent.parent.name}/{p.name}" for p in TEST_FILES])
def test_rostest_file(test_file: pathlib.Path, tmp_path: pathlib.Path):
    package = test_file.parent.parent.name
    # rostest's master and nodes on 127.0.0.1 unless ROS_IP / ROS_HOSTNAME say otherwise (the
    # env hook of devel/setup.bash does the same; this covers a pytest started without it).
    env = loopback_env(dict(os.environ))
    env["ROS_HOME"] = str(tmp_path / "ros_home")
    env["ROS_LOG_DIR"] = str(tmp_path / "ros_home" / "log")
    results = tmp_path / "results"
    # Not --text: in text mode rostest writes no JUnit files and exits 0 even when test nodes
    # fail; in XML mode it exits non-zero on failures and leaves per-case results to read.
    cmd = ["rostest", f"--results-base-dir={results}", package, test_file.name]
    try:
        proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=840)
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"")[-4000:] if isinstance(exc.stdout, bytes) else (exc.stdout or "")[-4000:]
        pytest.fail(f"rostest {test_file.name} did not finish within {exc.timeout} s\n{out}")
    output = proc.stdout + proc.stderr
    failures = _failures(results) if results.exists() else []
    assert proc.returncode == 0 and not failures, (
        f"rostest {package} {test_file.name} exited {proc.returncode}\n"
        + "\n".join(failures) + "\n--- output tail ---\n" + output[-6000:])
    assert results.exists() and _count_cases(results) > 0, f"{test_file.name} ran no test case\n{output[-3000:]}"
