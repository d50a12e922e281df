"""``ehss export-ssp SCENARIO -o FILE.ssp [--fmus native|scenario] [--set key=value ...]``:
write an SSP package.

The package (SSP 1.0: SystemStructure.ssd, the FMUs and .ssv parameter sets under
resources/) holds the scenario's closed loop and a source FMU with its trajectory and
disturbances, so third-party masters (libcosim, ecos, fmpy's SSP runner, the project's C
host) run it without this project (docs/interop.md). This project's FMUs in it are copies
whose start values are the scenario's values (``ehss export-fmu``), so a host that ignores
the ``.ssv`` runs the same system. ``--fmus native`` (default): the
native C plant, controller and source, which need no Python on the host;
``--fmus scenario``: the scenario's own FMUs and the generated pythonfmu source
(orchestration/apps/ssp/export.py).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.apps.ssp import FMU_CHOICES
from orchestration.cli.commands.common import add_command, add_scenario_argument, scenario_path
from orchestration.errors import UserInputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``export-ssp`` sub-command."""
    p = add_command(subparsers, "export-ssp", "export a scenario's closed loop as an SSP 1.0 "
                    "package (.ssp)", (
                        "ehss export-ssp paper_no_load -o out/paper_no_load.ssp",
                        "ehss export-ssp scenarios/paper_spring.toml -o spring.ssp --fmus "
                        "scenario"))
    add_scenario_argument(p)
    p.add_argument("-o", "--output", type=Path, required=True, help="package to write (.ssp)")
    p.add_argument("--fmus", choices=FMU_CHOICES, default=FMU_CHOICES[0],
                   help="native: the native C FMUs, no Python needed on the host (default); "
                        "scenario: the scenario's FMUs and the pythonfmu source")
    p.add_argument("--platforms", default="linux64,win64",
                   help="binaries of the native FMU copies, comma-separated (default: "
                        "linux64,win64; win64 needs x86_64-w64-mingw32-gcc)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of the packed FMUs: 2 (default), or 3 for the native "
                        "FMUs' FMI 3.0 twins (EhssPlantNative3, EhssControllerNative3, "
                        "EhssSourceNative3; with --fmus native)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario key before exporting")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load the scenario, export it and print where the package went."""
    from orchestration.apps.export_fmu import EXPORT_STAGES
    from orchestration.apps.ssp.export import export_scenario
    from orchestration.cli.commands.build import platforms
    from orchestration.progress import Progress
    from orchestration.results.writers import make_output_dir
    from orchestration.scenario import load_scenario

    out: Path = args.output
    if out.suffix.lower() != ".ssp":
        raise UserInputError(f"-o {out}: expected a file name ending in .ssp")
    if out.exists() and out.is_dir():
        raise UserInputError(f"-o {out}: is a directory, expected a .ssp file name")
    scenario = load_scenario(scenario_path(args.scenario), list(args.overrides))
    make_output_dir(out.parent)
    with Progress(2 * EXPORT_STAGES, label=scenario.name, unit="stage", delay=1.0) as bar:
        path = export_scenario(scenario, out, fmus=args.fmus,
                               platforms=platforms(args.platforms), progress=bar,
                               fmi=args.fmi)
    print(f"wrote {path}")
    return 0
