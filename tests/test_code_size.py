"""Cohesive modules: no module over 500 lines (but GeneralCommander's, one class whose public API
is that long) and no function over 60 lines without a ``# long: <why>`` comment in it."""
import importlib.util
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("code_size", ROOT / "scripts/code_size.py")
assert _spec and _spec.loader
code_size = importlib.util.module_from_spec(_spec)
sys.modules["code_size"] = code_size  # dataclasses look their module up there
_spec.loader.exec_module(code_size)

MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 60
# One class whose public API is this long: the published GeneralCommander method set.
LONG_MODULES_ALLOWED = {"src/arm_commander_pkg/src/arm_commander/api/general_commander.py"}
MODULES = code_size.modules(ROOT)


def test_the_packages_are_found():
    assert len(MODULES) > 50


@pytest.mark.parametrize("path", MODULES, ids=[str(p.relative_to(ROOT)) for p in MODULES])
def test_module_size(path):
    if str(path.relative_to(ROOT)) in LONG_MODULES_ALLOWED:
        return
    assert code_size.module_lines(path) <= MAX_MODULE_LINES, "split this module by concept"


def test_long_functions_say_why():
    unjustified = [f"{f.path}:{f.line} {f.name} ({f.length} lines)"
                   for p in MODULES for f in code_size.functions(p, ROOT)
                   if f.length > MAX_FUNCTION_LINES and not f.justified]
    assert not unjustified, "functions over 60 lines without a '# long: <why>' comment:\n" + "\n".join(unjustified)


def test_the_size_check_sees_a_long_function(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(70))
    src = tmp_path / "m.py"
    src.write_text(f"def f():\n{body}\n\ndef g():\n    # long: a table\n{body}\n")
    funcs = {f.name: f for f in code_size.functions(src, tmp_path)}
    assert funcs["f"].length == 71 and not funcs["f"].justified
    assert funcs["g"].justified
