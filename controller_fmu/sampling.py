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
    step_size = n Ts for a whole n >= 1, within STEP_TOLERANCE * Ts.
    """
    n = round(step_size / Ts)
    if n < 1 or abs(step_size - n * Ts) > STEP_TOLERANCE * Ts:
        raise StepSizeError(
            f"communication step {step_size!r} s is not a whole multiple of the "
            f"controller sample time Ts = {Ts!r} s"
        )
    return n
