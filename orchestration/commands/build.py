"""``ehss build``: build the project's FMUs into ``fmus/`` (or ``-o DIR``)."""

from __future__ import annotations

import argparse
from pathlib import Path

DEFAULT_FMU_DIR = Path(__file__).resolve().parents[2] / "fmus"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``build`` sub-command."""
    p = subparsers.add_parser("build", help="build EhssPlant.fmu and EhssController.fmu")
    p.add_argument("-o", "--output", type=Path, default=DEFAULT_FMU_DIR,
                   help="directory for the built FMUs (default: fmus/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build every FMU the project delivers and print where each went."""
    from controller_fmu.build import build_fmu as build_controller
    from plant_fmu.build import build_fmu as build_plant

    out: Path = args.output
    out.mkdir(parents=True, exist_ok=True)
    for builder in (build_plant, build_controller):
        path = builder(out)
        print(f"built {path}")
    # --- issue 5 (SSP/interop): the native C plant and its renamed vendor variant -------
    from plant_fmu.native.build import build_all as build_native

    for path in build_native(out):
        print(f"built {path}")
    # --- end issue 5 --------------------------------------------------------------------
    return 0
