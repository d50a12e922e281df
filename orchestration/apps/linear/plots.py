"""The linear models' plots: Bode plots of the plant, the loop's sensitivity functions,
and the measured closed-loop response beside the linear one (PNG, matplotlib)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from orchestration.results.plots import _pyplot, _save, plain_text

from .describing import DescribedResponse
from .freqresp import MeasuredResponse
from .loop import LinearLoop
from .plant import UNITS, LinearModel

__all__ = ["bode_plant", "plot_freqresp", "plot_sensitivities", "transfer"]


def transfer(model: LinearModel, output: str, input_: str, f: np.ndarray) -> np.ndarray:
    """The continuous plant's response output/input at ``f`` [Hz]: C (j w I - A)^-1 B + D."""
    i, j = model.outputs.index(output), model.inputs.index(input_)
    n = model.A.shape[0]
    out = np.empty(len(f), dtype=complex)
    for k, fk in enumerate(f):
        s = 2j * np.pi * fk
        out[k] = model.C[i] @ np.linalg.solve(s * np.eye(n) - model.A, model.B[:, j]) \
            + model.D[i, j]
    return out


def _bode_axes(plt, title: str):
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    mag.set_title(plain_text(title))
    mag.set_ylabel("magnitude [dB]")
    phase.set_ylabel("phase [deg]")
    phase.set_xlabel("frequency [Hz]")
    for ax in (mag, phase):
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
    return fig, mag, phase


def bode_plant(model: LinearModel, output: str, input_: str, path: Path,
               f: np.ndarray | None = None) -> Path:
    """Bode plot of the plant's output/input (``"x"``, ``"u"``) at its operating point."""
    plt = _pyplot()
    f = np.logspace(-1, 3.5, 800) if f is None else f
    H = transfer(model, output, input_, f)
    unit = f"{UNITS[output]}/{UNITS[input_]}"
    op = model.operating_point
    where = "steady" if op.source == "steady" else f"t = {op.t:g} s of the run"
    fig, mag, phase = _bode_axes(plt, f"plant {output}/{input_} [{unit}] at x = "
                                      f"{op.x * 1e3:.4g} mm, v = {op.v * 1e3:.4g} mm/s "
                                      f"({where})")
    mag.plot(f, 20 * np.log10(np.abs(H)))
    phase.plot(f, np.degrees(np.unwrap(np.angle(H))))
    return _save(fig, path)


def plot_sensitivities(loop: LinearLoop, path: Path, title: str = "") -> Path:
    """|S|, |T| and the sensitivity peak Ms of the loop broken at the plant input."""
    plt = _pyplot()
    f = loop.frequencies(2000)
    S = np.abs(loop.response(loop.sensitivity, f))
    T = np.abs(loop.response(loop.complementary, f))
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.semilogx(f, 20 * np.log10(S), label="S = 1/(1+L)")
    ax.semilogx(f, 20 * np.log10(T), label="T = L/(1+L)")
    Ms, Ms_hz = loop.sensitivity_peak()
    ax.plot(Ms_hz, 20 * np.log10(Ms), "o", color="C0")
    ax.annotate(f"Ms = {Ms:.3g} at {Ms_hz:.4g} Hz", (Ms_hz, 20 * np.log10(Ms)),
                textcoords="offset points", xytext=(-170, -4))
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("magnitude [dB]")
    ax.set_title(plain_text(title or f"sensitivity functions, {loop.law.law} "
                                     f"({loop.law.region})"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return _save(fig, path)


def plot_freqresp(measured: Sequence[tuple[str, MeasuredResponse]], loop: LinearLoop,
                  path: Path, title: str = "", described: DescribedResponse | None = None
                  ) -> Path:
    """The measured x/x_d of each (label, response) as points and the linear loop's as a
    line, on one Bode plot; ``described``: the linear loop with the valve's kink by its
    describing function, at its frequencies (a dashed line through them)."""
    plt = _pyplot()
    fmax = max(float(np.max(m.frequencies)) for _, m in measured)
    fmin = min(float(np.min(m.frequencies)) for _, m in measured)
    f = np.logspace(np.log10(fmin / 1.5), np.log10(min(fmax * 1.5, 0.999 / (2 * loop.h))), 600)
    H = loop.reference_response(f)
    fig, mag, phase = _bode_axes(plt, title or f"closed loop x/x_d, {loop.law.law}")
    mag.plot(f, 20 * np.log10(np.abs(H)), label="linear loop (the point's valve branch)")
    phase.plot(f, np.degrees(np.angle(H)), label="linear loop (the point's valve branch)")
    if described is not None:
        label = "linear loop, valve kink by its describing function"
        mag.plot(described.frequencies, 20 * np.log10(np.abs(described.response)), "k--",
                 marker="x", label=label)
        phase.plot(described.frequencies, np.degrees(np.angle(described.response)), "k--",
                   marker="x", label=label)
    for i, (label, m) in enumerate(measured):
        marker = "os^v"[i % 4]
        mag.plot(m.frequencies, 20 * np.log10(np.abs(m.response)), marker, ls="none",
                 label=label, color=f"C{i + 1}")
        phase.plot(m.frequencies, np.degrees(np.angle(m.response)), marker, ls="none",
                   label=label, color=f"C{i + 1}")
    mag.legend()
    return _save(fig, path)
