"""The paper-conditions experiment: which plant and gain conditions give the paper's
magnitudes, and whether they are physically plausible.

The paper's magnitudes (Section 4.2), as targets on the ``conditions`` runs
(:mod:`orchestration.apps.study.define.plan`: PID gains x f and SMC's reaching and
switching gains x f for f in :data:`~orchestration.apps.study.define.plan.CONDITION_FACTORS`,
ASMC as tuned, each with the default sensor and with the paper's stated 1 mm resolution;
and SMC's sliding-surface lambda x f for f in
:data:`~orchestration.apps.study.define.plan.SURFACE_FACTORS`, default sensor):

- ``T1``: PID and SMC without load "between -2.6 mm and 2.2 mm", read as *about* that
  size: every e after the transient within :data:`SLACK` times those bounds, and a peak
  |e| of at least :data:`PEAK_SHARE` of 2.6 mm;
- ``T2``: PID with the spring "over 3 mm";
- ``T3``: ASMC without load "mostly within 1 mm" (the share of claim C1).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from orchestration.apps.study.define.plan import (
    CONDITION_CHAINS,
    CONDITION_FACTORS,
    SURFACE_FACTORS,
)
from orchestration.apps.study.judge.claims import MOSTLY, PAPER_LAWS
from orchestration.apps.study.judge.index import Index

MM = 1e-3
PAPER_LOW, PAPER_HIGH = -2.6 * MM, 2.2 * MM
SLACK = 1.25
PEAK_SHARE = 0.5
PID_SPRING = 3.0 * MM

TARGETS = {
    "T1": f"PID and SMC, no load: e within {SLACK:g} x [-2.6, 2.2] mm with a peak |e| of at "
          f"least {PEAK_SHARE * 2.6:.2g} mm",
    "T2": "PID with the spring: max |e| > 3 mm",
    "T3": f"ASMC, no load: at least {100 * MOSTLY:.0f} % of samples within 1 mm",
}


def paper_range(m: Mapping[str, float] | None) -> bool | None:
    """T1 for one run's metrics (None: the run failed)."""
    if m is None:
        return None
    lo, hi = m["min_e_after_transient"], m["max_e_after_transient"]
    peak = max(-lo, hi)
    return lo >= SLACK * PAPER_LOW and hi <= SLACK * PAPER_HIGH and peak >= PEAK_SHARE * 2.6 * MM


def shortfall(m0: Mapping[str, float] | None, m1: Mapping[str, float] | None
              ) -> float | None:
    """How far a PID run pair (no load ``m0``, spring ``m1``) is from meeting T1 and T2
    together, m: the sum of every bound it misses by (0: both met; None: a run failed)."""
    if m0 is None or m1 is None:
        return None
    lo, hi = m0["min_e_after_transient"], m0["max_e_after_transient"]
    peak = max(-lo, hi)
    return (max(0.0, SLACK * PAPER_LOW - lo) + max(0.0, hi - SLACK * PAPER_HIGH)
            + max(0.0, PEAK_SHARE * 2.6 * MM - peak)
            + max(0.0, PID_SPRING - m1["max_abs_e_after_transient"]))


def _row(ix: Index, ps: str, c: str, variant: str, exp: str) -> Mapping | None:
    return ix.get("conditions", ps, exp, c, ix.representative(ps, c), variant)


def _metrics(ix: Index, ps: str, exp: str, c: str, chain: str, f: float) -> Mapping | None:
    r = _row(ix, ps, c, f"{chain} x{f:g}", exp)
    return None if r is None else r["metrics"]


def surface_rows(ix: Index, ps: str) -> list[dict[str, Any]]:
    """The SMC with its sliding surface slowed (lambda x f, default sensor): per factor,
    the status and max |e| of both experiments (empty: not run)."""
    out = []
    for f in SURFACE_FACTORS:
        rows = {exp: _row(ix, ps, "smc", f"default lambda x{f:g}", exp)
                for exp in ("no_load", "spring")}
        if all(r is None for r in rows.values()):
            continue
        out.append({"factor": f, **{exp: r for exp, r in rows.items()}})
    return out


def evaluate(ix: Index, ps: str) -> list[dict[str, Any]]:
    """One row per (sensor, law, factor): the run's figures and which targets it meets
    (none when the study ran no ``conditions`` runs on the set)."""
    if not any(r["group"] == "conditions" and r["plant_set"] == ps
               for r in ix.results["runs"]):
        return []
    out = []
    for chain in CONDITION_CHAINS:
        for c in PAPER_LAWS:
            factors = (1.0,) if c == "asmc" else CONDITION_FACTORS
            for f in factors:
                m0 = _metrics(ix, ps, "no_load", c, chain, f)
                m1 = _metrics(ix, ps, "spring", c, chain, f)
                row = {"chain": chain, "controller": c, "factor": f, "no_load": m0,
                       "spring": m1, "targets": {}}
                if c in ("pid", "smc"):
                    row["targets"]["T1"] = paper_range(m0)
                if c == "pid":
                    row["targets"]["T2"] = (None if m1 is None
                                            else m1["max_abs_e_after_transient"] > PID_SPRING)
                    row["shortfall"] = shortfall(m0, m1)
                if c == "asmc":
                    row["targets"]["T3"] = (None if m0 is None
                                            else m0["frac_within_res_after_transient"] >= MOSTLY)
                out.append(row)
    return out


def closest(rows: list[dict[str, Any]], chain: str) -> dict[str, Any] | None:
    """The PID row of ``chain`` with the smallest :func:`shortfall` (None: no PID row)."""
    sel = [r for r in rows if r["chain"] == chain and r["controller"] == "pid"
           and r.get("shortfall") is not None]
    return min(sel, key=lambda r: (r["shortfall"], -r["factor"])) if sel else None


def reproducing(rows: list[dict[str, Any]]) -> dict[str, dict[str, list[float]]]:
    """Per sensor: the factors of PID that meet T1 and T2, of SMC that meet T1, and
    whether ASMC meets T3 (``[1.0]`` or ``[]``)."""
    out: dict[str, dict[str, list[float]]] = {}
    for chain in CONDITION_CHAINS:
        sel = [r for r in rows if r["chain"] == chain]
        out[chain] = {
            "pid": [r["factor"] for r in sel if r["controller"] == "pid"
                    and r["targets"].get("T1") and r["targets"].get("T2")],
            "pid_T1": [r["factor"] for r in sel if r["controller"] == "pid"
                       and r["targets"].get("T1")],
            "smc": [r["factor"] for r in sel if r["controller"] == "smc"
                    and r["targets"].get("T1")],
            "asmc": [r["factor"] for r in sel if r["controller"] == "asmc"
                     and r["targets"].get("T3")],
        }
    return out
