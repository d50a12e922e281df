"""Where a study directory keeps each file.

::

    DIR/results.json                        every run's label, stability and metrics (SI),
                                            the margins, the checks, the presets' records
    DIR/series/<set>__<experiment>__<ctrl>__<tuning>[__<variant>].npz
                                            the series the figures are drawn from
    DIR/report.md, DIR/*.png                the report and its figures

The report is written from ``results.json`` alone (:func:`.report.render_report`), so a
test can check that every number in ``report.md`` (and in docs/study.md, which is the
report) is the number in that file.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from orchestration import files
from orchestration.files import read_json

if TYPE_CHECKING:
    from orchestration.apps.study.define.runs import RunLabel

__all__ = ["read_json", "report_path", "results_path", "series_path", "write_json"]


def results_path(root: Path) -> Path:
    """Path of the study's results file (what the report is written from)."""
    return root / "results.json"


def report_path(root: Path) -> Path:
    """Path of the report."""
    return root / "report.md"


def series_path(root: Path, label: RunLabel) -> Path:
    """Path of one run's recorded series, named by its label."""
    parts = [label.plant_set, label.experiment, label.controller, label.tuning]
    if label.variant:
        parts.append(label.variant.replace(" ", "_"))
    return root / "series" / ("__".join(parts) + ".npz")


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as a study file: indented JSON with sorted keys
    (:func:`orchestration.files.write_json`)."""
    files.write_json(path, data, sort_keys=True)
