"""``ehss build [-o DIR]``: build the project's FMUs.

Without ``-o`` they go to ``fmus/`` in a source checkout (the committed deliverables) and
to the current folder when the package is installed from a wheel.

Writes the pythonfmu FMUs ``EhssPlant.fmu`` and ``EhssController.fmu`` (each with the C
status shim as its linux64 binary) and the native C FMUs ``EhssPlantNative.fmu`` (with its
renamed vendor variant ``AcmeServoCylinder.fmu``), ``EhssControllerNative.fmu`` and the
signal source ``EhssSourceNative.fmu`` (the SSP export's), and the FMI 3.0 twins of the last
three, ``EhssPlantNative3.fmu``, ``EhssControllerNative3.fmu`` and
``EhssSourceNative3.fmu`` (fmu_common/fmi3.py), each with a binary per platform of
``--platforms`` (default linux64 and win64: gcc and the MinGW-w64 cross compiler).

On a machine without the MinGW-w64 cross compiler the native FMUs keep the win64 binaries
of the FMUs built before from the same sources (the committed ones), so the archives are
the bytes a full build writes; ``--platforms linux64`` builds them without win64 and says
so.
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
                    "plant, controller and source FMUs (FMI 2.0, and their FMI 3.0 twins)", (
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


def platform_line(chosen: tuple[str, ...], kept: tuple[str, ...]) -> str:
    """The one line that says which platforms of the native FMUs were rebuilt, which kept
    (their compiler is missing: the binary of the FMU built before from the same sources)
    and which dropped (not in ``--platforms``)."""
    from fmu_common.platforms import PLATFORMS

    rebuilt = [name for name in chosen if name not in kept]
    parts = [f"{', '.join(rebuilt)} rebuilt"]
    if kept:
        how = "; ".join(f"{PLATFORMS[name].compiler} not found, apt-get install "
                        f"{PLATFORMS[name].package} to rebuild it" for name in kept)
        parts.append(f"{', '.join(kept)} kept from the FMUs built before from the same "
                     f"sources ({how})")
    dropped = [name for name in PLATFORMS if name not in chosen]
    if dropped:
        parts.append(f"{', '.join(dropped)} dropped (--platforms {','.join(chosen)}): the "
                     f"native FMUs carry no {', '.join(dropped)} binary")
    return "native FMU platforms: " + "; ".join(parts)


def run(args: argparse.Namespace) -> int:
    """Build every FMU the project delivers, print where each went and one line on the
    platforms of the native FMUs.

    A platform of ``--platforms`` whose compiler is missing keeps the binary of the FMU
    of the same name in the output folder, else in the committed (installed) ``fmus/``,
    if that FMU was built from the same sources; otherwise the build stops with one line
    naming the compiler's package. A platform is never dropped but by ``--platforms``."""
    from controller_fmu.build import build_fmu as build_controller
    from controller_fmu.build import build_native_fmu as build_native_controller
    from controller_fmu.build import build_native_fmu3 as build_native_controller3
    from fmu_common.build import missing_python_headers
    from fmu_common.platforms import PlatformError, missing_compilers
    from orchestration.apps.ssp.source_fmu.native import (
        build_native_source_fmu,
        build_native_source_fmu3,
    )
    from orchestration.resources import FMUS_DIR, default_build_dir
    from orchestration.results.writers import make_output_dir
    from plant_fmu.build import build_fmu as build_plant
    from plant_fmu.build import build_native_fmu as build_native_plant
    from plant_fmu.build import build_native_fmu3 as build_native_plant3

    chosen = platforms(args.platforms)
    # the pythonfmu FMUs' status shim and the plant's C extension need gcc and Python.h
    missing = [*missing_compilers(("linux64",)), *filter(None, [missing_python_headers()])]
    if missing:
        raise UserInputError("cannot build the FMUs' binaries: " + "; ".join(missing))
    kept = tuple(name for name in chosen if missing_compilers((name,)))
    out: Path = make_output_dir(args.output or default_build_dir())
    keep = (out, FMUS_DIR)
    try:
        built = [build_plant(out), build_controller(out),
                 build_native_plant(out, platforms=chosen, keep_from=keep),
                 build_native_plant(out, vendor=True, platforms=chosen, keep_from=keep),
                 build_native_controller(out, platforms=chosen, keep_from=keep),
                 build_native_source_fmu(out, platforms=chosen, keep_from=keep),
                 build_native_plant3(out, platforms=chosen, keep_from=keep),
                 build_native_controller3(out, platforms=chosen, keep_from=keep),
                 build_native_source_fmu3(out, platforms=chosen, keep_from=keep)]
    except PlatformError as exc:
        raise UserInputError(f"{exc} (or --platforms {','.join(c for c in chosen if c not in kept)}"
                             f" to build without {','.join(kept)})") from None
    for path in built:
        print(f"built {path}")
    print(platform_line(chosen, kept))
    return 0
