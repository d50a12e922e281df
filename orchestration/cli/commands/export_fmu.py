"""``ehss export-fmu plant|controller (--preset NAME | --scenario S.toml | --fit fit.json)
[--set NAME=VALUE ...] -o FILE.fmu [--fmu MODEL_IDENTIFIER] [--fmi 3] [--platforms ...]``:
write a copy of the plant or controller FMU whose start values are the given ones
(``--fmi 3``: of its FMI 3.0 twin).

The copy's modelDescription.xml and its binaries hold the same values, it has its own
GUID and a description naming where its values came from and the day of the export, and
it is checked by instantiating it and reading every parameter back
(orchestration/apps/export_fmu, docs/interop.md).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestration.cli.commands.build import platforms
from orchestration.cli.commands.common import add_command, scenario_path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``export-fmu`` sub-command."""
    p = add_command(subparsers, "export-fmu", "write a copy of the plant or controller FMU "
                    "whose defaults are a preset's, a scenario's or a fit's values", (
                        "ehss export-fmu plant --scenario paper_spring --fmi 3 "
                        "-o SpringRig3.fmu",
                        "ehss export-fmu controller --preset paper_pid --set Kp=12.5 "
                        "-o MyPid.fmu --fmu EhssController"))
    p.add_argument("half", choices=("plant", "controller"), help="which FMU to copy")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--preset", metavar="NAME|FILE.toml",
                        help="a plant preset (kind = \"plant\") or a controller preset, "
                             "looked up in ./presets, then the shipped presets; or the path "
                             "of a preset file (the NAME.toml that ehss fit -o DIR writes)")
    source.add_argument("--scenario", metavar="S.toml",
                        help="a scenario (file or shipped name): every value it sets on "
                             "this component")
    source.add_argument("--fit", type=Path, metavar="fit.json",
                        help="the fitted plant values of `ehss fit` (docs/fit.md)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter of the FMU, applied last (e.g. --set Kv=1.2e-3)")
    p.add_argument("-o", "--output", type=Path, required=True, help="the copy to write (.fmu)")
    p.add_argument("--fmu", default=None, metavar="MODEL_IDENTIFIER",
                   help="the FMU to copy: EhssPlantNative (default for the plant), "
                        "AcmeServoCylinder, EhssPlant, EhssControllerNative (default for "
                        "the controller), EhssController, or an FMI 3.0 twin "
                        "(EhssPlantNative3, ...)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="the FMI version of the copy: 3 copies the native FMU's FMI 3.0 "
                        "twin (default: 2)")
    p.add_argument("--platforms", default="linux64,win64",
                   help="binaries of a native copy, comma-separated (default: linux64,win64;"
                        " win64 needs x86_64-w64-mingw32-gcc)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Collect the values, export the copy, print where it went and what it changed."""
    from orchestration.apps.export_fmu import EXPORT_STAGES, collect_values, export_fmu
    from orchestration.progress import Progress
    from orchestration.scenario import load_scenario

    scenario = (load_scenario(scenario_path(args.scenario)) if args.scenario is not None
                else None)
    values = collect_values(args.half, preset=args.preset, scenario=scenario, fit=args.fit,
                            sets=args.sets)
    with Progress(EXPORT_STAGES, label="export-fmu", unit="stage", delay=1.0) as bar:
        done = export_fmu(values, args.output, fmu=args.fmu,
                          platforms=platforms(args.platforms), progress=bar, fmi=args.fmi)
    print(f"wrote {done.path} ({done.model_identifier}, guid {done.guid})")
    print(f"description: {done.description}")
    changed = ", ".join(f"{k} = {v!r}" for k, v in done.changed.items()) or "none"
    print(f"start values changed: {changed}")
    if done.read_back:
        print(f"read back after initialisation: {len(done.read_back)} parameters, each as "
              f"declared")
    return 0
