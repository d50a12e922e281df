"""The report's explanations: every "because" is chosen by the numbers of the run that
isolates it, and names that run and its figure.

Each function returns :class:`Explanation` items for one plant set. The text is not fixed:
which conclusion is printed depends on the ablation's numbers (for example whether the
spring still leaves a P+D loop unaffected), so an explanation an ablation refutes is never
printed. Runs are named by their group and variant
(:mod:`orchestration.apps.study.define.plan`), figures by file name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENT_TITLES, EXPERIMENTS
from orchestration.apps.study.judge.claims import ALMOST_SAME_ABS, ALMOST_SAME_REL
from orchestration.apps.study.judge.index import BAD, Index, fmt_spread, spread
from orchestration.apps.study.judge.oscillation import LIMIT_CYCLE, STABLE

MM = 1e-3
#: A relative change smaller than this is "no measurable effect".
NEGLIGIBLE = 0.05


@dataclass(frozen=True)
class Explanation:
    """One explanation: its topic, the claims it bears on, the text (with its numbers),
    the runs it rests on and the figures that show them."""

    topic: str
    claims: tuple[str, ...]
    text: str
    runs: tuple[str, ...] = ()
    figures: tuple[str, ...] = field(default_factory=tuple)


def _fig(ix: Index, key: str) -> tuple[str, ...]:
    name = ix.results.get("figures", {}).get(key)
    return (name,) if name else ()


def _delta(ix: Index, group: str, ps: str, c: str, tuning: str, variant: str = ""
           ) -> float | None:
    a = ix.metric(group, ps, "no_load", c, tuning, "max_abs_e_after_transient", variant)
    b = ix.metric(group, ps, "spring", c, tuning, "max_abs_e_after_transient", variant)
    return None if a is None or b is None else b - a


def _unaffected(ix: Index, group: str, ps: str, c: str, tuning: str, variant: str = ""
                ) -> bool | None:
    """The C7 criterion: |change of max |e|| <= max(20 % of no load, 0.1 mm)."""
    a = ix.metric(group, ps, "no_load", c, tuning, "max_abs_e_after_transient", variant)
    d = _delta(ix, group, ps, c, tuning, variant)
    if a is None or d is None:
        return None
    return abs(d) <= max(ALMOST_SAME_REL * a, ALMOST_SAME_ABS)


def _count(flags: list[bool | None]) -> str:
    vals = [f for f in flags if f is not None]
    if not vals:
        return "in no seed"
    n = sum(vals)
    return "in every seed" if n == len(vals) else ("in no seed" if n == 0 else
                                                   f"in {n} of {len(vals)} seeds")


def spring_and_pid(ix: Index, ps: str) -> list[Explanation]:
    """C5, C6: why PID barely reacts to the spring, tested by removing the integral."""
    seeds = ix.seeds(ps)
    d_pid = spread([_delta(ix, "main", ps, "pid", t) for t in seeds])
    d_pd = spread([_delta(ix, "ablation", ps, "pid", t, "pid_pd") for t in seeds])
    d_p = spread([_delta(ix, "ablation", ps, "pid", t, "pid_p") for t in seeds])
    if d_pid is None or d_pd is None:
        return []
    pid_same = [_unaffected(ix, "main", ps, "pid", t) for t in seeds]
    pd_same = [_unaffected(ix, "ablation", ps, "pid", t, "pid_pd") for t in seeds]
    text = (f"With the spring, PID's max |e| changes by {fmt_spread(d_pid, 1e3, signed=True)}"
            f" mm (unaffected by the C7 criterion {_count(pid_same)}); with Ki = 0 (P+D) by "
            f"{fmt_spread(d_pd, 1e3, signed=True)} mm (unaffected {_count(pd_same)}) and with "
            f"P alone by {fmt_spread(d_p, 1e3, signed=True)} mm. ")
    if all(pd_same):
        text += ("So the integral is not what keeps PID insensitive to the spring: a P+D loop "
                 "is insensitive in every seed"
                 + ("" if all(pid_same) else
                    f" (PID itself is unaffected only {_count(pid_same)})")
                 + ". With a flow-controlled valve the cylinder integrates the valve flow "
                 "(speed about proportional to u), so holding the spring's force takes a "
                 "change of chamber pressure, not a position error; the spring only lowers "
                 "the metering drop and with it the flow gain a little.")
    elif all(pid_same) and not any(pd_same):
        text += ("Removing the integral makes the loop sensitive to the spring: here the "
                 "integral action is what absorbs the spring's force.")
    else:
        text += ("The ablation does not single out the integral: the effect of the spring "
                 "on PID and on P+D differs between seeds (numbers above).")
    return [Explanation("The spring and the PID", ("C5", "C6"), text,
                        ("main pid", "ablation pid_pd", "ablation pid_p"),
                        _fig(ix, f"ablation/pid/spring/{ps}") + _fig(ix, f"fig6b/{ps}"))]


def _rel(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or a <= 0 else (b - a) / a


def adaptation(ix: Index, ps: str) -> list[Explanation]:
    """C4, C7, C8: what the ASMC's adaptation adds over an SMC with the same gains."""
    seeds = ix.seeds(ps)
    parts, verdicts = [], []
    for exp in EXPERIMENTS:
        changes = [_rel(ix.metric("main", ps, exp, "asmc", t, "rms_e_after_transient"),
                        ix.metric("ablation", ps, exp, "asmc", t, "rms_e_after_transient",
                                  "asmc_fixed"))
                   for t in seeds]
        s = spread(changes)
        if s is None:
            continue
        parts.append(f"{EXPERIMENT_TITLES[exp]}, RMS e without adaptation "
                     f"{fmt_spread(s, 100, 0, signed=True)} % of the ASMC's")
        verdicts.append(s)
    if not verdicts:
        return []
    lo = min(v[0] for v in verdicts)
    hi = max(v[1] for v in verdicts)
    if lo > NEGLIGIBLE:
        concl = "The adaptation helps: the same law with the estimates held at phi*_0 tracks worse."
    elif hi < -NEGLIGIBLE:
        concl = ("The adaptation does not help, it costs: the same law with the estimates "
                 "held at phi*_0 tracks better.")
    elif abs(lo) <= NEGLIGIBLE and abs(hi) <= NEGLIGIBLE:
        concl = (f"The adaptation has no measurable effect (every change within "
                 f"{100 * NEGLIGIBLE:.0f} %): what ASMC gains over SMC comes from its gains, "
                 "not from adapting.")
    elif lo >= -NEGLIGIBLE:
        concl = ("The adaptation helps in some seeds or experiments and has no measurable "
                 f"effect (within {100 * NEGLIGIBLE:.0f} %) in the others; it never costs.")
    elif hi <= NEGLIGIBLE:
        concl = ("The adaptation costs in some seeds or experiments and has no measurable "
                 f"effect (within {100 * NEGLIGIBLE:.0f} %) in the others; it never helps.")
    else:
        concl = "The adaptation's effect changes sign between seeds or experiments."
    rep = ix.representative(ps, "asmc")
    contact = []
    for i in range(1, 5):
        vals = [ix.metric("main", ps, "no_load", "asmc", t, f"phi{i}_hat_at_bound")
                for t in seeds]
        s = spread(vals)
        if s is not None:
            contact.append(f"phi{i} {fmt_spread(s, 100, 0)} %")
    gamma1 = ix.manifest["presets"][ps]["asmc"][rep]["parameters"].get("gamma1", 0.0)
    text = ("; ".join(parts) + f" (every seed). {concl} Share of the time each estimate "
            "spends on a projection bound (no load, every seed): " + ", ".join(contact) + "."
            + (" phi1 is not adapted (gamma1 = 0, the paper's choice), so the spring's "
               "stiffness is left to the switching term." if gamma1 == 0.0 else ""))
    return [Explanation("What the adaptation adds", ("C4", "C7", "C8"), text,
                        ("main asmc", "ablation asmc_fixed"),
                        _fig(ix, f"ablation/asmc/no_load/{ps}") + _fig(ix, f"fig4/{ps}"))]


def boundary_layer(ix: Index, ps: str) -> list[Explanation]:
    """What the boundary layer (Eq. 28) does for SMC and ASMC."""
    out = []
    for c, variant in (("smc", "smc_sign"), ("asmc", "asmc_sign")):
        seeds = ix.seeds(ps)
        du = spread([ix.metric("main", ps, "no_load", c, t, "chattering") for t in seeds])
        du0 = spread([ix.metric("ablation", ps, "no_load", c, t, "chattering", variant)
                      for t in seeds])
        rms = spread([ix.metric("main", ps, "no_load", c, t, "rms_e_after_transient")
                      for t in seeds])
        rms0 = spread([ix.metric("ablation", ps, "no_load", c, t, "rms_e_after_transient", variant)
                       for t in seeds])
        status0 = [(ix.get("ablation", ps, "no_load", c, t, variant) or {}).get("status")
                   for t in seeds]
        if du is None or du0 is None:
            continue
        lc = sum(s in BAD for s in status0)
        more = du0[0] > du[1]
        text = (f"{c.upper()} with sigma = 0 (sign function): sum |du| "
                f"{fmt_spread(du0, 1, 0)} V against {fmt_spread(du, 1, 0)} V with the tuned "
                f"boundary layer, RMS e {fmt_spread(rms0, 1e3)} against {fmt_spread(rms, 1e3)}"
                f" mm (no load); {lc} of {len(seeds)} seeds limit-cycle or diverge without "
                "it. " + ("The boundary layer is what keeps the command from chattering."
                          if more else "Without the boundary layer the command does not "
                          "chatter more in every seed: its effect here is not the one "
                          "Eq. (28) is meant for."))
        out.append(Explanation(f"The boundary layer ({c.upper()})", ("C4",), text,
                               (f"main {c}", f"ablation {variant}"),
                               _fig(ix, f"ablation/{c}/no_load/{ps}")))
    return out


def measurement_chain(ix: Index, ps: str) -> list[Explanation]:
    """What the measurement chain costs each law (ideal state against the default chain)."""
    parts = []
    for c in CONTROLLERS:
        seeds = ix.seeds(ps)
        a = spread([ix.metric("main", ps, "no_load", c, t, "rms_e_after_transient") for t in seeds])
        b = spread([ix.metric("ideal_state", ps, "no_load", c, t, "rms_e_after_transient")
                    for t in seeds])
        if a is None or b is None:
            continue
        parts.append(f"{c.upper()} {fmt_spread(a, 1e3)} mm with the default chain, "
                     f"{fmt_spread(b, 1e3)} mm with the ideal state")
    if not parts:
        return []
    chain = ix.manifest["chains"][ix.manifest["default_chain"]]["title"]
    text = (f"RMS e without load, every seed: {'; '.join(parts)}. The default chain ({chain}) "
            "is the same for all three laws; the ideal-state experiment gives SMC and ASMC "
            "the plant's true velocity and acceleration and PID the exact position.")
    return [Explanation("The measurement chain", ("C1", "C4"), text,
                        ("main", "ideal_state"), _fig(ix, f"ideal_state/{ps}"))]


def dac(ix: Index, ps: str) -> list[Explanation]:
    """What the 12-bit D/A costs (ideal D/A against the default chain, representative
    presets), beside how many D/A codes the trajectory's peak speed needs."""
    info = ix.manifest["plant_sets"][ps]
    p = info["parameters"]
    bits = int(p.get("dac_bits", 12)) or 12
    codes = (0.025 * math.pi / 2 / info["speed_per_volt"]["extend"]) / (2 * p["u_max"] / 2 ** bits)
    parts = []
    for c in CONTROLLERS:
        t = ix.representative(ps, c)
        a = ix.metric("main", ps, "no_load", c, t, "max_abs_e_after_transient")
        b = ix.metric("chain", ps, "no_load", c, t, "max_abs_e_after_transient", "ideal_dac")
        if a is not None and b is not None:
            parts.append(f"{c.upper()} {1e3 * a:.3f} -> {1e3 * b:.3f} mm")
    if not parts:
        return []
    size = ("a coarse staircase: every law dithers between neighbouring codes"
            if codes < 50 else "fine compared with the command the trajectory needs")
    text = (f"The trajectory's peak speed needs {codes:.3g} codes of the {bits}-bit D/A "
            f"when extending ({size}). With an ideal D/A instead, max |e| without load "
            "(representative presets): " + "; ".join(parts) + ".")
    return [Explanation("The D/A", ("C1", "C4"), text, ("main", "chain ideal_dac"),
                        _fig(ix, f"ideal_dac/{ps}"))]


def friction(ix: Index, ps: str) -> list[Explanation]:
    """What the friction of a plant set adds (its no-friction ablation)."""
    parts = []
    for c in CONTROLLERS:
        v = f"{c}_no_friction"
        seeds = ix.seeds(ps)
        key = "max_abs_e_after_transient"
        d = spread([None if (a := ix.metric("main", ps, "no_load", c, t, key))
                    is None or (b := ix.metric("ablation", ps, "no_load", c, t,
                                               key, v)) is None else a - b
                    for t in seeds])
        if d is not None:
            parts.append(f"{c.upper()} {fmt_spread(d, 1e3, signed=True)} mm")
    if not parts:
        return []
    text = ("Friction's share of max |e| without load (tuned gains, with friction minus "
            "without, every seed): " + ", ".join(parts) + ".")
    return [Explanation("Friction", ("C3",), text, tuple(f"ablation {c}_no_friction"
                                                       for c in CONTROLLERS),
                        _fig(ix, f"no_friction/{ps}"))]


def hydraulic_frequency(p: Mapping[str, float], x: float = 0.035) -> float:
    """Natural frequency of the hydraulic mode at position x (Hz): sqrt(beta_e (A1^2 / V1 +
    A2^2 / V2) / m) / (2 pi), V1 = V10 + A1 x, V2 = V20 - A2 x."""
    v1 = p["V10"] + p["A1"] * x
    v2 = p["V20"] - p["A2"] * x
    k = p["beta_e"] * (p["A1"] ** 2 / v1 + p["A2"] ** 2 / v2)
    return math.sqrt(k / p["m"]) / (2 * math.pi)


def limit_cycles(ix: Index, ps: str) -> list[Explanation]:
    """Every tuned main run that holds a limit cycle or diverges, and the diagnosis run
    that ends it."""
    out = []
    p = ix.manifest["plant_sets"][ps]["parameters"]
    f_h = hydraulic_frequency(p)
    f_v = p.get("omega_v", 0.0) / (2 * math.pi)
    for r in ix.results["runs"]:
        if r["group"] != "main" or r["plant_set"] != ps or r["status"] == STABLE:
            continue
        m = r["metrics"]
        where = (f"{r['controller'].upper()} {r['tuning']}, {EXPERIMENT_TITLES[r['experiment']]}")
        if m is None:
            out.append(Explanation("Failed run", (), f"{where}: the run failed "
                                   f"({r.get('message', '')}).", ("main",), ()))
            continue
        text = (f"{where}: {r['status']}, {m['lc_freq']:.1f} Hz, amplitude "
                f"{1e3 * m['lc_amp_e']:.3f} mm in e and {m['lc_amp_u']:.3g} V in u, present in "
                f"{100 * m['lc_duty']:.0f} % of the 0.5 s windows (the hydraulic mode is at "
                f"{f_h:.0f} Hz at mid-stroke" + (f", the spool at {f_v:.0f} Hz" if f_v else "")
                + ").")
        if r["tuning"] == "default":
            text += " (Default gains: not diagnosed.)"
        else:
            ends, stays = [], []
            for name, title in ix.manifest["diagnoses"].items():
                d = ix.get("diagnosis", ps, r["experiment"], r["controller"], r["tuning"], name)
                if d is None:
                    continue
                (ends if d["status"] == STABLE else stays).append(title)
            if ends:
                text += " It ends with: " + "; ".join(ends) + "."
            if stays:
                text += " It stays with: " + "; ".join(stays) + "."
            if not ends:
                text += " No single removed cause ends it."
        key = f"spectrum/{ps}/{r['experiment']}/{r['controller']}/{r['tuning']}"
        out.append(Explanation("Limit cycle" if r["status"] == LIMIT_CYCLE else r["status"],
                               (), text, ("main", "diagnosis"), _fig(ix, key)))
    return out


def tuned_against_default(ix: Index, ps: str) -> list[Explanation]:
    """Where a tuned preset tracks worse than the default gains, and why."""
    out = []
    for c in CONTROLLERS:
        d = ix.robust(ps, c, "default")
        for t in ix.seeds(ps):
            worse = []
            for exp in EXPERIMENTS:
                a = ix.metric("main", ps, exp, c, t, "rms_e_after_transient")
                b = ix.metric("main", ps, exp, c, "default", "rms_e_after_transient")
                if a is not None and b is not None and a > b:
                    worse.append(f"{EXPERIMENT_TITLES[exp]} RMS e {1e3 * a:.3f} against "
                                 f"{1e3 * b:.3f} mm")
            if not worse:
                continue
            tr = ix.robust(ps, c, t)
            viol = "; ".join(f"{name} {status}" for name, _j, status, _r in d["violations"])
            rec = ix.manifest["presets"][ps][c][t]["record"]
            if viol:
                reason = (f"because the default gains fail the robustness requirement "
                          f"({viol}): the tuning trades nominal tracking for the worst case "
                          "of the robust set.")
            elif d["cost"] > tr["cost"]:
                reason = (f"because the default gains' robust cost is {d['cost']:.4g} (worst "
                          f"case {d['worst_case']}) against the tuned {tr['cost']:.4g} (worst "
                          f"case {tr['worst_case']}): the tuning trades nominal tracking for "
                          "the worst case of the robust set.")
            else:
                start = rec.get("start_cost")
                ranked = ("" if start is None else
                          f" (there {rec['cost']:.4g} against the default gains' "
                          f"{start:.4g})")
                reason = (f"and on the study's {ix.manifest['horizon_s']:g} s runs its "
                          f"robust cost {tr['cost']:.4g} (worst case {tr['worst_case']}) is "
                          f"also above the default gains' {d['cost']:.4g}: the tuning "
                          f"judged its candidates on {rec.get('horizon_s', 0):g} s runs, "
                          f"where it ranked this preset first{ranked}, and that lead does "
                          "not hold over the full horizon.")
            out.append(Explanation(
                "Tuned worse than default", (),
                f"{c.upper()} {t}: tuned tracks worse than the default gains "
                f"({'; '.join(worse)}), {reason}",
                ("main default", f"main {t}", "robust"), _fig(ix, f"default/{ps}")))
    return out


EXPLAINERS = (spring_and_pid, adaptation, boundary_layer, measurement_chain, dac, friction,
              limit_cycles, tuned_against_default)


def explanations(ix: Index, ps: str) -> list[Explanation]:
    """Every explanation for one plant set (the no-friction one only where it applies)."""
    out: list[Explanation] = []
    for fn in EXPLAINERS:
        out += fn(ix, ps)
    return out


def as_markdown(e: Explanation) -> str:
    """One bullet: the topic, the claims, the text, the runs and the figures."""
    claims = f" ({', '.join(e.claims)})" if e.claims else ""
    refs = []
    if e.runs:
        refs.append("runs: " + ", ".join(f"`{r}`" for r in e.runs))
    if e.figures:
        refs.append("figure: " + ", ".join(f"`{f}`" for f in e.figures))
    tail = f" [{'; '.join(refs)}]" if refs else ""
    return f"- **{e.topic}**{claims}: {e.text}{tail}"
