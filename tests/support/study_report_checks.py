"""The study report's numbers held against the results they were written from (the
report tests and the pipeline test)."""

from __future__ import annotations

import pytest

from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.write.markdown import parse_markdown_tables
from orchestration.apps.study.write.report import METRIC_COLUMNS


def check_report_against_results(text: str, results: dict) -> int:
    """Assert that every number of the report's metrics tables is the results' value."""
    tables = parse_markdown_tables(text)
    metric_rows = [r for t in tables for r in t if tuple(r) == METRIC_COLUMNS]
    ix = Index(results)
    n = 0
    seen = set()
    for r in metric_rows:
        key = (r["plant set"], r["experiment"], r["controller"], r["gains"])
        group = "ideal_state" if key in seen else "main"
        seen.add(key)
        row = ix.get(group, *key)
        assert row is not None, key
        m = row["metrics"]
        for col, k in (("max abs e after t0 (mm)", "max_abs_e_after_transient"),
                       ("RMS e after t0 (mm)", "rms_e_after_transient")):
            assert float(r[col]) == pytest.approx(1e3 * m[k], abs=5.1e-4), col
        lo, hi = r["e range after t0 (mm)"].split(" ... ")
        assert float(lo) == pytest.approx(1e3 * m["min_e_after_transient"], abs=5.1e-4)
        assert float(hi) == pytest.approx(1e3 * m["max_e_after_transient"], abs=5.1e-4)
        assert float(r["within 1 mm (%)"]) == pytest.approx(
            100 * m["frac_within_res_after_transient"], abs=0.051)
        assert float(r["chattering sum abs du (V)"]) == pytest.approx(m["chattering"],
                                                                       rel=1e-3)
        n += 1
    assert n == sum(1 for x in results["runs"] if x["group"] in ("main", "ideal_state"))
    return n
