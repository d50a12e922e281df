"""Benchmark of the co-simulation master on the paper scenario through both project FMUs.

Prints the wall time and real-time factor of a free run, then, from a second run with
every FMI call timed, the time per step inside fmi2DoStep, inside the other FMI calls
(fmi2SetReal/fmi2GetReal) and the master's own time: the free run's wall time per step
minus the two FMI times (the profiled loop's own timer overhead is thus not charged to
the master). The steps run in the C loop (``orchestration/master/native_loop.py``), which
then also does the timing; ``EHSS_STEPPER=python`` measures the Python loop, the profiled
run then being that loop with each FMI function wrapped in a timer. Targets:
>= 30x real time, <= 5 us master's own time per step.

    .venv/bin/python benchmarks/bench_master.py [--fmu-dir fmus] [--stop-time 16]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

from orchestration.master.algorithm import StepProfile, time_grid
from orchestration.master.execution import Runner, run_steps
from orchestration.master.native_loop import native_stepper
from orchestration.scenario import build_system, load_scenario, scenario_inputs

ROOT = Path(__file__).resolve().parents[1]


def fmu_paths(fmu_dir: Path | None) -> tuple[Path, Path]:
    """Use the FMUs in ``fmu_dir`` if given, else build both from the sources."""
    if fmu_dir is not None:
        return fmu_dir / "EhssPlant.fmu", fmu_dir / "EhssController.fmu"
    from controller_fmu.build import build_fmu as build_controller
    from plant_fmu.build import build_fmu as build_plant

    dest = Path(tempfile.mkdtemp(prefix="ehss-bench-"))
    return build_plant(dest), build_controller(dest)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="directory with EhssPlant.fmu and EhssController.fmu "
                             "(default: build from the sources)")
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios/paper_no_load.toml")
    parser.add_argument("--stop-time", type=float, default=16.0)
    parser.add_argument("--controller", default="asmc")
    parser.add_argument("--plant-fmu", type=Path, default=None,
                        help="another plant FMU, e.g. the native EhssPlantNative.fmu")
    args = parser.parse_args()

    plant, ctrl = fmu_paths(args.fmu_dir)
    plant = args.plant_fmu or plant
    scenario = load_scenario(args.scenario, {
        "stop_time": args.stop_time, "controller.algorithm": args.controller,
        "fmus.plant": str(plant), "fmus.controller": str(ctrl)})
    system = build_system(scenario)
    times = time_grid(scenario.n_steps, scenario.step_num, scenario.step_den)
    inputs = scenario_inputs(scenario, times)
    n = scenario.n_steps
    with Runner(system) as runner:
        # 1. the public path, as `ehss run` uses it
        sim = runner.simulate(None, inputs, times, scenario.step)
        print(f"plant {plant.name}, controller {ctrl.name}; step loop: "
              f"{'C' if native_stepper() is not None else 'Python'}")
        print(f"scenario {scenario.name} ({args.controller}), {n} steps of "
              f"{scenario.step * 1e3:g} ms, status {sim.status}")
        print(f"  Runner.simulate: wall {sim.wall_time:.3f} s, "
              f"real-time factor {sim.realtime_factor:.1f}x")
        # 2. the bare loop, free-running, then with each FMI call timed
        _, comps, record = runner.prepare(system, inputs, times)
        calibration_before = machine_calibration()
        cpu0, start = time.process_time(), time.perf_counter()
        run_steps(comps, record, times, scenario.step)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
        calibration_after = machine_calibration()
        _, comps, record = runner.prepare(system, inputs, times)
        stepper = native_stepper()
        if stepper is not None:  # the C loop times each call itself (clock_gettime)
            prof = StepProfile()
            run_steps(comps, record, times, scenario.step, profile=prof)
            noop = stepper.noop_functions()
            noop_set, noop_step, noop_get = noop
            loop = "C loop (orchestration/master/native_loop.py)"
        else:  # the Python loop itself, its FMI functions wrapped in timers
            prof = StepProfile(steps=n)
            run_steps(timed_components(comps, prof), record, times, scenario.step)
            noop_set = noop_step = noop_get = _noop
            loop = "Python loop (EHSS_STEPPER=python)"
        # 3. the master's own work alone: the same loop with every FMI call replaced by a
        #    no-op, minus the cost of calling the no-op itself
        noop_comps = [dataclasses.replace(c, set_real=noop_set, do_step=noop_step,
                                          get_real=noop_get) for c in comps]
        own_wall = own_cpu = float("inf")
        for _ in range(3):  # best of three: the machine may be shared
            cpu0, start = time.process_time(), time.perf_counter()
            run_steps(noop_comps, record, times, scenario.step)
            own_wall = min(own_wall, time.perf_counter() - start)
            own_cpu = min(own_cpu, time.process_time() - cpu0)
        if stepper is not None:  # a C no-op called from C costs nanoseconds: not subtracted
            noop_cost = noop_cpu = 0.0
        else:
            calls = 3 * len(comps) * n
            cpu0, start = time.process_time(), time.perf_counter()
            for _ in range(calls):
                _noop(0, 0, 0, 0)
            noop_cost, noop_cpu = time.perf_counter() - start, time.process_time() - cpu0
    us = 1e6 / n
    master = wall - prof.do_step - prof.other_fmi
    print(f"  load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores "
          f"(wall figures include time the machine gave to other processes)")
    print(f"  machine speed just before / after the free loop: {calibration_before:.2f} / "
          f"{calibration_after:.2f} us per pure-Python reference workload (plant physics "
          f"advance, median; {CALIBRATION_NOTE})")
    print(f"  free loop: wall {wall:.3f} s, real-time factor {args.stop_time / wall:.1f}x "
          f"({wall * us:.1f} us/step); CPU {cpu:.3f} s, "
          f"{args.stop_time / cpu:.1f}x real time on CPU time")
    print(f"  profiled with the {loop}")
    print(f"  per step (profiled run): doStep {prof.do_step * us:.2f} us, other FMI calls "
          f"{prof.other_fmi * us:.2f} us, master's own (free wall - FMI) {master * us:.2f} us")
    direct, direct_cpu = own_wall - noop_cost, own_cpu - noop_cpu
    print(f"  master's own time measured directly (FMI calls replaced by no-ops, the no-op "
          f"calls' cost subtracted): {direct * us:.2f} us/step wall, "
          f"{direct_cpu * us:.2f} us/step CPU")
    verdict = {True: "met", False: "NOT met"}
    print(f"  targets: >= 30x real time: wall {verdict[args.stop_time / wall >= 30]}, "
          f"CPU {verdict[args.stop_time / cpu >= 30]}; <= 5 us master's own time per step: "
          f"wall {verdict[direct * us <= 5]}, CPU {verdict[direct_cpu * us <= 5]}")


def timed_components(comps: list, prof: StepProfile) -> list:
    """``comps`` with each FMI function wrapped in a timer adding to ``prof`` [s] (for the
    Python loop, which calls them as they are; the C loop times its calls itself)."""
    clock = time.perf_counter

    def timed(function, field: str):
        def call(*args):
            t0 = clock()
            status = function(*args)
            setattr(prof, field, getattr(prof, field) + clock() - t0)
            return status
        return call

    return [dataclasses.replace(c, set_real=timed(c.set_real, "other_fmi"),
                                do_step=timed(c.do_step, "do_step"),
                                get_real=timed(c.get_real, "other_fmi")) for c in comps]


#: How to read the calibration figure.
CALIBRATION_NOTE = "compare runs only at similar figures"


def machine_calibration(steps: int = 3000) -> float:
    """Median us of one closed-loop ``HydraulicPlant.advance`` (the paper sinusoid, P
    control): a fixed pure-Python workload that shows how fast the machine is at the time
    of the run (on a shared machine that changes from minute to minute)."""
    import math
    import statistics

    from plant_fmu.physics import HydraulicPlant

    plant = HydraulicPlant()
    clock = time.perf_counter
    costs = []
    for i in range(steps):
        t = i * 1e-3
        u = 30.0 * (0.035 + 0.025 * math.sin(math.pi * t / 2.0) - plant.x)
        t0 = clock()
        plant.advance(t, 1e-3, u, 0.0)
        costs.append(clock() - t0)
    return statistics.median(costs) * 1e6


def _noop(*_args: object) -> int:
    return 0


if __name__ == "__main__":
    main()
