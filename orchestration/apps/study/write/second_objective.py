"""The report's verdicts under the second objective: the study's claims judged again on
study runs of the ``rms_*`` presets (group ``rms``: both experiments, every sensor-noise
seed), with the same claim rules and the same seed statistics as the main comparison.

A preset whose search found no stable candidate
(:data:`~orchestration.apps.study.judge.convergence.NO_STABLE`) is not run; the section
names it, and a claim that reads its law is not judged on that set.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from orchestration.apps.study.define.experiments import CONTROLLERS
from orchestration.apps.study.judge.claims import CLAIMS, NOT_EVALUATED, Claim
from orchestration.apps.study.judge.convergence import NO_STABLE, record_convergence
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.write.markdown import table

#: The claim's status over the seeds of a group: (plant set, group, claim) -> status.
StatusOf = Callable[[str, str, Claim], str]


def _presets(ix: Index, ps: str) -> list[tuple[str, str, Mapping[str, Any]]]:
    """(law, seed label, entry) of every second-objective preset of a set."""
    second = ix.manifest.get("second_objective") or {}
    return [(c, t, p) for c in CONTROLLERS
            for t, p in sorted(second.get(ps, {}).get(c, {}).items(),
                               key=lambda kv: int(kv[0][1:]))]


def no_stable(ix: Index, ps: str) -> list[tuple[str, str]]:
    """(law, preset name) of every second-objective preset of a set whose search found no
    stable candidate."""
    return [(c, p["name"]) for c, _t, p in _presets(ix, ps)
            if (record_convergence(p["record"]) or {}).get("verdict") == NO_STABLE]


def holds_cell(main: str, rms: str) -> str:
    """Whether a verdict holds under the second objective."""
    if rms == NOT_EVALUATED:
        return "not judged"
    return "holds" if rms == main else "**changes**"


def verdict_rows(ix: Index, status_of: StatusOf) -> list[list[str]]:
    """Per claim: for every plant set, its status under the study's objective (tuned
    presets) and under the second objective (``rms`` runs), and whether it holds."""
    rows = []
    for claim in CLAIMS:
        row = [claim.claim_id, claim.name]
        for ps in ix.plant_sets:
            main = status_of(ps, "main", claim)
            rms = status_of(ps, "rms", claim) if ix.group_seeds(ps, "rms") else NOT_EVALUATED
            row += [main, rms, holds_cell(main, rms)]
        rows.append(row)
    return rows


def _runs_line(ix: Index, ps: str) -> str:
    seeds = ix.group_seeds(ps, "rms")
    noise = ", ".join(str(k) for k in ix.noise_seeds())
    ran = [p["name"] for c, t, p in _presets(ix, ps) if t in seeds
           and ix.get("rms", ps, "no_load", c, t) is not None]
    n = sum(1 for r in ix.results["runs"] if r["group"] == "rms" and r["plant_set"] == ps)
    text = (f"- `{ps}`: " + (", ".join(ran) if ran else "no preset run")
            + (f", each in both experiments with sensor-noise seeds {noise} "
               f"(group `rms`, {n} runs)" if ran else "") + ".")
    bad = no_stable(ix, ps)
    if bad:
        text += (" **No stable candidate** in the search of "
                 + ", ".join(f"{c.upper()} ({name})" for c, name in bad)
                 + ": every candidate it tried had an unstable run, so that preset is not "
                 "run and a claim that reads its law is not judged here.")
    return text


def section(ix: Index, status_of: StatusOf) -> list[str]:
    """The section (empty when no second-objective preset exists)."""
    if not any(_presets(ix, ps) for ps in ix.plant_sets):
        return []
    head = ["claim", "in short"]
    for ps in ix.plant_sets:
        head += [f"{ps}: study objective", f"{ps}: pure RMS", f"{ps}: verdict"]
    return ["### Verdicts under the second objective", "",
            "Every claim judged again on study runs of the presets tuned for pure RMS "
            "(the same claim rules, the same seed statistics and the same smallest "
            "difference as \"Verdicts\": per seed for a claim that states a bound, on the "
            "distributions over tuned seeds x noise seeds for C4, C6 and C8), beside its "
            "verdict under the study's objective. \"holds\": the same status under both "
            "objectives; \"not judged\": a law the claim reads has no stable preset of "
            "the second objective on that set. The runs:", "",
            *(_runs_line(ix, ps) for ps in ix.plant_sets), "",
            *table(head, verdict_rows(ix, status_of)), ""]
