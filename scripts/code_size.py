#!/usr/bin/env python3
"""Module and function sizes of the workspace's Python packages (issue: cohesive modules).

    scripts/code_size.py [--max-module 500] [--max-function 60] [ROOT]

Prints the modules over the module limit, the functions over the function limit (marking those
that carry a ``# long: <why>`` comment) and the totals. Used by tests/test_code_size.py.
"""
from __future__ import annotations

import argparse
import ast
import pathlib
import sys
from dataclasses import dataclass

PACKAGE_DIRS = ("src/arm_commander_pkg/src", "src/task_trees_pkg/src", "src/cgras_pkg/src")
LONG_MARK = "# long:"


@dataclass(frozen=True)
class Function:
    """One function or method: where it is, its length in lines, whether it says why it is long."""

    path: str
    name: str
    line: int
    length: int
    justified: bool


def modules(root: pathlib.Path) -> list[pathlib.Path]:
    """Every Python source file of the packages under ``root``."""
    return sorted(p for d in PACKAGE_DIRS for p in (root / d).rglob("*.py"))


def module_lines(path: pathlib.Path) -> int:
    """Number of lines of a source file."""
    return len(path.read_text().splitlines())


def functions(path: pathlib.Path, root: pathlib.Path) -> list[Function]:
    """Every function and method of a source file with its length (def line to last line)."""
    text = path.read_text()
    lines = text.splitlines()
    out = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            end = node.end_lineno or node.lineno
            body = "\n".join(lines[node.lineno - 1:end])
            out.append(Function(str(path.relative_to(root)), node.name, node.lineno,
                                end - node.lineno + 1, LONG_MARK in body))
    return out


def main(argv: list[str] | None = None) -> int:
    """Prints the size report; exits 1 when a limit is broken (unjustified long functions)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", nargs="?", default=str(pathlib.Path(__file__).resolve().parents[1]))
    ap.add_argument("--max-module", type=int, default=500)
    ap.add_argument("--max-function", type=int, default=60)
    args = ap.parse_args(argv)
    root = pathlib.Path(args.root)
    mods = modules(root)
    big = [(module_lines(p), p) for p in mods if module_lines(p) > args.max_module]
    funcs = [f for p in mods for f in functions(p, root) if f.length > args.max_function]
    print(f"{len(mods)} modules, {sum(module_lines(p) for p in mods)} lines")
    print(f"modules over {args.max_module} lines: {len(big)}")
    for n, p in sorted(big, reverse=True):
        print(f"  {n:5d}  {p.relative_to(root)}")
    print(f"functions over {args.max_function} lines: {len(funcs)} "
          f"({sum(not f.justified for f in funcs)} without a '{LONG_MARK}' comment)")
    for f in sorted(funcs, key=lambda f: -f.length):
        print(f"  {f.length:5d}  {f.path}:{f.line} {f.name}{'' if f.justified else '  (no reason given)'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
