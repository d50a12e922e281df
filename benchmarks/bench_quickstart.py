"""The README's quick start from a fresh clone: wall time of each ``make`` target, and what
it left behind.

    .venv/bin/python benchmarks/bench_quickstart.py [--targets paper,test] [--without-mingw]
                                                    [--repo DIR]

Clones the repository's committed state (``git clone`` of HEAD, so uncommitted changes
are not measured) into a temporary folder and runs each target of ``--targets`` there, in
order, as a new user would: ``make paper`` creates the venv, builds ``fmus/`` and runs the
study; ``make test`` runs ruff and the whole suite. For each target it prints the wall
time and exit status; for ``paper`` also whether ``git status`` is clean (the build must
reproduce the committed FMUs byte for byte, the study the committed report), for ``test``
the counts of pytest's summary line. ``--without-mingw`` runs every target with a PATH
that hides the MinGW-w64 cross compiler (``x86_64-w64-mingw32-*``): the build keeps the
committed win64 binaries and must still leave ``git status`` clean. Exit status 1 when a
target fails or ``paper`` leaves the clone changed.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fmu_common.platforms import path_without

ROOT = Path(__file__).resolve().parents[1]
#: The targets this script knows, in the order a new user runs them.
TARGETS = ("fmus", "paper", "test")
#: Commands hidden by --without-mingw (name prefixes).
MINGW = ("x86_64-w64-mingw32-",)


def pytest_counts(output: str) -> str:
    """pytest's final summary (``1259 passed, 3 warnings in 401.2s``), or ``none``."""
    lines = [line.strip("= ") for line in output.splitlines()
             if re.search(r"\b\d+ (passed|failed|error)", line)]
    return lines[-1] if lines else "none"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", default="paper,test",
                        help=f"make targets, comma-separated, of {', '.join(TARGETS)} "
                             "(default paper,test)")
    parser.add_argument("--without-mingw", action="store_true",
                        help="hide x86_64-w64-mingw32-* from PATH")
    parser.add_argument("--repo", type=Path, default=ROOT,
                        help="repository to clone (default this one)")
    args = parser.parse_args(argv)
    targets = [t.strip() for t in args.targets.split(",") if t.strip()]
    bad = [t for t in targets if t not in TARGETS]
    if bad or not targets:
        parser.error(f"--targets {args.targets!r}: expected names of {', '.join(TARGETS)}")

    failed = False
    with tempfile.TemporaryDirectory(prefix="ehss_quickstart_") as tmp:
        clone = Path(tmp) / "clone"
        subprocess.run(["git", "clone", "-q", str(args.repo), str(clone)], check=True)
        commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=clone,
                                capture_output=True, text=True, check=True).stdout.strip()
        env = dict(os.environ)
        env.pop("VIRTUAL_ENV", None)
        if args.without_mingw:
            env["PATH"] = path_without(MINGW, Path(tmp) / "bin")
        print(f"fresh clone of commit {commit}; PATH "
              f"{'without' if args.without_mingw else 'with'} MinGW-w64; "
              f"{os.cpu_count()} cores")
        print("")
        print(f"{'command':<12} {'exit':>4} {'wall time':>10}  result")
        for target in targets:
            start = time.perf_counter()
            proc = subprocess.run(["make", target], cwd=clone, env=env, capture_output=True,
                                  text=True, check=False)
            wall = time.perf_counter() - start
            result = ""
            if target == "test":
                result = pytest_counts(proc.stdout)
            else:
                status = subprocess.run(["git", "status", "--porcelain"], cwd=clone,
                                        capture_output=True, text=True, check=True).stdout
                changed = [line[3:] for line in status.splitlines()]
                result = ("git status clean" if not changed else
                          f"git status: {len(changed)} changed ({', '.join(changed[:5])})")
                failed |= bool(changed)
            if target in ("fmus", "paper"):
                lines = [line for line in proc.stdout.splitlines()
                         if line.startswith("native FMU platforms:")]
                result += f"; {lines[-1]}" if lines else ""
            failed |= proc.returncode != 0
            print(f"make {target:<7} {proc.returncode:>4} {wall / 60:>7.1f} min  {result}",
                  flush=True)
            if proc.returncode != 0:
                print(proc.stderr[-2000:], file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
