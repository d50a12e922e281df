"""Build the copy: the FMU's table with the given start values, through the one builder.

Which FMU (``fmu``, the command's ``--fmu``), by model identifier (:data:`FMU_KINDS`):
``EhssPlantNative`` (default for the plant), ``AcmeServoCylinder`` (its vendor names),
``EhssPlant`` (pythonfmu), ``EhssControllerNative`` (default for the controller),
``EhssController`` (pythonfmu), and the FMI 3.0 twins of the native ones
(``EhssPlantNative3``, ``EhssControllerNative3``, ...: :data:`FMI3_KINDS`; ``fmi`` 3, the
command's ``--fmi 3``, picks the twin of the FMU named). The copy keeps the model
identifier (its binaries are ``binaries/<platform>/<model identifier>``), so the file name
of ``-o`` is free.

* A native copy is compiled from the project's C sources with the new starts in the
  generated header, for every platform of ``platforms`` (linux64 and win64 by default:
  gcc and MinGW-w64); a missing compiler stops the export with one line naming its
  package, as ``ehss build`` does.
* An FMI 3.0 copy is the same C build over the FMI 3.0 layer (:func:`fmu_common.fmi3.
  build_native3`); the pythonfmu FMUs have no FMI 3.0 twin.
* A pythonfmu copy bundles the ``_variables.py`` of the new table, from which its slave
  registers its variables and their starts.

The description of the copy is the FMU's own, then ``start values from <origin>,
exported <date> with ehss-cosim <version>``; the date is today's (UTC), or the day of
``SOURCE_DATE_EPOCH`` when that is set, so two exports of the same values on the same day
(or with the same ``SOURCE_DATE_EPOCH``) are the same bytes.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controller_fmu.build import native_spec as controller_native_spec
from controller_fmu.build import python_spec as controller_python_spec
from controller_fmu.build import table as controller_table
from fmu_common.build import build_native, build_pythonfmu
from fmu_common.fmi3 import build_native3, fmi3_identifier
from fmu_common.package_info import package_info
from fmu_common.platforms import NATIVE_PLATFORMS, PlatformError
from fmu_common.variables import Table, TableError
from orchestration.apps.export_fmu.readback import ReadBackError, check_in_child
from orchestration.apps.export_fmu.values import Values
from orchestration.errors import UserInputError
from orchestration.files import atomic_write_bytes
from orchestration.progress import Progress
from plant_fmu.build import native_spec as plant_native_spec
from plant_fmu.build import python_spec as plant_python_spec
from plant_fmu.build import table as plant_table

__all__ = ["EXPORT_STAGES", "FMI3_KINDS", "FMU_KINDS", "ExportedFmu", "default_fmu",
           "export_date", "export_fmu", "fmu_kinds"]


def fmu_kinds() -> dict[str, tuple[str, str | None]]:
    """Model identifier -> (half, variant: None for the pythonfmu FMU, else the table's
    variant key) of every FMU an export can copy."""
    kinds: dict[str, tuple[str, str | None]] = {}
    for half, table in (("plant", plant_table()), ("controller", controller_table())):
        kinds[table.model_identifier] = (half, None)
        kinds.update({v.model_identifier: (half, key) for key, v in table.variants.items()})
    return kinds


FMU_KINDS = fmu_kinds()
#: Model identifier of an FMI 3.0 twin -> its FMI 2.0 twin's (a native variant of
#: :data:`FMU_KINDS`).
FMI3_KINDS: dict[str, str] = {fmi3_identifier(i): i for i, (_h, variant) in FMU_KINDS.items()
                              if variant is not None}


def default_fmu(half: str) -> str:
    """The model identifier a copy of ``half`` is made from by default: its native twin."""
    table = plant_table() if half == "plant" else controller_table()
    return table.variants["native"].model_identifier


@dataclass(frozen=True)
class ExportedFmu:
    """The written copy: its path, model identifier, GUID, description, the starts that
    differ from the original FMU's, and what the check read back after initialisation
    ({parameter: (declared start, held value)})."""

    path: Path
    model_identifier: str
    guid: str
    description: str
    changed: dict[str, Any]
    read_back: dict[str, tuple[Any, Any]]


def export_date() -> str:
    """``YYYY-MM-DD`` (UTC) of ``SOURCE_DATE_EPOCH`` if set, else of now."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    try:
        seconds = int(epoch) if epoch else time.time()
    except ValueError:
        raise UserInputError(f"SOURCE_DATE_EPOCH={epoch!r}: expected whole seconds since "
                             f"1970") from None
    return time.strftime("%Y-%m-%d", time.gmtime(seconds))


def _starts(table: Table, variant: str | None, values: Values, identifier: str
            ) -> dict[str, Any]:
    """The values of ``values`` that the FMU ``identifier`` has as parameters and that
    differ from its starts. A setting of the pythonfmu FMU (``rk4_core``) is dropped for a
    native variant unless ``--set`` named it; any other name is refused."""
    params = {v.name: v for v in table.of("parameter")
              if variant is None or v.native_vr is not None}
    known = {v.name for v in table.of("parameter")}
    unknown = [n for n in values.values if n not in known]
    missing = [n for n in values.given if n in known and n not in params]
    if unknown or missing:
        name = (unknown or missing)[0]
        raise UserInputError(f"{values.origin}: {name!r} is not a parameter of {identifier} "
                             f"(parameters: {', '.join(params)})")
    return {name: value for name, value in values.values.items()
            if name in params and value != params[name].start}


#: The units of work of one export on a :class:`~orchestration.progress.Progress`: the
#: build and the check.
EXPORT_STAGES = 2


def export_fmu(values: Values, dest: Path, fmu: str | None = None,
               platforms: Sequence[str] = NATIVE_PLATFORMS, check: bool = True,
               progress: Progress | None = None, fmi: int = 2) -> ExportedFmu:
    """Write a copy of the FMU ``fmu`` (a model identifier of :data:`FMU_KINDS` or
    :data:`FMI3_KINDS`; default the native twin of ``values.half``) whose start values are
    ``values`` to ``dest``; ``fmi`` 3: of its FMI 3.0 twin (an FMI 3.0 ``fmu`` is one).

    ``check``: instantiate and initialise the copy in a child process and read every
    parameter back (:func:`~.readback.check_in_child`); a refusal or a value held
    differently is a UserInputError and nothing is written. ``progress``: advanced by
    one unit after the build and one after the check (:data:`EXPORT_STAGES`)."""
    if fmi not in (2, 3):
        raise UserInputError(f"--fmi {fmi!r}: expected 2 or 3")
    identifier = fmu or default_fmu(values.half)
    if identifier in FMI3_KINDS:
        identifier, fmi = FMI3_KINDS[identifier], 3
    if identifier not in FMU_KINDS:
        raise UserInputError(f"--fmu {identifier!r}: expected one of "
                             f"{', '.join([*FMU_KINDS, *FMI3_KINDS])}")
    half, variant = FMU_KINDS[identifier]
    if fmi == 3 and variant is None:
        raise UserInputError(f"--fmi 3: {identifier} (pythonfmu) has no FMI 3.0 twin; "
                             f"expected one of {', '.join(FMI3_KINDS.values())}")
    if half != values.half:
        raise UserInputError(f"--fmu {identifier}: a {half} FMU, but the values are for the "
                             f"{values.half} ({values.origin})")
    written = fmi3_identifier(identifier) if fmi == 3 else identifier
    table = plant_table() if half == "plant" else controller_table()
    changed = _starts(table, variant, values, written)
    base = table.description if variant is None else table.variants[variant].description
    description = (f"{base}; start values from {values.origin or 'the FMU itself'}, exported "
                   f"{export_date()} with ehss-cosim {package_info().version}")
    try:
        copy = table.with_starts(changed, description)
    except TableError as exc:
        raise UserInputError(f"{values.origin}: {exc}") from None
    dest = Path(dest)
    if dest.suffix.lower() != ".fmu":
        raise UserInputError(f"-o {dest}: expected a file name ending in .fmu")
    with tempfile.TemporaryDirectory(prefix="ehss_export_fmu_") as tmp:
        if progress is not None:
            progress.set_stage(f"building {written}")
        try:
            if variant is None:
                spec = plant_python_spec() if half == "plant" else controller_python_spec()
                built = build_pythonfmu(dataclasses.replace(spec, table=copy), Path(tmp))
            else:
                spec = plant_native_spec() if half == "plant" else controller_native_spec()
                build = build_native3 if fmi == 3 else build_native
                built = build(dataclasses.replace(spec, table=copy), variant, Path(tmp),
                              platforms)
        except PlatformError as exc:
            raise UserInputError(f"{exc} (or --platforms linux64 for a copy without the "
                                 f"other platforms)") from None
        held: dict[str, tuple[Any, Any]] = {}
        if progress is not None:
            progress.set_stage(f"reading {written} back")
            progress.update()
        if check:
            try:
                held = check_in_child(built)
            except ReadBackError as exc:
                raise UserInputError(f"{values.origin}: the copy of {written} refuses "
                                     f"these values: {exc}") from None
        from fmpy import read_model_description

        guid = read_model_description(str(built)).guid
        if progress is not None:
            progress.update()
        dest.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(dest, built.read_bytes())
    return ExportedFmu(dest, written, guid, description, changed, held)
