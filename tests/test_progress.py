"""The one progress display: a bar on a terminal, plain throttled lines elsewhere."""

from __future__ import annotations

import io

from orchestration.progress import Progress


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_off_a_terminal_plain_lines_at_most_every_interval():
    clock, out = Clock(), io.StringIO()
    progress = Progress(100, "study", "run", stream=out, interval=5.0, clock=clock)
    progress.set_stage("stability margins")
    for _ in range(100):
        clock.now += 0.5  # 50 s in all: a line at most every 5 s
        progress.update(1)
    progress.close()
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 9 <= len(lines) <= 11
    assert lines[0] == ("study: stability margins: 1/100 runs (1 %), 00:00 elapsed, about "
                        "00:49 left")
    assert lines[1].startswith("study: stability margins: 11/100 runs (11 %), 00:05 elapsed")


def test_the_delay_keeps_short_work_quiet_and_disabled_shows_nothing():
    clock, out = Clock(), io.StringIO()
    progress = Progress(10, "run", delay=1.0, stream=out, clock=clock)
    progress.update(10)
    assert out.getvalue() == ""
    quiet = Progress(10, "run", enabled=False, stream=out, clock=clock)
    clock.now += 10.0
    quiet.update(5)
    quiet.write("a line")
    assert out.getvalue() == ""


def test_a_growing_total_and_a_postfix_are_in_the_line():
    clock, out = Clock(), io.StringIO()
    progress = Progress(10, "sweep", "run", stream=out, clock=clock)
    progress.set_total(40)
    progress.set_postfix("2 failed")
    clock.now += 20.0
    progress.update(10)
    assert out.getvalue() == ("sweep: 10/40 runs (25 %), 00:20 elapsed, about 01:00 left, "
                              "2 failed\n")
    progress.write("between the lines")
    assert out.getvalue().endswith("between the lines\n")


def test_on_a_terminal_a_redrawn_bar():
    out = Terminal()
    with Progress(10, "run", "step", stream=out) as progress:
        progress.update(5)
        assert progress.terminal
    assert "\r" in out.getvalue() and "/10 [" in out.getvalue()  # tqdm's bar
