"""Sweep summary: per controller metric distributions, failure rates, and the worst runs.

Written next to the store by :func:`write_summary`:

- ``summary.md``: the tables below, in Markdown (also printed by the CLI), each metric
  with its unit in the header (``rms_e [mm]``, ``chattering [V]``, ``control_effort
  [V^2 s]``) and its values in that unit;
- ``summary_metrics.csv``: per controller and metric, over the successful runs: n, mean,
  std, min, 5 %, median, 95 %, max (in the metric's own SI unit); a metric that does not
  apply to a law has no row for it (no final estimates for PID and SMC);
- ``summary_failures.csv``: per controller: runs, ok, each failure status, failure rate,
  and the acceptance pass rate of the successful runs when the scenario has rules;
- ``worst_runs.csv``: per controller, the ``worst`` successful runs with the largest value
  of the ranking metric, with their parameters (every recorded metric is an error-like
  quantity where larger is worse: |e|, effort, chattering; rank by one of those);
- ``sensitivity.csv``: per controller and numeric parameter, Spearman's rank correlation
  with the ranking metric (which uncertain parameter drives the error);
- ``summary_boxplots.png``: one box plot per metric, controllers side by side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from orchestration.apps.sweep.store import STATUS_OK, SweepStore
from orchestration.results.metrics import applies_to, display_unit

#: Preferred ranking metrics, most preferred first, when the sweep file names none.
PREFERRED_RANK_METRICS = ("rms_e", "max_abs_e_after_transient", "max_abs_e", "mean_abs_e")

_QUANTILES = {"p05": 0.05, "median": 0.5, "p95": 0.95}

#: Bookkeeping values among the master's metrics: not distributions worth a table.
BOOKKEEPING_METRICS = frozenset({"rows", "t_end", "transient_time", "u_max"})


@dataclass
class SweepSummary:
    """The summary tables (DataFrames) and where they were written."""

    metrics: pd.DataFrame
    failures: pd.DataFrame
    worst: pd.DataFrame
    rank_by: str | None
    markdown: str
    files: list[Path]
    sensitivity: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: per controller and acceptance rule, how many successful runs failed it
    rule_failures: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: successful runs that failed some acceptance rule
    rejected: int = 0


def metric_columns(frame: pd.DataFrame, wanted: Sequence[str] = ()) -> list[str]:
    """The ``metric.*`` columns to summarise: ``wanted`` (in that order) or all numeric."""
    if wanted:
        return [f"metric.{m}" for m in wanted if f"metric.{m}" in frame.columns]
    cols = [c for c in frame.columns if c.startswith("metric.")
            and c.removeprefix("metric.") not in BOOKKEEPING_METRICS]
    return [c for c in cols if pd.api.types.is_numeric_dtype(frame[c])]


def choose_rank_metric(frame: pd.DataFrame, rank_by: str | None,
                       metrics: Sequence[str]) -> str | None:
    """The metric the worst runs are ranked by: the file's choice, else a tracking error."""
    if rank_by:
        return rank_by if f"metric.{rank_by}" in frame.columns else None
    names = [c.removeprefix("metric.") for c in metric_columns(frame, metrics)]
    for name in PREFERRED_RANK_METRICS:
        if name in names:
            return name
    return names[0] if names else None


def distribution_table(ok: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    """Per controller and metric: n, mean, std, min, p05, median, p95, max (finite values,
    SI units); no row for a metric that does not apply to the law
    (:func:`~orchestration.results.metrics.applies_to`: the final estimates of PID, SMC)."""
    rows = []
    for controller, group in ok.groupby("controller", sort=True):
        for col in columns:
            if not applies_to(col.removeprefix("metric."), str(controller)):
                continue
            values = pd.to_numeric(group[col], errors="coerce").to_numpy(dtype=float)
            values = values[np.isfinite(values)]
            row: dict[str, object] = {"controller": controller,
                                      "metric": col.removeprefix("metric."),
                                      "n": int(values.size)}
            if values.size:
                row.update(mean=values.mean(), std=values.std(ddof=1) if values.size > 1
                           else 0.0, min=values.min())
                row.update({k: float(np.quantile(values, q)) for k, q in _QUANTILES.items()})
                row["max"] = values.max()
            rows.append(row)
    cols = ["controller", "metric", "n", "mean", "std", "min", *_QUANTILES, "max"]
    return pd.DataFrame(rows, columns=cols)


def failure_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Per controller: runs, ok, a count per failure status, and the failure rate."""
    counts = pd.crosstab(frame["controller"], frame["status"])
    if STATUS_OK not in counts.columns:
        counts[STATUS_OK] = 0
    failures = [c for c in counts.columns if c != STATUS_OK]
    table = pd.DataFrame({"runs": counts.sum(axis=1), "ok": counts[STATUS_OK]})
    for status in sorted(failures):
        table[status] = counts[status]
    table["failure_rate"] = 1.0 - table["ok"] / table["runs"]
    if "passed" in frame.columns:
        judged = frame[(frame["status"] == STATUS_OK) & frame["passed"].notna()]
        if not judged.empty:
            rate = judged.groupby("controller")["passed"].agg(lambda v: float(v.astype(bool)
                                                                                .mean()))
            table["acceptance_pass_rate"] = rate.reindex(table.index)
    return table.reset_index()


def rule_failure_table(ok: pd.DataFrame) -> pd.DataFrame:
    """Per controller and acceptance rule: how many successful runs failed that rule."""
    if ok.empty or "failed_rules" not in ok.columns:
        return pd.DataFrame()
    rows = [{"controller": c, "rule": rule}
            for c, text in zip(ok["controller"], ok["failed_rules"], strict=True)
            if isinstance(text, str) and text for rule in text.split("; ")]
    if not rows:
        return pd.DataFrame()
    table = pd.DataFrame(rows).value_counts().rename("runs_failing").reset_index()
    return table.sort_values(["controller", "runs_failing"], ascending=[True, False],
                             ignore_index=True)


def worst_runs(ok: pd.DataFrame, rank_by: str | None, count: int) -> pd.DataFrame:
    """Per controller, the ``count`` runs with the largest ``rank_by`` metric."""
    if rank_by is None or count == 0 or ok.empty:
        return pd.DataFrame()
    col = f"metric.{rank_by}"
    params = [c for c in ok.columns if c.startswith("param.")]
    keep = ["controller", "run_id", col, *params]
    parts = [group.sort_values(col, ascending=False).head(count)[keep]
             for _, group in ok.groupby("controller", sort=True)]
    return pd.concat(parts, ignore_index=True)


def sensitivity_table(ok: pd.DataFrame, rank_by: str | None) -> pd.DataFrame:
    """Per controller and numeric varied parameter: Spearman's rank correlation between the
    parameter and the ranking metric (how strongly it drives the worst case), with n."""
    if rank_by is None or ok.empty:
        return pd.DataFrame()
    from scipy.stats import spearmanr

    col = f"metric.{rank_by}"
    params = [c for c in ok.columns if c.startswith("param.")
              and pd.api.types.is_numeric_dtype(ok[c]) and not pd.api.types.is_bool_dtype(ok[c])]
    rows = []
    for controller, group in ok.groupby("controller", sort=True):
        y = pd.to_numeric(group[col], errors="coerce")
        for p in params:
            x = group[p]
            keep = np.isfinite(y.to_numpy(dtype=float)) & np.isfinite(x.to_numpy(dtype=float))
            n = int(keep.sum())
            rho = math.nan
            if n >= 3 and x[keep].nunique() > 1 and y[keep].nunique() > 1:
                rho = float(spearmanr(x[keep], y[keep]).statistic)
            rows.append({"controller": controller, "parameter": p.removeprefix("param."),
                         "metric": rank_by, "spearman_rho": rho, "n": n})
    return pd.DataFrame(rows, columns=["controller", "parameter", "metric", "spearman_rho",
                                       "n"])


def plot_distributions(ok: pd.DataFrame, columns: Sequence[str], path: Path) -> Path | None:
    """Box plots, one panel per metric, one box per controller; ``None`` if nothing to plot.

    Drawn on a bare Agg figure with margins fixed in inches: no pyplot to import and no
    layout pass (a ``tight_layout`` draws the figure once more before it is saved).
    """
    if ok.empty or not columns:
        return None
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    controllers = sorted(ok["controller"].unique())
    ncols = min(3, len(columns))
    nrows = -(-len(columns) // ncols)
    width, height = 4.2 * ncols, 3.2 * nrows
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.75 / width, right=1 - 0.2 / width, bottom=0.45 / height,
                        top=1 - 0.35 / height, wspace=0.3, hspace=0.45)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax, col in zip(axes.flat, columns, strict=False):
        metric = col.removeprefix("metric.")
        unit, factor = display_unit(metric)
        laws = [c for c in controllers if applies_to(metric, str(c))]
        data = []
        for c in laws:
            v = pd.to_numeric(ok.loc[ok["controller"] == c, col], errors="coerce")
            data.append(factor * v[np.isfinite(v)].to_numpy())
        ax.boxplot(data, tick_labels=laws, showmeans=True)
        ax.set_title(f"{metric} [{unit}]" if unit else metric, fontsize=10)
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(columns):]:
        ax.set_visible(False)
    fig.savefig(path, dpi=110)
    return path


#: The columns of :func:`distribution_table` that hold values of the metric.
_VALUE_COLUMNS = ("mean", "std", "min", *_QUANTILES, "max")


def in_display_units(dist: pd.DataFrame) -> pd.DataFrame:
    """:func:`distribution_table` for people: each metric named with its unit
    (``rms_e [mm]``) and its values in that unit."""
    out = dist.copy()
    for i, metric in enumerate(dist["metric"]):
        unit, factor = display_unit(metric)
        if unit:
            out.loc[out.index[i], "metric"] = f"{metric} [{unit}]"
        for col in _VALUE_COLUMNS:
            out.loc[out.index[i], col] = dist[col].iloc[i] * factor
    return out


def worst_in_display_units(worst: pd.DataFrame, rank_by: str | None) -> pd.DataFrame:
    """:func:`worst_runs` for people: the ranking metric named with its unit, in that unit."""
    if worst.empty or rank_by is None:
        return worst
    unit, factor = display_unit(rank_by)
    col = f"metric.{rank_by}"
    out = worst.copy()
    out[col] = out[col] * factor
    return out.rename(columns={col: f"{rank_by} [{unit}]" if unit else rank_by})


def _markdown(frame: pd.DataFrame, floatfmt: str = ".4g") -> str:
    if frame.empty:
        return "(none)\n"
    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "---|" * len(frame.columns)
    lines = [head, rule]
    for row in frame.itertuples(index=False):
        cells = [format(v, floatfmt) if isinstance(v, float) else str(v) for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(store: SweepStore, run_ids: Sequence[str], title: str,
                  metrics: Sequence[str] = (), rank_by: str | None = None,
                  worst: int = 5) -> SweepSummary:
    """Summarise the sweep's recorded runs (``run_ids``) and write the files listed above."""
    frame = store.manifest_frame(run_ids)
    files: list[Path] = []
    if frame.empty:
        empty = pd.DataFrame()
        md = f"# Sweep {title}\n\nNo run recorded yet.\n"
        (store.root / "summary.md").write_text(md, encoding="utf-8")
        return SweepSummary(empty, empty, empty, None, md, [store.root / "summary.md"])
    ok = frame[frame["status"] == STATUS_OK]
    columns = metric_columns(ok, metrics) if not ok.empty else []
    rank = choose_rank_metric(ok, rank_by, metrics) if not ok.empty else None
    dist = distribution_table(ok, columns)
    fails = failure_table(frame)
    worst_table = worst_runs(ok, rank, worst)
    sensitivity = sensitivity_table(ok, rank)
    rule_failures = rule_failure_table(ok)
    failed = frame[frame["status"] != STATUS_OK][["controller", "run_id", "status", "reason"]]

    for name, table in (("summary_metrics.csv", dist), ("summary_failures.csv", fails),
                        ("worst_runs.csv", worst_table), ("sensitivity.csv", sensitivity)):
        table.to_csv(store.root / name, index=False)
        files.append(store.root / name)
    plot = plot_distributions(ok, columns, store.root / "summary_boxplots.png")
    if plot is not None:
        files.append(plot)

    md = (f"# Sweep {title}\n\n{len(frame)} of {len(run_ids)} runs recorded.\n\n"
          f"## Failures per controller\n\n{_markdown(fails)}\n"
          f"## Acceptance rules failed by successful runs\n\n{_markdown(rule_failures)}\n"
          f"## Metric distributions over successful runs\n\n"
          f"{_markdown(in_display_units(dist))}\n"
          f"## Worst runs by {rank}\n\n{_markdown(worst_in_display_units(worst_table, rank))}\n"
          f"## Sensitivity of {rank} (Spearman rank correlation)\n\n"
          f"{_markdown(sensitivity)}\n"
          f"## Failed runs\n\n{_markdown(failed.head(50))}")
    (store.root / "summary.md").write_text(md, encoding="utf-8")
    files.insert(0, store.root / "summary.md")
    rejected = int((ok["passed"] == False).sum()) if "passed" in ok.columns else 0  # noqa: E712
    return SweepSummary(dist, fails, worst_table, rank, md, files, sensitivity, rule_failures,
                        rejected)
