"""The report's sections on the method, the tuning and the checks (see :mod:`.report`).

Every number comes from the results file or from the constants of the modules that
define the method (search ranges, thresholds), never from text.
"""

from __future__ import annotations

import math
from typing import Any

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.plan import CONDITION_CHAINS, CONDITION_FACTORS
from orchestration.apps.study.define.plants import gain_check_case
from orchestration.apps.study.define.spaces import PAPER_GAMMAS
from orchestration.apps.study.judge import conditions as cond
from orchestration.apps.study.judge import oscillation as osc
from orchestration.apps.study.judge.claims import CLAIMS
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.run.margins import K_MAX, TOLERANCE
from orchestration.apps.study.write.explain import hydraulic_frequency
from orchestration.apps.study.write.markdown import fmt_g, fmt_mm, fmt_pct, table


def departures_section(ix: Index) -> list[str]:
    """The paper's printed values the study replaces (Table 1's estimates, the adaptation
    gains), with the values used and why."""
    from controller_fmu.nominal import PAPER_TABLE1

    out = ["## Departures from the paper's printed values", "",
           "- **Table 1 (initial estimates and their bounds) is replaced.** The paper gives "
           f"phi2 = {PAPER_TABLE1.initial[1]:g}, phi3 = {PAPER_TABLE1.initial[2]:g}, "
           f"beta = {PAPER_TABLE1.initial[3]:g} (bounds phi2 in "
           f"[{PAPER_TABLE1.minimum[1]:g}, {PAPER_TABLE1.maximum[1]:g}], phi3 in "
           f"[{PAPER_TABLE1.minimum[2]:g}, {PAPER_TABLE1.maximum[2]:g}], beta in "
           f"[{PAPER_TABLE1.minimum[3]:g}, {PAPER_TABLE1.maximum[3]:g}]) without units. "
           "They cannot be derived from the paper's own Section 4.2 plant values in any "
           "consistent unit system, so every law here uses the nominal coefficients of "
           "Eqs. (9)-(12) computed from each plant set (SI: phi2 in V s/m, phi3 in "
           "V s^2/m, beta in V s^3/m; docs/controller.md, \"Nominal parameters\") and "
           "projection bounds around them: "]
    parts = []
    for ps in ix.plant_sets:
        rep = ix.representative(ps, "asmc")
        p = ix.manifest["presets"][ps]["asmc"][rep]["parameters"]
        if not all(f"phi{i}_{k}" in p for i in (2, 3, 4) for k in ("0", "min", "max")):
            continue
        parts.append(f"`{ps}` ({rep}) " + ", ".join(
            f"{name} {p[f'phi{i}_0']:.4g} in [{p[f'phi{i}_min']:.4g}, {p[f'phi{i}_max']:.4g}]"
            for i, name in ((2, "phi2"), (3, "phi3"), (4, "beta"))))
    out[-1] += ("; ".join(parts) or "those of each preset") + "."
    gams = []
    for ps in ix.plant_sets:
        vals = sorted({tuple(p["parameters"][f"gamma{i}"] for i in range(1, 5))
                       for p in ix.manifest["presets"][ps]["asmc"].values()
                       if all(f"gamma{i}" in p["parameters"] for i in range(1, 5))})
        if not vals:
            continue
        gams.append(f"`{ps}` " + "; ".join(
            ", ".join(f"gamma{i + 1} = {v:.3g}" for i, v in enumerate(g)) for g in vals))
    out.append(
        "- **The adaptation gains are replaced.** The paper's "
        + ", ".join(f"gamma{i + 1} = {g:g}" for i, g in enumerate(PAPER_GAMMAS))
        + " are in its undisclosed units; in SI, gamma2 = 2e-6 and gamma3 = 5e-7 move "
        "the estimates by about 1e-6 of their size per second (|s| ~ 10 m/s^2, "
        "x2 ~ 0.04 m/s), i.e. not at all within a run. The study's ASMC presets use "
        "(tuned presets of every seed): " + (" | ".join(gams) or "-") + ". The SI values come "
        "from a scan on an off-nominal plant (docs/controller.md, \"How the default "
        "gains were chosen\"); the tuning scales them together by one factor g "
        "(gamma1 = 0 kept: phi1 is not adapted, the paper's choice).")
    return out + [""]


def plant_sets_section(ix: Index) -> list[str]:
    """The plant sets' valve arithmetic: speed per volt in each direction, D/A, sensor."""
    rows = []
    chain = ix.manifest["chains"][ix.manifest["default_chain"]]
    for ps, info in ix.manifest["plant_sets"].items():
        p = info["parameters"]
        v = info["speed_per_volt"]
        bits = int(p.get("dac_bits", 12)) or 12
        lsb = 2 * p["u_max"] / 2 ** bits
        u_peak = 0.025 * math.pi / 2 / v["extend"]
        rows.append([ps, f"{p['Kv']:.4g}", f"{p['w']:.3g}", f"{v['extend']:.4g}",
                     f"{v['retract']:.4g}", f"{v['symmetric']:.4g}", f"{1e3 * u_peak:.4g}",
                     f"{1e3 * lsb:.4g}", f"{u_peak / lsb:.4g}",
                     f"{1e3 * v['extend'] * lsb:.4g}", f"{hydraulic_frequency(p):.0f}",
                     f"{p.get('omega_v', 0.0) / (2 * math.pi):.0f}",
                     ", ".join(f"{k} = {val:g}" for k, val in info["overrides"].items())
                     or "-"])
    return ["## The plant sets", "",
            "Steady piston speed per volt of valve command without load, extending and "
            "retracting (the single-rod cylinder's two metering drops, Eqs. 2, 6; "
            "`plants.speed_per_volt`), and the linearised figure at p1 = ps/2 the tuning "
            "scales with; the command the trajectory's peak speed (39.3 mm/s) needs when "
            f"extending, in D/A steps; the hydraulic mode at mid-stroke. Position sensor of "
            f"every set: {chain['title']}.", "",
            *table(("plant set", "Kv (m/V)", "w (m)", "extend (m/s/V)", "retract (m/s/V)",
                    "linearised (m/s/V)", "u for peak speed (mV)", "D/A step (mV)",
                    "D/A steps across it", "speed of one D/A step (mm/s)",
                    "hydraulic mode (Hz)", "spool (Hz)", "study overrides"), rows), ""]


def _coord_cell(co: dict) -> str:
    mark = f" **at {co['at_bound']} bound: {co['finding']}**" if co.get("at_bound") else ""
    return f"{co['value']:.4g} in [{co['low']:.3g}, {co['high']:.3g}] {co['unit']}{mark}"


def tuning_section(ix: Index) -> list[str]:
    """Every tuned preset: its record's cost, worst case, budget and coordinates."""
    rows = []
    for ps in ix.plant_sets:
        for c in CONTROLLERS:
            for t, p in ix.manifest["presets"][ps][c].items():
                rec = p["record"]
                coords = rec.get("coordinates", {})
                rob = rec.get("robust_evaluation", {})
                rows.append([ps, c, t, f"`{p['name']}`", fmt_g(rec.get("cost")),
                             str(rob.get("worst_case", "-")),
                             str(rec.get("evaluations", "-")),
                             str(rec.get("runs_per_candidate", "-")),
                             str(rec.get("horizon_s", "-")), str(rec.get("objective", "-")),
                             "; ".join(f"{n} {_coord_cell(co)}" for n, co in coords.items()
                                       if isinstance(co, dict))])
    return ["## Tuning", "", ix.manifest["tuning_cost"], "",
            "Every coordinate of every preset beside its search range; a coordinate within "
            "1 % of the log range from a bound is marked with what that bound means.", "",
            *table(("plant set", "controller", "seed", "preset", "robust cost",
                    "worst case", "candidates", "runs per candidate", "horizon (s)",
                    "objective", "coordinates"), rows), ""]


def gain_checks(ix: Index) -> list[float]:
    """The gain factors the study's robust runs apply (x1.3 alone in a results file
    written before the lower check was run)."""
    return [float(f) for f in ix.manifest.get("gain_checks", [ix.manifest["gain_check"]])]


def gain_check_names(ix: Index) -> list[str]:
    """The robust-run variants of :func:`gain_checks`."""
    return [gain_check_case(f) for f in gain_checks(ix)]


def gain_check_text(ix: Index) -> str:
    """The gain factors as text: ``1.3 and x0.7``."""
    return " and x".join(f"{f:g}" for f in gain_checks(ix))


def robustness_section(ix: Index) -> list[str]:
    """Every preset on every case of the robust set: max |e| after t0 and stability."""
    cases = [c["name"] for c in ix.manifest["robust_cases"]] + list(gain_check_names(ix))
    spaces = ix.manifest["search_spaces"]
    gains = ", ".join(f"{c.upper()}: " + ", ".join(spaces[c]["gain_names"])
                      for c in CONTROLLERS)
    rows = []
    for ps in ix.plant_sets:
        for c in CONTROLLERS:
            for t in ix.tunings(ps):
                rob = {name: (j, status, r) for name, j, status, r in ix.robust(ps, c, t)["cases"]}
                cells = []
                for name in cases:
                    if name not in rob:
                        cells.append("-")
                        continue
                    _j, status, r = rob[name]
                    m = r["metrics"]
                    val = fmt_mm(m["max_abs_e_after_transient"]) if m else "failed"
                    cells.append(val if status == osc.STABLE else f"{val} **{status}**")
                rows.append([ps, c, t, *cells])
    return ["## Robustness", "",
            "max |e| after t0 (mm) of every preset on each plant of the robust tuning set "
            "(one parameter scaled; the controller keeps its gains and the nominal "
            "estimates; \"spring\" is the spring experiment) and with its gains x"
            f"{gain_check_text(ix)} ({gains}): the upper and the lower gain margin the "
            "tuning checks.",
            "", *table(("plant set", "controller", "gains", *cases), rows), ""]


def _margin_cell(m: dict | None) -> str:
    if m is None:
        return "-"
    if m["margin"] is None:
        return "**unstable at k = 1**"
    if m["capped"]:
        return f">= {m['margin']:.3g}"
    return f"{m['margin']:.3g} (unstable at {m['unstable_at']:.3g})"


def margins_section(ix: Index) -> list[str]:
    """The two stability margins of every tuned preset."""
    margins = ix.results.get("margins") or []
    if not margins:
        return []
    by = {(m["plant_set"], m["controller"], m["tuning"], m["kind"]): m for m in margins}
    rows = [[ps, c, t, _margin_cell(by.get((ps, c, t, "loop"))),
             _margin_cell(by.get((ps, c, t, "gains")))]
            for ps in ix.plant_sets for c in CONTROLLERS for t in ix.seeds(ps)]
    kinds = ix.manifest["margin_kinds"]
    return ["## Stability margins", "",
            f"The largest factor k that keeps the no-load loop stable without a limit cycle, "
            f"by bisection over runs on a log scale in [1, {K_MAX:g}] to {100 * TOLERANCE:g} % "
            f"(not a linearised margin): the loop-gain margin, {kinds['loop']}, and the "
            f"controller-gain margin, {kinds['gains']}. \">=\" means still stable at the "
            "cap.", "",
            *table(("plant set", "controller", "seed", "loop-gain margin",
                    "controller-gain margin"), rows), ""]


def ablation_section(ix: Index) -> list[str]:
    """Every ablation run: max |e| and RMS e after t0, chattering, stability."""
    rows = []
    for name, ab in ix.manifest["ablations"].items():
        for ps in ix.plant_sets:
            if ab["plant_sets"] and ps not in ab["plant_sets"]:
                continue
            for exp in EXPERIMENTS:
                for t in ix.seeds(ps):
                    base = ix.get("main", ps, exp, ab["controller"], t)
                    r = ix.get("ablation", ps, exp, ab["controller"], t, name)
                    if r is None or base is None:
                        continue
                    m, b = r["metrics"], base["metrics"]
                    rows.append([f"`{name}`", ps, exp, t,
                                 fmt_mm(b["max_abs_e_after_transient"]) if b else "failed",
                                 fmt_mm(m["max_abs_e_after_transient"]) if m else "failed",
                                 fmt_mm(b["rms_e_after_transient"]) if b else "-",
                                 fmt_mm(m["rms_e_after_transient"]) if m else "-",
                                 fmt_g(m["chattering"]) if m else "-",
                                 osc.shown_status(r["status"], m)])
    titles = [f"- `{n}`: {a['title']}" for n, a in ix.manifest["ablations"].items()]
    return ["## Ablations", "",
            "One cause removed from each tuned preset (every seed, both experiments): "
            "max |e| and RMS e after t0 (mm) of the preset as tuned and of the ablation.",
            "", *titles, "",
            *table(("ablation", "plant set", "experiment", "seed", "max abs e tuned (mm)",
                    "max abs e ablation (mm)", "RMS e tuned (mm)", "RMS e ablation (mm)",
                    "chattering ablation (V)", "ablation stability"), rows), ""]


def chain_section(ix: Index) -> list[str]:
    """The measurement chain changed one link at a time (representative presets)."""
    variants = ix.manifest["chain_variants"]
    rows = []
    for ps in ix.plant_sets:
        for exp in EXPERIMENTS:
            for c in CONTROLLERS:
                t = ix.representative(ps, c)
                base = ix.metric("main", ps, exp, c, t, "max_abs_e_after_transient")
                ideal = ix.metric("ideal_state", ps, exp, c, t, "max_abs_e_after_transient")
                cells = []
                for v in variants:
                    r = ix.get("chain", ps, exp, c, t, v)
                    if r is None:
                        cells.append("-")
                        continue
                    m = r["metrics"]
                    cells.append((fmt_mm(m["max_abs_e_after_transient"]) if m else "failed")
                                 + ("" if r["status"] == osc.STABLE else
                                    f" **{osc.shown_status(r['status'], r['metrics'])}**"))
                rows.append([ps, exp, c, t, fmt_mm(base), fmt_mm(ideal), *cells])
    return ["## Measurement chain", "",
            "max |e| after t0 (mm) with one link of the chain changed, the representative "
            "presets' gains unchanged.", "",
            *table(("plant set", "experiment", "controller", "seed", "default chain",
                    "ideal state", *variants.values()), rows), ""]


def checks_section(ix: Index) -> list[str]:
    """The integration check and the FMU-pair check."""
    out = ["## Checks", ""]
    data = ix.results.get("integration")
    if data:
        rows = [[r["plant_set"], r["experiment"], r["controller"], r["tuning"],
                 fmt_mm(r.get("max_abs_e_after_transient")),
                 fmt_mm(r.get("max_abs_e_after_transient_half")),
                 "failed" if r["max_change"] is None else fmt_pct(r["max_change"])]
                for r in data["rows"]]
        worst = data["worst_max_change"]
        out += [f"Integration: the representative main runs again at h_max = "
                f"{data['h_max_check_s']:g} s: largest change of max |e| after t0 "
                f"{'n/a' if worst is None else fmt_pct(worst) + ' %'}, limit "
                f"{fmt_pct(data['tolerance'])} %: "
                f"{'**passed**' if data['passed'] else '**FAILED**'}.", "",
                *table(("plant set", "experiment", "controller", "seed",
                        f"h_max {data['h_max_s']:g}", f"h_max {data['h_max_check_s']:g}",
                        "change %"), rows), ""]
    pairs = ix.results.get("pairs")
    if pairs:
        if pairs["others"]:
            for pair, r in pairs["others"].items():
                out.append(f"- FMU pair `{pair}` against `{pairs['pair']}` on the same "
                           f"{r['runs']} runs: largest difference of any metric "
                           f"{r['largest_difference']} ("
                           + ("identical" if r["identical"] else "**not identical**") + ").")
        else:
            out.append(f"- FMU pair check: no other pair than `{pairs['pair']}` is built.")
        out.append("")
    return out


def conditions_section(ix: Index) -> list[str]:
    """The paper-conditions experiment: the grid, what reproduces the paper, plausibility."""
    out = ["## Paper conditions: what it takes to see the paper's magnitudes", "",
           "PID with all gains x f and SMC with its reaching rate r and switching gain "
           "eta_v x f (the sliding surface kept; f in "
           + ", ".join(f"{f:g}" for f in CONDITION_FACTORS)
           + "), ASMC as tuned, each with the default sensor and with the paper's stated "
           "1 mm resolution (representative presets; runs `conditions`, variant "
           "`<sensor> x<f>`). Targets: "
           + "; ".join(f"{k}: {v}" for k, v in cond.TARGETS.items()) + ". \"shortfall\": "
           "how far a PID run pair is from T1 and T2 together (the sum of every bound it "
           "misses by, mm; 0 when both are met).", ""]
    for ps in ix.plant_sets:
        rows = cond.evaluate(ix, ps)
        if not rows:
            continue
        table_rows = []
        for r in rows:
            m0, m1 = r["no_load"], r["spring"]
            table_rows.append([
                r["chain"], r["controller"], f"{r['factor']:g}",
                (f"{fmt_mm(m0['min_e_after_transient'])} ... "
                 f"{fmt_mm(m0['max_e_after_transient'])}") if m0 else "failed",
                fmt_mm(m1["max_abs_e_after_transient"]) if m1 else "failed",
                fmt_pct(m0["frac_within_res_after_transient"]) if m0 else "-",
                ", ".join(f"{k} {'yes' if v else 'no'}" for k, v in r["targets"].items()),
                fmt_mm(r["shortfall"]) if r.get("shortfall") is not None else "-"])
        out += [f"### `{ps}`", "", *table(("sensor", "controller", "f", "e range no load (mm)",
                                           "max abs e spring (mm)", "within 1 mm (%)",
                                           "targets met", "PID shortfall (mm)"),
                                          table_rows), ""]
        out += _conditions_conclusion(ix, ps, rows)
    return out


def _kp_text(ix: Index, ps: str, f: float) -> str:
    t = ix.representative(ps, "pid")
    p = ix.manifest["presets"][ps]["pid"][t]["parameters"]
    kx = ix.manifest["plant_sets"][ps]["speed_per_volt"]["symmetric"]
    return f"Kp = {f * p['Kp']:.3g} V/m, crossover {f * p['Kp'] * kx:.3g} rad/s"


def _conditions_conclusion(ix: Index, ps: str, rows: list[dict[str, Any]]) -> list[str]:
    rep = cond.reproducing(rows)
    out = []
    together = {}
    for chain in CONDITION_CHAINS:
        r = rep[chain]
        title = ix.manifest["chains"][chain]["title"]
        together[chain] = bool(r["pid"] and r["smc"] and r["asmc"])
        pid = (", ".join(f"x{f:g} ({_kp_text(ix, ps, f)})" for f in r["pid"])
               or "no factor of the grid")
        smc = (f"reaching and switching gains {', '.join(f'x{f:g}' for f in r['smc'])}"
               if r["smc"]
               else "no factor of the grid")
        out.append(f"- `{ps}` with {title}: PID meets T1 and T2 at {pid}; SMC meets T1 at "
                   f"{smc}; ASMC {'meets' if r['asmc'] else 'does not meet'} T3. "
                   + ("All three magnitudes of the paper appear together."
                      if together[chain] else
                      "The paper's three magnitudes do not appear together."))
    res = ix.manifest["chains"]["default"]["plant"]["x_res"]
    slow = ("a PID slowed down and an SMC with a gentler reaching law by these factors are "
            "what a hand tuning without a robustness requirement can end at (the paper "
            "reports neither law's gains)")
    if together.get("default"):
        verdict = (f"Plausible: with the rig's own sensor ({1e6 * res:.0f} um per A/D code) "
                   f"only the gains differ from the robustly tuned ones, and {slow}.")
    elif together.get("1mm_sensor"):
        verdict = (f"Only with the 1 mm resolution: {slow}, but the sensor the paper's rig "
                   f"has resolves {1e6 * res:.0f} um through its 12-bit A/D, so that "
                   "condition is not a physically plausible account of the rig.")
    else:
        verdict = ("No condition of the grid gives all three magnitudes together on this "
                   "plant set: the paper's numbers are not explained by a slower PID, a "
                   "gentler SMC reaching law or the stated 1 mm resolution alone (the "
                   "closest PID below).")
    out.append(f"- Plausibility (`{ps}`): {verdict}")
    for chain in CONDITION_CHAINS:
        best = cond.closest(rows, chain)
        if best is not None:
            out.append(f"- Closest PID of the grid ({chain} sensor): x{best['factor']:g} "
                       f"({_kp_text(ix, ps, best['factor'])}), "
                       + ("meeting T1 and T2 together." if best["shortfall"] == 0.0 else
                          f"{fmt_mm(best['shortfall'])} mm short of T1 and T2 together."))
    surface = cond.surface_rows(ix, ps)
    if surface:
        def _txt(r: Any) -> str:
            if r is None:
                return "not run"
            m = r["metrics"]
            size = f", max abs e {fmt_mm(m['max_abs_e_after_transient'])} mm" if m else ""
            return f"{osc.shown_status(r['status'], m)}{size}"

        cells = "; ".join(f"lambda x{r['factor']:g}: no load {_txt(r['no_load'])}, spring "
                          f"{_txt(r['spring'])}" for r in surface)
        out.append("- Why the SMC arm slows the reaching law, not the surface: the SMC with "
                   "its sliding-surface lambda x f (c1 x f^2, c2 x f, zeta kept; default "
                   f"sensor; runs `conditions`, variant `default lambda x<f>`): {cells}. A "
                   "slower surface is not a slower SMC here, so that arm would say nothing "
                   "about the paper's magnitudes; the reaching rate and switching gain set "
                   "how hard the law pushes back towards the surface, which is what a "
                   "gentler hand tuning would change.")
    return out + [""]


def method_section(ix: Index) -> list[str]:
    """The claims' tests, the robust set, the limit-cycle detection."""
    claims = [[c.claim_id, c.quote, c.test, c.condition] for c in CLAIMS]
    spaces = [[law, c["name"], f"{c['low']:.3g}", f"{c['high']:.3g}", c["unit"]]
              for law, space in ix.manifest["search_spaces"].items()
              for c in space["coordinates"]]
    cases = ", ".join(c["name"] for c in ix.manifest["robust_cases"])
    return ["## The method", "",
            "### The claims (thresholds fixed before the runs)", "",
            *table(("id", "the paper (Section 4.2)", "test, after the transient",
                    "supported if"), claims), "",
            "### Tuning", "",
            f"Robust set: {cases}; plus the gain checks, the nominal plant with the law's "
            f"gains x{gain_check_text(ix)}. Search ranges (log-scaled; the upper "
            "frequencies are the sampling's Nyquist limit pi / Ts):", "",
            *table(("law", "coordinate", "low", "high", "unit"), spaces), "",
            "### Limit cycles", "",
            f"Welch spectrum of e after t0 ({osc.SEGMENT}-sample Hann segments, each "
            f"with its mean removed); the dominant peak above {osc.F_MIN:g} Hz, its "
            f"amplitude (the sinusoid with the power of +/- {osc.PEAK_BINS} bins) and "
            "prominence (its share of the band's power); the command's amplitude at the "
            "same frequency; the duty "
            f"(share of {osc.WINDOW:g} s windows in which the band-passed error reaches a "
            f"third of the amplitude). Flagged when the amplitude is at least "
            f"{1e3 * osc.AMPLITUDE:.3g} mm with a prominence of at least "
            f"{osc.PROMINENCE:g}; a run whose max |e| after t0 exceeds "
            f"{1e3 * osc.DIVERGED:g} mm counts as diverged when its error oscillates "
            f"(an amplitude of at least {1e3 * osc.AMPLITUDE:.3g} mm above "
            f"{osc.F_MIN:g} Hz or a limit cycle), else as {osc.LARGE_ERROR} (a slow error "
            "that follows the trajectory, such as the velocity lag of a loop without "
            "integral action). The tuning's cost penalises both alike.", ""]


#: The budget the tuning is specified with (population, generations, horizon in s); the
#: Reproduce section states how long it would take at the recorded rate.
FULL_BUDGET = (20, 10, 16.0)


#: The specified budget in candidates per searched coordinate (the equal budget per
#: dimension that stands for :data:`FULL_BUDGET`'s population of 20).
FULL_PER_COORDINATE = 4


def _per_coordinate(rec: dict) -> str | None:
    """``"N per coordinate"`` for a record whose population was set per coordinate."""
    rule = str(rec.get("population_rule") or "")
    return rule.split(" x ")[0] if " per coordinate x " in rule else None


def tuning_time(ix: Index) -> dict[str, float]:
    """The presets' tuning, from their records: presets, candidates, closed-loop runs,
    simulated seconds, wall time (s), the budget (population, generations, horizon) when
    all presets share it, and the wall time the :data:`FULL_BUDGET` would take at the
    same rate (s)."""
    recs = [p["record"] for ps in ix.plant_sets for c in CONTROLLERS
            for p in ix.manifest["presets"][ps][c].values()]
    runs = sum(int(r.get("evaluations", 0)) * int(r.get("runs_per_candidate", 1))
               for r in recs)
    simulated = sum(int(r.get("evaluations", 0)) * int(r.get("runs_per_candidate", 1))
                    * float(r.get("horizon_s", 0.0)) for r in recs)
    wall = sum(float(r.get("wall_time_s", 0.0)) for r in recs)
    budgets = {(_per_coordinate(r) or r.get("population"), r.get("generations"),
                r.get("horizon_s")) for r in recs}
    pop, gens, hor = FULL_BUDGET
    per_run = max((int(r.get("runs_per_candidate", 1)) for r in recs), default=1)
    full = (wall / simulated * len(recs) * pop * (gens + 1) * per_run * hor
            if simulated > 0 else None)
    return {"presets": len(recs), "runs": runs, "simulated_s": simulated, "wall_s": wall,
            "budget": (next(iter(budgets)) if len(budgets) == 1
                       and None not in next(iter(budgets)) else None),
            "full_budget_wall_s": full,
            "fmu_pairs": sorted({str(r.get("fmu_pair")) for r in recs})}


def reproduce_section(ix: Index) -> list[str]:
    """The commands that made the presets and this page, the budget and its time."""
    cmds = [p["record"]["command"] for ps in ix.plant_sets for c in CONTROLLERS
            for p in ix.manifest["presets"][ps][c].values() if p["record"].get("command")]
    tt = tuning_time(ix)
    n_runs = len(ix.results["runs"]) + sum(len(m["tested"]) for m in ix.results["margins"] or [])
    pop, gens, hor = FULL_BUDGET
    if tt["budget"] is not None and isinstance(tt["budget"][0], str):
        bp, bg, bh = tt["budget"]
        budget = (f"population {bp} (the equal budget per dimension), {bg} generations, "
                  f"horizon {bh:g} s")
    elif tt["budget"] is not None:
        bp, bg, bh = tt["budget"]
        budget = (f"population {bp}, {bg} generations, horizon {bh:g} s "
                  f"({bp * (bg + 1)} candidates per preset)")
    else:
        budget = "budgets that differ between presets (see the tuning table)"
    full = tt["full_budget_wall_s"]
    pairs = ", ".join(f"`{x}`" for x in tt["fmu_pairs"])
    full_text = ""
    specified = tt["budget"] in (FULL_BUDGET, (f"{FULL_PER_COORDINATE} per coordinate",
                                               gens, hor))
    if full is not None and not specified:
        full_text = (f" At the records' rate the specified budget (population {pop}, {gens} "
                     f"generations, horizon {hor:g} s) would take about {full / 3600:.1f} h "
                     "of wall time"
                     + (", more than the hour a re-tuning may take: the presets use the "
                        "smaller budget above (a horizon of whole periods of the sinusoid), "
                        "and the study judges them on the full 16 s." if full > 3600 else "."))
    return ["## Reproduce", "",
            "```sh",
            "make paper   # ehss build, then ehss study paper -o out/study --publish docs "
            "(the native pair, one worker per core)",
            "make tune    # re-tune every preset (the budget below, the native pair)",
            "```", "",
            f"The study ran {n_runs} closed-loop runs of at most {ix.manifest['horizon_s']:g} s "
            "(plus the integration and FMU-pair checks). The presets were made by these "
            f"commands (recorded in each `.tuning.json`; `make tune` runs them on the FMU "
            f"pair {pairs} and the sweep engine's cluster of `WORKERS` = 2 processes): "
            f"{tt['presets']} presets, each with {budget}; "
            f"{tt['runs']} closed-loop runs, {tt['simulated_s'] / 3600:.1f} h simulated, "
            f"in {tt['wall_s'] / 60:.0f} min of wall time (the sum of the records' "
            f"`wall_time_s`).{full_text}", "", "```sh", *cmds, "```", "",
            "From Python (`orchestration.apps.study`):", "",
            "```python",
            "from orchestration.apps.study import (RunSpec, StudyOptions, StudySession,",
            "                                      TuningOptions, run_spec, run_study,",
            "                                      tune_to_preset)",
            "",
            "with StudySession(pair=\"python\") as s:           # or \"native-plant\", \"native\"",
            "    r = run_spec(s, RunSpec(\"no_load\", \"paper\", \"pid\", ((\"Kp\", 5.0),)))",
            "    r.status, r.metrics[\"max_abs_e_after_transient\"], r.metrics[\"lc_freq\"]",
            "    tune_to_preset(s, \"scenarios/paper_no_load.toml\", \"smc\", name=\"my_smc\",",
            "                   param_set=\"realistic\", options=TuningOptions(seed=1))",
            "    run_study(Path(\"out/study\"), StudyOptions(horizon=4.0), session=s)",
            "```", ""]
