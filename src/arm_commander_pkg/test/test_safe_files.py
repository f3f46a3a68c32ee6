"""The file-safety kernel (arm_commander.validation.safe_files) and the named-pose files over it,
on real files in temporary directories: FIFOs, devices, directories, symlinks escaping the
allowed directory, ``..``, empty documents, a failure in the middle of a write, foreign files."""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from arm_commander.moves.named_poses import NamedPoses, is_named_pose_file
from arm_commander.planning.errors import InvalidInputError
from arm_commander.validation.config_loader import ConfigError, read_yaml_file
from arm_commander.validation.safe_files import AllowedDirs, atomic_write, read_regular_bytes, split_dirs

JOINTS = ("a", "b", "c")


def _tree(tmp_path):
    """allowed/ (the allowed directory) and outside/ beside it, with a file in each."""
    allowed, outside = tmp_path / "allowed", tmp_path / "outside"
    allowed.mkdir()
    outside.mkdir()
    (outside / "precious.yaml").write_text("robot_name: keep me\n")
    return allowed, outside


def _snapshot(directory):
    """Every file under ``directory`` with its bytes (to assert nothing changed)."""
    out = {}
    for root, _dirs, files in os.walk(directory):
        for name in files:
            path = os.path.join(root, name)
            if os.path.isfile(path) and not os.path.islink(path):
                with open(path, "rb") as f:
                    out[path] = f.read()
            else:
                out[path] = "special"
    return out


def _poses(**kw):
    return NamedPoses(JOINTS, [-3.0] * 3, [3.0] * 3, kw or {"home": [0.0, 0.1, 0.2]})


# ------------------------------------------------------------------ confinement
def test_paths_inside_are_resolved_and_relative_paths_land_in_the_first_dir(tmp_path):
    allowed, _ = _tree(tmp_path)
    area = AllowedDirs([str(allowed), str(tmp_path / "second")])
    assert area.resolve("poses.yaml") == str(allowed / "poses.yaml")
    assert area.resolve(str(allowed / "sub" / "x.yaml")) == str(allowed / "sub" / "x.yaml")
    assert area.resolve(str(tmp_path / "second" / "y.yaml")) == str(tmp_path / "second" / "y.yaml")
    assert area.root_of(str(allowed / "a.yaml")) == str(allowed)


@pytest.mark.parametrize("make_path", [
    lambda allowed, outside: str(outside / "precious.yaml"),                 # plainly outside
    lambda allowed, outside: str(allowed / ".." / "outside" / "precious.yaml"),  # '..'
    lambda allowed, outside: "../outside/precious.yaml",                      # relative '..'
    lambda allowed, outside: "/etc/passwd",
    lambda allowed, outside: "/dev/null",
    lambda allowed, outside: str(allowed),                                    # the directory itself
])
def test_paths_outside_are_refused_naming_the_path(tmp_path, make_path):
    allowed, outside = _tree(tmp_path)
    path = make_path(allowed, outside)
    with pytest.raises(ValueError, match="outside the allowed places") as info:
        AllowedDirs([str(allowed)]).resolve(path, what="poses file")
    assert path in str(info.value) and str(allowed) in str(info.value)


def test_symlinks_escaping_the_allowed_dir_are_refused(tmp_path):
    allowed, outside = _tree(tmp_path)
    os.symlink(outside / "precious.yaml", allowed / "link.yaml")           # a file link
    os.symlink(outside, allowed / "dirlink")                               # a directory link
    os.symlink(outside / "not_yet.yaml", allowed / "dangling.yaml")        # a dangling link out
    area = AllowedDirs([str(allowed)])
    for name in ("link.yaml", "dirlink/precious.yaml", "dirlink/new.yaml", "dangling.yaml"):
        with pytest.raises(ValueError, match="resolves to"):
            area.resolve(str(allowed / name))
    # A link that stays inside is fine (resolved to its target).
    (allowed / "real.yaml").write_text("named_poses: {}\n")
    os.symlink(allowed / "real.yaml", allowed / "inner.yaml")
    assert area.resolve(str(allowed / "inner.yaml")) == str(allowed / "real.yaml")


def test_a_symlinked_allowed_dir_is_resolved_once(tmp_path):
    allowed, _ = _tree(tmp_path)
    os.symlink(allowed, tmp_path / "alias")
    area = AllowedDirs([str(tmp_path / "alias")])
    assert area.resolve(str(tmp_path / "alias" / "p.yaml")) == str(allowed / "p.yaml")


@pytest.mark.parametrize("bad", ["", None, 5, "a\x00b", "x" * 5000, ["p.yaml"]])
def test_non_paths_are_refused(tmp_path, bad):
    with pytest.raises(ValueError):
        AllowedDirs([str(tmp_path)]).resolve(bad)


def test_no_allowed_dir_allows_nothing_but_the_listed_files(tmp_path):
    f = tmp_path / "default.yaml"
    area = AllowedDirs([], files=[str(f)])
    assert area.resolve(str(f)) == str(f)
    with pytest.raises(ValueError, match="outside"):
        area.resolve(str(tmp_path / "other.yaml"))
    with pytest.raises(ValueError, match="relative path"):
        area.resolve("default.yaml")


def test_split_dirs_of_a_parameter(monkeypatch):
    monkeypatch.setenv("SAFE_FILES_TEST", "/data")
    assert split_dirs("$SAFE_FILES_TEST/a::/b") == ("/data/a", "/b")
    assert split_dirs(["/x", " "]) == ("/x",)
    assert split_dirs("~/p")[0] == os.path.expanduser("~/p")


# ------------------------------------------------------------------ reading
def test_reading_refuses_a_fifo_without_blocking(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    # In a child with a hard timeout: a blocking open would hang the child, not this test.
    code = textwrap.dedent(f"""
        from arm_commander.validation.safe_files import read_regular_bytes
        try:
            read_regular_bytes({str(fifo)!r})
        except ValueError as exc:
            print(exc)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "FIFO, not a regular file" in out.stdout, out.stderr
    with pytest.raises(ConfigError, match="not a regular file"):
        read_yaml_file(fifo)


@pytest.mark.parametrize("path, kind", [("/dev/null", "character device"), ("/dev/zero", "character device")])
def test_reading_refuses_devices(path, kind):
    with pytest.raises(ValueError, match=kind):
        read_regular_bytes(path)


def test_reading_refuses_directories_missing_and_oversized_files(tmp_path):
    with pytest.raises(ValueError, match="directory, not a regular file"):
        read_regular_bytes(tmp_path)
    with pytest.raises(ValueError, match="cannot read"):
        read_regular_bytes(tmp_path / "missing")
    big = tmp_path / "big"
    big.write_bytes(b"x" * 2000)
    with pytest.raises(ValueError, match="over the 1000 byte limit"):
        read_regular_bytes(big, max_bytes=1000)
    assert read_regular_bytes(big, max_bytes=2000) == b"x" * 2000


# ------------------------------------------------------------------ writing
def _temp_files(directory):
    return [n for n in os.listdir(directory) if n.endswith(".tmp")]


def test_atomic_write_creates_and_replaces_only_when_allowed(tmp_path):
    target = tmp_path / "out.txt"
    assert atomic_write(target, "one") == str(target)
    assert target.read_text() == "one"
    with pytest.raises(ValueError, match="exists and is not a file this writer may replace"):
        atomic_write(target, "two")                                # overwrite=False: never
    assert target.read_text() == "one"
    atomic_write(target, "three", overwrite=lambda p: open(p).read() == "one")
    assert target.read_text() == "three"
    os.chmod(target, 0o600)
    atomic_write(target, b"four", overwrite=True)
    assert target.read_bytes() == b"four" and (os.stat(target).st_mode & 0o777) == 0o600   # mode kept
    assert _temp_files(tmp_path) == []


@pytest.mark.parametrize("make", ["fifo", "directory"])
def test_atomic_write_refuses_special_targets(tmp_path, make):
    target = tmp_path / "target"
    os.mkfifo(target) if make == "fifo" else target.mkdir()
    with pytest.raises(ValueError, match="not a regular file"):
        atomic_write(target, "x", overwrite=True)
    assert _temp_files(tmp_path) == []
    assert (os.path.isdir(target)) == (make == "directory")


def test_atomic_write_refuses_dev_null_and_outside_paths(tmp_path):
    allowed, outside = _tree(tmp_path)
    before = _snapshot(tmp_path)
    with pytest.raises(ValueError, match="character device"):
        atomic_write("/dev/null", "x", overwrite=True)
    for path in ("/dev/null", str(outside / "precious.yaml"), "../outside/new.yaml"):
        with pytest.raises(ValueError, match="outside the allowed places"):
            atomic_write(path, "x", overwrite=True, allowed=AllowedDirs([str(allowed)]))
    assert _snapshot(tmp_path) == before


def test_a_failure_in_the_middle_of_a_write_leaves_no_temp_file_and_the_old_file(tmp_path):
    """The write fails after the temporary file exists (a file-size limit, EFBIG): the target
    keeps its content and no temporary file stays (run in a child: the limit is per process)."""
    target = tmp_path / "poses.yaml"
    target.write_text("old content\n")
    code = textwrap.dedent(f"""
        import resource, signal
        from arm_commander.validation.safe_files import atomic_write
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
        try:
            atomic_write({str(target)!r}, "y" * 100000, overwrite=True)
        except ValueError as exc:
            print("refused:", exc)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "refused:" in out.stdout and "cannot write" in out.stdout, (out.stdout, out.stderr)
    assert target.read_text() == "old content\n"
    assert sorted(os.listdir(tmp_path)) == ["poses.yaml"]


def test_a_failing_directory_creation_leaves_nothing(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="cannot write"):
        atomic_write(tmp_path / "file" / "sub" / "out.txt", "x", make_dirs=True)
    assert sorted(os.listdir(tmp_path)) == ["file"]


# ------------------------------------------------------------------ named-pose files
def test_save_replaces_its_own_files_but_never_a_foreign_one(tmp_path):
    allowed, outside = _tree(tmp_path)
    area = AllowedDirs([str(allowed)])
    poses = _poses()
    path = poses.save("poses.yaml", allowed=area)
    assert path == str(allowed / "poses.yaml") and is_named_pose_file(path)
    poses.add("other", [0.3, 0.2, 0.1])
    poses.save(path, allowed=area)                                 # our own file: replaced
    assert "other" in _poses().read(path)
    robot_config = allowed / "robot.yaml"
    robot_config.write_text("robot_name: r\nnamed_poses:\n  home: [0, 0, 0]\nurdf: r.urdf\n")
    empty = allowed / "empty.yaml"
    empty.write_text("")
    text = allowed / "notes.txt"
    text.write_text("not yaml: [\n")
    before = _snapshot(tmp_path)
    for foreign in (robot_config, empty, text):
        with pytest.raises(InvalidInputError, match="is not a file this writer may replace"):
            poses.save(str(foreign), allowed=area)
    with pytest.raises(InvalidInputError, match="outside the allowed places"):
        poses.save(str(outside / "precious.yaml"), allowed=area)
    assert _snapshot(tmp_path) == before
    assert _temp_files(allowed) == []


def test_save_creates_the_data_dir_below_the_allowed_dir(tmp_path):
    area = AllowedDirs([str(tmp_path / "ros_home" / "named_poses")])
    path = _poses().save("cell/a.yaml", allowed=area)
    assert path == str(tmp_path / "ros_home" / "named_poses" / "cell" / "a.yaml") and os.path.isfile(path)


@pytest.mark.parametrize("content", ["", "named_poses:\n", "named_poses: {}\n", "{}\n", "# nothing\n"])
def test_replace_from_a_document_without_poses_is_refused(tmp_path, content):
    path = tmp_path / "empty.yaml"
    path.write_text(content)
    poses = _poses()
    with pytest.raises(InvalidInputError, match="holds no named pose; replace=true would remove every pose"):
        poses.load(str(path), replace=True)
    assert poses.names() == ["home"]
    assert poses.load(str(path), replace=False) == [] and poses.names() == ["home"]   # adding nothing is harmless


def test_load_refuses_dev_null_fifos_and_outside_paths_and_changes_nothing(tmp_path):
    allowed, outside = _tree(tmp_path)
    area = AllowedDirs([str(allowed)])
    os.mkfifo(allowed / "fifo.yaml")
    (outside / "poses.yaml").write_text("named_poses:\n  x: [0, 0, 0]\n")
    poses = _poses()
    for path, needle in [("/dev/null", "outside"), (str(allowed / "fifo.yaml"), "FIFO"),
                         (str(outside / "poses.yaml"), "outside"), ("../outside/poses.yaml", "outside"),
                         (str(allowed), "outside")]:
        with pytest.raises(InvalidInputError, match=needle):
            poses.load(path, replace=True, allowed=area)
    with pytest.raises(InvalidInputError, match="character device"):
        poses.load("/dev/null", replace=True)                      # unconfined (in-process): still refused
    assert poses.names() == ["home"]


def test_a_document_with_one_bad_entry_changes_nothing(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("named_poses:\n  good: [0, 0, 0]\n  bad: [0, 9, 0]\n")
    poses = _poses()
    with pytest.raises(InvalidInputError, match="bad"):
        poses.load(str(path), replace=True)
    assert poses.names() == ["home"] and np.allclose(poses.values("home"), [0.0, 0.1, 0.2])
