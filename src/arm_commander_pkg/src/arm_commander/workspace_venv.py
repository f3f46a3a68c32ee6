"""Re-running a node under the workspace's .venv interpreter.

catkin's devel-space relays start nodes with the PYTHON_EXECUTABLE of the build
(/usr/bin/python3), but PyBullet, Pinocchio, OMPL, py_trees and OpenCV are installed in the
workspace's .venv (made from that same interpreter with --system-site-packages). A node
calls `reexec_in_workspace_venv(__file__, "pybullet")` first thing: if the module it needs is
missing and a .venv exists at the repository root, the process is replaced by the same
script under the venv's python (same arguments, same environment). This module imports only
the standard library, so it works under the system interpreter.
"""
import importlib.util
import os
import pathlib
import sys

REPO_ROOT = pathlib.Path(__file__).resolve().parents[4]


def reexec_in_workspace_venv(script: str, needed_module: str, venv: pathlib.Path = REPO_ROOT / ".venv") -> None:
    """Replace this process by `script` under `venv`'s python when `needed_module` is missing.

    Returns normally when the module is importable, when there is no venv, or when this
    already is the venv's interpreter (so a broken venv fails with the ImportError, not a loop).
    """
    if importlib.util.find_spec(needed_module) is not None:
        return
    python = venv / "bin" / "python3"  # not resolved: the venv is recognised by this path
    if python.exists() and pathlib.Path(sys.prefix).resolve() != venv.resolve():
        os.execv(str(python), [str(python), str(pathlib.Path(script).resolve()), *sys.argv[1:]])
