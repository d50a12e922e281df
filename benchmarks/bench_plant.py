"""Cost of one 1 ms step of the plant: through fmpy (EhssPlant.fmu) and the physics alone.

Closed loop with a P controller on the paper's sinusoid (the representative load), so the
substep count is what a tracking run uses. Prints medians in microseconds.

    .venv/bin/python benchmarks/bench_plant.py [--fmu PATH] [--steps N] [--h-max S ...]
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

from plant_fmu.parameters import PlantParameters
from plant_fmu.physics import HydraulicPlant

KP = 30.0
DT = 1e-3


def reference(t: float) -> float:
    """The paper's sinusoid 35 + 25 sin(pi t/2) mm, in m."""
    return 0.035 + 0.025 * math.sin(math.pi * t / 2.0)


def bench_physics(h_max: float, steps: int) -> tuple[float, float]:
    """Median us of HydraulicPlant.advance over one 1 ms step, and the mean substeps."""
    plant = HydraulicPlant(PlantParameters(h_max=h_max))
    advance = plant.advance
    clock = time.perf_counter
    costs, substeps = [], 0
    for i in range(steps):
        t = i * DT
        u = KP * (reference(t) - plant.x)
        t0 = clock()
        advance(t, DT, u, 0.0)
        costs.append(clock() - t0)
        substeps += plant.last_substeps
    return statistics.median(costs) * 1e6, substeps / steps


def bench_fmu(fmu: Path, h_max: float, steps: int) -> tuple[float, float]:
    """Median us of fmi2DoStep alone and of a full exchange (setReal u, doStep, getReal)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="EhssPlant",
                      instanceName="bench")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setReal([vr["h_max"]], [h_max])
    slave.exitInitializationMode()
    u_ref, x_ref = [vr["u"]], [vr["x_meas"]]
    do_step, set_real, get_real = slave.doStep, slave.setReal, slave.getReal
    clock = time.perf_counter
    step_costs, exchange_costs = [], []
    x = get_real(x_ref)[0]
    for i in range(steps):
        t = i * DT
        t0 = clock()
        set_real(u_ref, [KP * (reference(t) - x)])
        t1 = clock()
        do_step(t, DT)
        t2 = clock()
        x = get_real(x_ref)[0]
        t3 = clock()
        step_costs.append(t2 - t1)
        exchange_costs.append(t3 - t0)
    slave.terminate()
    slave.freeInstance()
    return statistics.median(step_costs) * 1e6, statistics.median(exchange_costs) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=None,
                        help="EhssPlant.fmu to time (default: build from the sources)")
    parser.add_argument("--steps", type=int, default=5000, help="1 ms steps per measurement")
    parser.add_argument("--h-max", type=float, nargs="+",
                        default=[PlantParameters().h_max, 1e-3], help="h_max values, s")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu = args.fmu
        if fmu is None:
            from plant_fmu.build import build_fmu

            fmu = build_fmu(Path(tmp))
        print(f"EhssPlant step cost, median of {args.steps} closed-loop 1 ms steps "
              f"(P control, Kp = {KP} V/m, paper sinusoid)")
        for h_max in args.h_max:
            phys, n = bench_physics(h_max, args.steps)
            step, exchange = bench_fmu(fmu, h_max, args.steps)
            tag = " (default)" if h_max == PlantParameters().h_max else ""
            print(f"h_max = {h_max:.1e} s{tag}: mean substeps {n:.2f}; "
                  f"physics advance {phys:6.1f} us; fmpy doStep {step:6.1f} us; "
                  f"setReal+doStep+getReal {exchange:6.1f} us")


if __name__ == "__main__":
    main()
