"""``ehss build [-o DIR]``: build the project's FMUs.

Without ``-o`` they go to ``fmus/`` in a source checkout (the committed deliverables) and
to the current folder when the package is installed from a wheel.

Writes the pythonfmu FMUs ``EhssPlant.fmu`` and ``EhssController.fmu`` (each with the C
status shim as its linux64 binary) and the native C FMUs ``EhssPlantNative.fmu`` (with its
renamed vendor variant ``AcmeServoCylinder.fmu``), ``EhssControllerNative.fmu`` and the
signal source ``EhssSourceNative.fmu`` (the SSP export's), each with a binary per platform
of ``--platforms`` (default linux64 and win64: gcc and the MinGW-w64 cross compiler).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.cli.commands.common import add_command
from orchestration.errors import UserInputError

#: The platforms of the native FMUs (fmu_common.platforms.NATIVE_PLATFORMS).
PLATFORMS = ("linux64", "win64")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``build`` sub-command."""
    p = add_command(subparsers, "build", "build EhssPlant, EhssController and the native "
                    "plant, controller and source FMUs", (
                        "ehss build                         # into fmus/",
                        "ehss build -o /tmp/fmus --platforms linux64"))
    p.add_argument("-o", "--output", type=Path, default=None,
                   help="directory for the built FMUs (default: fmus/ in a source checkout, "
                        "the current folder when installed from a wheel)")
    p.add_argument("--platforms", default=",".join(PLATFORMS),
                   help="binaries of the native FMUs, comma-separated (default: "
                        f"{','.join(PLATFORMS)}; win64 needs x86_64-w64-mingw32-gcc)")
    p.set_defaults(func=run)


def platforms(text: str) -> tuple[str, ...]:
    """``--platforms`` as a tuple; UserInputError for an unknown or repeated name."""
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    bad = [name for name in names if name not in PLATFORMS]
    if bad or not names or len(set(names)) != len(names) or "linux64" not in names:
        raise UserInputError(f"--platforms {text!r}: expected linux64 and optionally win64, "
                             f"comma-separated (each once)")
    return names


def run(args: argparse.Namespace) -> int:
    """Build every FMU the project delivers and print where each went."""
    from controller_fmu.build import build_fmu as build_controller
    from controller_fmu.build import build_native_fmu as build_native_controller
    from fmu_common.platforms import missing_compilers
    from orchestration.apps.ssp.source_fmu.native import build_native_source_fmu
    from plant_fmu.build import build_fmu as build_plant
    from plant_fmu.build import build_native_fmu as build_native_plant

    chosen = platforms(args.platforms)
    missing = missing_compilers(chosen)
    if missing:
        raise UserInputError("cannot build the FMUs' binaries: " + "; ".join(missing) +
                             (" (or --platforms linux64)" if "win64" in chosen else ""))
    from orchestration.resources import default_build_dir
    from orchestration.results.writers import make_output_dir

    out: Path = make_output_dir(args.output or default_build_dir())
    built = [build_plant(out), build_controller(out),
             build_native_plant(out, platforms=chosen),
             build_native_plant(out, vendor=True, platforms=chosen),
             build_native_controller(out, platforms=chosen),
             build_native_source_fmu(out, platforms=chosen)]
    for path in built:
        print(f"built {path}")
    return 0
