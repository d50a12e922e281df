"""What the varied runs show (:mod:`orchestration.apps.study.define.variations`): claims C5
and C6 judged again on each load case, and each sensitivity case against the nominal run.

Every function reads the results (:class:`~.index.Index`) alone; a run that is missing
gives None, never a made-up figure.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.runs import RunLabel
from orchestration.apps.study.define.variations import (
    NOISE_REPEATED_GROUPS,
    is_noise_repeat,
    noise_variant,
)
from orchestration.apps.study.judge.claims import evaluate_claims
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.judge.oscillation import STABLE

#: The claims judged again on every load case, with the runs each one reads.
LOAD_CLAIMS: tuple[str, ...] = ("C5", "C6")
CLAIM_RUNS: dict[str, tuple[tuple[str, str], ...]] = {
    "C5": (("spring", "pid"),),
    "C6": tuple((exp, c) for exp in EXPERIMENTS for c in ("smc", "pid")),
}
#: The status of a load-case claim whose runs are not all stable.
UNSTABLE = "not judged (runs not stable)"


def cases(ix: Index, kind: str, ps: str) -> list[Mapping[str, Any]]:
    """The ``kind`` (``load`` or ``sensitivity``) cases of a plant set, as run."""
    return list(ix.manifest.get(f"{kind}_cases", {}).get(ps, []))


def case_rows(ix: Index, ps: str, case: Mapping[str, Any]) -> dict[tuple[str, str], Mapping]:
    """The rows of a load case: every law's representative preset, each experiment from
    the case's run where the case has one, else from the main run."""
    out = {}
    for exp in EXPERIMENTS:
        for c in CONTROLLERS:
            t = ix.representative(ps, c)
            group, variant = (("load", case["name"]) if exp in case["experiments"]
                              else ("main", ""))
            r = ix.get(group, ps, exp, c, t, variant)
            if r is not None:
                out[(exp, c)] = r
    return out


def case_table(ix: Index, ps: str, case: Mapping[str, Any]) -> dict[tuple[str, str], Mapping]:
    """The claim table of a load case (:func:`case_rows`' metrics, failed runs left out)."""
    return {k: r["metrics"] for k, r in case_rows(ix, ps, case).items()
            if r["metrics"] is not None}


def load_verdicts(ix: Index, ps: str, code: float, bounds: Mapping[str, tuple[float, float]]
                  ) -> list[dict[str, Any]]:
    """Per load case of the set (after the nominal plant, the main runs): its table, the
    verdicts of :data:`LOAD_CLAIMS` on it, the status of every run that is not stable
    (``{(experiment, law): status}``), and each claim's ``status``: its verdict, or
    :data:`UNSTABLE` when a run it reads (:data:`CLAIM_RUNS`) is not stable (a claim met
    by a loop that lost stability is no evidence for it)."""
    nominal = {"name": "nominal", "title": "the plant set as it is", "experiments": []}
    out = []
    for case in [nominal, *cases(ix, "load", ps)]:
        rows = case_rows(ix, ps, case)
        table = case_table(ix, ps, case)
        verdicts = {v.claim_id: v for v in evaluate_claims(table, bounds, code)
                    if v.claim_id in LOAD_CLAIMS}
        unstable = {k: r["status"] for k, r in rows.items() if r["status"] != STABLE}
        status = {cid: (UNSTABLE if any(k in unstable for k in CLAIM_RUNS[cid])
                        else v.status) for cid, v in verdicts.items()}
        out.append({"case": case, "table": table, "verdicts": verdicts, "status": status,
                    "unstable": unstable})
    return out


def sensitivity_rows(ix: Index, ps: str) -> list[dict[str, Any]]:
    """Per sensitivity case and law: the case's row and the nominal (main) row of the
    law's representative preset, without load."""
    out = []
    for case in cases(ix, "sensitivity", ps):
        for c in CONTROLLERS:
            t = ix.representative(ps, c)
            out.append({"case": case, "controller": c, "tuning": t,
                        "row": ix.get("sensitivity", ps, "no_load", c, t, case["name"]),
                        "nominal": ix.get("main", ps, "no_load", c, t)})
    return out


def noise_spread_rows(ix: Index, ps: str, key: str = "rms_e_after_transient"
                      ) -> list[dict[str, Any]]:
    """Per law, experiment and tuned seed: ``key`` over the noise seeds (min, max)."""
    out = []
    for exp in EXPERIMENTS:
        for c in CONTROLLERS:
            for t in ix.seeds(ps):
                vals = ix.noise_values(ps, exp, c, key, t)
                if vals:
                    out.append({"experiment": exp, "controller": c, "tuning": t,
                                "n": len(vals), "min": min(vals), "max": max(vals)})
    return out


def repeat_spread_rows(ix: Index, ps: str, key: str = "max_abs_e_after_transient"
                       ) -> list[dict[str, Any]]:
    """Per group of :data:`~..define.variations.NOISE_REPEATED_GROUPS`: how many of its
    runs on the set were repeated with the later noise seeds, the largest range of ``key``
    over one run's noise seeds (with that run's label), and the runs whose stability class
    differs between noise seeds (``[(label, [status per seed])]``)."""
    out = []
    seeds = ix.noise_seeds()
    for group in NOISE_REPEATED_GROUPS:
        n, worst, changed = 0, None, []
        for row in ix.results["runs"]:
            if row["group"] != group or row["plant_set"] != ps:
                continue
            label = RunLabel.of_row(row)
            if is_noise_repeat(label):
                continue
            repeats = [ix.rows.get(label.with_(variant=noise_variant(label.variant, k)))
                       for k in seeds[1:]]
            if any(r is None for r in repeats):
                continue
            n += 1
            runs = [row, *repeats]
            statuses = [r["status"] for r in runs]
            if len(set(statuses)) > 1:
                changed.append((label, statuses))
            vals = [r["metrics"][key] for r in runs if r["metrics"] is not None]
            if len(vals) == len(runs):
                spread = max(vals) - min(vals)
                if worst is None or spread > worst[0]:
                    worst = (spread, label, min(vals))
        if n:
            out.append({"group": group, "runs": n, "worst": worst, "changed": changed})
    return out
