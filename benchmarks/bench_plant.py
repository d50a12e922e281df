"""Cost of one 1 ms step of the plant: through fmpy (EhssPlant.fmu) and the physics alone.

Closed loop with a P controller on the paper's sinusoid (the representative load), so the
substep count is what a tracking run uses. Prints medians in microseconds, and the cost of
a trivial pythonfmu slave (``y = u``) measured in the same run: the machine is shared, so
compare ratios within one run rather than absolute figures across runs.

    .venv/bin/python benchmarks/bench_plant.py [--fmu PATH] [--steps N] [--h-max S ...]
                                               [--no-baseline]
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path
from types import ModuleType

from fmu_common.build import compile_extension
from plant_fmu.build import python_spec, table
from plant_fmu.core import RK4_CORES, load
from plant_fmu.parameters import PlantParameters
from plant_fmu.physics import HydraulicPlant

#: Values of EhssPlant's parameter rk4_core (the physics.py reference, the C core).
RK4_CORE_PYTHON, RK4_CORE_NATIVE = RK4_CORES["python"], RK4_CORES["native"]

KP = 30.0
DT = 1e-3
#: Every output of EhssPlant (its variable table), read at once by the full exchange.
OUTPUTS = tuple(v.name for v in table().of("output"))

#: Slave script of the trivial baseline FMU (pythonfmu's per-call cost, no physics).
TRIVIAL_SLAVE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Trivial(Fmi2Slave):
    """y = u: what one pythonfmu doStep costs with nothing inside."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous, start=0.0))
        self.register_variable(Real("y", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.y = self.u
        return True
'''


def reference(t: float) -> float:
    """The paper's sinusoid 35 + 25 sin(pi t/2) mm, in m."""
    return 0.035 + 0.025 * math.sin(math.pi * t / 2.0)


def bench_physics(h_max: float, steps: int,
                  core: ModuleType | None = None) -> tuple[float, float]:
    """Median us of one 1 ms step of the plant alone, and the mean substeps: the physics.py
    reference (HydraulicPlant.advance) or, given the compiled ``core``, the C core's
    ``Plant.advance`` (which also samples the sensors)."""
    params = PlantParameters(h_max=h_max)
    plant = HydraulicPlant(params) if core is None else core.Plant(params.as_vector(), 0.0)
    advance = plant.advance
    clock = time.perf_counter
    costs, substeps, x = [], 0, params.x0
    for i in range(steps):
        t = i * DT
        u = KP * (reference(t) - x)
        t0 = clock()
        out = advance(t, DT, u, 0.0)
        costs.append(clock() - t0)
        x = out[0]
        substeps += plant.last_substeps
    return statistics.median(costs) * 1e6, substeps / steps


def _open(fmu: Path, model: str | None = None) -> tuple:
    """An instantiated fmpy ``FMU2Slave`` of ``fmu`` and its name -> value reference map."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    model = model or md.coSimulation.modelIdentifier
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier=model,
                      instanceName="bench")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    return slave, vr


def bench_fmu(fmu: Path, h_max: float, steps: int,
              rk4_core: int | None = None) -> tuple[float, float, float, float]:
    """With the parameter ``rk4_core`` set if given (EhssPlant only; checked to be the core
    in use after initialisation): median us of fmi2DoStep alone through fmpy's
    ``FMU2Slave.doStep`` (even steps) and as a raw call of the C function fmpy loaded (odd
    steps, as ``orchestration`` calls it: untyped, arguments built once), of a feedback
    exchange (setReal u, doStep, getReal x_meas) and of getReal of all 13 outputs after a
    step."""
    import ctypes

    slave, vr = _open(fmu)  # EhssPlant, or a plant with its interface (EhssPlantNative)
    slave.setReal([vr["h_max"]], [h_max])
    if rk4_core is not None:
        slave.setInteger([vr["rk4_core"]], [rk4_core])
    slave.exitInitializationMode()
    if rk4_core is not None:
        active = slave.getInteger([vr["rk4_core_active"]])[0]
        if active != rk4_core:
            raise SystemExit(f"{fmu}: rk4_core = {rk4_core} asked for, {active} in use")
    u_ref, x_ref = [vr["u"]], [vr["x_meas"]]
    all_refs = [vr[name] for name in OUTPUTS]
    do_step, set_real, get_real = slave.doStep, slave.setReal, slave.getReal
    raw_step = ctypes.PYFUNCTYPE(ctypes.c_int)(
        ctypes.cast(slave.dll.fmi2DoStep, ctypes.c_void_p).value)
    handle, h_arg, t_arg, flag = (ctypes.c_void_p(slave.component), ctypes.c_double(DT),
                                  ctypes.c_double(), ctypes.c_int(1))
    clock = time.perf_counter
    step_costs, raw_costs, exchange_costs, read_costs = [], [], [], []
    x = get_real(x_ref)[0]
    for i in range(steps):
        t = i * DT
        t_arg.value = t
        t0 = clock()
        set_real(u_ref, [KP * (reference(t) - x)])
        t1 = clock()
        if i % 2:
            raw_step(handle, t_arg, h_arg, flag)
        else:
            do_step(t, DT)
        t2 = clock()
        x = get_real(x_ref)[0]
        t3 = clock()
        get_real(all_refs)
        t4 = clock()
        (raw_costs if i % 2 else step_costs).append(t2 - t1)
        exchange_costs.append(t3 - t0)
        read_costs.append(t4 - t3)
    slave.terminate()
    slave.freeInstance()
    return (statistics.median(step_costs) * 1e6, statistics.median(raw_costs) * 1e6,
            statistics.median(exchange_costs) * 1e6, statistics.median(read_costs) * 1e6)


def build_trivial_fmu(dest_dir: Path) -> Path:
    """Build the baseline FMU ``Trivial.fmu`` (``y = u``) into ``dest_dir``."""
    from fmu_common.build import pythonfmu_builder

    script = Path(dest_dir) / "trivial_slave.py"
    script.write_text(TRIVIAL_SLAVE)
    with pythonfmu_builder() as builder:
        return Path(builder.build_FMU(script, dest=dest_dir))


def bench_trivial(fmu: Path, steps: int) -> float:
    """Median us of fmi2DoStep of the trivial slave."""
    slave, vr = _open(fmu, "Trivial")
    slave.exitInitializationMode()
    clock = time.perf_counter
    costs = []
    for i in range(steps):
        t0 = clock()
        slave.doStep(i * DT, DT)
        costs.append(clock() - t0)
    slave.terminate()
    slave.freeInstance()
    return statistics.median(costs) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", type=Path, default=None,
                        help="plant FMU to time (default: EhssPlant built from the sources)")
    parser.add_argument("--steps", type=int, default=5000, help="1 ms steps per measurement")
    parser.add_argument("--h-max", type=float, nargs="+",
                        default=[PlantParameters().h_max, 2.5e-4],
                        help="h_max values, s (each at most the paper set's stability limit)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the trivial pythonfmu slave (y = u) baseline")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu = args.fmu
        if fmu is None:
            from plant_fmu.build import build_fmu

            fmu = build_fmu(Path(tmp))
        from fmpy import read_model_description

        names = {v.name for v in read_model_description(str(fmu)).modelVariables}
        # EhssPlant: both cores (rk4_core 1 = physics.py, 2 = C); other plants as they are
        cores: list[int | None] = [RK4_CORE_PYTHON, RK4_CORE_NATIVE] if "rk4_core" in names \
            else [None]
        native = load(compile_extension(python_spec().extension, table(), Path(tmp) / "core"))
        print(f"{fmu.name} step cost, median of {args.steps} closed-loop 1 ms steps "
              f"(P control, Kp = {KP} V/m, paper sinusoid)")
        trivial = None
        if not args.no_baseline:
            trivial = bench_trivial(build_trivial_fmu(Path(tmp)), args.steps)
            print(f"baseline: trivial pythonfmu slave (y = u) fmpy doStep {trivial:6.1f} us")
        for h_max in args.h_max:
            tag = " (default)" if h_max == PlantParameters().h_max else ""
            phys, n = bench_physics(h_max, args.steps)
            phys_native, _ = bench_physics(h_max, args.steps, native)
            print(f"h_max = {h_max:.1e} s{tag}: mean substeps {n:.2f}; physics advance "
                  f"{phys:6.1f} us (physics.py reference), {phys_native:6.1f} us (C core)")
            for core in cores:
                step, raw, exchange, read = bench_fmu(fmu, h_max, args.steps, core)
                label = {None: "", RK4_CORE_PYTHON: " rk4_core=1 (physics.py)",
                         RK4_CORE_NATIVE: " rk4_core=2 (C core)"}[core]
                ratio = f" (= {step / trivial:.1f} x trivial)" if trivial else ""
                print(f"  {fmu.stem}{label}: fmpy doStep {step:6.1f} us{ratio}; "
                      f"raw fmi2DoStep {raw:6.1f} us; "
                      f"setReal+doStep+getReal {exchange:6.1f} us; "
                      f"getReal of all 13 outputs {read:6.1f} us")


if __name__ == "__main__":
    main()
