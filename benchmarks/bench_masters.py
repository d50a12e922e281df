"""Wall time of one closed-loop package in three masters, side by side.

The interop reference scenario (tests/support/reference_case.py: ASMC, sine, load
step, spring, sensor noise) is exported once as an SSP package and run, on the same FMUs
(pythonfmu plant and controller, generated source), by:

* this project's master (``ehss run FILE.ssp``, Jacobi, every output recorded),
* ecos through ecospy in this process (Jacobi; without recording, and with a post-step
  listener recording plant::x),
* fmpy's SSP runner (``fmpy.ssp.simulation.simulate_ssp``, records every connector).

"loop" is the stepping loop only, "total" includes loading and initialising the FMUs.
Best of ``--repeats`` runs. Usage::

    .venv/bin/python benchmarks/bench_masters.py [--stop-time 2.0] [--repeats 3]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from controller_fmu.build import build_fmu as build_controller
from orchestration.apps.ssp import third_party as tp
from orchestration.apps.ssp.export import export_scenario
from orchestration.apps.ssp.run_ssp import run_package
from plant_fmu.build import build_fmu as build_plant

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the tests' helpers
from support.reference_case import interop_scenario  # noqa: E402

STEP = 1e-3


def time_own(ssp: Path) -> tuple[float, float, float]:
    start = time.perf_counter()
    result = run_package(ssp)
    total = time.perf_counter() - start
    assert result.status == "passed", result.message
    return result.simulation.wall_time, total, float(result.frame["plant.x"].iloc[-1])


def time_ecos(ssp: Path, n: int, record: bool) -> tuple[float, float, float]:
    from ecospy import EcosSimulation, SimulationListener

    values: list[float] = []

    class Recorder(SimulationListener):
        def post(self, info: object) -> None:
            values.append(sim.get_real("plant::x"))

    start = time.perf_counter()
    sim = EcosSimulation(ssp_path=str(ssp), step_size=STEP)
    if record:
        sim.add_listener("recorder", Recorder())
    sim.init(parameter_set="scenario")
    loop_start = time.perf_counter()
    sim.step(n)
    loop = time.perf_counter() - loop_start
    x = sim.get_real("plant::x")
    sim.terminate()
    sim.free()
    total = time.perf_counter() - start
    if record:
        assert len(values) == n
    return loop, total, x


def time_fmpy(ssp: Path, stop: float) -> tuple[float, float, float]:
    start = time.perf_counter()
    result = tp.run_fmpy_ssp(ssp, STEP, stop)
    total = time.perf_counter() - start
    return float("nan"), total, float(result["plant.x"][-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=2.0, help="simulated time, s")
    parser.add_argument("--repeats", type=int, default=3, help="runs per master (best kept)")
    args = parser.parse_args()
    n = round(args.stop_time / STEP)
    with tempfile.TemporaryDirectory(prefix="bench_masters_") as tmp:
        work = Path(tmp)
        plant, controller = build_plant(work), build_controller(work)
        scenario = interop_scenario(plant, controller, stop_time=args.stop_time)
        ssp = export_scenario(scenario, work / "loop.ssp", fmus="scenario")
        masters = {
            "ehss master (jacobi)": lambda: time_own(ssp),
            "ecospy in process": lambda: time_ecos(ssp, n, record=False),
            "ecospy + recorder": lambda: time_ecos(ssp, n, record=True),
            "fmpy simulate_ssp": lambda: time_fmpy(ssp, args.stop_time),
        }
        best: dict[str, tuple[float, float, float]] = {}
        for _ in range(args.repeats):
            for name, run in masters.items():
                loop, total, x = run()
                old = best.get(name)
                if old is None or total < old[1]:
                    best[name] = (loop, total, x)
    own_loop, own_total, _ = best["ehss master (jacobi)"]
    print(f"closed loop, {args.stop_time:g} s at 1 ms ({n} steps), best of {args.repeats}")
    print(f"{'master':24s} {'loop s':>8s} {'total s':>8s} {'total/ehss':>10s} "
          f"{'loop/ehss':>9s} {'steps/s':>9s}  final plant.x (m)")
    for name, (loop, total, x) in best.items():
        loop_ratio = loop / own_loop if loop == loop else float("nan")
        rate = n / loop if loop == loop else n / total
        print(f"{name:24s} {loop:8.3f} {total:8.3f} {total / own_total:10.2f} "
              f"{loop_ratio:9.2f} {rate:9.0f}  {x!r}")
    print("(fmpy's runner has no separate loop time; its steps/s uses the total. "
          "fmpy's final x differs: it starts every connector at 0, see docs/interop.md)")


if __name__ == "__main__":
    main()
