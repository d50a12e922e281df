"""The report's section on the ASMC's adaptation: whether its estimates settle, how much
of the time the projection holds them, and why they need not converge to the plant's
coefficients (persistency of excitation)."""

from __future__ import annotations

from orchestration.apps.study.define.experiments import EXPERIMENT_TITLES, EXPERIMENTS
from orchestration.apps.study.judge.index import Index, fmt_spread, spread
from orchestration.apps.study.judge.metrics import LATE_SHARE
from orchestration.apps.study.write.figures import ESTIMATE_TITLES
from orchestration.apps.study.write.markdown import table
from orchestration.apps.study.write.summary_figures import adapted


def adaptation_section(ix: Index, prefix: str = "") -> list[str]:
    """Per plant set and adapted estimate: its late range and time on a bound over the
    tuned seeds, the adaptation figure, and the note on persistency of excitation."""
    rows = []
    for ps in ix.plant_sets:
        params = ix.manifest["presets"][ps]["asmc"][ix.representative(ps, "asmc")]["parameters"]
        for name in adapted(params):
            for exp in EXPERIMENTS:
                late = [ix.metric("main", ps, exp, "asmc", t, f"{name}_late_range")
                        for t in ix.seeds(ps)]
                bound = [ix.metric("main", ps, exp, "asmc", t, f"{name}_at_bound")
                         for t in ix.seeds(ps)]
                if all(v is None for v in late):
                    continue
                rows.append([ps, ESTIMATE_TITLES[name], EXPERIMENT_TITLES[exp],
                             fmt_spread(spread(late), 1.0, 2),
                             fmt_spread(spread(bound), 100.0, 0)])
    figs = ix.results.get("figures", {})
    out = ["## Adaptation and persistency of excitation", "",
           "The ASMC adapts the estimates whose gain gamma_i is not zero (gamma1 = 0: phi1 "
           "is not adapted). \"late range\": an estimate's range over the last "
           f"{100 * LATE_SHARE:.0f} % of the run over its range over the whole run (0: it "
           "settled; near 1: it moves as much at the end as ever); \"on a bound\": the share "
           "of the time after t0 the projection holds it on a bound. Spread over the tuned "
           "seeds (runs `main`).", ""]
    if rows:
        out += [*table(("plant set", "estimate", "experiment", "late range (-)",
                        "on a bound (%)"), rows), ""]
    for ps in ix.plant_sets:
        name = figs.get(f"convergence/{ps}")
        if name:
            from orchestration.apps.study.write.captions import caption

            out += [f"![{ps}: ASMC estimates over time]({prefix}{name})", "",
                    f"*{caption(f'convergence/{ps}', ix)}*", ""]
    out += ["Persistency of excitation: the adaptation law (Eqs. 22, 27) moves each estimate "
            "along s times its regressor in u_eq = phi1 x1 + phi2 x2 + phi3 x3 + beta w4 "
            "(Eq. 23; x2 the velocity, x3 the acceleration, w4 = dddx_d - c1 e2 - c2 e3). "
            "The reference x_d = 35 + 25 sin(pi t / 2) mm is one sinusoid, so in steady "
            "tracking x2 follows its cosine, x3 its sine, and w4 its third derivative, "
            "-(pi/2)^2 times the velocity: x2 and w4 point the same way, and u_eq only sees "
            "the combination phi2 - (pi/2)^2 beta. The three adapted estimates are not "
            "persistently excited: any change of phi2 and beta that keeps that combination "
            "leaves the error unchanged, so the estimates drift along it or stop on a "
            "projection bound, and they need not converge to the plant's coefficients "
            "(the table above gives how much each still moves at the end of a run and how "
            "long the projection holds it on a bound). A "
            "reference with at least two frequencies would separate them; the paper's "
            "experiment has one, so the estimates are read here as the law's internal "
            "state, not as identified parameters.", ""]
    return out
