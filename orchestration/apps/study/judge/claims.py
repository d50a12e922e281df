"""The paper's Section 4.2 claims as checkable statements, and their verdicts.

Each claim quotes the paper, states the test this reproduction applies (with its
thresholds, chosen before the runs and written here), and is evaluated on one *tuning*'s
metrics table: ``table[(experiment, controller)]`` is the dictionary of
:func:`orchestration.apps.study.judge.metrics.compute_run_metrics` (SI units), with experiments
``no_load`` / ``spring`` and controllers ``asmc`` / ``smc`` / ``pid``. Errors are judged
after the transient (``*_after`` keys), as the paper's figures are read.

A verdict across tunings (:func:`combine`): ``supported`` or ``not supported`` only if
every tuning (each seed's presets) agrees, else ``undecided``; it carries the spread of
the claim's deciding figure (:attr:`Finding.value`) over the tunings.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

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

SUPPORTED, NOT_SUPPORTED, UNDECIDED, NOT_EVALUATED = (
    "supported", "not supported", "undecided", "not evaluated")

Table = Mapping[tuple[str, str], Mapping[str, float]]
Bounds = Mapping[str, tuple[float, float]]


@dataclass(frozen=True)
class Finding:
    """What a check found: ``ok``, the reason with its numbers, and the deciding figure
    ``value`` in ``unit`` (what :func:`combine` spreads over the tunings)."""

    ok: bool
    reason: str
    value: float
    unit: str


@dataclass(frozen=True)
class Verdict:
    """Outcome of one claim on one tuning: ``status`` is 'supported', 'not supported' or
    'not evaluated'; ``value``/``unit`` the deciding figure (None when not evaluated)."""

    claim_id: str
    status: str
    reason: str
    value: float | None = None
    unit: str = ""


@dataclass(frozen=True)
class Claim:
    """One statement of the paper, the check that decides it, and the condition under
    which it counts as supported (printed with every verdict)."""

    claim_id: str
    #: The claim in a few words, printed beside its id (``C1``) in the verdict printout.
    name: str
    quote: str
    test: str
    check: Callable[[Table, Bounds], Finding]
    condition: str


def _mm(x: float) -> str:
    return f"{x / MM:.3f} mm"


def _c1(t: Table, b: Bounds) -> Finding:
    m = t[("no_load", "asmc")]
    f = m["frac_within_res_after_transient"]
    worst = _mm(m["max_abs_e_after_transient"])
    return Finding(f >= MOSTLY, f"{100 * f:.1f} % of samples within 1 mm (max |e| {worst})",
                   100 * f, "%")


def _c2(t: Table, b: Bounds) -> Finding:
    vals = {c: t[("no_load", c)]["max_abs_e_after_transient"] for c in PAPER_LAWS}
    worst = max(vals.values())
    return Finding(worst <= 3 * MM,
                   "max |e|: " + ", ".join(f"{c.upper()} {_mm(v)}" for c, v in vals.items()),
                   worst / MM, "mm")


def _c3(t: Table, b: Bounds) -> Finding:
    parts, ok, worst = [], True, 0.0
    for c in ("pid", "smc"):
        m = t[("no_load", c)]
        lo, hi = m["min_e_after_transient"], m["max_e_after_transient"]
        ok = ok and lo >= -2.6 * MM and hi <= 2.2 * MM
        worst = max(worst, -lo, hi)
        parts.append(f"{c.upper()} e in [{lo / MM:.3f}, {hi / MM:.3f}] mm")
    return Finding(ok, "; ".join(parts), worst / MM, "mm")


def _c4(t: Table, b: Bounds) -> Finding:
    a = t[("no_load", "asmc")]
    others = [t[("no_load", c)] for c in ("smc", "pid")]
    rms = "rms_e_after_transient"
    ok = all(a[k] < o[k] for o in others for k in (rms, "max_abs_e_after_transient"))
    best_other = min(o[rms] for o in others)
    ratio = a[rms] / best_other if best_other > 0 else float("inf")
    return Finding(ok, (
        f"RMS e ASMC {_mm(a[rms])}, SMC {_mm(others[0][rms])}, "
        f"PID {_mm(others[1][rms])} (ASMC / best other = {ratio:.2f})"),
        ratio, "x")


def _c5(t: Table, b: Bounds) -> Finding:
    v = t[("spring", "pid")]["max_abs_e_after_transient"]
    return Finding(v > 3 * MM, f"PID max |e| with the spring {_mm(v)}", v / MM, "mm")


def _delta(t: Table, c: str) -> float:
    key = "max_abs_e_after_transient"
    return t[("spring", c)][key] - t[("no_load", c)][key]


def _c6(t: Table, b: Bounds) -> Finding:
    ds, dp = _delta(t, "smc"), _delta(t, "pid")
    return Finding(abs(ds) < abs(dp),
                   f"change of max |e|: SMC {ds / MM:+.3f} mm, PID {dp / MM:+.3f} mm",
                   (abs(ds) - abs(dp)) / MM, "mm")


def _c7(t: Table, b: Bounds) -> Finding:
    base = t[("no_load", "asmc")]["max_abs_e_after_transient"]
    d = _delta(t, "asmc")
    limit = max(ALMOST_SAME_REL * base, ALMOST_SAME_ABS)
    return Finding(abs(d) <= limit,
                   f"change {d / MM:+.3f} mm against a limit of {limit / MM:.3f} mm",
                   d / MM, "mm")


def _c8(t: Table, b: Bounds) -> Finding:
    vals = {c: t[("spring", c)]["max_abs_e_after_transient"] for c in PAPER_LAWS}
    ok = vals["asmc"] < vals["smc"] and vals["asmc"] < vals["pid"]
    margin = vals["asmc"] - min(vals["smc"], vals["pid"])
    return Finding(ok, "max |e| with the spring: " + ", ".join(
        f"{c.upper()} {_mm(v)}" for c, v in vals.items()), margin / MM, "mm")


def _c9(t: Table, b: Bounds) -> Finding:
    if not b:
        raise KeyError("estimate bounds")
    bad = []
    for exp in ("no_load", "spring"):
        m = t[(exp, "asmc")]
        for name, (lo, hi) in b.items():
            tol = 1e-9 * max(1.0, abs(lo), abs(hi))
            if m[f"{name}_min"] < lo - tol or m[f"{name}_max"] > hi + tol:
                bad.append(f"{name} in {exp} left [{lo:g}, {hi:g}]")
    if bad:
        return Finding(False, "; ".join(bad), float(len(bad)), "estimates outside")
    return Finding(True, "every estimate stayed within its bounds in both experiments", 0.0,
                   "estimates outside")


CLAIMS: tuple[Claim, ...] = (
    Claim("C1", "ASMC mostly within 1 mm",
          "The tracking error of ASMC is ... mostly within the measurement resolution "
          "of 1 mm (Figs. 3, 5b).",
          f"no load, after the transient: at least {100 * MOSTLY:.0f} % of samples with "
          "|e| <= 1 mm", _c1, f"share within 1 mm >= {100 * MOSTLY:.0f} %"),
    Claim("C2", "every law within 3 mm",
          "The tracking errors of the piston rod is not more than 3 mm (Fig. 5b).",
          "no load, after the transient: max |e| <= 3 mm for all three controllers", _c2,
          "largest max |e| <= 3 mm"),
    Claim("C3", "PID and SMC within -2.6 to 2.2 mm",
          "For PID and SMC, the numerical range of trajectory error is between "
          "-2.6 mm and 2.2 mm.",
          "no load, after the transient: -2.6 mm <= e <= 2.2 mm for PID and SMC", _c3,
          "-2.6 mm <= e <= 2.2 mm"),
    Claim("C4", "ASMC the most accurate",
          "The tracking error of ASMC is relatively very small.",
          "no load, after the transient: ASMC has a smaller RMS e and a smaller max |e| "
          "than both SMC and PID", _c4, "ASMC below both in RMS and max |e|"),
    Claim("C5", "PID over 3 mm with the spring",
          "The PID controller cannot handle such a disturbance well and a large "
          "tracking error over 3 mm is exhibited (Fig. 6).",
          "with the spring, after the transient: PID max |e| > 3 mm", _c5,
          "PID max |e| > 3 mm"),
    Claim("C6", "SMC changes less than PID with the spring",
          "There are also some changes for SMC ... it does not change so much as the "
          "PID controller.",
          "|change of max |e| from no load to spring|: SMC < PID", _c6,
          "|change| SMC - |change| PID < 0"),
    Claim("C7", "ASMC almost unchanged by the spring",
          "The tracking error of the proposed ASMC is almost invariable.",
          f"|change of ASMC max |e|| <= max({100 * ALMOST_SAME_REL:.0f} % of its no-load "
          f"value, {ALMOST_SAME_ABS / MM:.1f} mm)", _c7,
          f"|change| <= max({100 * ALMOST_SAME_REL:.0f} % of no load, "
          f"{ALMOST_SAME_ABS / MM:.1f} mm)"),
    Claim("C8", "ASMC the best with the spring",
          "The dynamic behavior of the proposed controller is remaining better than "
          "the other two controllers (Fig. 6).",
          "with the spring, after the transient: ASMC max |e| < SMC and < PID", _c8,
          "ASMC max |e| - best other < 0"),
    Claim("C9", "ASMC estimates within their bounds",
          "The uncertain parameters are dynamic adjusted in certain bounded values "
          "(Fig. 4).",
          "every ASMC estimate stays within its [min, max] bounds in both experiments", _c9,
          "no estimate outside its bounds"),
)


def evaluate_claims(table: Table, bounds: Bounds) -> list[Verdict]:
    """Verdict of every claim in :data:`CLAIMS` on one tuning's metrics table.

    ``bounds`` maps ``phi1_hat`` ... ``phi4_hat`` to the (min, max) the ASMC run used. A
    claim whose runs are missing from ``table`` is 'not evaluated', naming what is missing.
    """
    verdicts = []
    for claim in CLAIMS:
        try:
            f = claim.check(table, bounds)
        except KeyError as exc:
            verdicts.append(Verdict(claim.claim_id, NOT_EVALUATED, f"missing {exc}"))
            continue
        verdicts.append(Verdict(claim.claim_id, SUPPORTED if f.ok else NOT_SUPPORTED,
                                f.reason, f.value, f.unit))
    return verdicts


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
    """All supported -> supported; all not supported -> not supported; a mix ->
    undecided; none evaluated -> not evaluated."""
    evaluated = [v for v in verdicts if v.status != NOT_EVALUATED]
    cid = verdicts[0].claim_id if verdicts else ""
    if not evaluated:
        return Combined(cid, NOT_EVALUATED, 0, 0, None, "")
    n_ok = sum(v.status == SUPPORTED for v in evaluated)
    status = (SUPPORTED if n_ok == len(evaluated) else
              NOT_SUPPORTED if n_ok == 0 else UNDECIDED)
    values = [v.value for v in evaluated if v.value is not None]
    spread = (min(values), max(values)) if values else None
    return Combined(cid, status, len(evaluated), n_ok, spread, evaluated[0].unit)
