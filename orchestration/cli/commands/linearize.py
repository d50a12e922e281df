"""``ehss linearize SCENARIO --at T | --operating-point x=...,v=0 [-o DIR] [--controller
PRESET]``: the plant (and the loop) as linear models (docs/linear.md)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from orchestration.cli.commands import common


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``linearize`` sub-command."""
    p = common.add_command(
        subparsers, "linearize", "linearise the plant (and the loop) at an operating point",
        ("ehss linearize paper_no_load --operating-point x=0.035,v=0",
         "ehss linearize paper_no_load --at 2.0 --controller paper_pid -o out/lin"))
    common.add_scenario_argument(p)
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--at", type=float, metavar="T",
                       help="the state of the scenario's run at time T [s]")
    where.add_argument("--operating-point", metavar="x=...,v=...",
                       help="a steady point: x [m] and v [m/s] or u [V] (the other solved), "
                            "optionally F_ext [N], t [s], p1 and p2 [Pa]")
    p.add_argument("--controller", metavar="PRESET",
                   help="close the loop with this law (pid, smc, asmc) or preset "
                        "(paper_pid, tuned_paper_smc_s1, ...): margins, Ms, bandwidth")
    common.add_output_option(p, "out/<scenario name>_linear")
    common.add_set_option(p)
    p.add_argument("--json", action="store_true", help="print linear.json on stdout")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Linearise, write the files, print a summary."""
    from orchestration.apps.linear.operating_point import parse_point
    from orchestration.apps.linear.report import linearization, write_linearization
    from orchestration.results.writers import make_output_dir

    path = common.scenario_path(args.scenario)
    point = parse_point(args.operating_point) if args.operating_point else None
    sc, model, loop = linearization(path, at=args.at, point=point, controller=args.controller,
                                    overrides=args.overrides)
    out = make_output_dir(args.output or common.default_output(sc.name, "_linear", source=path))
    summary = write_linearization(sc, model, loop, out, plots=not args.no_plots)
    if args.json:
        print(json.dumps(json.loads((out / "linear.json").read_text())))
        return 0
    print_summary(model, summary, out)
    return 0


def print_summary(model, summary: dict, out: Path) -> None:
    """The operating point, the poles, the textbook comparison and the loop's margins."""
    op = model.operating_point
    print(f"operating point ({op.source}): x = {op.x:.6g} m, v = {op.v:.6g} m/s, "
          f"p1 = {op.p1:.6g} Pa, p2 = {op.p2:.6g} Pa, u = {op.u:.6g} V, F_ext = {op.F_ext:.6g} N")
    poles = ", ".join(f"{p.real:.5g}{p.imag:+.5g}j" for p in model.poles)
    print(f"  poles [1/s]: {poles}")
    tb, ex = summary["comparison"]["textbook"], summary["comparison"]["exact"]
    print(f"  hydraulic mode: {ex['f_n']:.5g} Hz, zeta {ex['zeta']:.4g} "
          f"(textbook {tb['f_h']:.5g} Hz, zeta {tb['zeta_h']:.4g})")
    print(f"  flow gains Kq1 {ex['Kq1']:.4g}, Kq2 {ex['Kq2']:.4g} m^2/s (textbook Kq "
          f"{tb['Kq']:.4g}); Kc1 {ex['Kc1']:.4g}, Kc2 {ex['Kc2']:.4g} m^3/(s Pa) "
          f"(textbook Kc {tb['Kc']:.4g})")
    loop = summary.get("loop")
    if loop:
        print(f"  loop with {loop['law']} ({loop['region']}), step {loop['step_s']:g} s: "
              f"gain margin {loop['gain_margin_db']:.3g} dB at "
              f"{loop['phase_crossover_hz']:.4g} Hz, phase margin "
              f"{loop['phase_margin_deg']:.3g} deg at {loop['gain_crossover_hz']:.4g} Hz, "
              f"Ms {loop['Ms']:.3g} at {loop['Ms_hz']:.4g} Hz, disk margin "
              f"{loop['disk_margin']:.3g} (+/-{loop['disk_gain_margin_db']:.3g} dB, "
              f"+/-{loop['disk_phase_margin_deg']:.3g} deg), bandwidth "
              f"{loop['bandwidth_hz']:.4g} Hz, {stability(loop)}")
    print(f"  results in {out}/")


def stability(loop: dict) -> str:
    """``stable``, ``marginally stable (N poles on the unit circle)`` or ``NOT stable``."""
    if loop["stable"]:
        return "stable"
    if loop["largest_pole_magnitude"] <= 1.0 + 1e-12:
        return (f"marginally stable ({loop['poles_on_unit_circle']} poles on the unit circle: "
                f"states no signal drives, such as ASMC's estimates at rest)")
    return "NOT stable"
