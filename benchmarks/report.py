"""Run the benchmark scripts and write the benchmarks page: machine, date, commands, figures.

    .venv/bin/python benchmarks/report.py [--quick] [--fmu-dir fmus] [-o FILE]
                                          [--only NAME ... [--update]] [--dry-run]
                                          [--list]

``make bench`` builds ``fmus/`` and runs this with the defaults, which writes
``docs/benchmarks.md``. Each benchmark runs as its own subprocess (the same command a user
types, shown on the page), one after the other, and the page holds what it printed.
``--quick`` runs every script with a short horizon and few repetitions (a check that the
scripts and this page work, not figures to quote) and writes ``out/benchmarks_quick.md``
unless ``-o`` says otherwise. ``--only NAME ... --update`` runs those benchmarks and
replaces only their sections and summary rows in the existing page (each saying when and
on which commit it ran), keeping the rest. ``--dry-run`` writes the page with the commands but runs
nothing. Exit status 0 when every benchmark exited 0, 1 when one failed (the page is
written either way, with the failure and the end of its stderr), 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import os
import platform
import re
import shlex
import subprocess
import sys
import textwrap
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH_DIR = ROOT / "benchmarks"
DEFAULT_OUTPUT = ROOT / "docs" / "benchmarks.md"
QUICK_OUTPUT = ROOT / "out" / "benchmarks_quick.md"
#: Placeholder in a benchmark's arguments for the directory of the built FMUs.
FMU_DIR = "{fmu_dir}"
#: Lines of a failed benchmark's stderr kept on the page.
STDERR_TAIL = 20


@dataclass(frozen=True)
class Benchmark:
    """One entry of the page: ``script`` in benchmarks/ run with ``args`` (``quick_args``
    with ``--quick``); ``{fmu_dir}`` in an argument is replaced by the FMU directory."""

    name: str
    title: str
    script: str
    args: tuple[str, ...]
    quick_args: tuple[str, ...]
    what: str


#: Every benchmark of the page, in page order. A new script in benchmarks/ gets an entry
#: here (tests/test_bench_report.py fails while one is missing).
BENCHMARKS: tuple[Benchmark, ...] = (
    Benchmark(
        "master", "Master: the paper scenario through both FMUs", "bench_master.py",
        ("--fmu-dir", FMU_DIR), ("--fmu-dir", FMU_DIR, "--stop-time", "2"),
        "Wall time and real-time factor of `paper_no_load` (16 s at 1 ms, ASMC) through "
        "EhssPlant and EhssController, then per step: time inside the two doSteps, in the "
        "other FMI calls, and the master's own time. Targets: >= 30x real time, <= 5 us "
        "master's own time per step."),
    Benchmark(
        "master_native_plant", "Master with the native C plant", "bench_master.py",
        ("--fmu-dir", FMU_DIR, "--plant-fmu", f"{FMU_DIR}/EhssPlantNative.fmu"),
        ("--fmu-dir", FMU_DIR, "--plant-fmu", f"{FMU_DIR}/EhssPlantNative.fmu",
         "--stop-time", "2"),
        "The same scenario with `EhssPlantNative.fmu` (C) as the plant and the pythonfmu "
        "controller."),
    Benchmark(
        "native", "The native pair: master, libcosim, a 1,000-run sweep", "bench_native.py",
        ("--fmu-dir", FMU_DIR), ("--fmu-dir", FMU_DIR, "--stop-time", "2", "--runs", "8"),
        "`paper_no_load` through EhssPlantNative and EhssControllerNative: the master's C "
        "step loop (wall and CPU real-time factor, time in the FMI calls and the master's "
        "own), the public `api.simulate`; the exported native SSP package in libcosim "
        "against the master's Jacobi loop; a Monte Carlo sweep of 1,000 plants "
        "(`scenarios/sweeps/native_mc.toml`) on 2 Dask workers. Targets: >= 2000x real "
        "time, libcosim within 2x, <= 60 s for the sweep."),
    Benchmark(
        "bulk", "Bulk work against the free C loop", "bench_bulk.py",
        ("--fmu-dir", FMU_DIR),
        ("--fmu-dir", FMU_DIR, "--stop-time", "2", "--runs", "16", "--py-runs", "2",
         "--scale", "64"),
        "Every figure a ratio against the native pair's free C step loop measured in the "
        "same run: `api.simulate` warm (the loaded scenario run again on a shared runner; "
        "the scenario file loaded for each run beside it) and cold (the file and a fresh "
        "runner each time; the first run of a new process beside it), on both FMU pairs; the "
        "1,000-run sweep `native_mc` on 2 local Dask workers against its floor (runs x "
        "loop / workers), and a short pythonfmu sweep; the client's peak memory of a "
        "1,000-run and a 10,000-run sweep on an external cluster (separate `dask "
        "scheduler` and `dask worker` processes) and whether it stores the same results as "
        "the local cluster. Targets: warm within 1.5x, cold within 4x, sweep within 2x the "
        "floor (whole call + 3 s), 10,000-run client memory within 1.5x."),
    Benchmark(
        "plant", "Plant FMU: one 1 ms step", "bench_plant.py",
        ("--fmu", f"{FMU_DIR}/EhssPlant.fmu"),
        ("--fmu", f"{FMU_DIR}/EhssPlant.fmu", "--steps", "500", "--h-max", "5e-4"),
        "Median cost of one closed-loop plant step (P control on the paper sinusoid) in the "
        "physics alone and through fmpy, with the `physics.py` reference and the C core "
        "(`rk4_core` 1 and 2), beside a trivial pythonfmu slave (`y = u`) timed in the same "
        "run: pythonfmu's fixed cost per call. Target: <= 10 us per fmpy doStep at the "
        "default h_max."),
    Benchmark(
        "plant_native", "Native plant FMU: one 1 ms step", "bench_plant.py",
        ("--fmu", f"{FMU_DIR}/EhssPlantNative.fmu", "--h-max", "5e-4"),
        ("--fmu", f"{FMU_DIR}/EhssPlantNative.fmu", "--steps", "500", "--h-max", "5e-4",
         "--no-baseline"),
        "The same step through `EhssPlantNative.fmu` (C, no Python in the FMU)."),
    Benchmark(
        "controller", "Controller: one 1 ms sample", "bench_controller.py",
        (), ("--samples", "1000"),
        "Cost per sample of the plain controller core (each law with each estimator) and "
        "of the FMU through fmpy (set 9 inputs, doStep, get 9 outputs); best of 3."),
    Benchmark(
        "masters", "The same SSP package in three masters", "bench_masters.py",
        ("--repeats", "5"), ("--repeats", "1", "--stop-time", "0.5"),
        "The interop reference case (2 s, Jacobi) exported as SSP and run by this "
        "project's master, by ecos in process (ecospy, with and without a recorder) and by "
        "fmpy's SSP runner; best of the repeats. \"loop\" is the stepping loop, \"total\" "
        "includes loading and initialising the FMUs."),
    Benchmark(
        "sweep", "Sweep throughput with 1 and 2 Dask workers", "bench_sweep.py",
        ("--runs", "40"), ("--runs", "4", "--stop-time", "2"),
        "Runs per minute of the paper scenario (16 s, ASMC, a different plant per run) "
        "with one and two workers after a warm-up run per worker, and the scaling "
        "efficiency rpm(2) / (2 rpm(1)). Target: >= 85 % on 2 cores. The client and the "
        "Dask scheduler share the cores with the workers."),
    Benchmark(
        "tuning", "Robust tuning: the cost of one candidate", "bench_tuning.py",
        ("--fmu-dir", FMU_DIR), ("--fmu-dir", FMU_DIR, "--horizon", "2"),
        "One candidate of the robust tuning (the robust set's runs and the gain check, "
        "the records' horizon) evaluated again for the best preset of each law and plant "
        "set, on each FMU pair that is built: its robust cost (equal to its record's) and "
        "its wall time, and the serial time of all committed tunings at that rate."),
    Benchmark(
        "fit", "ehss fit: four plant parameters from one 10 s experiment", "bench_fit.py",
        (), ("--stop-time", "2", "--repeat", "1"),
        "`ehss fit` on the shipped example (`scenarios/fit_example/multisine.csv`: beta_e, "
        "Kv, F_c and B from a 10 s experiment at 500 Hz) on the native pair, without plots: "
        "wall and CPU time, and how many simulations it took (optimiser, Jacobian, the "
        "noise draws of the standard errors). Target: <= 60 s on 2 cores."),
    Benchmark(
        "quickstart_paper", "The quick start: make paper from a fresh clone",
        "bench_quickstart.py", ("--targets", "paper", "--without-mingw"),
        ("--targets", "fmus", "--without-mingw"),
        "The README's first command as a new user runs it: a `git clone` of the committed "
        "state, then `make paper` (the venv, `ehss build`, the study on its defaults: the "
        "native pair, one worker per core) with the MinGW-w64 cross compiler hidden from "
        "PATH, so the build keeps the committed win64 binaries. Its wall time, and whether "
        "it left `git status` clean. It takes longer when other work shares the cores."),
    Benchmark(
        "quickstart_test", "The quick start: make test from a fresh clone",
        "bench_quickstart.py", ("--targets", "test"), ("--targets", "fmus"),
        "The README's second command from a fresh clone: `make test` (the venv, ruff, the "
        "whole suite on two pytest-xdist workers), with every tool of the README's "
        "`apt-get install` line. Its wall time and pytest's counts. It takes longer when "
        "other work shares the cores."),
)


@dataclass(frozen=True)
class Outcome:
    """What one benchmark did: ``returncode`` None means it was not run (dry run)."""

    benchmark: Benchmark
    command: tuple[str, ...]
    returncode: int | None
    seconds: float
    stdout: str
    stderr: str


def display_path(path: Path | str) -> str:
    """``path`` relative to the repository when inside it, else as given."""
    path = Path(os.path.abspath(path))  # not resolve(): keep .venv/bin/python a venv path
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def command_for(bench: Benchmark, quick: bool, fmu_dir: Path,
                python: str = sys.executable) -> tuple[str, ...]:
    """The command line of ``bench``, paths relative to the repository where possible
    (the commands run with the repository as working directory)."""
    fmu = display_path(fmu_dir)
    args = bench.quick_args if quick else bench.args
    return (display_path(python), display_path(BENCH_DIR / bench.script),
            *(a.replace(FMU_DIR, fmu) for a in args))


def run_benchmark(bench: Benchmark, command: Sequence[str], timeout: float | None = None,
                  cwd: Path = ROOT) -> Outcome:
    """Run ``command`` in ``cwd`` and capture what it prints. A timeout counts as a
    failure (return code -9, the reason in stderr)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    start = time.perf_counter()
    try:
        done = subprocess.run(list(command), cwd=cwd, env=env, capture_output=True,
                              text=True, timeout=timeout, check=False)
        code, out, err = done.returncode, done.stdout, done.stderr
    except subprocess.TimeoutExpired as exc:
        code = -9
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        err = f"timed out after {timeout:g} s"
    return Outcome(bench, tuple(command), code, time.perf_counter() - start, out, err)


def _read(path: str) -> str:
    try:
        return Path(path).read_text()
    except OSError:
        return ""


def _first_line(command: Sequence[str]) -> str:
    try:
        done = subprocess.run(list(command), capture_output=True, text=True, timeout=30,
                              check=False, cwd=ROOT)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    lines = (done.stdout or done.stderr).strip().splitlines()
    return lines[0].strip() if done.returncode == 0 and lines else "unknown"


def cpu_model() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), else what platform reports."""
    info = _read("/proc/cpuinfo")

    def field(name: str) -> str | None:
        match = re.search(rf"^{name}\s*:\s*(.+)$", info, re.MULTILINE)
        return match.group(1).strip() if match else None

    model = field("model name")
    if model is None:
        return platform.processor() or platform.machine() or "unknown"
    family, number = field("cpu family"), field("model")
    return f"{model} (family {family}, model {number})" if family and number else model


def memory_gib() -> str:
    match = re.search(r"^MemTotal:\s*(\d+) kB", _read("/proc/meminfo"), re.MULTILINE)
    return f"{int(match.group(1)) / 2**20:.1f} GiB" if match else "unknown"


def os_name() -> str:
    match = re.search(r'^PRETTY_NAME="?([^"\n]+)"?', _read("/etc/os-release"), re.MULTILINE)
    kernel = f"{platform.system()} {platform.release()} {platform.machine()}"
    return f"{match.group(1)} ({kernel})" if match else kernel


def package_versions() -> dict[str, str]:
    """Installed version of every runtime dependency of the project (pyproject.toml)."""
    try:
        requirements = importlib.metadata.requires("ehss-cosim") or []
    except importlib.metadata.PackageNotFoundError:
        requirements = []
    names = [re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0] for r in requirements
             if "extra ==" not in r]
    versions = {}
    for name in ["ehss-cosim", *names]:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def git_revision() -> str:
    """The commit benchmarked, with ``+ local changes`` when the tree differs from it."""
    commit = _first_line(["git", "rev-parse", "--short=12", "HEAD"])
    if commit == "unknown":
        return commit
    try:
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, capture_output=True, text=True, timeout=30,
                               check=False).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        dirty = ""
    return f"{commit} + local changes" if dirty else commit


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def machine_info() -> dict[str, str]:
    """The machine and software the benchmarks ran on, as label -> text."""
    cores = os.cpu_count()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else cores
    return {
        "CPU": cpu_model(),
        "cores": f"{cores} ({usable} usable by this process)",
        "memory": memory_gib(),
        "OS": os_name(),
        "Python": f"{platform.python_implementation()} {platform.python_version()} "
                  f"({display_path(sys.executable)})",
        "C compiler": _first_line(["cc", "--version"]),
        "commit": git_revision(),
    }


def anchor(title: str) -> str:
    """The link target Markdown renderers (GitHub, GitLab) give the heading ``title``."""
    return re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-")


def _para(text: str) -> str:
    return textwrap.fill(text, width=90, break_on_hyphens=False, break_long_words=False)


def _fence(text: str) -> str:
    return f"```text\n{text.rstrip()}\n```" if text.strip() else "(no output)"


def render(machine: dict[str, str], versions: dict[str, str], outcomes: Sequence[Outcome],
           started: datetime.datetime, quick: bool, load_before: str, load_after: str,
           regenerate: str) -> str:
    """The benchmarks page as Markdown."""
    kind = ("a quick run (short horizons, few repetitions): it checks the scripts and "
            "this page; its figures are not for quoting" if quick else "a full run")
    lines = [
        "# Benchmarks",
        "",
        f"<!-- Generated by benchmarks/report.py ({regenerate}); edit that script, not "
        "this page. -->",
        "",
        _para("Every performance figure of the project lives on this page, with the "
              f"command that printed it. This page is {kind}, written by `{regenerate}`: "
              "each script in `benchmarks/` runs as its own process, one after the other, "
              "and its output is copied below unchanged."),
        "",
        _para("**How to read it.** The figures depend on the machine below and on what "
              "else ran on it: the machine may be shared with other work, and its speed can "
              "change from minute to minute. Compare ratios taken within one run (for "
              "example an FMU's doStep against the trivial pythonfmu slave timed beside it, "
              "or one worker against two), not absolute figures across runs or machines. "
              "To compare two versions of the code, run the same command on both, "
              "alternating, in one sitting."),
        "",
        "## Machine",
        "",
        "| | |",
        "|---|---|",
        f"| date (UTC) | {started:%Y-%m-%d %H:%M} |",
        *(f"| {label} | {value} |" for label, value in machine.items()),
        f"| load average (1, 5, 15 min) before / after | {load_before} / {load_after} |",
        "",
        _para("Packages: " + ", ".join(f"{name} {version}"
                                       for name, version in versions.items()) + "."),
        "",
        "## Summary",
        "",
        "| benchmark | command | exit status | wall time |",
        "|---|---|---|---|",
    ]
    for o in outcomes:
        status = "not run" if o.returncode is None else str(o.returncode)
        wall = "" if o.returncode is None else f"{o.seconds:.0f} s"
        lines.append(f"| [{o.benchmark.title}](#{anchor(o.benchmark.title)}) | "
                     f"`{shlex.join(o.command)}` | {status} | {wall} |")
    for o in outcomes:
        lines += ["", f"## {o.benchmark.title}", "", _para(o.benchmark.what), "", "```sh",
                  shlex.join(o.command), "```", ""]
        if o.returncode is None:
            lines.append("Not run (dry run).")
            continue
        lines += [f"Exit status {o.returncode}, {o.seconds:.0f} s wall time. Output:", "",
                  _fence(o.stdout)]
        if o.returncode != 0:
            tail = "\n".join(o.stderr.rstrip().splitlines()[-STDERR_TAIL:])
            lines += ["", "**Failed.** Last lines of its stderr:", "", _fence(tail)]
    return "\n".join(lines) + "\n"


def _sections(page: str) -> dict[str, str]:
    """{title: text} of every ``## title`` section of a page (to the next one)."""
    parts = re.split(r"^## (.+)$", page, flags=re.M)
    return {title: body for title, body in zip(parts[1::2], parts[2::2], strict=True)}


def update_page(old: str, new: str, chosen: Sequence[Benchmark], note: str) -> str:
    """``old`` with the sections and summary rows of ``chosen`` taken from ``new`` (a page
    of only those), each such section opening with ``note``; a benchmark not yet on
    ``old`` is added in page order (:data:`BENCHMARKS`)."""
    fresh = _sections(new)
    sections = _sections(old)
    head = re.split(r"^## ", old, maxsplit=1, flags=re.M)[0]
    rows = {anchor(b.title): row for b in BENCHMARKS
            for row in fresh.get("Summary", "").splitlines()
            if row.startswith(f"| [{b.title}](#{anchor(b.title)})")}
    for bench in chosen:
        sections[bench.title] = f"\n\n{_para(note)}{fresh[bench.title]}"
    summary = sections.get("Summary", "")
    lines = summary.splitlines()
    body = [line for line in lines if line.startswith("| [")]
    kept = {line.split("](#")[1].split(")")[0]: line for line in body}
    kept.update(rows)
    ordered = [kept[anchor(b.title)] for b in BENCHMARKS if anchor(b.title) in kept]
    start = lines.index(body[0]) if body else len(lines)
    sections["Summary"] = "\n".join([*lines[:start], *ordered, "", ""])
    order = ["Machine", "Summary", *(b.title for b in BENCHMARKS)]
    titles = [t for t in order if t in sections] + [t for t in sections if t not in order]
    return head + "\n\n".join(f"## {t}{sections[t].rstrip()}" for t in titles) + "\n"


def select(names: Sequence[str] | None) -> list[Benchmark]:
    """The benchmarks named (all when ``names`` is empty), in page order."""
    if not names:
        return list(BENCHMARKS)
    known = {b.name for b in BENCHMARKS}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown benchmark {', '.join(unknown)} "
                         f"(known: {', '.join(sorted(known))})")
    return [b for b in BENCHMARKS if b.name in names]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="short runs; default output out/benchmarks_quick.md")
    parser.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus",
                        help="directory of the built FMUs (`ehss build`), default fmus/")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="page to write (default docs/benchmarks.md; --quick: "
                             "out/benchmarks_quick.md)")
    parser.add_argument("--only", nargs="+", metavar="NAME",
                        help="run only these benchmarks (see --list)")
    parser.add_argument("--dry-run", action="store_true",
                        help="write the page with the commands, run nothing")
    parser.add_argument("--list", action="store_true", help="print the benchmarks and exit")
    parser.add_argument("--update", action="store_true",
                        help="with --only: replace only these benchmarks' sections and "
                             "summary rows in the existing page, keep the rest")
    parser.add_argument("--timeout", type=float, default=3600.0,
                        help="seconds per benchmark before it counts as failed")
    args = parser.parse_args(argv)
    try:
        chosen = select(args.only)
    except ValueError as exc:
        parser.error(str(exc))
    if args.update and not args.only:
        parser.error("--update needs --only NAME ...")
    if args.list:
        for b in BENCHMARKS:
            print(f"{b.name:20s} {shlex.join(command_for(b, args.quick, args.fmu_dir))}")
        return 0
    if not args.dry_run:
        needed = ["EhssPlant.fmu", "EhssController.fmu", "EhssPlantNative.fmu"]
        missing = [n for n in needed if not (args.fmu_dir / n).is_file()]
        if missing:
            parser.error(f"{display_path(args.fmu_dir)}: missing {', '.join(missing)} "
                         "(run `ehss build -o DIR` or `make bench`)")
    output = args.output or (QUICK_OUTPUT if args.quick else DEFAULT_OUTPUT)
    if args.update and not output.is_file():
        parser.error(f"--update: {display_path(output)} does not exist (run the full page "
                     "first)")
    started = datetime.datetime.now(datetime.UTC)
    load_before = load_average()
    machine = machine_info()  # before the runs: the commit and tree they ran on
    machine["FMUs"] = (f"`{display_path(args.fmu_dir)}/` for the scripts given `--fmu-dir` "
                       "or `--fmu`; the others build theirs from the sources")
    outcomes = []
    for i, bench in enumerate(chosen, 1):
        command = command_for(bench, args.quick, args.fmu_dir)
        if args.dry_run:
            outcomes.append(Outcome(bench, command, None, 0.0, "", ""))
            continue
        print(f"[{i}/{len(chosen)}] {shlex.join(command)}", file=sys.stderr, flush=True)
        outcome = run_benchmark(bench, command, args.timeout)
        print(f"    exit {outcome.returncode}, {outcome.seconds:.0f} s", file=sys.stderr,
              flush=True)
        outcomes.append(outcome)
    regenerate = "make bench" if not args.quick and not args.only else \
        shlex.join(["benchmarks/report.py", *(argv if argv is not None else sys.argv[1:])])
    page = render(machine, package_versions(), outcomes, started, args.quick,
                  load_before, load_average(), regenerate)
    if args.update:
        note = (f"Measured on its own by `{regenerate}` at commit {machine['commit']}, on "
                f"the machine above." if not args.dry_run else
                f"Not measured yet: `{regenerate.replace(' --dry-run', '')}` measures it.")
        page = update_page(output.read_text(), page, [o.benchmark for o in outcomes], note)
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(page)
    failed = [o.benchmark.name for o in outcomes if o.returncode not in (None, 0)]
    print(f"wrote {display_path(output)}"
          + (f"; FAILED: {', '.join(failed)}" if failed else ""), file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
