"""Sample-time handling: a communication step must be a whole multiple of Ts."""

from __future__ import annotations

#: Relative tolerance (of Ts) within which h is taken as a whole multiple of Ts.
STEP_TOLERANCE = 1e-6


class StepSizeError(ValueError):
    """A communication step that is not a positive whole multiple of the sample time."""


class NonFiniteInputError(ValueError):
    """An input that is NaN or infinite (it would poison the estimates for good)."""


def samples_in_step(step_size: float, Ts: float) -> int:
    """Number of controller samples in a communication step of ``step_size`` [s].

    Raises :class:`StepSizeError` (with a message naming both values) unless
    step_size = n Ts for a whole n >= 1 (at most 1e15), within STEP_TOLERANCE * Ts.
    C twin: ``samples_in_step`` in controller_fmu/c/controller_core.c.
    """
    ratio = step_size / Ts
    n = round(ratio) if ratio - ratio == 0.0 and ratio <= 1e15 else 0  # NaN, inf: none
    if n < 1 or abs(step_size - n * Ts) > STEP_TOLERANCE * Ts:
        raise StepSizeError(
            f"communication step {step_size!r} s is not a whole multiple of the "
            f"controller sample time Ts = {Ts!r} s"
        )
    return n
