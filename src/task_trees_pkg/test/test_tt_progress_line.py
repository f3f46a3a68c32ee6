"""The live progress line (task_trees.views.progress_line) in both modes: a terminal (a stream
whose isatty() is True: one line rewritten in place) and a log (plain lines, one per change,
throttled, the last state never lost)."""
import io

import pytest

from task_trees.views.progress_line import CLEAR_TO_EOL, ProgressLine, format_progress


class TtyStream(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self):
        return True


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_format_leaves_out_empty_parts():
    assert format_progress("CaptureAllTask", "WORKING", "tile 5/12", "all_submerge", 12.34) == \
        "CaptureAllTask WORKING tile 5/12 [all_submerge] 12.3 s"
    assert format_progress("T", label="arm1:") == "arm1: T"
    assert format_progress("T", "SUCCEEDED", extra="placed 2") == "T SUCCEEDED placed 2"


def test_on_a_terminal_one_line_is_rewritten_in_place():
    stream = TtyStream()
    line = ProgressLine(stream, width=40)
    assert line.tty
    line.show("T WORKING tile 1/12 1.0 s")
    line.show("T WORKING tile 1/12 1.0 s")           # the same text: nothing written
    line.show("T WORKING tile 2/12 2.0 s")
    line.show("x" * 100)                              # cut to the width
    line.end()
    out = stream.getvalue()
    assert out.count("\n") == 1 and out.endswith("\n")
    assert out.count("\r") == 3 and out.count(CLEAR_TO_EOL) == 3
    frames = [f[:-len(CLEAR_TO_EOL)] for f in out.rstrip("\n").split("\r")[1:]]
    assert frames[:2] == ["T WORKING tile 1/12 1.0 s", "T WORKING tile 2/12 2.0 s"]
    assert len(frames[2]) <= 40 and frames[2].endswith("…")
    line.show("next")
    line.clear()                                      # wipes it for other output
    assert stream.getvalue().endswith("\rnext" + CLEAR_TO_EOL + "\r" + CLEAR_TO_EOL)


def test_elsewhere_plain_lines_one_per_change_at_most_a_few_a_second():
    stream, clock = io.StringIO(), Clock()
    line = ProgressLine(stream, min_interval=0.5, clock=clock)
    assert not line.tty
    line.show("T WORKING tile 1/12 0.1 s", key="tile 1/12")
    clock.t = 0.2
    line.show("T WORKING tile 1/12 0.3 s", key="tile 1/12")      # only the elapsed time changed
    clock.t = 0.3
    line.show("T WORKING tile 2/12 0.4 s", key="tile 2/12")      # a change within 0.5 s: held back
    line.show("T WORKING tile 3/12 0.5 s", key="tile 3/12")      # ... replaced by a newer one
    assert stream.getvalue().splitlines() == ["T WORKING tile 1/12 0.1 s"]
    clock.t = 0.9
    line.flush_pending()
    assert stream.getvalue().splitlines()[-1] == "T WORKING tile 3/12 0.5 s"
    clock.t = 1.0
    line.show("T WORKING tile 4/12 1.0 s", key="tile 4/12")      # held back again ...
    line.end()                                                    # ... but never lost
    lines = stream.getvalue().splitlines()
    assert lines == ["T WORKING tile 1/12 0.1 s", "T WORKING tile 3/12 0.5 s", "T WORKING tile 4/12 1.0 s"]
    assert CLEAR_TO_EOL not in stream.getvalue() and "\r" not in stream.getvalue()


def test_a_stream_without_isatty_counts_as_a_log_and_bad_interval_is_refused():
    class Bare:
        def __init__(self):
            self.text = ""

        def write(self, s):
            self.text += s

        def flush(self):
            pass
    bare = Bare()
    line = ProgressLine(bare, min_interval=0.0)
    line.show("a")
    line.show("b")
    assert not line.tty and bare.text == "a\nb\n"
    with pytest.raises(ValueError, match="min_interval must be >= 0 s, got -1"):
        ProgressLine(bare, min_interval=-1)
