"""Files of a run directory: results.csv/.parquet, metrics.json, run.json (and plots)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from orchestration.errors import UserInputError


def _clean(value: Any) -> Any:
    """JSON-safe copy: NaN and infinities as strings, numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, Path):
        return str(value)
    return value


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON."""
    path.write_text(json.dumps(_clean(data), indent=2) + "\n")


def make_output_dir(path: Path) -> Path:
    """Create ``path`` (and parents); a path that is a file is a user error."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserInputError(f"-o {path}: exists and is not a directory")
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_outputs(result: Any, out_dir: Path, plots: bool = True) -> list[Path]:
    """Write every file of one run into ``out_dir``; return the paths written."""
    out = make_output_dir(out_dir)
    written = []
    csv_path = out / "results.csv"
    result.frame.to_csv(csv_path, index=False, float_format="%.12g")
    written.append(csv_path)
    parquet = out / "results.parquet"
    result.frame.to_parquet(parquet, index=False)
    written.append(parquet)
    write_json(out / "metrics.json", result.metrics)
    written.append(out / "metrics.json")
    write_json(out / "run.json", result.run_info)
    written.append(out / "run.json")
    if plots and len(result.frame) > 1:
        from orchestration.plots import save_run_plots

        written.extend(save_run_plots(result.frame, out, title=result.scenario.name))
    return written
