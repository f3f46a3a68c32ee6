"""The generic packages name no application: no CGRAS or pick-and-place word in their Python sources.

Words (case-insensitive) are matched as tokens of identifiers and text split on non-letters, so
``tank_frame``, ``TankPose`` and "the tank's" all count, while ``tankless`` would not.
"""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERIC = [ROOT / "src/arm_commander_pkg/src", ROOT / "src/task_trees_pkg/src"]
WORDS = {"tank", "tile", "tiles", "coral", "cgras", "pickplace", "conveyor"}


def _tokens(line: str):
    # Split on non-letters, then camelCase humps: "TankPose" -> tank, pose.
    for chunk in re.split(r"[^A-Za-z]+", line):
        for token in re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+", chunk):
            yield token.lower()


def app_words(path: pathlib.Path):
    """(line number, word) of every application word in the file."""
    found = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        found += [(number, t) for t in _tokens(line) if t in WORDS]
    return found


def test_the_token_rule():
    assert list(_tokens("tank_frame TankPose the tank's CGRAS tiles")) == [
        "tank", "frame", "tank", "pose", "the", "tank", "s", "cgras", "tiles"]
    assert not [t for t in _tokens("tankless stiles coralline") if t in WORDS]


@pytest.mark.parametrize("package", GENERIC, ids=lambda p: p.parent.name)
def test_no_application_words_in_the_generic_sources(package):
    offenders = {}
    for py in sorted(package.rglob("*.py")):
        hits = app_words(py)
        if hits:
            offenders[str(py.relative_to(ROOT))] = hits[:5]
    assert not offenders, "application words in generic sources:\n" + "\n".join(
        f"{path}: {hits}" for path, hits in offenders.items())
