"""Limits on the work one run may ask for, checked before anything is allocated or run.

A scenario is data, and data can ask for 10^15 steps (``stop_time = 1e12``), a record of
petabytes or a plant that takes a billion RK4 substeps: such a run would exhaust the memory
or never end, so the master refuses it up front with a one-line error that names the key,
the limit and how to raise it (docs/reliability.md lists them). :class:`Limits` holds the
ones a user may raise (``ehss run``/``compare``: ``--max-steps``, ``--max-memory``,
``--max-inner-steps``); the others are constants here.
"""

from __future__ import annotations

from dataclasses import dataclass

from orchestration.errors import UserInputError

#: Controller samples in one communication step (step / Ts): the pythonfmu controller
#: spends some microseconds per sample, so 1000 keep a 1 ms step near 5 ms of wall time.
MAX_SAMPLES_PER_STEP = 1000
#: The largest CSV table a trajectory or force profile reads, bytes.
MAX_TABLE_BYTES = 256 << 20


def count(n: float) -> str:
    """``n`` in three significant digits (``1e+15``), also for an int beyond any float."""
    try:
        return f"{float(n):.3g}"
    except OverflowError:
        return "more than 1e+308"


@dataclass(frozen=True)
class Limits:
    """The raisable limits of one run.

    Attributes:
        max_steps: communication steps (stop_time / step); 10^7 is 10^4 s at 1 ms.
        max_record_mib: memory of the record (the step matrix and the results frame),
            MiB.
        max_inner_steps: the plant's RK4 substeps plus the controller's samples over the
            whole run (the project's FMUs; step / h_max and step / Ts per step).
    """

    max_steps: int = 10_000_000
    max_record_mib: float = 2048.0
    max_inner_steps: int = 200_000_000

    def check_steps(self, n_steps: int, label: str, key: str = "stop_time") -> None:
        """Raise ``UserInputError`` if ``n_steps`` is above :attr:`max_steps`."""
        if n_steps > self.max_steps:
            raise UserInputError(self.steps_problem(n_steps, label, key))

    def steps_problem(self, n_steps: int, label: str = "", key: str = "stop_time") -> str:
        """The message of a run of ``n_steps`` steps (over :attr:`max_steps`)."""
        head = f"{label}: " if label else ""
        return (f"{head}key '{key}': {count(n_steps)} steps, more than the limit of "
                f"{self.max_steps:.3g} (raise it with --max-steps)")

    def check_record(self, rows: int, columns: int, label: str) -> None:
        """Raise ``UserInputError`` if a record of ``rows`` x ``columns`` float64 (once in
        the step matrix, once in the results) needs more than :attr:`max_record_mib`."""
        mib = rows * columns * 8 * 2 / (1 << 20)
        if mib > self.max_record_mib:
            raise UserInputError(
                f"{label}: key 'stop_time': the record of {count(rows)} rows x {columns} "
                f"columns needs {mib:.4g} MiB, more than the limit of "
                f"{self.max_record_mib:g} MiB (raise it with --max-memory, or record fewer "
                f"variables with [record] variables)")

    def inner_steps_problem(self, inner: float) -> str | None:
        """The problem of a run of ``inner`` RK4 substeps and controller samples, or None."""
        if inner <= self.max_inner_steps:
            return None
        return (f"key 'stop_time': {count(inner)} plant RK4 substeps and controller samples "
                f"over the run, more than the limit of {self.max_inner_steps:.3g} (raise it "
                f"with --max-inner-steps, or lower stop_time, raise plant h_max or "
                f"controller Ts)")


#: The limits of a run that names none.
DEFAULT_LIMITS = Limits()
