"""``ehss freqresp SCENARIO [-o DIR]``: the closed loop's frequency response measured on
the co-simulation with stepped sines, beside the linear loop's (docs/linear.md)."""

from __future__ import annotations

import argparse

from orchestration.cli.commands import common
from orchestration.errors import UserInputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``freqresp`` sub-command."""
    p = common.add_command(
        subparsers, "freqresp", "measure the closed-loop frequency response with stepped sines",
        ("ehss freqresp paper_no_load --set controller.algorithm=pid",
         "ehss freqresp paper_no_load --frequencies 1,5,20 --amplitude 1e-4"))
    common.add_scenario_argument(p)
    common.add_output_option(p, "out/<scenario name>_freqresp")
    p.add_argument("--frequencies", metavar="F,F,...",
                   help="sine frequencies [Hz] (default: 1-2-5 steps from 0.5 Hz to half "
                        "the hydraulic mode)")
    p.add_argument("--amplitude", type=common.positive_float, default=1e-4, metavar="M",
                   help="sine amplitude [m] (default 1e-4)")
    p.add_argument("--periods", type=common.positive_int, default=4,
                   help="whole periods fitted per frequency (default 4)")
    p.add_argument("--settle", type=common.positive_float, default=1.0, metavar="S",
                   help="time before them [s] (default 1)")
    p.add_argument("--fmus", choices=("native", "python", "scenario"), default="native",
                   help="the FMU pair: the native or the pythonfmu FMUs, or the scenario's "
                        "own (default native)")
    common.add_set_option(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or table")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plot")
    p.set_defaults(func=run)


def frequencies(text: str | None) -> list[float] | None:
    """``--frequencies``: positive numbers separated by commas."""
    if text is None:
        return None
    out = []
    for item in text.split(","):
        try:
            value = float(item)
        except ValueError:
            value = -1.0
        if not value > 0.0:
            raise UserInputError(f"--frequencies {item.strip()}: expected a frequency > 0 [Hz]")
        out.append(value)
    return out


def run(args: argparse.Namespace) -> int:
    """Measure, compare, write, print the table."""
    from orchestration.apps.linear.report import write_freqresp
    from orchestration.progress import Progress
    from orchestration.resources import fmu_file
    from orchestration.results.writers import make_output_dir
    from orchestration.scenario import load_scenario

    path = common.scenario_path(args.scenario)
    sc = load_scenario(path, list(args.overrides))
    out = make_output_dir(args.output or common.default_output(sc.name, "_freqresp", source=path))
    pairs = {"native": ("EhssPlantNative.fmu", "EhssControllerNative.fmu"),
             "python": ("EhssPlant.fmu", "EhssController.fmu")}
    fmus = (tuple(fmu_file(name) for name in pairs[args.fmus]) if args.fmus in pairs
            else None)
    with Progress(0, f"freqresp {sc.name}", unit="sine", delay=1.0,
                  enabled=not args.quiet) as bar:
        result = write_freqresp(path, out, frequencies=frequencies(args.frequencies),
                                amplitude=args.amplitude, periods=args.periods,
                                settle=args.settle, overrides=args.overrides,
                                fmus=fmus,
                                plots=not args.no_plots, progress=bar.update,
                                on_total=bar.set_total)
    if not args.quiet:
        print(f"closed loop x/x_d, {result['law']}, amplitude {args.amplitude:g} m "
              f"(hydraulic mode {result['hydraulic_mode_hz']:.4g} Hz):")
        print("  f [Hz]   measured [dB] [deg]    linear [dB] [deg]    difference [dB] [deg]")
        for r in result["rows"]:
            print(f"  {r['frequency_hz']:7.3g}  {r['measured_db']:8.3f} {r['measured_deg']:7.2f}"
                  f"   {r['linear_db']:8.3f} {r['linear_deg']:7.2f}   "
                  f"{r['difference_db']:8.3f} {r['difference_deg']:7.2f}")
        print(f"  results in {out}/")
    return 0
