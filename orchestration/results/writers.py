"""Files of a run directory: results.csv/.parquet, metrics.json, run.json (and plots)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orchestration.errors import UserInputError
from orchestration.files import write_json


def make_output_dir(path: Path) -> Path:
    """Create ``path`` (and parents) and check that it can be written to; a path that is
    a file, lies below one or cannot be created or written is a user error."""
    import os

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserInputError(f"-o {path}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise UserInputError(f"-o {path}: cannot create the folder ({reason})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise UserInputError(f"-o {path}: the folder is not writable")
    return path


def check_output_dir(path: Path) -> Path:
    """That ``path`` can become a writable folder, without creating it: it is a folder or
    does not exist, and its nearest existing ancestor is a writable folder."""
    import os

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserInputError(f"-o {path}: exists and is not a directory")
    ancestor = path
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise UserInputError(f"-o {path}: cannot create the folder ({ancestor} is a file)")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise UserInputError(f"-o {path}: {ancestor} is not writable")
    return path


def write_outputs(result: Any, out_dir: Path, plots: bool = True) -> list[Path]:
    """Write every file of one run (a :class:`~orchestration.api.RunResult`) into
    ``out_dir``; return the paths written."""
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
        from orchestration.results.plots import save_run_plots

        written.extend(save_run_plots(result.frame, out, title=result.name))
    return written
