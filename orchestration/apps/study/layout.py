"""Where a study directory keeps each file, and the names of what it compares.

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
from typing import Any

from orchestration import files
from orchestration.files import read_json
from orchestration.scenario import CONTROLLER_ALGORITHMS

__all__ = ["CONTROLLERS", "EXPERIMENTS", "EXPERIMENT_TITLES", "PARAM_SETS", "read_json",
           "report_path", "results_path", "series_path", "write_json"]

#: The laws the study compares: every law of the controller's registry (the paper's three).
CONTROLLERS: tuple[str, ...] = tuple(CONTROLLER_ALGORITHMS)
EXPERIMENTS: tuple[str, ...] = ("no_load", "spring")
EXPERIMENT_TITLES = {"no_load": "without load", "spring": "with the tension spring"}
#: The study's plant sets (:data:`orchestration.apps.study.plants.PLANT_SETS`).
PARAM_SETS: tuple[str, ...] = ("paper", "realistic")


def results_path(root: Path) -> Path:
    """Path of the study's results file (what the report is written from)."""
    return root / "results.json"


def report_path(root: Path) -> Path:
    """Path of the report."""
    return root / "report.md"


def series_path(root: Path, label: dict[str, Any]) -> Path:
    """Path of one run's recorded series, named by its label."""
    parts = [label["plant_set"], label["experiment"], label["controller"], label["tuning"]]
    if label.get("variant"):
        parts.append(str(label["variant"]).replace(" ", "_"))
    return root / "series" / ("__".join(parts) + ".npz")


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as a study file: indented JSON with sorted keys
    (:func:`orchestration.files.write_json`)."""
    files.write_json(path, data, sort_keys=True)
