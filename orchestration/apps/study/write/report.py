"""The study's report, rendered from its results file alone (``results.json``).

Nothing here runs a simulation: every number in the report is read from the results
(:mod:`orchestration.apps.study.judge.index`) and formatted by :mod:`.markdown` (errors
in mm with three decimals), so a test can parse the report back and compare it with the
file, and docs/study.md, which is this report, cannot hold a hand-copied number. The
sections that describe results are here; those that describe the method and the checks
are in :mod:`.sections`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENT_TITLES, EXPERIMENTS
from orchestration.apps.study.judge import conditions as cond
from orchestration.apps.study.judge import variations as var
from orchestration.apps.study.judge.claims import (
    CLAIMS,
    MAGNITUDE_FACTOR,
    P_DECIDE,
    SENSOR_CODE,
    Claim,
    combine,
    compared_laws,
    evaluate_claims,
    magnitude,
    seed_verdict,
)
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.judge.oscillation import STABLE, shown_status
from orchestration.apps.study.write import searches as searches
from orchestration.apps.study.write import second_objective as second_objective
from orchestration.apps.study.write import sections as sections
from orchestration.apps.study.write import variations as variations
from orchestration.apps.study.write.adaptation import adaptation_section
from orchestration.apps.study.write.captions import caption
from orchestration.apps.study.write.explain import as_markdown, explanations
from orchestration.apps.study.write.markdown import (
    fmt_g,
    fmt_mm,
    fmt_pct,
    parse_markdown_tables,
    table,
)

__all__ = ["METRIC_COLUMNS", "PAPER_SAYS", "parse_markdown_tables", "render_report",
           "verdict_lines"]

#: What the paper reports for each (experiment, controller), Section 4.2 and Figs. 5-6.
PAPER_SAYS: dict[tuple[str, str], str] = {
    ("no_load", "asmc"): "mostly within 1 mm",
    ("no_load", "smc"): "-2.6 ... 2.2 mm",
    ("no_load", "pid"): "-2.6 ... 2.2 mm",
    ("spring", "asmc"): "almost unchanged",
    ("spring", "smc"): "changes, less than PID",
    ("spring", "pid"): "over 3 mm",
}

METRIC_COLUMNS = (
    "plant set", "experiment", "controller", "gains", "max abs e after t0 (mm)",
    "RMS e after t0 (mm)", "e range after t0 (mm)", "within 1 mm (%)",
    "measured max abs e (mm)", "chattering sum abs du (V)", "saturated (%)",
    "limit cycle", "paper",
)


def _bounds(ix: Index, ps: str) -> dict[str, tuple[float, float]]:
    return {k: tuple(v) for k, v in ix.manifest["plant_sets"][ps]["bounds"].items()}


def sensor_code(ix: Index) -> float:
    """One code of the default chain's position sensor, m (the smallest difference the
    verdicts count)."""
    man = ix.manifest
    res = man["chains"][man["default_chain"]]["plant"].get("x_res") or 0.0
    return float(res) if res > 0 else SENSOR_CODE


def verdicts(ix: Index, ps: str, group: str, tunings: list[str]) -> dict[str, list]:
    """Per claim: the verdict of every tuning (``group`` runs)."""
    per: dict[str, list] = {c.claim_id: [] for c in CLAIMS}
    for t in tunings:
        for v in evaluate_claims(ix.table(group, ps, t), _bounds(ix, ps), sensor_code(ix)):
            per[v.claim_id].append(v)
    return per


def _spread_text(comb, unit_scale: float = 1.0) -> str:
    if comb.spread is None:
        return ""
    a, b = comb.spread
    fa, fb = f"{a:.3g}", f"{b:.3g}"
    return fa if fa == fb else f"{fa}..{fb}"


#: The groups whose runs are repeated with every sensor-noise seed (``main`` by the
#: ``noise`` runs, ``rms`` by its own runs of variant ``noise <seed>``).
NOISE_GROUPS = ("main", "rms")


def seeds_of(ix: Index, ps: str, group: str) -> list[str]:
    """The tuned seeds a group's verdicts read: the second objective's presets that were
    run for ``rms``, the study's tuned presets otherwise."""
    return ix.group_seeds(ps, group) if group == "rms" else ix.seeds(ps)


def seed_tables(ix: Index, ps: str, group: str, claim_id: str = "") -> list:
    """The tables a comparison is judged on: per tuned seed, its table of every
    sensor-noise seed (main and rms runs), or its one table (the noise-free ideal
    state). For ``rms``, only the seeds with runs of every law ``claim_id`` compares
    (:func:`~orchestration.apps.study.judge.claims.compared_laws`): a preset whose search
    found no stable candidate is not run."""
    seeds = seeds_of(ix, ps, group)
    if group == "rms":
        laws = compared_laws(claim_id)
        seeds = [t for t in seeds
                 if all((e, c) in ix.table(group, ps, t) for e in EXPERIMENTS for c in laws)]
    if group in NOISE_GROUPS:
        return [ix.noise_tables(ps, t, group) for t in seeds]
    return [ix.table(group, ps, t) for t in seeds]


def seed_status(ix: Index, ps: str, group: str, claim: Claim, verdict_list) -> str:
    """A claim's status over the seeds: the seed-distribution rule for a comparison
    claim, else every seed's common status (:func:`combine`)."""
    rule = seed_verdict(claim.claim_id, seed_tables(ix, ps, group, claim.claim_id),
                        sensor_code(ix))
    return rule[0] if rule else combine(verdict_list).status


def claim_status(ix: Index, ps: str, group: str, claim: Claim) -> str:
    """A claim's status over every seed of ``group`` (:func:`seeds_of`) on a set, by
    :func:`seed_status`."""
    tv = verdicts(ix, ps, group, seeds_of(ix, ps, group))[claim.claim_id]
    return seed_status(ix, ps, group, claim, tv)


def _cell(claim, verdict_list, ix: Index | None = None, ps: str = "", group: str = "") -> str:
    comb = combine(verdict_list)
    if comb.n == 0:
        return "not evaluated"
    sp = _spread_text(comb)
    unit = f" {comb.unit}" if comb.unit else ""
    rule = None
    if ix is not None and comb.n > 1:
        rule = seed_verdict(claim.claim_id, seed_tables(ix, ps, group, claim.claim_id),
                            sensor_code(ix))
    if rule:
        return (f"**{rule[0]}** (seed distributions: {rule[1]}; per seed "
                f"{comb.n_supported}/{comb.n} supported; {sp}{unit}; needs {claim.condition})")
    return (f"**{comb.status}** ({comb.n_supported}/{comb.n} seeds; {sp}{unit}; "
            f"needs {claim.condition})" if comb.n > 1 else
            f"**{comb.status}** ({sp}{unit}; needs {claim.condition})")


def _magnitude_part(ix: Index, claim: Claim, ps: str, group: str, tunings: list[str]
                    ) -> str | None:
    found = [(t, magnitude(claim, ix.table(group, ps, t))) for t in tunings]
    found = [(t, m) for t, m in found if m is not None]
    if not found:
        return None
    n = sum(m[0] for _t, m in found)
    shown = next(((t, m) for t, m in found if not m[0]), found[0])
    return f"{n}/{len(found)} ({shown[0]}: {shown[1][1]})"


def _grid_part(ix: Index, claim: Claim, ps: str) -> str:
    target = {"C3": "T1", "C5": "T2"}.get(claim.claim_id)
    if target is None:
        return ""
    rows = cond.evaluate(ix, ps)
    if not rows:
        return ""
    hits = sorted({f"{r['controller'].upper()} x{r['factor']:g} ({r['chain']})" for r in rows
                   if r["targets"].get(target)})
    return ("; paper-conditions grid: " + (", ".join(hits) if hits else "at no factor")
            + f" ({target})")


def magnitude_cell(ix: Index, claim: Claim) -> str:
    """Whether the paper's magnitude is reproduced, per plant set and condition (tuned
    seeds, default gains, ideal state, the paper-conditions grid), or that the claim
    states no magnitude."""
    if claim.magnitude is None:
        return "no magnitude stated (a comparison or a bound)"
    parts = []
    for ps in ix.plant_sets:
        cells = []
        for title, group, tunings in (("tuned", "main", ix.seeds(ps)),
                                      ("default gains", "main", ["default"]),
                                      ("ideal state", "ideal_state", ix.seeds(ps))):
            m = _magnitude_part(ix, claim, ps, group, tunings)
            if m:
                cells.append(f"{title} {m}")
        if cells:
            parts.append(f"`{ps}`: " + ", ".join(cells) + _grid_part(ix, claim, ps))
    return (f"runs with the paper's size (within a factor {MAGNITUDE_FACTOR:g} of it) of "
            "the runs judged: " + "; ".join(parts)
            if parts else "not evaluated")


def verdict_rows(ix: Index) -> list[list[str]]:
    """The verdict table: per claim and plant set, tuned (every seed), default gains and
    the ideal-state experiment (every seed), then whether the paper's magnitude is
    reproduced."""
    rows = []
    per = {ps: {"tuned": verdicts(ix, ps, "main", ix.seeds(ps)),
                "default": verdicts(ix, ps, "main", ["default"]),
                "ideal": verdicts(ix, ps, "ideal_state", ix.seeds(ps))}
           for ps in ix.plant_sets}
    for claim in CLAIMS:
        r = [claim.claim_id, claim.quote]
        for ps in ix.plant_sets:
            r += [_cell(claim, per[ps]["tuned"][claim.claim_id], ix, ps, "main"),
                  _cell(claim, per[ps]["default"][claim.claim_id]),
                  _cell(claim, per[ps]["ideal"][claim.claim_id], ix, ps, "ideal_state")]
        r.append(magnitude_cell(ix, claim))
        rows.append(r)
    return rows


def verdict_header(ix: Index) -> list[str]:
    """Columns of the verdict table."""
    out = ["claim", "the paper says"]
    for ps in ix.plant_sets:
        out += [f"{ps}: tuned", f"{ps}: default gains", f"{ps}: ideal state, tuned"]
    return out + ["paper's magnitude reproduced"]


def verdict_lines(results: Mapping[str, Any]) -> list[str]:
    """The verdict table as plain lines for the terminal (status per plant set)."""
    ix = Index(results)
    lines = ["verdicts (tuned presets, every seed; default gains; ideal state):"]
    width = 1 + max(len(claim.name) for claim in CLAIMS)
    for claim in CLAIMS:
        parts = []
        for ps in ix.plant_sets:
            tv = verdicts(ix, ps, "main", ix.seeds(ps))[claim.claim_id]
            t = combine(tv)
            d = combine(verdicts(ix, ps, "main", ["default"])[claim.claim_id])
            iv = verdicts(ix, ps, "ideal_state", ix.seeds(ps))[claim.claim_id]
            parts.append(f"{ps}: {seed_status(ix, ps, 'main', claim, tv)} "
                         f"({t.n_supported}/{t.n}), default {d.status}, "
                         f"ideal {seed_status(ix, ps, 'ideal_state', claim, iv)}")
        lines.append(f"  {claim.claim_id} {claim.name + ':':{width}s} " + "; ".join(parts))
    return lines


def _verdict_section(ix: Index) -> list[str]:
    seeds = {ps: len(ix.seeds(ps)) for ps in ix.plant_sets}
    code = sensor_code(ix)
    return ["## Verdicts", "",
            "Tuned: the presets of each seed, "
            + ", ".join(f"{n} on `{ps}`" for ps, n in seeds.items()) + ". "
            "A claim that states a bound is decided per seed, and the seeds' common status "
            "is the verdict; seeds that disagree leave it **undecided**. A claim that "
            "compares laws (C4, C6, C8) is decided on the distributions of every law's "
            "seeds, each main run repeated with every sensor-noise seed "
            f"({', '.join(str(k) for k in ix.noise_seeds())}; `noise_seed` in each run's "
            "row, runs `main` and `noise`), no run of one law paired with a run of another: "
            "**supported** when "
            "the law's best run and its median are both lower than the other law's by "
            f"more than the smallest difference counted (one sensor code, {1e3 * code:.3f} "
            "mm, or the laws' noise-seed spread where that is larger) and the one-sided "
            "exact "
            f"Mann-Whitney U test gives p <= {P_DECIDE:g} over all their runs (tuned seeds x "
            "noise seeds; the runs of one preset share its gains, so p is a rank statistic "
            "of the runs, not of independent designs), "
            "**contradicted** when the same holds the other way round, **no difference** "
            "when bests and medians differ by at most that much, else **undecided**. "
            "A claim the evidence goes against is **contradicted**; a difference below one "
            "sensor code, or inside the spread the sensor-noise seed alone makes (the "
            "largest range of the figure over one preset's noise seeds), is **no "
            "difference**; a test that cannot fail on the runs it judges is **not "
            "testable**; "
            "a bound the projection enforces **holds by construction**. Each cell gives "
            "the figures that decide it and the condition for support; the last column, "
            "whether the simulated errors have the paper's size, and where. The tests, "
            "thresholds and the figure each uses are under \"The claims\" below.",
            "", *table(verdict_header(ix), verdict_rows(ix)), ""]


def _summary_section(ix: Index) -> list[str]:
    """The flags a reviewer looks for first."""
    out = ["## Summary of flags", ""]
    bad = [r for r in ix.results["runs"] if r["group"] == "main" and r["status"] != STABLE]
    if bad:
        out.append("- Main runs that are not stable (limit cycle, diverged, stable with large "
                   "error or failed): "
                   + "; ".join(f"`{r['plant_set']}` {r['experiment']} "
                               f"{r['controller'].upper()} {r['tuning']}: "
                               f"{shown_status(r['status'], r['metrics'])}"
                               + (f" ({r['metrics']['lc_freq']:.0f} Hz, "
                                  f"{fmt_mm(r['metrics']['lc_amp_e'])} mm)"
                                  if r["metrics"] else "") for r in bad) + ".")
    else:
        out.append("- Every main run is stable, without a limit cycle.")
    fragile = []
    for ps in ix.plant_sets:
        for c in CONTROLLERS:
            for t in ix.seeds(ps):
                v = ix.robust(ps, c, t)["violations"]
                if v:
                    fragile.append(f"`{ps}` {c.upper()} {t} ({', '.join(x[0] for x in v)})")
    if fragile:
        out.append("- Tuned presets that are **not** stable without a limit cycle under every "
                   "perturbation of the robust set and with their gains "
                   f"x{sections.gain_check_text(ix)}: " + "; ".join(fragile) + ".")
    else:
        out.append("- Every tuned preset stays stable, without a limit cycle, under every "
                   "perturbation of its robust tuning set and with its gains "
                   f"x{sections.gain_check_text(ix)} (table \"Robustness\"; at the "
                   f"tuning's sensor-noise seed {ix.noise_seeds()[0]}).")
    out += _robust_noise_flags(ix)
    on_bound = []
    for ps in ix.plant_sets:
        for c in CONTROLLERS:
            for t, p in ix.manifest["presets"][ps][c].items():
                for name, co in p["record"].get("coordinates", {}).items():
                    if isinstance(co, dict) and co.get("at_bound"):
                        on_bound.append(f"`{ps}` {c.upper()} {t} {name} at its "
                                        f"{co['at_bound']} bound ({co['finding']})")
    out.append("- Tuned coordinates on a bound of their search range: "
               + ("; ".join(on_bound) if on_bound else "none") + ".")
    return out + [""]


def _lc_cell(m: Mapping[str, Any], status: str) -> str:
    if status != STABLE:
        if m is None:
            return status
        return f"**{status}** {m['lc_freq']:.0f} Hz {fmt_mm(m['lc_amp_e'])} mm"
    return f"no ({m['lc_freq']:.0f} Hz {fmt_mm(m['lc_amp_e'])} mm)"


def metrics_rows(ix: Index, group: str = "main") -> list[list[str]]:
    """Rows of the metrics table (:data:`METRIC_COLUMNS`)."""
    rows = []
    for ps in ix.plant_sets:
        for exp in EXPERIMENTS:
            for c in CONTROLLERS:
                for t in ix.tunings(ps):
                    r = ix.get(group, ps, exp, c, t)
                    if r is None:
                        continue
                    m = r["metrics"]
                    if m is None:
                        rows.append([ps, exp, c, t] + ["failed"] * 8 + [PAPER_SAYS[(exp, c)]])
                        continue
                    rows.append([
                        ps, exp, c, t, fmt_mm(m["max_abs_e_after_transient"]),
                        fmt_mm(m["rms_e_after_transient"]),
                        f"{fmt_mm(m['min_e_after_transient'])} ... "
                        f"{fmt_mm(m['max_e_after_transient'])}",
                        fmt_pct(m["frac_within_res_after_transient"]),
                        fmt_mm(m.get("max_abs_e_meas_after_transient")), fmt_g(m["chattering"]),
                        fmt_pct(m["saturation_share"]), _lc_cell(m, shown_status(r["status"], m)),
                        PAPER_SAYS[(exp, c)]])
    return rows


def _metrics_section(ix: Index) -> list[str]:
    return ["## Metrics", "",
            "Main runs: the default measurement chain, the tuned presets of every seed and "
            "the default gains. Errors after t0 on the true position; \"measured\" is "
            "x_meas - x_d, what the rig's own sensor shows. \"limit cycle\": the dominant "
            "oscillation of e after t0 (frequency, amplitude), flagged when it is one; "
            "method under \"Limit cycles\" below.", "",
            *table(METRIC_COLUMNS, metrics_rows(ix)), "",
            "The same runs with the ideal state (estimator 0, exact position):", "",
            *table(METRIC_COLUMNS, metrics_rows(ix, "ideal_state")), ""]


def _explanations_section(ix: Index) -> list[str]:
    out = ["## Why: explanations and the runs behind them", "",
           "Each explanation is chosen by the numbers of the runs that isolate its cause "
           "(named in brackets with the figure that shows them); an explanation those runs "
           "refute is not printed.", ""]
    for ps in ix.plant_sets:
        out += [f"### Plant set `{ps}`", ""]
        out += [as_markdown(e) for e in explanations(ix, ps)] or ["- (no explanations)"]
        out.append("")
    return out


FIGURE_TITLES = (
    ("fig3", "Fig. 3: ASMC tracking and error, no load"),
    ("fig4", "Fig. 4: ASMC estimates with their projection bounds, no load"),
    ("fig5a", "Fig. 5a: tracking, no load"),
    ("fig5b", "Fig. 5b: error of each law, no load"),
    ("fig6a", "Fig. 6a: tracking, with the spring"),
    ("fig6b", "Fig. 6b: error of each law, with the spring"),
)


def _figure(ix: Index, key: str, prefix: str, alt: str) -> list[str]:
    """One figure with its caption (nothing when the study drew no such figure)."""
    name = ix.results.get("figures", {}).get(key)
    if not name:
        return []
    return [f"![{alt}]({prefix}{name})", "", f"*{caption(key, ix)}*", ""]


def _figures_section(ix: Index, prefix: str) -> list[str]:
    figs = ix.results.get("figures", {})
    out = ["## Figures", "",
           "Representative presets (per law, the seed with the lowest robust cost): "
           + "; ".join(f"`{ps}` " + ", ".join(f"{c.upper()} {ix.representative(ps, c)}"
                                               for c in CONTROLLERS)
                       for ps in ix.plant_sets) + ".", ""]
    for ps in ix.plant_sets:
        for key, title in FIGURE_TITLES:
            out += _figure(ix, f"{key}/{ps}", prefix, f"{ps}: {title}")
    for key in sorted(figs):
        if key.startswith(("ablation/", "spectrum/", "ideal_state/", "ideal_dac/",
                           "no_friction/", "default/")) or key == "margins":
            out += _figure(ix, key, prefix, key)
    return out


def _default_section(ix: Index) -> list[str]:
    rows = []
    for ps in ix.plant_sets:
        for c in CONTROLLERS:
            d = ix.robust(ps, c, "default")
            for t in ix.seeds(ps) + ["default"]:
                rob = d if t == "default" else ix.robust(ps, c, t)
                no = ix.metric("main", ps, "no_load", c, t, "rms_e_after_transient")
                sp = ix.metric("main", ps, "spring", c, t, "rms_e_after_transient")
                viol = ", ".join(f"{x[0]}: {x[2]}" for x in rob["violations"]) or "none"
                rows.append([ps, c, t, fmt_mm(no), fmt_mm(sp), fmt_g(rob["cost"]),
                             str(rob["worst_case"]), viol])
    return ["## Default and tuned gains side by side", "",
            "RMS e after t0 (mm) of each law with its tuned presets and with the controller "
            "FMU's documented default gains (mapped to the plant set through the tuning's "
            "coordinates), and their robust cost: the tuning's objective on the same runs "
            "(worst J over the robust set plus the penalty per unstable run). Why a tuned "
            "preset is worse than the default somewhere: under \"Why\".", "",
            *table(("plant set", "controller", "gains", "RMS e no load (mm)",
                    "RMS e spring (mm)", "robust cost", "worst case",
                    "unstable runs of the robust set"), rows), ""]


def _setup_section(ix: Index) -> list[str]:
    man = ix.manifest
    chain = man["chains"][man["default_chain"]]
    out = ["## Setup", "",
           "- Plant sets: " + "; ".join(f"`{ps}`: {info['description']}"
                                        for ps, info in man["plant_sets"].items()),
           f"- Measurement chain, the same for every law: {chain['title']} (plant "
           + ", ".join(f"{k} = {v:g}" for k, v in chain["plant"].items()) + "; controller "
           + ", ".join(f"{k} = {v:g}" for k, v in chain["controller"].items())
           + "). SMC and ASMC use the estimator's velocity and acceleration; PID acts on "
           "the same measured position with its own filtered derivative. The ideal-state "
           "chain is a separate, labelled experiment.",
           "- Experiments: " + "; ".join(f"`{e}` ({EXPERIMENT_TITLES[e]}, scenario "
                                          f"`{man['scenarios'][e]}`)" for e in EXPERIMENTS)
           + ".",
           ]
    spring = man.get("spring")
    if spring:
        out.append(f"- Spring: stiffness {spring['k_spring']:g} N/m, unstretched at "
                   f"x = {1e3 * spring['x_spring0']:g} mm, preload {spring['F_spring0']:g} N, "
                   f"from t = {spring['t_spring_on']:g} s.")
    out.append(f"- Co-simulation: {man['stepping']} (controller, then plant), "
               f"{1e3 * man['step_s']:g} ms step, {man['horizon_s']:g} s per run, plant RK4 "
               f"substeps of at most h_max = {man['h_max_s']:g} s, FMU pair "
               f"`{man['fmu_pair']}`; errors after the transient t0 = "
               f"{man['t_transient']:g} s.")
    return out + [""]


def render_report(results: Mapping[str, Any], figure_prefix: str = "") -> str:
    """The whole report as Markdown (figures linked as ``figure_prefix + name``)."""
    ix = Index(results)
    man = ix.manifest
    lines = [
        "# Reproduction of Yang et al., Section 4: ASMC vs SMC vs PID", "",
        "This page is generated by `ehss study paper` (`make paper`) from the committed "
        "tuned presets and their records; every number below is read from the study's "
        "results file (`docs/study/results.json` beside this page). How to repeat it: "
        "\"Reproduce\" at the end.", "",
        f"Horizon {man['horizon_s']:g} s, communication step {1e3 * man['step_s']:g} ms, "
        f"transient window t0 = {man['t_transient']:g} s. Errors are e = x - x_d on the "
        "true piston position.", "",
    ]
    lines += _figure(ix, "seed_summary", figure_prefix,
                     "every law's errors over all its seeds, both plant sets")
    lines += _verdict_section(ix)
    lines += _summary_section(ix)
    lines += _setup_section(ix)
    lines += sections.departures_section(ix)
    lines += _metrics_section(ix)
    lines += _explanations_section(ix)
    lines += _default_section(ix)
    lines += sections.conditions_section(ix)
    lines += variations.noise_section(ix)
    lines += variations.sensitivity_section(ix)
    lines += variations.load_section(ix, sensor_code(ix), lambda ps: _bounds(ix, ps))
    lines += adaptation_section(ix, figure_prefix)
    lines += sections.plant_sets_section(ix)
    lines += sections.tuning_section(ix)
    lines += searches.searches_section(ix, figure_prefix)
    lines += second_objective.section(ix, lambda ps, group, claim: claim_status(
        ix, ps, group, claim))
    lines += sections.robustness_section(ix)
    lines += sections.margins_section(ix)
    lines += sections.ablation_section(ix)
    lines += sections.chain_section(ix)
    lines += sections.checks_section(ix)
    lines += _figures_section(ix, figure_prefix)
    lines += sections.method_section(ix)
    lines += sections.reproduce_section(ix)
    return "\n".join(lines).rstrip() + "\n"


def _robust_noise_flags(ix: Index) -> list[str]:
    """A flag for the robust-set and gain-check runs whose stability class changes at the
    later sensor-noise seeds (:func:`..judge.variations.repeat_spread_rows`), per set."""
    changed = []
    for ps in ix.plant_sets:
        for r in var.repeat_spread_rows(ix, ps):
            if r["group"] == "robust":
                changed += [f"`{ps}` {lab.experiment} {lab.controller.upper()} {lab.tuning} "
                            f"{lab.variant}: {' / '.join(st)}" for lab, st in r["changed"]]
    if not changed:
        return []
    seeds = ", ".join(str(k) for k in ix.noise_seeds())
    return [f"- Robust-set and gain-check runs whose stability changes with the sensor-noise "
            f"seed (statuses for seeds {seeds}; section \"Sensor-noise seeds\"): "
            + "; ".join(changed) + "."]
