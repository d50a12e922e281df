"""``ehss fit EXPERIMENT.toml --data MEASURED.csv --parameters A,B -o DIR``: plant
parameters identified from measured experiments (docs/fit.md).

``--data`` may be repeated; each is a CSV file of the positional scenario, or
``SCENARIO.toml:DATA.csv`` with its own scenario. ``--validate`` (same forms, repeatable)
reports the fitted model on held-out experiments. The work is in
:mod:`orchestration.apps.fit`. Exit status: 0 when the fit ran (whether every parameter
is determined is in the summary and fit.json), 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestration.cli.commands.common import add_command, print_json, scenario_path
from orchestration.errors import UserInputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fit`` sub-command."""
    p = add_command(subparsers, "fit", "fit plant parameters to measured experiments and "
                    "write them as a plant preset", (
                        "ehss fit scenarios/fit_example/multisine.toml --data "
                        "scenarios/fit_example/multisine.csv --parameters beta_e,Kv,F_c,B "
                        "-o out/fit",
                        "ehss fit rig.toml --data run1.csv --data steps.toml:run2.csv "
                        "--validate run3.csv --parameters Kv,B --name my_cylinder -o out/fit"))
    p.add_argument("scenario", type=Path,
                   help="the experiment's scenario (.toml), or the name of a shipped one: "
                        "trajectory, controller and its preset, load, sensors, plant set")
    p.add_argument("--data", action="append", default=[], required=True,
                   metavar="[SCENARIO.toml:]DATA.csv",
                   help="measured CSV (time, u, x; optional p1, p2, F_ext), repeatable; "
                        "with SCENARIO.toml: its own scenario")
    p.add_argument("--parameters", required=True, metavar="NAME[,NAME...]",
                   help="the plant parameters to fit, comma-separated (e.g. beta_e,Kv,F_c,B)")
    p.add_argument("--validate", action="append", default=[],
                   metavar="[SCENARIO.toml:]DATA.csv",
                   help="a held-out experiment to report the fitted model on, repeatable")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a key of every experiment's scenario")
    p.add_argument("--name", default=None,
                   help="name of the plant preset written (default: fitted_<scenario name>)")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="output directory (default: out/fit_<scenario file stem>)")
    p.add_argument("--max-evaluations", type=int, default=200,
                   help="most residual evaluations of the optimiser (default 200)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or summary")
    p.add_argument("--json", action="store_true", help="print fit.json on stdout")
    p.set_defaults(func=run)


def experiment_specs(default: Path, items: list[str], option: str) -> list[tuple[Path, Path]]:
    """``[SCENARIO.toml:]DATA.csv`` items -> (scenario, data) pairs."""
    from orchestration.apps.fit.experiment import split_spec

    out = []
    for item in items:
        scenario, data = split_spec(item)
        if not str(data):
            raise UserInputError(f"{option} {item!r}: expected [SCENARIO.toml:]DATA.csv")
        out.append((scenario_path(scenario) if scenario is not None else default, data))
    return out


def run(args: argparse.Namespace) -> int:
    """Parse, fit, print the summary."""
    from orchestration.apps.fit import run_fit
    from orchestration.files import read_json
    from orchestration.progress import Progress

    scenario = scenario_path(args.scenario)
    names = [n.strip() for n in args.parameters.split(",") if n.strip()]
    specs = experiment_specs(scenario, args.data, "--data")
    held_out = experiment_specs(scenario, args.validate, "--validate")
    if args.max_evaluations < 1:
        raise UserInputError(f"--max-evaluations {args.max_evaluations}: expected >= 1")
    out = args.output or Path("out") / f"fit_{scenario.stem}"
    with Progress(0, "fit", "simulation", delay=1.0, enabled=not args.quiet) as bar:
        result = run_fit(specs, names, out, overrides=args.overrides, validate=held_out,
                         preset_name=args.name, plots=not args.no_plots, progress=bar,
                         max_evaluations=args.max_evaluations)
    if args.json:
        print_json(read_json(out / "fit.json"))
    elif not args.quiet:
        print(result.text, file=sys.stdout)
    return 0
