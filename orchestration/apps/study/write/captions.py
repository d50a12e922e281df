"""A caption for every figure of the study, by its key in ``results["figures"]``: what is
drawn, from which runs (group, presets), and how to read it."""

from __future__ import annotations

from orchestration.apps.study.define.experiments import EXPERIMENT_TITLES
from orchestration.apps.study.judge.index import Index


def _reps(ix: Index, ps: str) -> str:
    return ", ".join(f"{c.upper()} {ix.representative(ps, c)}"
                     for c in ix.manifest["representative"][ps])


def caption(key: str, ix: Index) -> str:
    """The caption of figure ``key`` (one sentence or a few)."""
    parts = key.split("/")
    kind, ps = parts[0], parts[-1]
    if kind == "seed_summary":
        seeds = ", ".join(str(k) for k in ix.noise_seeds())
        return ("Every law's RMS e and max |e| after t0 on both plant sets: one marker per "
                f"main or noise run, its shape the tuned seed, side by side its sensor-noise "
                f"seeds ({seeds}); filled without load, open with the spring; the dashed "
                "line is one sensor code, the smallest difference the verdicts count. "
                "Log scale.")
    if kind == "search_convergence":
        return ("The best robust cost after each generation of every preset's search (one "
                "line per plant set, law and tuned seed; log scale): a search is converged "
                "when its last three generations together improved it by under 1 %.")
    if kind == "convergence":
        return (f"Plant set `{ps}`: the adapted ASMC estimates of every tuned seed over "
                "time, each divided by its nominal initial value (Eq. 12), with the "
                "projection bounds (Eq. 27); no load solid, with the spring dashed (runs "
                "`main`). See \"Adaptation and persistency of excitation\".")
    if kind == "margins":
        return ("The largest stable factor of the loop gain (Kv x k) and of the law's gains "
                "(x k) for every tuned preset, by bisection over closed-loop runs without "
                "load (runs `margin`); the dashed line is the robust set's gain check.")
    if kind == "spectrum":
        _k, ps, exp, law, tuning = parts
        return (f"Plant set `{ps}`, {EXPERIMENT_TITLES[exp]}: power spectral density of "
                f"the error of {law.upper()} ({tuning}) after t0, with the detected peak and "
                "the limit-cycle search band (run `main`; method under \"Limit cycles\").")
    if kind == "ablation":
        _k, law, exp, ps = parts
        return (f"Plant set `{ps}`, {EXPERIMENT_TITLES[exp]}: the error of {law.upper()} as "
                f"tuned ({ix.representative(ps, law)}, run `main`) and with one part "
                "removed at a time (runs `ablation`), one panel each on a shared scale.")
    pair = {"ideal_state": "with the ideal state (runs `ideal_state`)",
            "ideal_dac": "with an ideal D/A (runs `chain`, variant `ideal_dac`)",
            "no_friction": "on the plant without friction (runs `ablation`, variant "
                           "`<law>_no_friction`)",
            "default": "with the controller FMU's default gains (runs `main`, `default`)"}
    if kind in pair:
        return (f"Plant set `{ps}`, without load: each law's error as tuned ({_reps(ix, ps)}; "
                f"coloured) and {pair[kind]} (black, dashed, drawn on top); the legend gives "
                "the largest difference between the two traces.")
    paper = {"fig3": "Fig. 3: the ASMC's desired and actual position and its error without "
                     "load, with the paper's 1 mm resolution",
             "fig4": "Fig. 4: the four ASMC estimates without load with their projection "
                     "bounds and nominal initial values",
             "fig5a": "Fig. 5a: the three laws' positions without load over x_d",
             "fig5b": "Fig. 5b: each law's error without load, on a shared scale",
             "fig6a": "Fig. 6a: the three laws' positions with the spring over x_d",
             "fig6b": "Fig. 6b: each law's error with the spring, on a shared scale"}
    if kind in paper:
        return (f"Plant set `{ps}`, the equivalent of the paper's {paper[kind]} "
                f"(representative presets {_reps(ix, ps)}, runs `main`).")
    return f"Figure `{key}`."
