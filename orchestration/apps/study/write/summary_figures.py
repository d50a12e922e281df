"""The report's overview figures: the seed summary (every law's errors over all its tuned
seeds and sensor-noise seeds, both plant sets) and the ASMC's adaptation over time.

The seed summary is drawn from the results rows alone; the adaptation plot from the main
runs' recorded estimates. Uses matplotlib's Agg backend (as :mod:`.figures`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestration.apps.study.define.experiments import (  # noqa: E402
    CONTROLLERS,
    EXPERIMENT_TITLES,
    EXPERIMENTS,
)
from orchestration.apps.study.define.runs import RunLabel  # noqa: E402
from orchestration.apps.study.judge.index import Index  # noqa: E402
from orchestration.apps.study.write.figures import COLOURS, ESTIMATE_TITLES, _save  # noqa: E402

Series = Mapping[str, np.ndarray]
#: The metrics of the seed summary's two rows: key, axis label.
SUMMARY_METRICS = (("rms_e_after_transient", "RMS e after t0 (mm)"),
                   ("max_abs_e_after_transient", "max |e| after t0 (mm)"))
SEED_MARKERS = ("o", "s", "^", "D", "v", "P")


def fig_seed_summary(ix: Index, code: float, path: Path) -> str:
    """Every law's RMS e and max |e| after t0 (rows) on each plant set (columns): one
    marker per run, the tuned seed by its shape, its noise seeds side by side; no load
    and with the spring side by side per law; one sensor code dashed (log scale)."""
    sets = ix.plant_sets
    fig, axes = plt.subplots(len(SUMMARY_METRICS), len(sets), figsize=(3.6 * len(sets), 5.6),
                             sharey="row", squeeze=False, layout="constrained")
    positions = {(c, exp): 3.2 * i + 1.3 * j for i, c in enumerate(CONTROLLERS)
                 for j, exp in enumerate(EXPERIMENTS)}
    for col, ps in enumerate(sets):
        seeds = ix.seeds(ps)
        for row, (key, label) in enumerate(SUMMARY_METRICS):
            ax = axes[row][col]
            for (c, exp), x0 in positions.items():
                for i, t in enumerate(seeds):
                    vals = ix.noise_values(ps, exp, c, key, t)
                    xs = x0 + 0.12 * (i - (len(seeds) - 1) / 2) + \
                        0.03 * np.arange(len(vals))
                    colour = COLOURS.get(c, "k")
                    ax.scatter(xs, 1e3 * np.asarray(vals), s=14, edgecolors=colour,
                               marker=SEED_MARKERS[i % len(SEED_MARKERS)],
                               facecolors="none" if exp == "spring" else colour)
            ax.axhline(1e3 * code, color="grey", ls="--", lw=0.8)
            ax.set_yscale("log")
            ax.set_xticks([positions[(c, e)] for c in CONTROLLERS for e in EXPERIMENTS],
                          [f"{c.upper()}\n{'no load' if e == 'no_load' else 'spring'}"
                           for c in CONTROLLERS for e in EXPERIMENTS], fontsize=6.5)
            if col == 0:
                ax.set_ylabel(label)
            if row == 0:
                ax.set_title(f"plant set '{ps}'", fontsize=9)
    handles = [plt.Line2D([], [], ls="none", marker=SEED_MARKERS[i % len(SEED_MARKERS)],
                          color="grey", label=t) for i, t in enumerate(ix.seeds(sets[0]))]
    handles.append(plt.Line2D([], [], color="grey", ls="--", lw=0.8, label="one sensor code"))
    axes[0][0].legend(handles=handles, loc="upper left", fontsize=7,
                      title="tuned seed (filled: no load)", title_fontsize=7)
    return _save(fig, path)


def adapted(params: Mapping[str, float]) -> list[str]:
    """The estimates the ASMC adapts (gamma_i > 0), by series name."""
    return [f"phi{i}_hat" for i in range(1, 5) if float(params.get(f"gamma{i}", 0.0)) > 0.0]


def fig_convergence(runs: Mapping[tuple[str, str], Series], params: Mapping[str, float],
                    bounds: Mapping[str, Any], path: Path, title: str) -> str:
    """The adapted ASMC estimates over time, each over its nominal initial value (Eq. 12),
    one line per (tuned seed, experiment): no load solid, spring dashed; the projection
    bounds (Eq. 27) over the same value, dotted."""
    names = adapted(params)
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.8 * len(names) + 1.8), sharex=True,
                             squeeze=False, layout="constrained")
    for ax, name in zip(axes[:, 0], names, strict=True):
        ref = float(params[f"{name[:4]}_0"]) or 1.0
        for (tuning, exp), s in sorted(runs.items()):
            if name in s:
                ax.plot(s["t"], np.asarray(s[name]) / ref, lw=0.8,
                        color=plt.cm.tab10(int(tuning[1:]) % 10),
                        ls="-" if exp == "no_load" else "--",
                        label=f"{tuning}, {EXPERIMENT_TITLES[exp]}")
        if name in bounds:
            for j, b in enumerate(bounds[name]):
                ax.axhline(float(b) / ref, color="black", ls=":", lw=0.8,
                           label="projection bounds (Eq. 27)" if j == 0 else None)
        ax.set_ylabel(f"{ESTIMATE_TITLES[name]} / initial (-)", fontsize=8)
    axes[0, 0].set_title(title, fontsize=9)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", fontsize=7, ncol=3, frameon=False)
    axes[-1, 0].set_xlabel("t (s)")
    return _save(fig, path)


def draw(root: Path, results: Mapping[str, Any], series: Mapping[RunLabel, Series],
         code: float) -> dict[str, str]:
    """The seed summary and one adaptation figure per plant set into ``root``."""
    ix = Index(results)
    out = {"seed_summary": fig_seed_summary(ix, code, root / "seed_summary.png")}
    for ps in ix.plant_sets:
        rep = ix.representative(ps, "asmc")
        params = ix.manifest["presets"][ps]["asmc"][rep]["parameters"]
        runs = {(t, exp): series[lab] for t in ix.seeds(ps) for exp in EXPERIMENTS
                if (lab := RunLabel("main", ps, exp, "asmc", t)) in series}
        if runs and adapted(params):
            out[f"convergence/{ps}"] = fig_convergence(
                runs, params, ix.manifest["plant_sets"][ps]["bounds"],
                root / f"convergence_{ps}.png",
                f"plant set '{ps}': ASMC estimates over time, every tuned seed")
    return out
