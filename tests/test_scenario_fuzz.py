"""Fuzz test: seeded mutations of the shipped scenarios through the ``ehss`` command line.

Every case must end in exit status 0, 1 or 2, never in a traceback, a crash or a hang,
and a status 2 must come with one printable line of at most ~300 characters
(tests/support/scenario_fuzz.py makes the cases and checks each outcome). The cases run
in this process through ``orchestration.cli.main.main`` with a per-case timeout (SIGALRM),
and a smaller batch runs the console entry point in child processes, where a crash would
show as a signal. Mutations that pass validation run the real FMUs for a few steps
(``stop_time`` is capped), with low work limits (``--max-steps``,
``--max-inner-steps``), so the suite stays fast.

Size: ``EHSS_FUZZ_CASES`` in-process cases (default 1000), ``EHSS_FUZZ_CHILDREN`` child
processes (default 12), seed ``EHSS_FUZZ_SEED``. The in-process cases are made from the one
seed and dealt in order to :data:`PARTS` tests of equal size, so that parallel workers share
them; each part holds the whole run's checks. For example
``EHSS_FUZZ_CASES=20000 EHSS_FUZZ_CHILDREN=200 pytest tests/test_scenario_fuzz.py`` for a
longer local run. Half of the cases write to the default ``out/<name>``, from a working
directory of their own, and nothing may appear outside it.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from orchestration.cli.main import main
from support.scenario_fuzz import cases, check_outcome

CASES = int(os.environ.get("EHSS_FUZZ_CASES", "1000"))
CHILDREN = int(os.environ.get("EHSS_FUZZ_CHILDREN", "12"))
SEED = int(os.environ.get("EHSS_FUZZ_SEED", "15"))
#: Tests the in-process cases are dealt to (each its own working folder and checks).
PARTS = 4
#: Simulated seconds of a case that passes validation.
CAP = 0.02
#: Seconds one in-process case may take (a run of CAP s takes well under one).
CASE_TIMEOUT = 60.0
#: Work limits of every case: a mutation asking for more is refused at validation.
LIMITS = ["--max-steps", "200", "--max-inner-steps", "200000", "--max-memory", "64"]


class CaseTimeout(BaseException):
    """A case ran past CASE_TIMEOUT (a hang)."""


def _alarm(_signum, _frame):
    raise CaseTimeout()


def run_case(case, path: Path, out: Path | None) -> tuple[object, str, BaseException | None]:
    """``main`` on one case with a timeout; (exit status, stderr, what escaped main)."""
    argv = [case.command, str(path), "-q", "--no-plots", *LIMITS, *case.options]
    if out is not None:
        argv += ["-o", str(out)]
    err = io.StringIO()
    code: object = None
    raised = None
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
    except SystemExit as exc:  # argparse rejecting an option
        code = exc.code
    except BaseException as exc:  # noqa: BLE001 - anything else is a finding
        raised = exc
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return code, err.getvalue(), raised


@pytest.mark.parametrize("part", range(PARTS))
def test_fuzzed_scenarios_through_the_cli(part, tmp_path, plant_fmu_path, controller_fmu_path):
    every = cases(CASES, SEED, CAP, plant_fmu_path, controller_fmu_path)
    batch = every[part * CASES // PARTS:(part + 1) * CASES // PARTS]
    work = tmp_path / "cwd"
    work.mkdir()
    files = tmp_path / "cases"
    files.mkdir()
    cwd = os.getcwd()
    found: list[str] = []
    codes: dict[object, int] = {}
    start = time.perf_counter()
    os.chdir(work)
    try:
        for case in batch:
            path = files / f"case{case.index}.toml"
            path.write_bytes(case.text)
            out = tmp_path / "o" / str(case.index) if case.index % 2 else None
            code, err, raised = run_case(case, path, out)
            codes[code] = codes.get(code, 0) + 1
            found += check_outcome(case, code, err, raised)
            if os.getcwd() != str(work):
                found.append(f"{case.describe()}: left the process in {os.getcwd()}")
                os.chdir(work)
    finally:
        os.chdir(cwd)
    elapsed = time.perf_counter() - start
    print(f"{len(batch)} of {CASES} cases in {elapsed:.1f} s, exit statuses {codes}")
    assert not found, f"{len(found)} findings, first: {found[:5]}"
    assert sorted(p.name for p in tmp_path.iterdir()) <= ["cases", "cwd", "o"]
    assert [p.name for p in work.iterdir()] in ([], ["out"])
    # the mutations reach the runs, not only the schema
    assert sum(codes.values()) == len(batch) >= CASES // PARTS
    assert codes.get(0, 0) + codes.get(1, 0) >= len(batch) // 20, codes
    assert codes.get(2, 0) >= len(batch) // 2, codes


@pytest.mark.skipif(CHILDREN == 0, reason="EHSS_FUZZ_CHILDREN=0")
def test_fuzzed_scenarios_in_child_processes(tmp_path, plant_fmu_path, controller_fmu_path):
    """The console entry point in child processes: a crash shows as a signal here."""
    batch = cases(CHILDREN, SEED + 1, CAP, plant_fmu_path, controller_fmu_path)

    def one(case):
        path = tmp_path / f"case{case.index}.toml"
        path.write_bytes(case.text)
        argv = [sys.executable, "-m", "orchestration.cli", case.command, str(path), "-q",
                "--no-plots", "-o", str(tmp_path / "o" / str(case.index)), *LIMITS,
                *case.options]
        try:
            proc = subprocess.run(argv, capture_output=True, text=True, errors="replace",
                                  timeout=300, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            return [f"{case.describe()}: hung (300 s)"]
        if proc.returncode < 0:
            return [f"{case.describe()}: killed by signal {-proc.returncode}"]
        return check_outcome(case, proc.returncode, proc.stderr, None)

    with ThreadPoolExecutor(2) as pool:
        found = [p for problems in pool.map(one, batch) for p in problems]
    assert not found, found[:5]
