"""The closed loop's frequency response measured on the nonlinear co-simulation: stepped
sines through ``orchestration.api.simulate``.

For each frequency f the scenario runs with its trajectory replaced by the sine
x_d = offset + amplitude sin(2 pi f t) (and its exact derivatives, the ``sine``
trajectory), for ``settle`` seconds plus ``periods`` periods. Over the last ``periods``
whole periods both x_d and the plant's x are fitted by least squares with
c0 + c1 t + a cos(w t) + b sin(w t) (the trend absorbs a slow drift of the operating
point), and the response is the ratio of their complex amplitudes (a - j b):
H(f) = X / X_d. Everything nonlinear in the loop acts as it does in any run (the valve's
square roots and their branch at each reversal, D/A and sensor quantisation, saturation):
a small amplitude keeps the loop near the operating point where the linear loop holds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from orchestration.errors import UserInputError

__all__ = ["MeasuredResponse", "fit_amplitude", "measure"]


@dataclass
class MeasuredResponse:
    """H(f) = X / X_d measured at ``frequencies`` [Hz] (complex ``response``), with the
    amplitude [m] and offset [m] of the sines, and the fit's relative residual per
    frequency (the part of x that is not the sine: harmonics, noise, quantisation)."""

    frequencies: np.ndarray
    response: np.ndarray
    amplitude: float
    offset: float
    residual: np.ndarray

    def as_dict(self) -> dict:
        """For ``freqresp.json``: magnitude [dB] and phase [deg] per frequency [Hz]."""
        return {"frequency_hz": self.frequencies.tolist(),
                "magnitude_db": (20.0 * np.log10(np.abs(self.response))).tolist(),
                "phase_deg": np.degrees(np.angle(self.response)).tolist(),
                "real": self.response.real.tolist(), "imag": self.response.imag.tolist(),
                "fit_residual": self.residual.tolist(), "amplitude_m": self.amplitude,
                "offset_m": self.offset}


def fit_amplitude(t: np.ndarray, y: np.ndarray, f: float) -> tuple[complex, float]:
    """(Y, r): the complex amplitude Y = a - j b of y ~ c0 + c1 t + a cos(2 pi f t) +
    b sin(2 pi f t) (least squares), and the rms of the rest relative to |Y|."""
    w = 2.0 * math.pi * f
    tc = t - t.mean()
    M = np.column_stack([np.ones_like(t), tc, np.cos(w * t), np.sin(w * t)])
    coef, *_ = np.linalg.lstsq(M, y, rcond=None)
    Y = complex(coef[2], -coef[3])
    rest = y - M @ coef
    return Y, float(np.sqrt(np.mean(rest * rest)) / max(abs(Y), 1e-300))


def measure(scenario_path, frequencies: Sequence[float], *, amplitude: float,
            offset: float | None = None, periods: int = 4, settle: float = 1.0,
            overrides: Sequence[str] = (), fmus: tuple[str, str] | None = None,
            on_frequency: Callable[[int, float], None] | None = None) -> MeasuredResponse:
    """Stepped sines on the scenario file ``scenario_path`` (see the module text).

    ``amplitude`` [m]; ``offset`` [m] (default: the scenario's own sine offset, else the
    plant's initial position x0); ``periods`` whole periods fitted after ``settle`` [s];
    ``overrides``: ``--set`` items applied first; ``fmus``: the (plant, controller) FMU
    files (default: the scenario's own); ``on_frequency(i, f)`` is called after each run.
    """
    from orchestration.api import ScenarioRunner, simulate
    from orchestration.scenario import load_scenario

    if not amplitude > 0.0:
        raise UserInputError(f"--amplitude: expected a positive amplitude [m], got {amplitude!r}")
    if periods < 1:
        raise UserInputError(f"--periods: expected at least 1, got {periods!r}")
    pair = [] if fmus is None else [f"fmus.plant={fmus[0]}", f"fmus.controller={fmus[1]}"]
    base = [*overrides, *pair, "acceptance=[]"]
    first = load_scenario(scenario_path, list(base))
    if offset is None:
        offset = float(first.trajectory.get("offset", first.plant_parameters.get("x0")))
    h = first.step
    response, residual = [], []
    with ScenarioRunner() as runner:
        for i, f in enumerate(frequencies):
            n_steps = math.ceil((settle + periods / f) / h)
            items = [*base, "trajectory={}", "trajectory.type=sine",
                     f"trajectory.offset={offset!r}", f"trajectory.amplitude={amplitude!r}",
                     f"trajectory.frequency={float(f)!r}", "trajectory.phase=0.0",
                     f"stop_time={n_steps * h:.12g}", "plant.parameters.x0=" + repr(offset)]
            result = simulate(scenario_path, overrides=items, runner=runner,
                              record=["plant.x", "controller.x_ref"])
            if not result.ok:
                raise UserInputError(f"{scenario_path}: the sine of {f!r} Hz failed: "
                                     f"{result.message}")
            frame = result.frame
            t = frame["time"].to_numpy()
            window = t >= t[-1] - periods / f - 0.5 * h
            X, r_x = fit_amplitude(t[window], frame["plant.x"].to_numpy()[window], f)
            R, _ = fit_amplitude(t[window], frame["controller.x_ref"].to_numpy()[window], f)
            response.append(X / R)
            residual.append(r_x)
            if on_frequency is not None:
                on_frequency(i, f)
    return MeasuredResponse(np.asarray(frequencies, dtype=float), np.asarray(response),
                            float(amplitude), float(offset), np.asarray(residual))
