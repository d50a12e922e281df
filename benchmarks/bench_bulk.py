"""Bulk work against the free C step loop: single runs, a sweep, sweep scale, both pairs.

    .venv/bin/python benchmarks/bench_bulk.py [--fmu-dir fmus] [--stop-time 16]
                                             [--runs 1000] [--workers 2] [--py-runs 8]
                                             [--scale 10000] [--scale-stop-time 2]
                                             [--no-tuning]

Every figure is a ratio against the free loop measured in the same run (the master's C
step loop, ``orchestration/master/loop.c``, on ``scenarios/paper_no_load.toml``: best of
5 free runs, FMUs already initialised), so a machine shared with other work shows in both
sides of a ratio:

1. ``api.simulate`` of the scenario on the native pair (EhssPlantNative +
   EhssControllerNative), results as a pandas frame and judged: warm (the scenario loaded
   once and run again on a shared ``ScenarioRunner``, best of 10; beside it the scenario
   file loaded again for each run) and cold (the scenario file and a fresh runner each
   time, best of 3, in this process: the scenario read and its plan looked up, the probe
   record and the extraction cache (``orchestration/master/fmu_cache.py``) looked up and
   checked, the FMUs loaded, instantiated, run and freed; the model descriptions and the
   checks of FMU files already read in this process are not repeated). Then the first
   run of a new Python process, after its imports: the same plus reading and checking
   the scenario and the FMUs. Targets: warm within 1.5x the loop, cold within 4x.
2. The same on the pythonfmu pair (EhssPlant + EhssController), against that pair's own
   free loop (pythonfmu's fixed cost per call is its floor).
3. The sweep ``scenarios/sweeps/native_mc.toml`` (``--runs`` plants, ``--workers`` Dask
   workers of a local cluster): from the first submission to the last run stored, against
   the floor ``runs x loop / workers`` (target: within 2x), and the whole call
   (validation, cluster start, summary; target: within 2x the floor + 3 s); then the
   same sweep on the pythonfmu pair with ``--py-runs`` runs, against its floor.
4. Scale (``--scale`` > 0): the sweep of ``--runs`` and of ``--scale`` plants at
   ``--scale-stop-time`` s, each as ``ehss sweep --scheduler`` on an external Dask
   cluster (a ``dask scheduler`` process and a ``dask worker`` process of ``--workers``
   worker processes): the peak resident memory of the client process of each (target:
   the larger sweep within 1.5x the smaller one's), and whether the smaller one stored
   the same results as the same sweep on the local cluster.

5. Tuning: one robust-cost evaluation (``evaluate_candidate``: the robust set's runs and
   the gain check) of the best committed ASMC preset of the paper plant set on the
   native pair at ``make tune``'s horizon, against its floor (as many free loops of that
   horizon as it has runs; target: within 2x); then the estimate of ``make tune`` on its
   default budget (the Makefile's ``TUNE_OPTIONS``: plant sets x laws x seeds x
   population x (generations + 1) candidates, on ``--workers`` workers at this rate).

The load average is printed before and after: on a shared machine the sweep (long) and
the loop (short, best of 5) see different shares of the cores, which inflates the sweep's
ratio; compare runs only at similar load.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

from orchestration.api import ScenarioRunner, simulate
from orchestration.master.algorithm import time_grid
from orchestration.master.execution import Runner, run_steps
from orchestration.scenario import build_system, load_scenario, scenario_inputs

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios/paper_no_load.toml"
SWEEP = ROOT / "scenarios/sweeps/native_mc.toml"
VERDICT = {True: "met", False: "NOT met"}
PAIRS = {"native": ("EhssPlantNative.fmu", "EhssControllerNative.fmu"),
         "pythonfmu": ("EhssPlant.fmu", "EhssController.fmu")}


def pair_overrides(fmus: Path, pair: str, stop_time: float) -> dict[str, object]:
    """The scenario overrides that select the FMU pair ``pair`` of ``fmus``."""
    plant, controller = PAIRS[pair]
    return {"stop_time": stop_time, "fmus.plant": str(fmus / plant),
            "fmus.controller": str(fmus / controller)}


def free_loop(overrides: dict[str, object], repeats: int = 5,
              cpu: bool = False) -> float:
    """Wall time [s] of the fastest of ``repeats`` free runs of the step loop (its CPU
    time with ``cpu``)."""
    scenario = load_scenario(SCENARIO, overrides)
    system = build_system(scenario)
    times = time_grid(scenario.n_steps, scenario.step_num, scenario.step_den)
    inputs = scenario_inputs(scenario, times)
    clock = time.process_time if cpu else time.perf_counter
    best = float("inf")
    with Runner(system) as runner:
        for _ in range(repeats):
            _, comps, record = runner.prepare(system, inputs, times)
            start = clock()
            run_steps(comps, record, times, scenario.step)
            best = min(best, clock() - start)
    return best


def process_cpu_seconds() -> float:
    """CPU time of the calling process [s]; run on each worker."""
    return time.process_time()


def single_runs(overrides: dict[str, object], warm_repeats: int, cold_repeats: int
                ) -> dict[str, float]:
    """Wall times [s] of ``api.simulate``, best of the repeats: ``cold`` (the scenario
    file and a fresh runner each time), ``warm`` (one loaded scenario run again on a
    shared runner) and ``warm_file`` (the scenario file loaded again each run, shared
    runner)."""
    cold = float("inf")
    for _ in range(cold_repeats):
        start = time.perf_counter()
        result = simulate(SCENARIO, overrides=overrides)
        cold = min(cold, time.perf_counter() - start)
    assert isinstance(result.frame, pd.DataFrame) and result.ok, result.message
    scenario = load_scenario(SCENARIO, overrides)
    warm = warm_file = float("inf")
    with ScenarioRunner() as runner:
        simulate(scenario, runner=runner)
        for _ in range(warm_repeats):
            start = time.perf_counter()
            simulate(scenario, runner=runner)
            warm = min(warm, time.perf_counter() - start)
            start = time.perf_counter()
            simulate(SCENARIO, overrides=overrides, runner=runner)
            warm_file = min(warm_file, time.perf_counter() - start)
    return {"cold": cold, "warm": warm, "warm_file": warm_file}


#: One cold ``api.simulate`` in a new interpreter, timed after the imports.
FIRST_RUN = """
import json, sys, time
from orchestration.api import simulate
start = time.perf_counter()
result = simulate(sys.argv[1], overrides=json.loads(sys.argv[2]))
print(time.perf_counter() - start if result.ok else "failed: " + result.message)
"""


def first_run_in_new_process(overrides: dict[str, object]) -> float:
    """Wall time [s] of the first ``api.simulate`` of a new Python process (the imports
    not included): reading and checking the scenario and the FMUs, the probe record and
    the extraction cache looked up, the FMUs loaded and instantiated, run, results."""
    import json

    out = subprocess.run([sys.executable, "-c", FIRST_RUN, str(SCENARIO),
                          json.dumps(overrides)], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    return float(out)


def section_single(fmus: Path, pair: str, stop_time: float, number: int) -> float:
    """Sections 1 and 2; returns the pair's free loop [s]."""
    overrides = pair_overrides(fmus, pair, stop_time)
    native = pair == "native"
    loop = free_loop(overrides, 5 if native else 3)
    times = single_runs(overrides, 10 if native else 3, 3 if native else 2)
    first = first_run_in_new_process(overrides)
    warm, cold = times["warm"], times["cold"]
    print(f"{number}. api.simulate, paper_no_load {stop_time:g} s, {pair} pair: free loop "
          f"{loop * 1e3:.2f} ms; warm (shared runner) {warm * 1e3:.2f} ms = "
          f"{warm / loop:.2f}x the loop; cold (fresh runner) {cold * 1e3:.1f} ms = "
          f"{cold / loop:.2f}x")
    print(f"   warm, the scenario file loaded again each run: {times['warm_file'] * 1e3:.2f}"
          f" ms = {times['warm_file'] / loop:.2f}x; the first run of a new process "
          f"(imports excluded): {first * 1e3:.1f} ms = {first / loop:.2f}x")
    if native:
        print(f"   targets: warm within 1.5x {VERDICT[warm <= 1.5 * loop]}, cold within 4x "
              f"{VERDICT[cold <= 4.0 * loop]} (new process: "
              f"{VERDICT[first <= 4.0 * loop]})")
    return loop


def local_sweep(fmus: Path, pair: str, runs: int, workers: int, stop_time: float,
                out: Path) -> tuple[float, float, int, int, float]:
    """(sweep wall, whole call wall [s], runs ran, runs failed, the workers' CPU time
    during the sweep [s]) of native_mc on a local cluster of ``workers`` processes."""
    from orchestration.apps.sweep import load_sweep, run_sweep
    from orchestration.apps.sweep.cluster import open_client

    spec = load_sweep(SWEEP)
    plant, controller = PAIRS[pair]
    fixed = {**spec.fixed, "fmus.plant": str(fmus / plant),
             "fmus.controller": str(fmus / controller), "stop_time": stop_time}
    spec = dataclasses.replace(spec, samples=runs, fixed=fixed)
    start = time.perf_counter()
    with open_client(None, workers) as client:
        before = client.run(process_cpu_seconds)
        outcome = run_sweep(spec, out, client=client, progress=False)
        after = client.run(process_cpu_seconds)
    total = time.perf_counter() - start
    cpu = sum(after[w] - before[w] for w in after)
    return (outcome.report.wall_time_s, total, outcome.report.ran, outcome.report.failed,
            cpu)


def section_sweep(fmus: Path, args: argparse.Namespace, loops: dict[str, float],
                  work: Path) -> None:
    """Section 3."""
    for pair, runs in (("native", args.runs), ("pythonfmu", args.py_runs)):
        if runs <= 0:
            continue
        wall, total, ran, failed, cpu = local_sweep(fmus, pair, runs, args.workers,
                                                    args.stop_time, work / f"sweep_{pair}")
        floor = runs * loops[pair] / args.workers
        loop_cpu = free_loop(pair_overrides(fmus, pair, args.stop_time), 3, cpu=True)
        print(f"3. sweep native_mc on the {pair} pair, {ran} runs of {args.stop_time:g} s "
              f"on {args.workers} workers ({failed} failed): floor {floor:.2f} s; first "
              f"submission to last run stored {wall:.2f} s = {wall / floor:.2f}x the "
              f"floor; whole call {total:.2f} s = floor x 2 + {total - 2 * floor:.2f} s")
        print(f"   the workers' CPU time per run {cpu / ran * 1e3:.2f} ms = "
              f"{cpu / ran / loop_cpu:.2f}x the free loop's CPU time ({loop_cpu * 1e3:.2f} "
              f"ms); they had {cpu / (wall * args.workers) * 100:.0f} % of "
              f"{args.workers} cores during the sweep")
        if pair == "native":
            print(f"   targets: sweep within 2x the floor {VERDICT[wall <= 2 * floor]}, "
                  f"whole call within 2x the floor + 3 s "
                  f"{VERDICT[total <= 2 * floor + 3.0]}")


def sweep_file(folder: Path, fmus: Path, runs: int, stop_time: float) -> Path:
    """native_mc.toml with ``runs`` samples at ``stop_time`` s, its paths made absolute."""
    text = SWEEP.read_text()
    text = text.replace('scenario = "../paper_no_load.toml"', f'scenario = "{SCENARIO}"')
    text = text.replace('"../../fmus/', f'"{fmus.resolve()}/')
    text = text.replace("samples = 1000", f"samples = {runs}")
    text = text.replace('set = { ', f'set = {{ "stop_time" = {stop_time}, ', 1)
    path = folder / f"native_mc_{runs}.toml"
    path.write_text(text)
    return path


def peak_rss_of(command: list[str]) -> tuple[int, float, int]:
    """(exit status, wall time [s], peak resident memory [MiB]) of ``command``."""
    start = time.perf_counter()
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr.read().decode(errors="replace"))
    proc.stderr.close()
    return proc.returncode, time.perf_counter() - start, usage.ru_maxrss // 1024


def section_scale(fmus: Path, args: argparse.Namespace, work: Path) -> None:
    """Section 4: an external cluster, the client's peak memory at two sweep sizes."""
    from orchestration.apps.sweep import SweepStore

    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or "dask"
    scheduler_file = work / "scheduler.json"
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        import json

        address = json.loads(scheduler_file.read_text())["address"]
        worker = subprocess.Popen([dask, "worker", "--scheduler-file", str(scheduler_file),
                                   "--nworkers", str(args.workers), "--nthreads", "1",
                                   "--no-dashboard", "--host", "127.0.0.1"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        rss = {}
        for runs in (args.runs, args.scale):
            out = work / f"external_{runs}"
            code, wall, rss[runs] = peak_rss_of(
                [sys.executable, "-m", "orchestration.cli", "sweep",
                 str(sweep_file(work, fmus, runs, args.scale_stop_time)), "-o", str(out),
                 "--scheduler", address, "--quiet"])
            print(f"4. external cluster ({args.workers} worker processes), {runs} runs of "
                  f"{args.scale_stop_time:g} s: ehss sweep exited {code} after {wall:.1f} s; "
                  f"the client's peak RSS {rss[runs]} MiB")
        local_wall, _, _, _, _ = local_sweep(fmus, "native", args.runs, args.workers,
                                          args.scale_stop_time, work / "local_small")
        columns = ["run_id", "status"]
        external = SweepStore(work / f"external_{args.runs}").manifest_frame()
        local = SweepStore(work / "local_small").manifest_frame()
        metric_cols = sorted(c for c in local.columns if c.startswith(("metric.", "param.")))
        same = external[columns + metric_cols].sort_values("run_id").reset_index(drop=True) \
            .equals(local[columns + metric_cols].sort_values("run_id").reset_index(drop=True))
        print(f"   {args.runs} runs on the local cluster: {local_wall:.1f} s; same stored "
              f"results as the external cluster: {'yes' if same else 'NO'}")
        ratio = rss[args.scale] / rss[args.runs]
        print(f"   target: {args.scale} runs within 1.5x the peak RSS of {args.runs}: "
              f"{ratio:.2f}x, {VERDICT[ratio <= 1.5]}")
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()


def make_tune_plans() -> tuple[float, list]:
    """``make tune``'s plans, as ``ehss tune`` makes them from the Makefile's tune recipe
    (its ``--controllers`` and ``--param-set``) and ``TUNE_OPTIONS``: the horizon [s] and
    one :class:`~orchestration.apps.study.TunePlan` per plant set."""
    import re
    import shlex

    from orchestration.apps.study import plan_tuning
    from orchestration.cli.commands.common import split_controllers
    from orchestration.cli.commands.tune import parse_seeds
    from orchestration.resources import PRESETS_DIR

    text = (ROOT / "Makefile").read_text()
    line = next(line for line in text.splitlines() if line.startswith("TUNE_OPTIONS ?="))
    words = shlex.split(line.split("?=", 1)[1])
    options = dict(zip(words[::2], words[1::2], strict=True))
    recipe = text.split("\ntune:", 1)[1].split("\n\n", 1)[0]
    laws = split_controllers(re.search(r"--controllers (\S+)", recipe).group(1))
    sets = re.search(r"--param-set (\S+)", recipe).group(1).split(",")
    horizon = float(options["--horizon"])
    plans = [plan_tuning(ROOT / "scenarios" / "paper_no_load.toml", laws,
                         parse_seeds(options["--seeds"]), preset_dir=PRESETS_DIR,
                         param_set=ps, generations=int(options["--generations"]),
                         horizon=horizon, force=True,
                         per_coordinate=int(options["--population-per-coordinate"]))
             for ps in sets]
    return horizon, plans


def section_tuning(fmus: Path, workers: int) -> None:
    """Section 5."""
    from orchestration.apps.study import (
        StudySession,
        TuningOptions,
        evaluate_candidate,
        load_preset,
        run_spec,
        tuning_problem,
    )
    from orchestration.resources import PRESETS_DIR

    horizon, plans = make_tune_plans()
    records = [load_preset(p.stem, PRESETS_DIR)
               for p in sorted(PRESETS_DIR.glob("tuned_paper_asmc_s*.toml"))]
    record = min(records, key=lambda r: r["tuning"]["cost"])["tuning"]
    with StudySession(fmus, "native") as session:
        options = TuningOptions(horizon=horizon, h_max=record["plant_h_max_s"],
                                chain=record["chain"], robust=True)
        problem = tuning_problem(session, "no_load", "asmc", "paper", options)
        coords = {k: v["value"] for k, v in record["coordinates"].items()}
        evaluate_candidate(session, (problem, coords))  # the FMUs loaded once
        best = floor = float("inf")
        for _ in range(3):
            start = time.perf_counter()
            result = evaluate_candidate(session, (problem, coords))
            best = min(best, time.perf_counter() - start)
            # the floor: the free step loops of the same runs (each run's loop wall time)
            floor = min(floor, sum(run_spec(session, spec).wall_time_s
                                   for _, spec in problem.runs(problem.gains(coords))))
    runs = len(result.cases)
    print(f"5. tuning: one robust-cost evaluation (ASMC, paper set, native pair, {horizon:g} "
          f"s, {runs} runs, best of 3) {best * 1e3:.1f} ms; floor (the step loops of the "
          f"same {runs} runs) {floor * 1e3:.1f} ms: {best / floor:.2f}x; target within 2x "
          f"{VERDICT[best <= 2 * floor]}")
    candidates = sum(plan.candidates for plan in plans)
    presets = sum(len(plan.jobs) for plan in plans)
    estimate = candidates * best / workers
    print(f"   make tune on its default budget ({presets} presets, {candidates} candidates "
          f"of {horizon:g} s, as ehss tune plans them from the Makefile) on {workers} "
          f"workers at this ASMC rate: about {estimate / 60:.1f} min. An estimate only, "
          f"not a measurement of the 60-minute target: the laws' runs differ in cost, and "
          f"the searches add the work between candidates; `make tune` prints its estimate "
          f"and, at the end, its measured time")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus")
    parser.add_argument("--stop-time", type=float, default=16.0)
    parser.add_argument("--runs", type=int, default=1000, help="sweep runs (0: no sweep)")
    parser.add_argument("--py-runs", type=int, default=8,
                        help="runs of the pythonfmu pair's sweep (0: none)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scale", type=int, default=10000,
                        help="runs of the scale sweep (0: no scale section)")
    parser.add_argument("--scale-stop-time", type=float, default=2.0)
    parser.add_argument("--no-tuning", dest="tuning", action="store_false",
                        help="leave out the tuning section")
    args = parser.parse_args()
    fmus = args.fmu_dir.resolve()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    loops = {"native": section_single(fmus, "native", args.stop_time, 1),
             "pythonfmu": section_single(fmus, "pythonfmu", args.stop_time, 2)}
    with tempfile.TemporaryDirectory(prefix="ehss-bench-bulk-") as tmp:
        work = Path(tmp)
        if args.runs:
            section_sweep(fmus, args, loops, work)
        if args.scale and args.runs:
            section_scale(fmus, args, work)
    if args.tuning:
        section_tuning(fmus, args.workers)
    after = free_loop(pair_overrides(fmus, "native", args.stop_time))
    print(f"load average {os.getloadavg()[0]:.2f} after the runs; the native free loop "
          f"then {after * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
