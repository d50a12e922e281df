"""What a fit writes: ``fit.json``, the plant preset, the plots and the one-screen summary.

``fit.json`` holds ``parameters`` (per name: ``value``, ``std``, ``low``, ``high``,
``initial``, ``unit``, ``determined``), ``correlation`` (name -> name -> coefficient),
``rms`` (per signal, over the fitted experiments: the RMS of simulated minus measured
[SI units]), ``experiments`` (per experiment: scenario, data file, samples, signals, noise
levels, RMS before and after) and, with ``--validate``, ``validation`` (the same per
held-out experiment). The preset ``NAME.toml`` holds the values of the determined
parameters only: one the data do not determine keeps its parameter set's value, and the
preset says so in a comment.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.apps.fit.experiment import Experiment
from orchestration.apps.fit.solve import FitOutcome
from orchestration.files import write_json
from orchestration.results.plots import plain_text
from orchestration.scenario.plant_presets import write_plant_preset

#: Display unit and scale of each signal in the summary and the plots.
DISPLAY = {"x": ("mm", 1e3), "p1": ("bar", 1e-5), "p2": ("bar", 1e-5), "u": ("V", 1.0),
           "F_ext": ("N", 1.0)}


@dataclass
class Validation:
    """The fitted model on one held-out experiment: RMS per signal [SI units] before
    (initial values) and after (fitted values), the noise levels, the simulated signals."""

    experiment: Experiment
    rms_initial: dict[str, float]
    rms: dict[str, float]
    sigma: dict[str, float]
    simulated: dict[str, np.ndarray]


def _finite(value: float) -> float | None:
    """JSON has no inf or NaN: None stands for them."""
    return float(value) if math.isfinite(value) else None


def pooled_rms(experiments: Sequence[Experiment], per_experiment: Sequence[dict[str, float]]
               ) -> dict[str, float]:
    """RMS per signal over every sample of ``experiments`` [SI units]."""
    sums: dict[str, float] = {}
    counts: dict[str, int] = {}
    for exp, rms in zip(experiments, per_experiment, strict=True):
        for name, value in rms.items():
            sums[name] = sums.get(name, 0.0) + value ** 2 * exp.data.rows.size
            counts[name] = counts.get(name, 0) + exp.data.rows.size
    return {name: math.sqrt(sums[name] / counts[name]) for name in sums}


def _experiment_entry(exp: Experiment, sigma: Mapping[str, float],
                      rms_initial: Mapping[str, float], rms: Mapping[str, float]
                      ) -> dict[str, Any]:
    return {"label": exp.label, "scenario": exp.scenario.source, "data": str(exp.data.path),
            "samples": int(exp.data.rows.size), "fitted_signals": list(exp.data.fitted),
            "noise": {k: _finite(v) for k, v in sigma.items()},
            "rms_initial": {k: _finite(v) for k, v in rms_initial.items()},
            "rms": {k: _finite(v) for k, v in rms.items()}}


def fit_json(outcome: FitOutcome, experiments: Sequence[Experiment],
             validations: Sequence[Validation]) -> dict[str, Any]:
    """The content of ``fit.json`` (see the module docstring)."""
    params = {p.name: {"value": outcome.values[p.name], "std": _finite(outcome.std[p.name]),
                       "low": p.low, "high": p.high, "initial": p.initial, "unit": p.unit,
                       "determined": outcome.determined[p.name]}
              for p in outcome.parameters}
    corr = {a: {b: _finite(c) for b, c in row.items()}
            for a, row in outcome.correlation.items()}
    data = {"parameters": params, "correlation": corr,
            "rms": pooled_rms(experiments, outcome.rms),
            "experiments": [_experiment_entry(e, s, ri, r) for e, s, ri, r in zip(
                experiments, outcome.sigma, outcome.rms_initial, outcome.rms, strict=True)],
            "simulations": outcome.simulations, "wall_time": outcome.wall_time,
            "cost": outcome.cost, "optimizer_message": outcome.message}
    if validations:
        data["validation"] = [_experiment_entry(v.experiment, v.sigma, v.rms_initial, v.rms)
                              for v in validations]
    return data


def write_fit(outcome: FitOutcome, experiments: Sequence[Experiment],
              validations: Sequence[Validation], out: Path, preset_name: str,
              plots: bool = True) -> list[Path]:
    """Write fit.json, the preset ``preset_name``.toml and (``plots``) the PNGs into
    ``out``; return the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "fit.json", fit_json(outcome, experiments, validations))
    paths = [out / "fit.json", write_preset(outcome, experiments, out, preset_name)]
    if plots:
        for i, exp in enumerate(experiments):
            paths += plot_experiment(exp, outcome.simulated[i], out, "fit")
        for v in validations:
            paths += plot_experiment(v.experiment, v.simulated, out, "validate")
    return paths


def write_preset(outcome: FitOutcome, experiments: Sequence[Experiment], out: Path,
                 name: str) -> Path:
    """The plant preset ``out/name.toml`` with the determined parameters' fitted values,
    completing the first experiment's parameter set."""
    first = experiments[0]
    parameter_set = first.scenario.resolved.get("plant", {}).get("parameter_set")
    header = [f"Plant preset fitted by ehss fit to {', '.join(e.label for e in experiments)}.",
              "value +- one standard error (fit.json has the correlations):"]
    for p in outcome.parameters:
        std = outcome.std[p.name]
        state = "" if outcome.determined[p.name] else \
            " NOT DETERMINED by the data: left out, the parameter set's value applies"
        header.append(f"  {p.name} = {outcome.values[p.name]:.6g} +- {std:.2g} {p.unit}{state}")
    values = {p.name: outcome.values[p.name] for p in outcome.parameters
              if outcome.determined[p.name]}
    description = (f"fitted to {', '.join(e.label for e in experiments)}: "
                   f"{', '.join(values) or 'no parameter determined'}")
    return write_plant_preset(name, description, values, header, out, parameter_set)


def plot_experiment(exp: Experiment, simulated: Mapping[str, np.ndarray], out: Path,
                    kind: str) -> list[Path]:
    """``<kind>_<label>.png`` (measured against simulated, one panel per signal) and
    ``<kind>_<label>_residuals.png`` (simulated minus measured); nothing for a failed
    run."""
    from orchestration.results.plots import _pyplot, _save

    if not simulated:
        return []
    plt = _pyplot()
    t = exp.data.time
    names = [n for n in (*exp.data.fitted, "u") if n in simulated and n in exp.data.signals]
    stem = f"{kind}_{_file_label(exp)}"
    title = plain_text(exp.label)
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.2 * len(names) + 0.6),
                             sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names, strict=True):
        unit, scale = DISPLAY[name]
        ax.plot(t, exp.data.signals[name] * scale, ".", ms=1.5, color="0.5", label="measured")
        ax.plot(t, simulated[name] * scale, lw=1.0, label="simulated (fitted)")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[0, 0].set_title(f"{title}: measured and simulated ({kind})")
    axes[-1, 0].set_xlabel("t [s]")
    paths = [_save(fig, out / f"{stem}.png")]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.0 * len(names) + 0.6),
                             sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names, strict=True):
        unit, scale = DISPLAY[name]
        ax.plot(t, (simulated[name] - exp.data.signals[name]) * scale, lw=0.6)
        ax.set_ylabel(f"{name} res. [{unit}]")
        ax.grid(True)
    axes[0, 0].set_title(f"{title}: residuals, simulated - measured ({kind})")
    axes[-1, 0].set_xlabel("t [s]")
    paths.append(_save(fig, out / f"{stem}_residuals.png"))
    return paths


def _file_label(exp: Experiment) -> str:
    """The data file's stem, as a plot file name."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in exp.data.path.stem)


def _quantity(value: float, unit: str) -> str:
    return f"{value:.4g} {unit}".rstrip()


def summary(outcome: FitOutcome, experiments: Sequence[Experiment],
            validations: Sequence[Validation], written: Sequence[Path]) -> str:
    """The one-screen summary printed by ``ehss fit``."""
    lines = [f"ehss fit: {len(outcome.parameters)} parameters, {len(experiments)} "
             f"experiment(s), {outcome.simulations} simulations in "
             f"{outcome.wall_time:.1f} s"]
    lines.append(f"{'parameter':<10} {'initial':>11} {'fitted':>11} {'std':>9} "
                 f"{'rel.':>7}  unit     verdict")
    for p in outcome.parameters:
        value, std = outcome.values[p.name], outcome.std[p.name]
        rel = std / abs(value) if value != 0 and math.isfinite(std) else math.inf
        verdict = "determined" if outcome.determined[p.name] else "NOT DETERMINED"
        rel_text = f"{rel:7.1%}" if math.isfinite(rel) else "    inf"
        lines.append(f"{p.name:<10} {p.initial:>11.4g} {value:>11.4g} {std:>9.2g} "
                     f"{rel_text}  {p.unit:<8} {verdict}")
    strong = [(a, b, c) for i, a in enumerate(outcome.correlation)
              for b, c in list(outcome.correlation[a].items())[i + 1:]
              if math.isfinite(c) and abs(c) >= 0.5]
    lines.append("correlations |r| >= 0.5: " + (", ".join(
        f"{a}/{b} {c:+.2f}" for a, b, c in strong) or "none"))
    for label, rows in (("fit", zip(experiments, outcome.sigma, outcome.rms_initial,
                                    outcome.rms, strict=True)),
                        ("validate", ((v.experiment, v.sigma, v.rms_initial, v.rms)
                                      for v in validations))):
        for exp, sigma, before, after in rows:
            parts = []
            for name in exp.data.fitted:
                unit, scale = DISPLAY[name]
                parts.append(f"{name} {_quantity(before[name] * scale, '')} -> "
                             f"{_quantity(after[name] * scale, unit)} (noise "
                             f"{_quantity(sigma[name] * scale, unit)})")
            lines.append(f"{label} {exp.label}: rms {'; '.join(parts)}")
    lines.append("wrote " + ", ".join(str(p) for p in written[:2])
                 + (f" and {len(written) - 2} plots" if len(written) > 2 else ""))
    return "\n".join(lines)
