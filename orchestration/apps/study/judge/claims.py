"""The paper's Section 4.2 claims as checkable statements, and their verdicts.

Each claim quotes the paper, states the test this reproduction applies (with its
thresholds, chosen before the runs and written here), and is evaluated on one *tuning*'s
metrics table: ``table[(experiment, controller)]`` is the dictionary of
:func:`orchestration.apps.study.judge.metrics.compute_run_metrics` (SI units), with experiments
``no_load`` / ``spring`` and controllers ``asmc`` / ``smc`` / ``pid``. Errors are judged
after the transient (``*_after`` keys), as the paper's figures are read.

The rules every check follows:

- a difference of errors smaller than one sensor code (:attr:`Context.code`, the default
  chain's A/D step), or inside the spread of the same preset over its sensor-noise seeds,
  is **no difference**: the rig could not see it, or the noise alone makes it;
- a claim whose evidence goes against it is **contradicted**;
- a check whose threshold cannot fail on the runs it judges (C7's absolute floor above the
  whole error it judges) is **not testable**, saying why;
- a bound that the law's projection enforces (C9 with an estimate clipped on a bound) holds
  **by construction**: it is reported as such, not as support.

A verdict across tunings (:func:`combine`): the same status in every tuning is the verdict,
else ``undecided``; it carries the spread of the claim's deciding figure
(:attr:`Finding.value`) over the tunings. The comparisons between laws (C4, C6, C8) are
also judged on the distributions of their runs (:func:`seed_verdict`: every tuned seed
with every sensor-noise seed; best and median, with a one-sided exact Mann-Whitney U
test), where a difference inside the spread that the noise seed alone makes is no
difference.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from orchestration.apps.study.define.chain import POSITION_RESOLUTION

MM = 1e-3
#: The laws the paper compares (Section 4.2): its claims name these three, whatever else
#: the controller registry holds.
PAPER_LAWS: tuple[str, ...] = ("asmc", "smc", "pid")

#: "mostly within 1 mm": at least this share of the samples after the transient.
MOSTLY = 0.90
#: "almost invariable": max |e| changes by at most this share of its no-load value ...
ALMOST_SAME_REL = 0.20
#: ... or by at most this much, whichever is larger (m).
ALMOST_SAME_ABS = 0.1 * MM
#: One A/D code of the default position sensor, m (0.29 m / 2^12), the smallest error
#: difference counted when a study names no sensor.
SENSOR_CODE = POSITION_RESOLUTION
#: A paper magnitude is reproduced when the simulated figure is within this factor of it
#: (either way).
MAGNITUDE_FACTOR = 2.0
#: Largest one-sided p-value of the seed-distribution rank test that decides a comparison.
P_DECIDE = 0.05

SUPPORTED, UNDECIDED, NOT_EVALUATED = "supported", "undecided", "not evaluated"
CONTRADICTED, NO_DIFFERENCE, NOT_TESTABLE, BY_CONSTRUCTION = (
    "contradicted", "no difference", "not testable", "holds by construction")

Table = Mapping[tuple[str, str], Mapping[str, float]]
Bounds = Mapping[str, tuple[float, float]]


@dataclass(frozen=True)
class Context:
    """What a check needs beside the table: the ASMC estimates' projection ``bounds``
    (``{phi: (min, max)}``) and the sensor ``code`` (m), below which a difference is none."""

    bounds: Bounds
    code: float = SENSOR_CODE


@dataclass(frozen=True)
class Finding:
    """What a check found: ``ok``, the reason with its numbers, and the deciding figure
    ``value`` in ``unit`` (what :func:`combine` spreads over the tunings). ``status``, when
    set, overrides ``ok`` (no difference, not testable, holds by construction)."""

    ok: bool
    reason: str
    value: float
    unit: str
    status: str | None = None


@dataclass(frozen=True)
class Verdict:
    """Outcome of one claim on one tuning: ``status`` is one of the statuses above;
    ``value``/``unit`` the deciding figure (None when not evaluated)."""

    claim_id: str
    status: str
    reason: str
    value: float | None = None
    unit: str = ""


@dataclass(frozen=True)
class Claim:
    """One statement of the paper, the check that decides it, and the condition under
    which it counts as supported (printed with every verdict); ``magnitude``, for a claim
    that states a size, whether one tuning's runs show the paper's size."""

    claim_id: str
    #: The claim in a few words, printed beside its id (``C1``) in the verdict printout.
    name: str
    quote: str
    test: str
    check: Callable[[Table, Context], Finding]
    condition: str
    magnitude: Callable[[Table], tuple[bool, str]] | None = None


def _mm(x: float) -> str:
    return f"{x / MM:.3f} mm"


def _c1(t: Table, ctx: Context) -> Finding:
    m = t[("no_load", "asmc")]
    f = m["frac_within_res_after_transient"]
    worst = _mm(m["max_abs_e_after_transient"])
    return Finding(f >= MOSTLY, f"{100 * f:.1f} % of samples within 1 mm (max |e| {worst})",
                   100 * f, "%")


def _c2(t: Table, ctx: Context) -> Finding:
    vals = {c: t[("no_load", c)]["max_abs_e_after_transient"] for c in PAPER_LAWS}
    worst = max(vals.values())
    return Finding(worst <= 3 * MM,
                   "max |e|: " + ", ".join(f"{c.upper()} {_mm(v)}" for c, v in vals.items()),
                   worst / MM, "mm")


def _c3(t: Table, ctx: Context) -> Finding:
    parts, ok, worst = [], True, 0.0
    for c in ("pid", "smc"):
        m = t[("no_load", c)]
        lo, hi = m["min_e_after_transient"], m["max_e_after_transient"]
        ok = ok and lo >= -2.6 * MM and hi <= 2.2 * MM
        worst = max(worst, -lo, hi)
        parts.append(f"{c.upper()} e in [{lo / MM:.3f}, {hi / MM:.3f}] mm")
    return Finding(ok, "; ".join(parts), worst / MM, "mm")


def _lower(d: float, code: float) -> str:
    """A difference a - b of errors (m): "lower" (below by more than a code), "higher"
    or "same" (within one code)."""
    return "lower" if d < -code else "higher" if d > code else "same"


def _c4(t: Table, ctx: Context) -> Finding:
    a = t[("no_load", "asmc")]
    others = {c: t[("no_load", c)] for c in ("smc", "pid")}
    rms = "rms_e_after_transient"
    keys = (rms, "max_abs_e_after_transient")
    sides = [_lower(a[k] - o[k], ctx.code) for o in others.values() for k in keys]
    best_other = min(o[rms] for o in others.values())
    ratio = a[rms] / best_other if best_other > 0 else float("inf")
    reason = (f"RMS e ASMC {_mm(a[rms])}, SMC {_mm(others['smc'][rms])}, "
              f"PID {_mm(others['pid'][rms])} (ASMC / best other = {ratio:.2f})")
    if all(s == "lower" for s in sides):
        return Finding(True, reason, ratio, "x")
    if "higher" in sides:
        return Finding(False, reason, ratio, "x")
    return Finding(False, reason + f"; every difference within one sensor code "
                   f"({_mm(ctx.code)})", ratio, "x", NO_DIFFERENCE)


def _c5(t: Table, ctx: Context) -> Finding:
    v = t[("spring", "pid")]["max_abs_e_after_transient"]
    return Finding(v > 3 * MM, f"PID max |e| with the spring {_mm(v)}", v / MM, "mm")


def _delta(t: Table, c: str) -> float:
    key = "max_abs_e_after_transient"
    return t[("spring", c)][key] - t[("no_load", c)][key]


def _c6(t: Table, ctx: Context) -> Finding:
    ds, dp = _delta(t, "smc"), _delta(t, "pid")
    reason = f"change of max |e|: SMC {ds / MM:+.3f} mm, PID {dp / MM:+.3f} mm"
    value = (abs(ds) - abs(dp)) / MM
    if dp < -ctx.code:
        return Finding(False, reason + "; PID's error fell with the spring, the opposite of "
                       "the change the claim measures SMC against", value, "mm")
    side = _lower(abs(ds) - max(dp, 0.0), ctx.code)
    if side == "same":
        return Finding(False, reason + f"; the changes differ by less than one sensor code "
                       f"({_mm(ctx.code)})", value, "mm", NO_DIFFERENCE)
    return Finding(side == "lower", reason, value, "mm")


def _c7(t: Table, ctx: Context) -> Finding:
    base = t[("no_load", "asmc")]["max_abs_e_after_transient"]
    d = _delta(t, "asmc")
    limit = max(ALMOST_SAME_REL * base, ALMOST_SAME_ABS)
    reason = f"change {d / MM:+.3f} mm against a limit of {limit / MM:.3f} mm"
    if ALMOST_SAME_ABS > base:
        return Finding(False, reason + f"; the {ALMOST_SAME_ABS / MM:.1f} mm floor exceeds "
                       f"ASMC's whole no-load max |e| ({_mm(base)}), so the test could not "
                       "fail on a change of that size", d / MM, "mm", NOT_TESTABLE)
    return Finding(abs(d) <= limit, reason, d / MM, "mm")


def _c8(t: Table, ctx: Context) -> Finding:
    vals = {c: t[("spring", c)]["max_abs_e_after_transient"] for c in PAPER_LAWS}
    margin = vals["asmc"] - min(vals["smc"], vals["pid"])
    sides = [_lower(vals["asmc"] - vals[c], ctx.code) for c in ("smc", "pid")]
    reason = "max |e| with the spring: " + ", ".join(
        f"{c.upper()} {_mm(v)}" for c, v in vals.items())
    if all(s == "lower" for s in sides):
        return Finding(True, reason, margin / MM, "mm")
    if "higher" in sides:
        return Finding(False, reason, margin / MM, "mm")
    return Finding(False, reason + f"; a difference within one sensor code ({_mm(ctx.code)})",
                   margin / MM, "mm", NO_DIFFERENCE)


def _c9(t: Table, ctx: Context) -> Finding:
    if not ctx.bounds:
        raise KeyError("estimate bounds")
    bad, clipped = [], []
    for exp in ("no_load", "spring"):
        m = t[(exp, "asmc")]
        for name, (lo, hi) in ctx.bounds.items():
            tol = 1e-9 * max(1.0, abs(lo), abs(hi))
            if m[f"{name}_min"] < lo - tol or m[f"{name}_max"] > hi + tol:
                bad.append(f"{name} in {exp} left [{lo:g}, {hi:g}]")
            share = m.get(f"{name}_at_bound", 0.0) or 0.0
            if share > 0.0:
                clipped.append((share, name, exp))
    if bad:
        return Finding(False, "; ".join(bad), float(len(bad)), "estimates outside")
    if clipped:
        share, name, exp = max(clipped)
        return Finding(False, "every estimate stayed within its bounds because the "
                       f"projection clipped it there: {name} sits on a bound "
                       f"{100 * share:.0f} % of the time ({exp})", 100 * share,
                       "% on a bound", BY_CONSTRUCTION)
    return Finding(True, "every estimate stayed within its bounds in both experiments "
                   "without the projection clipping it", 0.0, "% on a bound")


def _sized(v: float, paper: float) -> bool:
    return paper / MAGNITUDE_FACTOR <= v <= MAGNITUDE_FACTOR * paper


def _m_c1(t: Table) -> tuple[bool, str]:
    peak = t[("no_load", "asmc")]["max_abs_e_after_transient"]
    return _sized(peak, MM), f"ASMC max |e| {_mm(peak)} against the paper's about 1 mm"


def _m_c2(t: Table) -> tuple[bool, str]:
    worst = max(t[("no_load", c)]["max_abs_e_after_transient"] for c in PAPER_LAWS)
    return (_sized(worst, 3 * MM) and worst <= 3 * MM,
            f"largest max |e| {_mm(worst)} against the paper's up to 3 mm")


def _m_c3(t: Table) -> tuple[bool, str]:
    ranges = {c: (t[("no_load", c)]["min_e_after_transient"],
                  t[("no_load", c)]["max_e_after_transient"]) for c in ("pid", "smc")}
    ok = all(_sized(-lo, 2.6 * MM) and _sized(hi, 2.2 * MM) for lo, hi in ranges.values())
    return ok, ("e " + ", ".join(f"{c.upper()} [{lo / MM:.3f}, {hi / MM:.3f}] mm"
                                 for c, (lo, hi) in ranges.items())
                + " against the paper's [-2.6, 2.2] mm")


def _m_c5(t: Table) -> tuple[bool, str]:
    v = t[("spring", "pid")]["max_abs_e_after_transient"]
    return (v > 3 * MM and _sized(v, 3 * MM),
            f"PID max |e| {_mm(v)} against the paper's over 3 mm")


CLAIMS: tuple[Claim, ...] = (
    Claim("C1", "ASMC mostly within 1 mm",
          "The tracking error of ASMC is ... mostly within the measurement resolution "
          "of 1 mm (Figs. 3, 5b).",
          f"no load, after the transient: at least {100 * MOSTLY:.0f} % of samples with "
          "|e| <= 1 mm", _c1, f"share within 1 mm >= {100 * MOSTLY:.0f} %", _m_c1),
    Claim("C2", "every law within 3 mm",
          "The tracking errors of the piston rod is not more than 3 mm (Fig. 5b).",
          "no load, after the transient: max |e| <= 3 mm for all three controllers", _c2,
          "largest max |e| <= 3 mm", _m_c2),
    Claim("C3", "PID and SMC within -2.6 to 2.2 mm",
          "For PID and SMC, the numerical range of trajectory error is between "
          "-2.6 mm and 2.2 mm.",
          "no load, after the transient: -2.6 mm <= e <= 2.2 mm for PID and SMC", _c3,
          "-2.6 mm <= e <= 2.2 mm", _m_c3),
    Claim("C4", "ASMC the most accurate",
          "The tracking error of ASMC is relatively very small.",
          "no load, after the transient: ASMC has a smaller RMS e and a smaller max |e| "
          "than both SMC and PID, by more than one sensor code", _c4,
          "ASMC below both in RMS and max |e|"),
    Claim("C5", "PID over 3 mm with the spring",
          "The PID controller cannot handle such a disturbance well and a large "
          "tracking error over 3 mm is exhibited (Fig. 6).",
          "with the spring, after the transient: PID max |e| > 3 mm", _c5,
          "PID max |e| > 3 mm", _m_c5),
    Claim("C6", "SMC changes less than PID with the spring",
          "There are also some changes for SMC ... it does not change so much as the "
          "PID controller.",
          "|change of max |e| from no load to spring|: SMC < PID, with PID's error rising "
          "(a PID whose error falls with the spring contradicts it)", _c6,
          "|change| SMC - |change| PID < 0"),
    Claim("C7", "ASMC almost unchanged by the spring",
          "The tracking error of the proposed ASMC is almost invariable.",
          f"|change of ASMC max |e|| <= max({100 * ALMOST_SAME_REL:.0f} % of its no-load "
          f"value, {ALMOST_SAME_ABS / MM:.1f} mm); not testable when the floor exceeds ASMC's "
          "no-load max |e|", _c7,
          f"|change| <= max({100 * ALMOST_SAME_REL:.0f} % of no load, "
          f"{ALMOST_SAME_ABS / MM:.1f} mm)"),
    Claim("C8", "ASMC the best with the spring",
          "The dynamic behavior of the proposed controller is remaining better than "
          "the other two controllers (Fig. 6).",
          "with the spring, after the transient: ASMC max |e| < SMC and < PID, by more than "
          "one sensor code", _c8,
          "ASMC max |e| - best other < 0"),
    Claim("C9", "ASMC estimates within their bounds",
          "The uncertain parameters are dynamic adjusted in certain bounded values "
          "(Fig. 4).",
          "every ASMC estimate stays within its [min, max] bounds in both experiments, "
          "without the projection clipping it (clipped: holds by construction)", _c9,
          "no estimate outside its bounds or clipped on one"),
)


def evaluate_claims(table: Table, bounds: Bounds, code: float = SENSOR_CODE) -> list[Verdict]:
    """Verdict of every claim in :data:`CLAIMS` on one tuning's metrics table.

    ``bounds`` maps ``phi1_hat`` ... ``phi4_hat`` to the (min, max) the ASMC run used;
    ``code`` is the sensor code (m) below which a difference is none. A claim whose runs
    are missing from ``table`` is 'not evaluated', naming what is missing; a check that
    fails is 'contradicted' (the evidence goes against the claim).
    """
    ctx = Context(bounds, code)
    verdicts = []
    for claim in CLAIMS:
        try:
            f = claim.check(table, ctx)
        except KeyError as exc:
            verdicts.append(Verdict(claim.claim_id, NOT_EVALUATED, f"missing {exc}"))
            continue
        status = f.status or (SUPPORTED if f.ok else CONTRADICTED)
        verdicts.append(Verdict(claim.claim_id, status, f.reason, f.value, f.unit))
    return verdicts


def magnitude(claim: Claim, table: Table) -> tuple[bool, str] | None:
    """Whether one tuning's runs show the size the claim's quote states (within
    :data:`MAGNITUDE_FACTOR` of it), with the figures; None for a claim that states no
    size or whose runs are missing."""
    if claim.magnitude is None:
        return None
    try:
        return claim.magnitude(table)
    except KeyError:
        return None


@dataclass(frozen=True)
class Combined:
    """A claim's verdict across tunings: the status, how many tunings, how many
    supported it, and the spread (min, max) of its deciding figure."""

    claim_id: str
    status: str
    n: int
    n_supported: int
    spread: tuple[float, float] | None
    unit: str


def combine(verdicts: Sequence[Verdict]) -> Combined:
    """The one status every evaluated tuning gives, else undecided; none evaluated ->
    not evaluated."""
    evaluated = [v for v in verdicts if v.status != NOT_EVALUATED]
    cid = verdicts[0].claim_id if verdicts else ""
    if not evaluated:
        return Combined(cid, NOT_EVALUATED, 0, 0, None, "")
    n_ok = sum(v.status == SUPPORTED for v in evaluated)
    statuses = {v.status for v in evaluated}
    status = statuses.pop() if len(statuses) == 1 else UNDECIDED
    values = [v.value for v in evaluated if v.value is not None]
    spread = (min(values), max(values)) if values else None
    return Combined(cid, status, len(evaluated), n_ok, spread, evaluated[0].unit)


@dataclass(frozen=True)
class SeedComparison:
    """``a`` against ``b`` over their seeds (m): each one's best (lowest) and median, the
    one-sided exact Mann-Whitney U p-values of a lower than b and of b lower than a, and
    the status the rule of :func:`compare_seeds` gives."""

    best: tuple[float, float]
    median: tuple[float, float]
    p_lower: float
    p_higher: float
    status: str


def compare_seeds(a: Sequence[float], b: Sequence[float], code: float = SENSOR_CODE
                  ) -> SeedComparison:
    """Is ``a`` lower than ``b`` (errors of every seed of two laws, m)?

    The rule: *supported* when a's best and median are both lower than b's by more than
    ``code`` and the one-sided exact Mann-Whitney U test of a < b gives p <= :data:`P_DECIDE`;
    *contradicted* when the same holds with a and b swapped; *no difference* when both the
    bests and the medians differ by at most ``code``; else *undecided*. With three seeds a
    side the exact test reaches p = 0.05 only when every seed of one law is below every
    seed of the other.
    """
    import numpy as np
    from scipy.stats import mannwhitneyu

    av, bv = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    best = (float(av.min()), float(bv.min()))
    med = (float(np.median(av)), float(np.median(bv)))
    p_lo = float(mannwhitneyu(av, bv, alternative="less", method="exact").pvalue)
    p_hi = float(mannwhitneyu(av, bv, alternative="greater", method="exact").pvalue)
    db, dm = best[0] - best[1], med[0] - med[1]
    if db < -code and dm < -code and p_lo <= P_DECIDE:
        status = SUPPORTED
    elif db > code and dm > code and p_hi <= P_DECIDE:
        status = CONTRADICTED
    elif abs(db) <= code and abs(dm) <= code:
        status = NO_DIFFERENCE
    else:
        status = UNDECIDED
    return SeedComparison(best, med, p_lo, p_hi, status)


#: The comparisons judged on the seed distributions: claim -> (experiment, metric, law
#: compared, the laws it is compared against).
_SEED_RULES: dict[str, tuple[str, tuple[str, ...], str, tuple[str, ...]]] = {
    "C4": ("no_load", ("rms_e_after_transient", "max_abs_e_after_transient"), "asmc",
           ("smc", "pid")),
    "C8": ("spring", ("max_abs_e_after_transient",), "asmc", ("smc", "pid")),
}
_METRIC_NAMES = {"rms_e_after_transient": "RMS e", "max_abs_e_after_transient": "max |e|"}


def compared_laws(claim_id: str) -> tuple[str, ...]:
    """The laws a comparison claim's seed rule (:func:`seed_verdict`) reads, in both
    experiments: C4 and C8 the law compared and those it is compared against, C6 SMC and
    PID; () for a claim without a seed rule."""
    if claim_id in _SEED_RULES:
        _exp, _keys, law, others = _SEED_RULES[claim_id]
        return (law, *others)
    return ("smc", "pid") if claim_id == "C6" else ()


def _merge(statuses: Sequence[str]) -> str:
    if all(s == SUPPORTED for s in statuses):
        return SUPPORTED
    if CONTRADICTED in statuses:
        return CONTRADICTED
    if all(s == NO_DIFFERENCE for s in statuses):
        return NO_DIFFERENCE
    return UNDECIDED


def _cmp_text(name: str, la: str, lb: str, c: SeedComparison, n: tuple[int, int],
              floor: float, code: float) -> str:
    text = (f"{name} {la.upper()} best {_mm(c.best[0])}, median {_mm(c.median[0])} / "
            f"{lb.upper()} best {_mm(c.best[1])}, median {_mm(c.median[1])}, "
            f"p = {min(c.p_lower, c.p_higher):.2g} ({n[0]} vs {n[1]} runs)")
    if floor > code:
        text += f", noise-seed spread {_mm(floor)}"
    return text


def _groups(tables: Sequence[Table] | Sequence[Sequence[Table]]) -> list[list[Table]]:
    """The tables as one list per tuning (its noise seeds); a flat list: one seed each."""
    return [list(t) if not isinstance(t, Mapping) else [t] for t in tables]


def noise_spread(groups: Sequence[Sequence[Table]], value: Callable[[Table], float]
                 ) -> float:
    """The largest range (max - min) of ``value`` over the noise seeds of one tuning (0
    with one noise seed per tuning)."""
    out = 0.0
    for g in groups:
        if len(g) > 1:
            vals = [value(t) for t in g]
            out = max(out, max(vals) - min(vals))
    return out


def seed_verdict(claim_id: str, tables: Sequence[Table] | Sequence[Sequence[Table]],
                 code: float = SENSOR_CODE) -> tuple[str, str] | None:
    """A comparison claim (C4, C6, C8) judged on the distributions of its runs
    (:func:`compare_seeds` for every pair of laws it compares): ``tables`` holds one table
    per tuning, or per tuning the list of its tables, one per sensor-noise seed; every
    table is one run of each law, no run of one law paired with a run of another. The
    smallest difference counted is the larger of one sensor ``code`` and the laws'
    noise-seed spread (:func:`noise_spread`): a difference inside the spread the noise
    seed alone makes is **no difference**. Returns (status, figures); None for another
    claim, fewer than two tables, or missing runs."""
    groups = _groups(tables)
    flat = [t for g in groups for t in g]
    if len(flat) < 2 or claim_id not in (*_SEED_RULES, "C6"):
        return None
    try:
        if claim_id == "C6":
            def ds_of(t: Table) -> float:
                return abs(_delta(t, "smc"))

            def dp_of(t: Table) -> float:
                return max(_delta(t, "pid"), 0.0)

            floor = max(code, noise_spread(groups, ds_of), noise_spread(groups, dp_of))
            ds = [ds_of(t) for t in flat]
            dp = [_delta(t, "pid") for t in flat]
            c = compare_seeds(ds, [max(d, 0.0) for d in dp], floor)
            text = _cmp_text("|change| of max |e|", "smc", "pid", c, (len(ds), len(dp)),
                             floor, code)
            median_dp = float(sorted(dp)[len(dp) // 2])
            if median_dp < -floor:
                return CONTRADICTED, (f"PID's median change of max |e| {median_dp / MM:+.3f} "
                                      f"mm: its error fell with the spring; {text}")
            return c.status, text
        exp, keys, law, others = _SEED_RULES[claim_id]
        parts, statuses = [], []
        for k in keys:
            for o in others:
                floor = max(code, *(noise_spread(groups, lambda t, x=x, k=k: t[(exp, x)][k])
                                    for x in (law, o)))
                a = [t[(exp, law)][k] for t in flat]
                b = [t[(exp, o)][k] for t in flat]
                c = compare_seeds(a, b, floor)
                statuses.append(c.status)
                parts.append(_cmp_text(_METRIC_NAMES[k], law, o, c, (len(a), len(b)), floor,
                                       code))
        return _merge(statuses), "; ".join(parts)
    except KeyError:
        return None
