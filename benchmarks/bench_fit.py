"""``ehss fit`` on the shipped example: four plant parameters from one 10 s experiment.

    .venv/bin/python benchmarks/bench_fit.py [--parameters beta_e,Kv,F_c,B]
                                             [--stop-time S] [--repeat N]

Fits the parameters to ``scenarios/fit_example/multisine.csv`` (the example's 10 s
experiment, recorded by the project at 500 Hz) on the native pair, as ``ehss fit`` does
but without plots, and prints per repetition the wall time, the CPU time of this process,
the number of simulations (the optimiser's, its Jacobian's and the noise draws behind the
standard errors) and the wall time per simulation. The target: at most 60 s of wall time
on 2 cores. ``--stop-time`` fits only the first S seconds (a short check run).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "fit_example"
TARGET_S = 60.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parameters", default="beta_e,Kv,F_c,B")
    parser.add_argument("--stop-time", type=float, default=None)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)

    from orchestration.apps.fit import run_fit

    names = args.parameters.split(",")
    overrides = [] if args.stop_time is None else [f"stop_time={args.stop_time!r}"]
    print(f"experiment: {EXAMPLE.relative_to(ROOT)}/multisine.toml + multisine.csv"
          f"{'' if args.stop_time is None else f' (first {args.stop_time:g} s)'}, "
          f"native pair, {len(names)} parameters ({', '.join(names)}), "
          f"{os.cpu_count()} cores")
    print(f"{'run':>3} {'wall [s]':>9} {'cpu [s]':>8} {'simulations':>11} "
          f"{'ms/simulation':>13}  fitted")
    walls = []
    for i in range(args.repeat):
        with tempfile.TemporaryDirectory() as out:
            wall, cpu = time.perf_counter(), time.process_time()
            run = run_fit([(EXAMPLE / "multisine.toml", EXAMPLE / "multisine.csv")], names,
                          Path(out), overrides=overrides, plots=False)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        o = run.outcome
        walls.append(wall)
        fitted = ", ".join(f"{n} {o.values[n]:.4g}" for n in names)
        print(f"{i + 1:>3} {wall:9.2f} {cpu:8.2f} {o.simulations:11d} "
              f"{1e3 * wall / o.simulations:13.1f}  {fitted}")
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"load average (1, 5, 15 min) after: {load} on {os.cpu_count()} cores (wall times "
          f"include the time the machine gave to other processes)")
    best = min(walls)
    print(f"best wall time {best:.2f} s (target <= {TARGET_S:.0f} s): "
          f"{'met' if best <= TARGET_S else 'NOT met'}")
    return 0 if best <= TARGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
