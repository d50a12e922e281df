"""Progress of a long command on stderr: the one display of ``run``, ``compare``,
``sweep``, ``tune`` and ``study``.

On a terminal, :class:`Progress` is a tqdm bar (redrawn in place, with its rate and time
left). Anywhere else (a log file, a pipe, CI) it draws no bar and writes no carriage
return: a plain line at most every :data:`PLAIN_INTERVAL` s of wall time, such as

    study: stability margins: 120/480 runs (25 %), 00:40 elapsed, about 02:00 left

Lines the command prints meanwhile go through :meth:`Progress.write`, so that they do not
tear the bar.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import IO

from orchestration.closing import Closing

#: Least wall time between two plain progress lines off a terminal [s].
PLAIN_INTERVAL = 5.0


def is_terminal(stream: IO[str]) -> bool:
    """Whether ``stream`` is an interactive terminal (where a redrawn bar belongs)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


def clock_text(seconds: float) -> str:
    """``mm:ss`` or ``h:mm:ss`` of a duration [s] (tqdm's own format)."""
    from tqdm import tqdm

    return tqdm.format_interval(max(0.0, seconds))


class Progress(Closing):
    """``n`` of ``total`` units of work done, shown on ``stream`` (default stderr).

    Args:
        total: the units of work expected (:meth:`set_total` changes it as a command
            learns more).
        label: what runs (``"study"``, the scenario's name).
        unit: the name of one unit (``"step"``, ``"run"``, ``"candidate"``).
        delay: show nothing before this many seconds of wall time (short runs stay quiet).
        enabled: False shows nothing at all (``--quiet``).
        interval: least time between two plain lines off a terminal [s] (default
            :data:`PLAIN_INTERVAL`).
        clock: the wall clock [s] (tests pass their own).
    """

    def __init__(self, total: int, label: str = "", unit: str = "step", *,
                 delay: float = 0.0, enabled: bool = True, stream: IO[str] | None = None,
                 interval: float | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.total = int(total)
        self.n = 0
        self.label = label
        self.unit = unit
        self.stage = ""
        self.postfix = ""
        self.enabled = enabled
        self.delay = delay
        self.interval = PLAIN_INTERVAL if interval is None else interval
        self._clock = clock
        self._start = clock()
        self._last_line: float | None = None
        self._bar = None
        if enabled and is_terminal(self.stream):
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=label, unit=unit, file=self.stream,
                             leave=False, delay=delay, mininterval=0.2, dynamic_ncols=True)

    @property
    def terminal(self) -> bool:
        """Whether a redrawn bar is shown (enabled, on a terminal)."""
        return self._bar is not None

    def update(self, n: int = 1) -> None:
        """``n`` more units done."""
        self.n += n
        if self._bar is not None:
            self._bar.update(n)
        else:
            self._plain()

    def set_total(self, total: int) -> None:
        """The units of work now expected in all (done ones included)."""
        self.total = max(int(total), self.n)
        if self._bar is not None:
            self._bar.total = self.total
            self._bar.refresh()

    def set_stage(self, stage: str) -> None:
        """Name the part of the work that runs now, in words."""
        self.stage = stage
        if self._bar is not None:
            self._bar.set_description(self._title(), refresh=True)

    def set_postfix(self, text: str) -> None:
        """A short note after the counts (``"2 failed"``, ``"best cost 0.013"``)."""
        self.postfix = text
        if self._bar is not None:
            self._bar.set_postfix_str(text, refresh=False)

    def write(self, line: str) -> None:
        """Print ``line`` on the stream without tearing the bar (nothing when disabled)."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def close(self) -> None:
        """Remove the bar (a plain display prints nothing more)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def _title(self) -> str:
        return ": ".join(part for part in (self.label, self.stage) if part)

    def line(self) -> str:
        """The plain progress line of now."""
        elapsed = self._clock() - self._start
        done = f"{self.n}/{self.total} {self.unit}s"
        if self.total > 0:
            done += f" ({100.0 * self.n / self.total:.0f} %)"
        text = f"{self._title()}: {done}, {clock_text(elapsed)} elapsed"
        if 0 < self.n < self.total:
            text += f", about {clock_text(elapsed / self.n * (self.total - self.n))} left"
        return text + (f", {self.postfix}" if self.postfix else "")

    def _plain(self) -> None:
        if not self.enabled:
            return
        now = self._clock()
        if now - self._start < self.delay:
            return
        if self._last_line is not None and now - self._last_line < self.interval:
            return
        self._last_line = now
        print(self.line(), file=self.stream, flush=True)
