"""A hostile user's run of ``ehss`` and of the FMUs, with the counts of what went wrong.

``python tests/support/hostile_run.py [--fmi] [--cli] [--mutations N] [--seed S]``

* ``--cli``: hand-made bad files (:mod:`support.hostile_files`: scenarios, presets,
  sweep files, SSP packages, options) and ``N`` seeded mutations of the shipped
  scenarios, presets and sweep files, each through its ``ehss`` command (run, compare,
  sweep, export-ssp, run of an .ssp, tune, study, validate, build -o) in a child process.
* ``--fmi``: every case of :mod:`support.hostile_fmi` on every FMU of ``fmus/`` and on a
  pythonfmu source FMU, each in a child process.

Each outcome is classed: ``traceback`` (one on stderr), ``crash`` (a signal), ``hang``
(past the timeout), ``wrong verdict`` (exit 0 with a run REJECTED or FAILED, a hand-made
case that should be refused and is not, an FMU step accepted with a NaN or infinite
output, an instance leaking more than 20 kB), ``escape`` (a file written outside the
output folder), ``message`` (an exit 2 whose message is not one line of at most ~300
characters naming the file). The counts per class are printed, then every finding.
Exit status 1 when anything was found.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from support import hostile_fmi  # noqa: E402

CLASSES = ("traceback", "crash", "hang", "wrong verdict", "escape", "message")
LEAK_KB = 20.0
FMI_TIMEOUT = 300.0


def _fmus(tmp: Path, fmu_dir: Path) -> list[Path]:
    from orchestration.apps.ssp.source_fmu import build_source_fmu
    from orchestration.apps.ssp.source_table import SignalTable

    table = SignalTable(0.0, 1e-3, {"x_ref": [0.035 + 1e-4 * k for k in range(50)],
                                    "F_ext": [10.0] * 50}, units={"x_ref": "m", "F_ext": "N"})
    return [*sorted(fmu_dir.glob("*.fmu")), build_source_fmu(table, tmp / "src")]


def fmi_findings(tmp: Path, workers: int, fmu_dir: Path = ROOT / "fmus"
                 ) -> tuple[int, list[tuple[str, str]]]:
    """(cases run, [(class, finding)]) of every hostile FMI case on every FMU of
    ``fmu_dir`` and a pythonfmu source FMU built from the sources."""
    jobs = [(fmu, case) for fmu in _fmus(tmp, fmu_dir) for case in hostile_fmi.CASES]

    def one(job: tuple[Path, str]) -> list[tuple[str, str]]:
        fmu, case = job
        what = f"{fmu.name} {case}"
        try:
            proc = subprocess.run([sys.executable, hostile_fmi.__file__, str(fmu), case],
                                  capture_output=True, text=True, timeout=FMI_TIMEOUT,
                                  cwd=tmp, errors="replace")
        except subprocess.TimeoutExpired:
            return [("hang", what)]
        if proc.returncode < 0:
            return [("crash", f"{what}: signal {-proc.returncode}")]
        if "Traceback" in proc.stderr or proc.returncode != 0:
            return [("traceback", f"{what}: {proc.stderr.strip()[-300:]}")]
        out = json.loads(proc.stdout.strip().splitlines()[-1])
        found = []
        if not out["finite"]:
            found.append(("wrong verdict", f"{what}: fmi2OK with a non-finite output "
                          f"{out.get('parameter', '')} {out['statuses'][-4:]}"))
        if out.get("kb_per_instance", 0.0) > LEAK_KB:
            found.append(("wrong verdict", f"{what}: {out['kb_per_instance']:.1f} kB per "
                          f"instance"))
        if case == "cycles":
            print(f"  {fmu.name}: {out['kb_per_instance']:.2f} kB per instance", flush=True)
        return found

    with ThreadPoolExecutor(workers) as pool:
        found = [f for result in pool.map(one, jobs) for f in result]
    return len(jobs), found


def cli_findings(tmp: Path, mutations: int, seed: int, workers: int
                 ) -> tuple[int, list[tuple[str, str]]]:
    """(cases run, [(class, finding)]) of the hand-made files and the mutations."""
    from support import hostile_files

    cases = hostile_files.handmade(tmp) + hostile_files.mutations(tmp, mutations, seed)

    def one(case) -> list[tuple[str, str]]:
        return hostile_files.judge(case, *hostile_files.run(case))

    with ThreadPoolExecutor(workers) as pool:
        found = [f for result in pool.map(one, cases) for f in result]
    return len(cases), found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmi", action="store_true", help="the hostile FMI calls")
    parser.add_argument("--cli", action="store_true", help="the hostile files and options")
    parser.add_argument("--mutations", type=int, default=300)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus",
                        help="the FMUs of --fmi (default fmus/; `ehss build -o DIR` makes "
                             "them from the sources)")
    args = parser.parse_args(argv)
    if not (args.fmi or args.cli):
        args.fmi = args.cli = True
    total, found = 0, []
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if args.cli:
            n, f = cli_findings(Path(tmp), args.mutations, args.seed, args.workers)
            print(f"cli: {n} cases, {len(f)} findings", flush=True)
            total, found = total + n, found + f
        if args.fmi:
            n, f = fmi_findings(Path(tmp), args.workers, args.fmu_dir)
            print(f"fmi: {n} cases, {len(f)} findings", flush=True)
            total, found = total + n, found + f
    counts = {c: sum(1 for k, _ in found if k == c) for c in CLASSES}
    print(f"{total} cases in {time.perf_counter() - start:.0f} s: "
          + ", ".join(f"{c} {n}" for c, n in counts.items()))
    for kind, text in found:
        print(f"  [{kind}] {text}")
    return 1 if found else 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
