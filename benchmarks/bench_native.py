"""Benchmark of the native pair (EhssPlantNative + EhssControllerNative): this project's
master, libcosim and a Monte Carlo sweep, side by side in one run.

    .venv/bin/python benchmarks/bench_native.py [--fmu-dir fmus] [--stop-time 16]
                                               [--runs 1000] [--workers 2]

1. The paper scenario (``scenarios/paper_no_load.toml``, ASMC, 1 ms) through the master's
   C step loop (``orchestration/master/loop.c``): the free loop's wall and CPU time (best
   of 5) as real-time factors, the time per step inside the two fmi2DoStep calls and the
   other FMI calls (a profiled run, each call timed with clock_gettime), and the master's
   own time (the same loop with no-op FMI functions); then the public entry
   ``orchestration.api.simulate`` (loading, initialisation and results included).
2. The same scenario, exported with the native FMUs (``ehss export-ssp``, Jacobi), in
   libcosim (libcosimpy) with a last-value observer, against this master's Jacobi loop on
   the same package: ``step(n)`` alone, best of 3, with the package's algorithm (its
   ``com.opensimulationplatform`` annotation: no worker threads) and with libcosim's
   default thread pool; and libcosim's own cost per step, measured on the package cut
   down to its source FMU (a table lookup per step) with no connections.
3. A Monte Carlo sweep of ``--runs`` plants (``scenarios/sweeps/native_mc.toml``: ASMC,
   four uncertain plant parameters, metrics only) on ``--workers`` Dask workers: the
   sweep's own wall time (first submission to last run stored) and the whole command's
   (validation of every run, cluster start, summary).

Targets: >= 2000x real time for 1., libcosim within 2x of this master for 2., <= 60 s
for 1,000 runs on 2 cores for 3. The machine may be shared: the load average and a
machine-speed figure (a fixed pure-Python workload, benchmarks/bench_master.py) are
printed beside the figures; compare runs only at similar machine-speed figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

from bench_master import CALIBRATION_NOTE, machine_calibration

from orchestration.master.algorithm import StepProfile, time_grid
from orchestration.master.execution import Runner, run_steps
from orchestration.master.native_loop import native_stepper
from orchestration.scenario import build_system, load_scenario, scenario_inputs

ROOT = Path(__file__).resolve().parents[1]
VERDICT = {True: "met", False: "NOT met"}


def fmu_dir_or_build(fmu_dir: Path | None) -> Path:
    """``fmu_dir``, or a temporary folder with the native FMUs built from the sources."""
    if fmu_dir is not None:
        return fmu_dir
    from controller_fmu.build import build_native_fmu as build_controller
    from orchestration.apps.ssp.source_fmu.native import build_native_source_fmu
    from plant_fmu.build import build_native_fmu as build_plant

    dest = Path(tempfile.mkdtemp(prefix="ehss-bench-native-"))
    platforms = ("linux64",)
    build_plant(dest, platforms=platforms)
    build_controller(dest, platforms=platforms)
    build_native_source_fmu(dest, platforms=platforms)
    return dest


def best_loop(runner: Runner, system, inputs, times, step: float, comps_map=None,
              repeats: int = 5) -> tuple[float, float]:
    """(wall, CPU) [s] of the fastest of ``repeats`` free runs of the step loop."""
    wall = cpu = float("inf")
    for _ in range(repeats):
        _, comps, record = runner.prepare(system, inputs, times)
        if comps_map is not None:
            comps = comps_map(comps)
        c0, t0 = time.process_time(), time.perf_counter()
        run_steps(comps, record, times, step)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def master(fmus: Path, stop_time: float) -> float:
    """Section 1; returns the free loop's wall time [s]."""
    from orchestration.api import simulate

    overrides = {"stop_time": stop_time, "fmus.plant": str(fmus / "EhssPlantNative.fmu"),
                 "fmus.controller": str(fmus / "EhssControllerNative.fmu")}
    scenario = load_scenario(ROOT / "scenarios/paper_no_load.toml", overrides)
    system = build_system(scenario)
    times = time_grid(scenario.n_steps, scenario.step_num, scenario.step_den)
    inputs = scenario_inputs(scenario, times)
    n = scenario.n_steps
    stepper = native_stepper()
    if stepper is None:
        raise SystemExit("the C step loop is unavailable (see the warning above)")
    with Runner(system) as runner:
        wall, cpu = best_loop(runner, system, inputs, times, scenario.step)
        _, comps, record = runner.prepare(system, inputs, times)
        prof = StepProfile()
        run_steps(comps, record, times, scenario.step, profile=prof)
        noop = stepper.noop_functions()
        own_wall, own_cpu = best_loop(runner, system, inputs, times, scenario.step,
                                      lambda cs: [dataclasses.replace(
                                          c, set_real=noop[0], do_step=noop[1],
                                          get_real=noop[2]) for c in cs])
    public = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        result = simulate(ROOT / "scenarios/paper_no_load.toml", overrides=overrides)
        public = min(public, time.perf_counter() - t0)
    us = 1e6 / n
    print(f"1. master, C step loop: paper_no_load {stop_time:g} s, {n} steps, EhssPlantNative "
          f"+ EhssControllerNative, Gauss-Seidel")
    print(f"   free loop (best of 5): wall {wall * 1e3:.1f} ms = {stop_time / wall:.0f}x real "
          f"time ({wall * us:.2f} us/step); CPU {cpu * 1e3:.1f} ms = {stop_time / cpu:.0f}x "
          f"({cpu * us:.2f} us/step)")
    print(f"   per step (profiled run, each call timed): fmi2DoStep x2 {prof.do_step * us:.2f} "
          f"us, fmi2SetReal/GetReal x4 {prof.other_fmi * us:.2f} us")
    print(f"   master's own time (no-op FMI functions, best of 5): {own_wall * us:.2f} us/step "
          f"wall, {own_cpu * us:.2f} us/step CPU")
    print(f"   api.simulate (load, initialise, run, results; best of 3): {public * 1e3:.0f} ms "
          f"= {stop_time / public:.0f}x real time; status {result.status}")
    print(f"   target >= 2000x real time: wall {VERDICT[stop_time / wall >= 2000]}, CPU "
          f"{VERDICT[stop_time / cpu >= 2000]}")
    return wall


def libcosim(fmus: Path, stop_time: float, work: Path) -> None:
    """Section 2."""
    from orchestration.apps.ssp.export import export_scenario
    from orchestration.apps.ssp.reader import read_ssp
    from orchestration.apps.ssp.run_ssp import system_structure
    from orchestration.apps.ssp.third_party import run_libcosim
    from orchestration.apps.ssp.writer import write_ssp

    overrides = {"stop_time": stop_time, "algorithm": "jacobi",
                 "fmus.plant": str(fmus / "EhssPlantNative.fmu"),
                 "fmus.controller": str(fmus / "EhssControllerNative.fmu")}
    scenario = load_scenario(ROOT / "scenarios/paper_no_load.toml", overrides)
    ssp = export_scenario(scenario, work / "native.ssp")
    n, h = scenario.n_steps, scenario.step

    def best(package: Path, variable: str, package_algorithm: bool = True) -> float:
        return min(run_libcosim(package, h, n, [variable], record=False,
                                package_algorithm=package_algorithm).step_seconds
                   for _ in range(3))

    theirs = best(ssp, "plant.x")
    pooled = best(ssp, "plant.x", package_algorithm=False)
    desc = read_ssp(ssp, work / "unpacked")
    # libcosim's own cost: the package cut down to its source FMU (a table lookup per
    # step), no connections
    source = dataclasses.replace(desc, components=[c for c in desc.components
                                                   if c.name == "source"],
                                 connections=[], order=["source"])
    floor = best(write_ssp(source, work / "source_only.ssp"), "source.x_ref")
    system = system_structure(desc)
    times = time_grid(n, scenario.step_num, scenario.step_den)
    with Runner(system) as runner:
        ours, _ = best_loop(runner, system, [], times, h, repeats=3)
    us = 1e6 / n
    print(f"2. libcosim (libcosimpy), the exported native package, Jacobi, {n} steps, step(n) "
          f"alone, best of 3:")
    print(f"   the package's algorithm (fixed step, no worker threads): {theirs * 1e3:.0f} ms = "
          f"{stop_time / theirs:.0f}x real time ({theirs * us:.2f} us/step)")
    print(f"   libcosim's default thread pool (step size passed): {pooled * 1e3:.0f} ms "
          f"({pooled * us:.2f} us/step)")
    print(f"   libcosim with the package cut to its source FMU (one table lookup per step), "
          f"no connections: {floor * us:.2f} us/step")
    print(f"   this master on the same package: {ours * 1e3:.1f} ms ({ours * us:.2f} us/step): "
          f"libcosim / ours = {theirs / ours:.1f}; libcosim - ours = "
          f"{(theirs - ours) * us:.2f} us/step, more than this master's whole step with "
          f"every FMU call in it")
    print(f"   target libcosim within 2x of ours: {VERDICT[theirs <= 2.0 * ours]}")


def sweep(runs: int, workers: int, stop_time: float, fmus: Path, work: Path) -> None:
    """Section 3."""
    from orchestration.apps.sweep import load_sweep, run_sweep

    spec = load_sweep(ROOT / "scenarios/sweeps/native_mc.toml")
    fixed = {**spec.fixed, "fmus.plant": str(fmus / "EhssPlantNative.fmu"),
             "fmus.controller": str(fmus / "EhssControllerNative.fmu")}
    if stop_time != 16.0:
        fixed["stop_time"] = stop_time
    spec = dataclasses.replace(spec, samples=runs, fixed=fixed)
    cpu0, start = time.process_time(), time.perf_counter()
    outcome = run_sweep(spec, work / "sweep", workers=workers, progress=False)
    total = time.perf_counter() - start
    report = outcome.report
    print(f"3. sweep native_mc, {report.ran} runs of {stop_time:g} s on {workers} workers: "
          f"{report.wall_time_s:.1f} s from the first submission to the last run stored "
          f"({report.ran / report.wall_time_s:.1f} runs/s), {total:.1f} s for the whole "
          f"command (validation, cluster, summary); {report.failed} failed; this process "
          f"(client + scheduler) {time.process_time() - cpu0:.1f} s CPU")
    if runs == 1000 and workers == 2 and stop_time == 16.0:
        within = report.wall_time_s <= 60.0
        print(f"   target <= 60 s for 1,000 runs on 2 cores: sweep {VERDICT[within]}, whole "
              f"command {VERDICT[total <= 60.0]}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="folder with the native FMUs (default: build from the sources)")
    parser.add_argument("--stop-time", type=float, default=16.0)
    parser.add_argument("--runs", type=int, default=1000, help="sweep runs (0: no sweep)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    fmus = fmu_dir_or_build(args.fmu_dir)
    before = machine_calibration()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; machine speed "
          f"{before:.2f} us per pure-Python reference workload ({CALIBRATION_NOTE})")
    with tempfile.TemporaryDirectory(prefix="ehss-bench-native-") as tmp:
        master(fmus, args.stop_time)
        libcosim(fmus, args.stop_time, Path(tmp))
        if args.runs:
            sweep(args.runs, args.workers, args.stop_time, fmus, Path(tmp))
    after = machine_calibration()
    print(f"load average {os.getloadavg()[0]:.2f}; machine speed {after:.2f} us per reference "
          f"workload after the runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
