"""Acceptance criteria of a scenario (``[[acceptance]]`` rules), judged on a run's results.

:func:`acceptance_record` makes sure, before a run, that every rule names a signal the
run records and a metric it computes; :func:`judge` gives a run's metrics, its rules'
results and its status (:data:`PASSED`, :data:`COMPLETED`, :data:`REJECTED` or
``"failed"``).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from orchestration.errors import UserInputError, shown
from orchestration.results.metrics import Columns, compute_metrics, metric_names

#: A run's status: ran to the stop time and every acceptance rule passed; ran to the stop
#: time with no acceptance rules to judge; some rule failed; or it stopped early (an FMU
#: error or a NaN).
PASSED = "passed"
COMPLETED = "completed"
REJECTED = "rejected"
FAILED = "failed"

#: The note beside :data:`COMPLETED` (metrics ``acceptance_note``, the CLI summaries).
NO_ACCEPTANCE_RULES = "no acceptance rules"


def acceptance_record(rules: Sequence[dict[str, Any]], written: Sequence[dict[str, Any]],
                      source: str, outputs: Mapping[str, Sequence[str]],
                      driven: Sequence[str], record: Sequence[str] | None
                      ) -> list[str] | None:
    """The variables to record: ``record`` (None: every output) plus the signals the
    acceptance ``rules`` judge, so that a rule is never failed for want of a column.

    Raises one ``UserInputError`` naming the rules' keys (their index among ``written``,
    the rules as the file ``source`` writes them) if a rule names a signal that is neither
    a ``driven`` input nor an output (``outputs``: per component, its canonical Real
    outputs) or a metric the run does not compute, before anything runs.
    """
    if not rules:
        return None if record is None else list(record)
    signals = {"time"} | set(driven)
    every_output = {f"{c}.{v}" for c, names in outputs.items() for v in names}
    signals |= every_output
    judged = [rule["signal"] for rule in rules if "signal" in rule]
    if record is not None:
        record = list(record) + [s for s in judged if s in every_output and s not in record]
        recorded = signals - every_output | set(record) & every_output
    else:
        recorded = signals
    metrics = metric_names(recorded)
    problems = []
    for n, rule in enumerate(rules):
        i = next((j for j, r in enumerate(written) if r is rule), n)
        for key, known, what in (("signal", signals, "recorded signal"),
                                 ("metric", metrics, "metric")):
            if key not in rule or rule[key] in known:
                continue
            near = difflib.get_close_matches(str(rule[key]), sorted(known), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            problems.append(f"key 'acceptance[{i}].{key}': no {what} {shown(rule[key])}"
                            f"{hint}")
    if problems:
        raise UserInputError(source, problems)
    return record


def judge(frame: pd.DataFrame, step: float, transient_time: float, u_max: float | None,
          rules: list[dict[str, Any]] | None, failed: bool) -> tuple[dict[str, Any], str]:
    """(metrics, status) of a run of ``step`` [s], ``failed`` if it stopped early: the
    metrics of :func:`~orchestration.results.metrics.compute_metrics` with ``status``
    and, for a scenario's ``rules`` (None for a system run), ``acceptance`` and
    ``acceptance_passed``."""
    status = FAILED if failed else ""
    columns = Columns(frame)
    if rules is None:
        metrics = compute_metrics(columns, step, transient_time)
    else:
        metrics = compute_metrics(columns, step, transient_time, u_max)
        acceptance = check_acceptance(columns, metrics, rules)
        metrics["acceptance"] = acceptance
        metrics["acceptance_passed"] = all(r["passed"] for r in acceptance)
    if status != FAILED and not rules:  # a system run, or a scenario without rules
        status = COMPLETED
        metrics["acceptance_note"] = NO_ACCEPTANCE_RULES
    elif status != FAILED:
        status = PASSED if metrics["acceptance_passed"] else REJECTED
    metrics["status"] = status
    return metrics, status


def check_acceptance(frame: pd.DataFrame | Columns, metrics: dict[str, Any],
                     rules: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Evaluate acceptance rules; each result has name, passed, value and the rule.

    A ``signal`` rule looks at the column over after <= t <= before: ``max_abs`` bounds
    max |signal|, ``min``/``max`` bound every sample. A ``metric`` rule bounds a value of
    ``metrics``. A missing column or metric fails the rule with an explanation.
    """
    results = []
    frame = frame if isinstance(frame, Columns) else Columns(frame)
    t = frame["time"] if frame.rows else np.zeros(0)
    for i, rule in enumerate(rules):
        name = rule.get("name") or rule.get("signal") or rule.get("metric") or f"rule {i}"
        res: dict[str, Any] = {"name": name, "rule": {k: v for k, v in rule.items()
                                                      if k != "name"}}
        if "signal" in rule:
            col = rule["signal"]
            if col not in frame:
                res.update(passed=False, value=None, detail=f"no recorded signal {col!r}")
                results.append(res)
                continue
            lo, hi = rule.get("after", 0.0), rule.get("before", math.inf)
            values = frame[col][(t >= lo) & (t <= hi)]
            if values.size == 0:
                res.update(passed=False, value=None, detail="no samples in the time window")
                results.append(res)
                continue
            checks, shown = [], {}
            if "max_abs" in rule:
                peak = float(np.max(np.abs(values)))
                checks.append(peak <= rule["max_abs"])
                shown["max_abs"] = peak
            if "min" in rule:
                low = float(np.min(values))
                checks.append(low >= rule["min"])
                shown["min"] = low
            if "max" in rule:
                high = float(np.max(values))
                checks.append(high <= rule["max"])
                shown["max"] = high
            res.update(passed=bool(all(checks)) and frame.rows > 0, value=shown)
        else:
            key = rule["metric"]
            value = metrics.get(key)
            if value is None:
                res.update(passed=False, value=None, detail=f"no metric {key!r}")
                results.append(res)
                continue
            ok = (value >= rule.get("min", -math.inf)) and (value <= rule.get("max", math.inf))
            if "max_abs" in rule:
                ok = ok and abs(value) <= rule["max_abs"]
            res.update(passed=bool(ok), value=value)
        results.append(res)
    return results
