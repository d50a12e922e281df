"""The study's figures, drawn from its runs' series: the paper's Figs. 3-6, the ablations
behind the report's explanations, the error spectrum of every limit cycle and the margins.

Every axis has its unit; bounds, references and thresholds have legend entries; traces
that would hide each other get their own panels. Positions and errors in mm like the
paper's figures; e = x - x_d on the true position. Uses matplotlib's Agg backend.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENT_TITLES  # noqa: E402
from orchestration.apps.study.define.runs import RunLabel  # noqa: E402
from orchestration.apps.study.judge.oscillation import (  # noqa: E402
    AMPLITUDE,
    F_MIN,
    LIMIT_CYCLE,
    error_spectrum,
)

Series = Mapping[str, np.ndarray]
COLOURS = {"asmc": "tab:red", "smc": "tab:blue", "pid": "tab:green"}
ESTIMATE_UNITS = {"phi1_hat": "V/m", "phi2_hat": "V s/m", "phi3_hat": "V s^2/m",
                  "phi4_hat": "V s^3/m"}
ESTIMATE_TITLES = {"phi1_hat": "phi1", "phi2_hat": "phi2", "phi3_hat": "phi3",
                   "phi4_hat": "beta (phi4)"}
#: The figures of two runs per law behind an explanation: (figure key, group and variant of
#: the second run ({law} is the law's name), file name, legend label). Without load, on
#: the representative presets (the ``default`` group: the default gains' main run).
PAIR_FIGURES = (
    ("ideal_state", "ideal_state", "", "ideal_state", "with the ideal state"),
    ("ideal_dac", "chain", "ideal_dac", "ideal_dac", "with an ideal D/A"),
    ("no_friction", "ablation", "{law}_no_friction", "no_friction", "without friction"),
    ("default", "default", "", "default_gains", "with the default gains"),
)
#: The most spectra drawn (the worst limit cycles first).
MAX_SPECTRA = 8
DPI = 90


def _save(fig: plt.Figure, path: Path) -> str:
    if not fig.get_layout_engine():
        fig.tight_layout()
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)
    return path.name


def _err_mm(s: Series) -> np.ndarray:
    return 1e3 * (np.asarray(s["x"]) - np.asarray(s["x_ref"]))


def fig3_tracking(s: Series, path: Path, title: str) -> str:
    """Fig. 3: ASMC desired and actual position, and the tracking error (mm), with the
    paper's 1 mm resolution as reference lines."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    ax1.plot(s["t"], 1e3 * s["x_ref"], "k--", lw=1, label="x_d (desired)")
    ax1.plot(s["t"], 1e3 * s["x"], color=COLOURS["asmc"], lw=1, alpha=0.8,
             label="x (ASMC, true)")
    ax1.set_ylabel("position (mm)")
    ax1.legend(loc="upper right")
    ax1.set_title(title)
    ax2.plot(s["t"], _err_mm(s), color=COLOURS["asmc"], lw=0.8, label="e = x - x_d")
    for i, y in enumerate((-1.0, 1.0)):
        ax2.axhline(y, color="grey", lw=0.8, ls=":",
                    label="+/- 1 mm (paper's resolution)" if i == 0 else None)
    ax2.set_ylabel("e (mm)")
    ax2.set_xlabel("t (s)")
    ax2.legend(loc="upper right")
    return _save(fig, path)


def fig4_estimates(s: Series, bounds: Mapping[str, Sequence[float]],
                   initial: Mapping[str, float], contact: Mapping[str, float],
                   path: Path, title: str) -> str:
    """Fig. 4: the four ASMC estimates (their SI units) with their projection bounds and
    nominal initial values; each panel's title gives the share of time on a bound."""
    names = [n for n in ESTIMATE_UNITS if n in s]
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.9 * len(names) + 1.2), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names, strict=True):
        ax.plot(s["t"], s[name], color=COLOURS["asmc"], lw=1, label="estimate")
        if name in bounds:
            lo, hi = bounds[name]
            ax.axhline(lo, color="black", lw=0.8, ls="--", label="projection bounds (Eq. 27)")
            ax.axhline(hi, color="black", lw=0.8, ls="--")
            pad = 0.08 * (hi - lo)
            ax.set_ylim(lo - pad, hi + pad)
        if name in initial:
            ax.axhline(initial[name], color="grey", lw=0.8, ls=":",
                       label="nominal initial value (Eq. 12)")
        share = contact.get(name)
        extra = "" if share is None else f": {100 * share:.0f} % of the time on a bound"
        ax.set_title(f"{ESTIMATE_TITLES[name]}{extra}", fontsize=9)
        ax.set_ylabel(ESTIMATE_UNITS[name])
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _save(fig, path)


def fig_compare(runs: Mapping[str, Series], experiment: str, path_a: Path, path_b: Path,
                title: str) -> tuple[str, str]:
    """Figs. 5/6: (a) the positions of the three laws over x_d, semi-transparent; (b) each
    law's error in its own panel, on a shared scale."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    first = next(iter(runs.values()))
    ax.plot(first["t"], 1e3 * first["x_ref"], "k--", lw=1.2, label="x_d (desired)")
    for c in CONTROLLERS:
        if c in runs:
            ax.plot(runs[c]["t"], 1e3 * runs[c]["x"], color=COLOURS[c], lw=1, alpha=0.6,
                    label=f"x ({c.upper()})")
    ax.set_ylabel("position (mm)")
    ax.set_xlabel("t (s)")
    ax.set_title(f"{title}\ntracking {EXPERIMENT_TITLES[experiment]}", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    a = _save(fig, path_a)
    panels = [[(runs[c], {"color": COLOURS[c], "label": c.upper()})]
              for c in CONTROLLERS if c in runs]
    return a, _error_panels(panels, path_b, f"{title}\ntracking error e = x - x_d "
                            f"{EXPERIMENT_TITLES[experiment]}", 1.8, 0.8, 8)


def fig_ablation(traces: Sequence[tuple[str, Series]], path: Path, title: str) -> str:
    """An ablation: the error of the full law and of each variant, one panel each."""
    panels = [[(s, {"color": "tab:purple", "label": name})] for name, s in traces]
    return _error_panels(panels, path, title, 1.7, 0.8, 8)


def fig_pairs(pairs: Mapping[str, Sequence[tuple[str, Series]]], path: Path, title: str) -> str:
    """Two runs of each law (the main run and the run that isolates one cause), one panel
    per law: both errors on a shared scale, the main run in the law's colour and the
    second drawn on top of it, thin, black and dashed, so that it stays visible where the
    two coincide; the second's legend entry gives the largest difference between them."""
    panels = []
    for c in CONTROLLERS:
        if c not in pairs:
            continue
        (name0, s0), (name1, s1) = pairs[c][0], pairs[c][1]
        diff = _largest_difference(s0, s1)
        panels.append([
            (s0, {"color": COLOURS[c], "ls": "-", "lw": 1.2, "alpha": 0.7, "zorder": 2,
                  "label": f"{c.upper()}: {name0}"}),
            (s1, {"color": "black", "ls": "--", "lw": 0.6, "alpha": 0.9, "zorder": 3,
                  "label": f"{c.upper()}: {name1} (differs by at most "
                           f"{diff:.3f} mm)"})])
    return _error_panels(panels, path, title, 1.8, 0.9, 7)


def _largest_difference(a: Series, b: Series) -> float:
    """max |e_a - e_b| over the common samples, mm."""
    n = min(len(a["t"]), len(b["t"]))
    return float(np.max(np.abs(_err_mm(a)[:n] - _err_mm(b)[:n]))) if n else 0.0


def _error_panels(panels: Sequence[Sequence[tuple[Series, dict[str, Any]]]], path: Path,
                  title: str, height: float, pad: float, legend_size: float) -> str:
    """A column of tracking-error panels, e = x - x_d [mm] over t [s] on a shared scale:
    ``panels`` holds, per panel, each line's run and its matplotlib line options; each
    panel ``height`` inches tall, plus ``pad`` for the title and the time axis. The
    layout is constrained, so long legend entries and the axis labels stay inside."""
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, height * len(panels) + pad),
                             sharex=True, sharey=True, layout="constrained")
    axes = np.atleast_1d(axes)
    for ax, lines in zip(axes, panels, strict=True):
        for s, style in lines:
            ax.plot(s["t"], _err_mm(s), **{"lw": 0.7, **style})
        ax.axhline(0.0, color="grey", lw=0.5)
        ax.set_ylabel("e (mm)")
        ax.legend(loc="upper right", fontsize=legend_size)
    axes[0].set_title(title, fontsize=9)
    axes[-1].set_xlabel("t (s)")
    return _save(fig, path)


def fig_spectrum(s: Series, metrics: Mapping[str, float], t_settle: float, path: Path,
                 title: str) -> str:
    """The error's power spectral density after settling, with the detected peak and the
    limit-cycle search band."""
    f, p = error_spectrum(s["t"], 1e3 * (np.asarray(s["x"]) - np.asarray(s["x_ref"])),
                          t_settle)
    fig, ax = plt.subplots(figsize=(7, 3.4))
    ax.semilogy(f[1:], p[1:], color="tab:purple", lw=0.9, label="PSD of e")
    ax.axvline(F_MIN, color="grey", ls=":", lw=0.8, label=f"search band from {F_MIN:g} Hz")
    ax.axvline(metrics["lc_freq"], color="tab:red", ls="--", lw=0.8,
               label=f"peak {metrics['lc_freq']:.1f} Hz, amplitude "
                     f"{1e3 * metrics['lc_amp_e']:.3f} mm (flag from "
                     f"{1e3 * AMPLITUDE:.3f} mm)")
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel("PSD of e (mm^2/Hz)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    return _save(fig, path)


def fig_margins(margins: Sequence[Mapping[str, Any]], path: Path, k_max: float) -> str:
    """The two stability margins of every tuned preset (bars; the cap marked)."""
    loop = [m for m in margins if m["kind"] == "loop"]
    names = [f"{m['plant_set']} {m['controller'].upper()} {m['tuning']}" for m in loop]
    gains = {(m["plant_set"], m["controller"], m["tuning"]): m for m in margins
             if m["kind"] == "gains"}
    y = np.arange(len(loop))
    fig, ax = plt.subplots(figsize=(7, 0.32 * len(loop) + 1.4))
    lv = [m["margin"] or 0.0 for m in loop]  # 0: unstable at k = 1 (no bar)
    gv = [(gains.get((m["plant_set"], m["controller"], m["tuning"])) or {}).get("margin") or 0.0
          for m in loop]
    ax.barh(y - 0.2, [max(v, 1.0) - 1.0 for v in lv], left=1.0, height=0.4,
            color="tab:blue", label="loop gain (Kv x k)")
    ax.barh(y + 0.2, [max(v, 1.0) - 1.0 for v in gv], left=1.0, height=0.4,
            color="tab:orange", label="law's gains x k")
    ax.axvline(1.3, color="black", ls="--", lw=0.8, label="gain check: 1.3")
    ax.axvline(k_max, color="grey", ls=":", lw=0.8, label=f"search cap {k_max:g}")
    for i, (a, b) in enumerate(zip(lv, gv, strict=True)):
        for off, v in ((-0.2, a), (0.2, b)):
            if v == 0.0:
                ax.text(1.02, i + off, "unstable at k = 1", va="center", fontsize=6)
    ax.set_yticks(y, names, fontsize=7)
    ax.set_xscale("log")
    ax.set_xlim(1.0, 1.15 * k_max)
    ticks = [1, 1.3, 2, 3, 4, 6, 8]
    ax.set_xticks([t for t in ticks if t <= k_max], [f"{t:g}" for t in ticks if t <= k_max])
    ax.minorticks_off()
    ax.set_xlabel("largest stable factor k (-)")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title("Stability margins of the tuned presets (no load)", fontsize=9)
    return _save(fig, path)


def draw_all(root: Path, results: Mapping[str, Any],
             series: Mapping[RunLabel, Series], presets: Any) -> dict[str, Any]:
    """Every figure of the study into ``root``; returns their names by role."""
    from orchestration.apps.study.run.margins import K_MAX

    man = results["manifest"]
    out: dict[str, Any] = {}
    for ps in man["plant_sets"]:
        rep = {c: f"s{presets.representative[ps][c]}" for c in CONTROLLERS}
        title = f"plant set '{ps}'"

        def main(exp: str, c: str, tuning: str | None = None, _ps: str = ps,
                 _rep: dict = rep) -> Series | None:
            return series.get(RunLabel("main", _ps, exp, c, tuning or _rep[c]))

        asmc = main("no_load", "asmc")
        if asmc is not None:
            out[f"fig3/{ps}"] = fig3_tracking(asmc, root / f"fig3_{ps}.png",
                                             f"{title}: ASMC ({rep['asmc']}), no load")
            bounds = man["plant_sets"][ps]["bounds"]
            params = man["presets"][ps]["asmc"][rep["asmc"]]["parameters"]
            initial = {f"phi{i}_hat": params[f"phi{i}_0"] for i in range(1, 5)
                       if f"phi{i}_0" in params}
            row = _find(results["runs"], "main", ps, "no_load", "asmc", rep["asmc"])
            contact = {n: row["metrics"].get(f"{n}_at_bound") for n in ESTIMATE_UNITS} \
                if row and row["metrics"] else {}
            contact = {k: v for k, v in contact.items() if v is not None}
            out[f"fig4/{ps}"] = fig4_estimates(asmc, bounds, initial, contact,
                                              root / f"fig4_{ps}.png",
                                              f"{title}: ASMC estimates ({rep['asmc']}), "
                                              "no load")
        for exp, num in (("no_load", "5"), ("spring", "6")):
            runs = {c: main(exp, c) for c in CONTROLLERS}
            runs = {c: s for c, s in runs.items() if s is not None}
            if runs:
                which = ", ".join(f"{c.upper()} {t}" for c, t in rep.items())
                a, b = fig_compare(runs, exp, root / f"fig{num}a_{ps}.png",
                                   root / f"fig{num}b_{ps}.png", f"{title} ({which})")
                out[f"fig{num}a/{ps}"], out[f"fig{num}b/{ps}"] = a, b
        for law, variants in (("pid", ("pid_pd", "pid_p")), ("asmc", ("asmc_fixed",
                                                                     "asmc_sign")),
                              ("smc", ("smc_sign",))):
            for exp in ("no_load", "spring"):
                base = main(exp, law)
                if base is None:
                    continue
                traces = [(f"{law.upper()} as tuned ({rep[law]})", base)]
                for v in variants:
                    s = series.get(RunLabel("ablation", ps, exp, law, rep[law], v))
                    if s is not None:
                        traces.append((man["ablations"][v]["title"], s))
                if len(traces) > 1:
                    name = f"ablation_{law}_{exp}_{ps}.png"
                    out[f"ablation/{law}/{exp}/{ps}"] = fig_ablation(
                        traces, root / name,
                        f"{title}, {EXPERIMENT_TITLES[exp]}: {law.upper()} and its ablations")
        for key, group, variant, name, label in PAIR_FIGURES:
            pairs = {}
            for c in CONTROLLERS:
                tuning = "default" if group == "default" else rep[c]
                other = series.get(RunLabel("main" if group == "default" else group, ps,
                                            "no_load", c, tuning, variant.format(law=c)))
                base = main("no_load", c)
                if base is not None and other is not None:
                    pairs[c] = [(f"as tuned ({rep[c]})", base), (label, other)]
            if pairs:
                out[f"{key}/{ps}"] = fig_pairs(
                    pairs, root / f"{name}_{ps}.png",
                    f"{title}, without load: tracking error as tuned and {label}")
    flagged = sorted((r for r in results["runs"] if r["group"] == "main"
                      and r["status"] == LIMIT_CYCLE and r["metrics"]),
                     key=lambda r: -r["metrics"]["lc_amp_e"])[:MAX_SPECTRA]
    for r in flagged:
        s = series.get(RunLabel.of_row(r))
        if s is None:
            continue
        name = f"spectrum_{r['plant_set']}_{r['experiment']}_{r['controller']}_{r['tuning']}.png"
        out[f"spectrum/{r['plant_set']}/{r['experiment']}/{r['controller']}/{r['tuning']}"] = \
            fig_spectrum(s, r["metrics"], man["t_transient"], root / name,
                         f"{r['plant_set']}, {EXPERIMENT_TITLES[r['experiment']]}, "
                         f"{r['controller'].upper()} {r['tuning']}: error spectrum after "
                         f"t0 = {man['t_transient']:g} s")
    if results.get("margins"):
        out["margins"] = fig_margins(results["margins"], root / "margins.png", K_MAX)
    from orchestration.apps.study.write.searches import draw_convergence

    name = draw_convergence(man, root)
    if name:
        out["search_convergence"] = name
    return out


def _find(rows: Sequence[Mapping[str, Any]], group: str, ps: str, exp: str, c: str,
          tuning: str, variant: str = "") -> Mapping[str, Any] | None:
    label = RunLabel(group, ps, exp, c, tuning, variant)
    for r in rows:
        if RunLabel.of_row(r) == label:
            return r
    return None
