"""The pandas example of docs/results.md, run as the page prints it.

The page's shell line is run as a command (the ``ehss`` of this venv) with a shorter
horizon (``--set stop_time=2``, so the test takes seconds rather than the 16 s scenario's
time), then its one Python block is executed in that folder. The oracle for what it
computes is the controller FMU's own output: its ``e`` in row k + 1 is x - x_d at row k
(the paper scenario has ideal sensors, x_meas = x).
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytestmark = pytest.mark.integration

PAGE = Path(__file__).resolve().parents[1] / "docs" / "results.md"
STOP = "2"


def code_blocks(language: str) -> list[str]:
    """The fenced ``language`` blocks of the page, in order."""
    return re.findall(rf"^```{language}\n(.*?)^```$", PAGE.read_text(), re.M | re.S)


def test_pandas_example_computes_and_plots_the_tracking_error(tmp_path, monkeypatch):
    (shell,) = code_blocks("sh")
    (python,) = code_blocks("python")
    argv = shlex.split(shell.strip())
    assert argv[:2] == ["ehss", "run"]
    ehss = Path(sys.executable).with_name("ehss")
    proc = subprocess.run([str(ehss), *argv[1:], "--set", f"stop_time={STOP}", "--no-plots",
                           "-q"], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                          check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    monkeypatch.chdir(tmp_path)

    printed = io.StringIO()
    namespace: dict = {}
    with contextlib.redirect_stdout(printed):
        exec(compile(python, str(PAGE), "exec"), namespace)

    run = pd.read_parquet(tmp_path / "out" / "paper_no_load" / "results.parquet")
    measured = 1e3 * run["controller.e"].to_numpy()[1:]  # row k + 1: e at t_k, mm
    error_mm = namespace["error_mm"]
    assert len(error_mm) == len(run) == 2001
    np.testing.assert_array_equal(error_mm.to_numpy()[:-1], measured)
    match = re.fullmatch(r"max \|e\| after 1 s: ([\d.]+) mm, RMS ([\d.]+) mm\n",
                         printed.getvalue())
    assert match, printed.getvalue()
    late_true = np.abs(error_mm.to_numpy()[1000:])  # t_k >= 1 s
    assert float(match[1]) == pytest.approx(late_true.max(), abs=5e-5)
    assert float(match[2]) == pytest.approx(np.sqrt(np.mean(late_true ** 2)), abs=5e-5)
    figure = tmp_path / "tracking_error.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 10_000
