"""Read access to a study's results: every run row by its label, and what the report
derives from several rows (a preset's robust evaluation, a claim table per tuning).

A row is ``{group, plant_set, experiment, controller, tuning, variant, status, metrics,
cost}`` (see :class:`~orchestration.apps.study.define.runs.RunLabel`); metrics are SI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.plants import GAIN_CHECK_CASES
from orchestration.apps.study.define.runs import RunLabel
from orchestration.apps.study.judge.cost import FAILED_COST, W_VIOLATION
from orchestration.apps.study.judge.oscillation import DIVERGED_STATUS, FAILED, LIMIT_CYCLE

Row = Mapping[str, Any]
BAD = (FAILED, DIVERGED_STATUS, LIMIT_CYCLE)


class Index:
    """The rows of ``results["runs"]`` by their :class:`RunLabel`."""

    def __init__(self, results: Mapping[str, Any]):
        self.results = results
        self.manifest = results["manifest"]
        self.rows: dict[RunLabel, Row] = {RunLabel.of_row(r): r for r in results["runs"]}

    def get(self, group: str, ps: str, exp: str, c: str, tuning: str, variant: str = ""
            ) -> Row | None:
        """The row of label (group, ps, exp, c, tuning, variant), or None."""
        return self.rows.get(RunLabel(group, ps, exp, c, tuning, variant))

    def metric(self, group: str, ps: str, exp: str, c: str, tuning: str, key: str,
               variant: str = "") -> float | None:
        """One metric of a row (None: no row, or the run failed)."""
        r = self.get(group, ps, exp, c, tuning, variant)
        if r is None or r["metrics"] is None:
            return None
        v = r["metrics"].get(key)
        return None if v is None else float(v)

    @property
    def plant_sets(self) -> list[str]:
        """The study's plant sets, in order."""
        return list(self.manifest["plant_sets"])

    def tunings(self, ps: str) -> list[str]:
        """``s<seed>`` of every tuning of the set with runs of all laws, then ``default``."""
        seen = {r["tuning"] for r in self.results["runs"]
                if r["group"] == "main" and r["plant_set"] == ps}
        seeds = sorted((t for t in seen if t != "default"), key=lambda t: int(t[1:]))
        return seeds + (["default"] if "default" in seen else [])

    def seeds(self, ps: str) -> list[str]:
        """The tuned ``s<seed>`` labels of a set."""
        return [t for t in self.tunings(ps) if t != "default"]

    def representative(self, ps: str, c: str) -> str:
        """``s<seed>`` of the law's representative preset (lowest robust cost)."""
        return f"s{self.manifest['representative'][ps][c]}"

    def table(self, group: str, ps: str, tuning: str, variant: str = ""
              ) -> dict[tuple[str, str], Mapping]:
        """The claim table of one tuning: ``{(experiment, law): metrics}``."""
        out = {}
        for exp in EXPERIMENTS:
            for c in CONTROLLERS:
                r = self.get(group, ps, exp, c, tuning, variant)
                if r is not None and r["metrics"] is not None:
                    out[(exp, c)] = r["metrics"]
        return out

    def noise_seeds(self) -> list[int]:
        """The sensor-noise seeds of the study (the first is every main run's)."""
        return [int(k) for k in self.manifest.get("noise_seeds", [1])]

    def group_seeds(self, ps: str, group: str) -> list[str]:
        """The tuned ``s<seed>`` labels with runs of ``group`` (variant empty) on a set."""
        seen = {r["tuning"] for r in self.results["runs"]
                if r["group"] == group and r["plant_set"] == ps and not r.get("variant")}
        return sorted((t for t in seen if t != "default"), key=lambda t: int(t[1:]))

    def noise_tables(self, ps: str, tuning: str, group: str = "main"
                     ) -> list[dict[tuple[str, str], Mapping]]:
        """The claim tables of one tuning, one per noise seed: the ``group`` runs (the
        first seed), then the runs of every other seed that has rows: the ``noise`` runs
        for ``main``, the ``group`` runs of variant ``noise <seed>`` for any other group
        (``rms``, the presets of the second objective)."""
        out = [self.table(group, ps, tuning)]
        noise_group = "noise" if group == "main" else group
        for k in self.noise_seeds()[1:]:
            t = self.table(noise_group, ps, tuning, f"noise {k}")
            if t:
                out.append(t)
        return out

    def noise_values(self, ps: str, exp: str, c: str, key: str, tuning: str | None = None
                     ) -> list[float]:
        """One metric of law ``c`` over every tuned seed (or ``tuning`` alone) and every
        noise seed (runs that failed left out)."""
        out = []
        for t in ([tuning] if tuning else self.seeds(ps)):
            for table in self.noise_tables(ps, t):
                m = table.get((exp, c))
                if m is not None and m.get(key) is not None:
                    out.append(float(m[key]))
        return out

    def robust(self, ps: str, c: str, tuning: str) -> dict[str, Any]:
        """A preset's evaluation on the robust set, as the tuning's robust cost computes
        it: ``cases`` [(case, J, status, row)], ``cost``, ``worst_case``, ``violations``."""
        cases = []
        for case in self.manifest["robust_cases"]:
            name = case["name"]
            if case["parameter"] is None:
                row = self.get("main", ps, case["experiment"], c, tuning)
            else:
                row = self.get("robust", ps, case["experiment"], c, tuning, name)
            if row is not None:
                cases.append((name, row.get("cost", FAILED_COST), row["status"], row))
        for name in GAIN_CHECK_CASES:
            row = self.get("robust", ps, "no_load", c, tuning, name)
            if row is not None:
                cases.append((name, row.get("cost", FAILED_COST), row["status"], row))
        plain = [x for x in cases if x[0] not in GAIN_CHECK_CASES]
        worst = max(plain, key=lambda x: x[1]) if plain else None
        violations = [x for x in cases if x[2] in BAD]
        if any(x[2] == FAILED for x in cases):
            cost = FAILED_COST
        elif worst is None:
            cost = math.nan
        else:
            cost = min(FAILED_COST, worst[1] + W_VIOLATION * len(violations))
        return {"cases": cases, "cost": cost, "worst_case": worst[0] if worst else None,
                "violations": violations}


def spread(values: Sequence[float | None]) -> tuple[float, float] | None:
    """(min, max) of the values that exist, None if none does."""
    vals = [v for v in values if v is not None and math.isfinite(v)]
    return (min(vals), max(vals)) if vals else None


def fmt_spread(s: tuple[float, float] | None, scale: float = 1.0, digits: int = 3,
               signed: bool = False) -> str:
    """``a`` when min == max at the shown precision, else ``a..b``; '-' for None."""
    if s is None:
        return "-"
    f = f"{{:{'+' if signed else ''}.{digits}f}}"
    a, b = f.format(scale * s[0]), f.format(scale * s[1])
    return a if a == b else f"{a}..{b}"
