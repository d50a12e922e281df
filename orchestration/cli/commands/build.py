"""``ehss build [-o DIR]``: build the project's FMUs.

Without ``-o`` they go to ``fmus/`` in a source checkout (the committed deliverables) and
to the current folder when the package is installed from a wheel.

Writes the pythonfmu FMUs ``EhssPlant.fmu`` and ``EhssController.fmu`` (each with the C
status shim as its linux64 binary) and the native C plant ``EhssPlantNative.fmu`` with its
renamed vendor variant ``AcmeServoCylinder.fmu``. Needs gcc.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from orchestration.errors import UserInputError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``build`` sub-command."""
    p = subparsers.add_parser(
        "build", help="build EhssPlant, EhssController and the native plant FMUs")
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="directory for the built FMUs (default: fmus/ in a source checkout, "
                        "the current folder when installed from a wheel)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build every FMU the project delivers and print where each went."""
    from controller_fmu.build import build_fmu as build_controller
    from plant_fmu.build import build_fmu as build_plant
    from plant_fmu.build import build_native_fmus as build_native

    if shutil.which("gcc") is None:
        raise UserInputError("no gcc on PATH: the FMUs' linux64 binaries are compiled "
                             "(Debian: apt-get install gcc)")
    from orchestration.resources import default_build_dir

    out: Path = args.output or default_build_dir()
    out.mkdir(parents=True, exist_ok=True)
    for path in (build_plant(out), build_controller(out), *build_native(out)):
        print(f"built {path}")
    return 0
