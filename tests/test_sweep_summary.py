"""The sweep summary: distribution tables, failure rates, worst runs and sensitivities."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from orchestration.apps.sweep.store import (
    STATUS_ERROR,
    STATUS_OK,
    STATUS_WORKER_DIED,
    RunRecord,
    SweepStore,
)
from orchestration.apps.sweep.summary import write_summary

META = {"scenario_digest": "d", "scenario_file": "b.toml", "sweep_file": "s.toml"}


def filled_store(tmp_path: Path) -> tuple[SweepStore, list[RunRecord]]:
    """asmc: 10 ok runs whose rms_e grows with m; pid: 6 ok, 1 error, 1 worker death."""
    rng = np.random.default_rng(5)
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    records = []
    for i in range(10):
        m = 3.5 + 0.1 * i
        records.append(RunRecord(f"a{i}", "asmc", i, 0, {"m": m, "beta_e": float(rng.random())},
                                 STATUS_OK, metrics={"rms_e": 1e-4 * m, "rows": 11.0},
                                 passed=i != 9,
                                 failed_rules=["max |e| after 1 s", "p2 in [0, ps]"]
                                 if i == 9 else []))
    for i in range(8):
        status = STATUS_OK if i < 6 else (STATUS_ERROR if i == 6 else STATUS_WORKER_DIED)
        metrics = {"rms_e": float(1e-3 * (1 + rng.random()))} if status == STATUS_OK else {}
        records.append(RunRecord(f"p{i}", "pid", i, 0, {"m": 3.5 + 0.1 * i, "beta_e": 0.5},
                                 status, reason="boom" if metrics == {} else "",
                                 metrics=metrics, passed=True if metrics else None))
    for rec in records:
        store.record(rec, None)
    return store, records


def test_tables_match_the_recorded_runs(tmp_path: Path) -> None:
    store, records = filled_store(tmp_path)
    summary = write_summary(store, [r.run_id for r in records], "t", worst=3)
    assert summary.rank_by == "rms_e"

    dist = summary.metrics.set_index(["controller", "metric"])
    assert ("asmc", "rows") not in dist.index  # bookkeeping, not a distribution
    asmc = np.array([r.metrics["rms_e"] for r in records if r.controller == "asmc"])
    row = dist.loc[("asmc", "rms_e")]
    assert row["n"] == 10
    assert math.isclose(row["mean"], asmc.mean()) and math.isclose(row["std"], asmc.std(ddof=1))
    assert math.isclose(row["p95"], np.quantile(asmc, 0.95))
    assert row["min"] == asmc.min() and row["max"] == asmc.max()
    assert dist.loc[("pid", "rms_e"), "n"] == 6

    fails = summary.failures.set_index("controller")
    assert fails.loc["asmc", "failure_rate"] == 0.0
    assert fails.loc["pid", "runs"] == 8 and fails.loc["pid", STATUS_ERROR] == 1
    assert fails.loc["pid", STATUS_WORKER_DIED] == 1
    assert math.isclose(fails.loc["pid", "failure_rate"], 2 / 8)
    assert math.isclose(fails.loc["asmc", "acceptance_pass_rate"], 0.9)

    worst = summary.worst
    assert list(worst[worst["controller"] == "asmc"]["run_id"]) == ["a9", "a8", "a7"]
    pid_ok = sorted((r for r in records if r.controller == "pid" and r.metrics),
                    key=lambda r: -r.metrics["rms_e"])
    assert list(worst[worst["controller"] == "pid"]["run_id"]) == [r.run_id for r in pid_ok[:3]]
    assert {"param.m", "param.beta_e"} <= set(worst.columns)

    sens = summary.sensitivity.set_index(["controller", "parameter"])
    assert math.isclose(sens.loc[("asmc", "m"), "spearman_rho"], 1.0)  # rms_e grows with m
    assert abs(sens.loc[("asmc", "beta_e"), "spearman_rho"]) < 1.0
    assert math.isnan(sens.loc[("pid", "beta_e"), "spearman_rho"])  # constant: undefined

    for name in ("summary.md", "summary_metrics.csv", "summary_failures.csv",
                 "worst_runs.csv", "sensitivity.csv", "summary_boxplots.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert "| pid | p7 | worker-died | boom |" in summary.markdown
    assert "| asmc | max |e| after 1 s | 1 |" in summary.markdown
    assert "| asmc | p2 in [0, ps] | 1 |" in summary.markdown
    assert store.manifest_frame().set_index("run_id").loc["a9", "failed_rules"] == \
        "max |e| after 1 s; p2 in [0, ps]"
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "worst_runs.csv"), worst,
                                  check_dtype=False)


def test_only_the_current_sweeps_runs_are_summarised(tmp_path: Path) -> None:
    store, records = filled_store(tmp_path)
    summary = write_summary(store, ["a0", "a1", "p7"], "t")
    fails = summary.failures.set_index("controller")
    assert fails.loc["asmc", "runs"] == 2 and fails.loc["pid", "runs"] == 1


def test_people_read_units_and_no_estimates_for_laws_that_have_none(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    ids = []
    for law in ("asmc", "smc", "pid"):
        for i in range(3):
            metrics = {"rms_e": 1e-4 * (i + 1), "chattering": 2.0 + i,
                       "control_effort": 0.5 * (i + 1), "final_phi2_hat": 0.7 + 0.01 * i}
            store.record(RunRecord(f"{law}{i}", law, i, 0, {"m": 4.0 + i}, STATUS_OK,
                                   metrics=metrics, passed=None), None)
            ids.append(f"{law}{i}")
    summary = write_summary(store, ids, "units", worst=1)
    rows = set(zip(summary.metrics["controller"], summary.metrics["metric"], strict=True))
    assert ("asmc", "final_phi2_hat") in rows
    assert ("smc", "final_phi2_hat") not in rows and ("pid", "final_phi2_hat") not in rows
    md = summary.markdown
    assert "| asmc | rms_e [mm] | 3 | 0.2 |" in md  # mean of 0.1, 0.2, 0.3 mm
    assert "| pid | chattering [V] |" in md and "| smc | control_effort [V^2 s] |" in md
    assert "| asmc | final_phi2_hat [V s/m] |" in md and "| pid | final_phi2_hat" not in md
    assert "rms_e [mm]" in md.split("## Worst runs by rms_e")[1].splitlines()[2]
    # the CSV keeps SI values
    assert summary.metrics.set_index(["controller", "metric"]).loc[("asmc", "rms_e"),
                                                                   "mean"] == 2e-4
