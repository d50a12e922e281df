"""The native signal source ``EhssSourceNative``: a C FMU that plays back a signal table.

Its variables are ``variables.toml`` beside this file (the outputs x_ref, dx_ref, ddx_ref,
dddx_ref [m, m/s, m/s^2, m/s^3] and F_ext [N]); its model hooks are ``c/model.c``, on the
shared FMI 2.0 API of the project's native FMUs, built for every platform of
:data:`fmu_common.platforms.NATIVE_PLATFORMS` by the one builder
(:func:`fmu_common.build.build_native`). It plays back ``resources/ehss_source_table.bin``
exactly as :meth:`orchestration.apps.ssp.source_table.SignalTable.values_at` does.

* :func:`build_native_source_fmu`: ``EhssSourceNative.fmu`` (``ehss build``; the committed
  ``fmus/EhssSourceNative.fmu``), its table one row of zeros.
* :func:`native_source_fmu`: a copy of a built one with a scenario's table as its resource
  (``ehss export-ssp``): no compiler needed, the binaries and the GUID stay (the GUID hashes
  the variable table and the sources, not the resource).
"""

from __future__ import annotations

import struct
from functools import cache
from pathlib import Path

from fmu_common.build import NativeFmu, build_native, read_fmu_members, write_fmu
from fmu_common.fmi3 import fmi3_identifier
from fmu_common.platforms import NATIVE_PLATFORMS
from fmu_common.variables import Table, load_table
from orchestration.apps.ssp.source_table import SignalTable
from orchestration.errors import UserInputError

__all__ = ["MODEL_IDENTIFIER", "TABLE_MEMBER", "build_native_source_fmu",
           "build_native_source_fmu3", "contracts", "native_source_fmu", "native_spec",
           "table", "table_bytes"]

HERE = Path(__file__).resolve().parent
#: The table file inside the FMU.
TABLE_MEMBER = "resources/ehss_source_table.bin"
#: Magic of the table file (c/model.c).
MAGIC = b"EHSSTAB1"
PREFIX = "SOURCE"


@cache
def table() -> Table:
    """The source's variable table, ``variables.toml`` beside this file."""
    return load_table(HERE / "variables.toml")


#: The model identifier of the native variant.
MODEL_IDENTIFIER = "EhssSourceNative"


def contracts() -> dict[str, dict[str, str]]:
    """Model identifier -> {variable: causality} of the native source's interface contract
    and its FMI 3.0 twin's (``ehss validate``; the generated pythonfmu source has no fixed
    table)."""
    source = table().variants["native"]
    return {source.model_identifier: table().contract("native"),
            fmi3_identifier(source.model_identifier): table().contract("native")}


def native_spec() -> NativeFmu:
    """What :func:`build_native_source_fmu` builds."""
    return NativeFmu(table(), PREFIX, (HERE / "c" / "model.c",))


def outputs() -> tuple[str, ...]:
    """The columns the source plays back, in output (file) order."""
    return tuple(v.name for v in table().of("output"))


def table_bytes(signals: SignalTable) -> bytes:
    """The table file of ``signals`` (c/model.c's format): every output's column, a column
    the table lacks as zeros. UserInputError for a column the source has no output for."""
    names = outputs()
    extra = [name for name in signals.names if name not in names]
    if extra:
        raise UserInputError(f"the native source has the outputs {', '.join(names)}; the "
                             f"scenario also drives {', '.join(extra)} (export with "
                             "--fmus scenario for the generated pythonfmu source)")
    zeros = [0.0] * signals.n_rows
    columns = [signals.columns.get(name, zeros) for name in names]
    head = MAGIC + struct.pack("<IIQdd", len(names), 0, signals.n_rows, signals.t0, signals.h)
    rows = struct.pack(f"<{signals.n_rows * len(names)}d",
                       *(value for row in zip(*columns, strict=True) for value in row))
    return head + rows


def _zero_table() -> SignalTable:
    return SignalTable(t0=0.0, h=1.0, columns={name: [0.0] for name in outputs()})


def build_native_source_fmu(dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                            keep_from: tuple[Path, ...] = ()) -> Path:
    """Write ``EhssSourceNative.fmu`` (every output 0) into ``dest_dir``; return its path
    (``keep_from``: fmu_common.build.build_native)."""
    return build_native(native_spec(), "native", dest_dir, platforms,
                        resources={TABLE_MEMBER.split("/", 1)[1]: table_bytes(_zero_table())},
                        keep_from=keep_from)


def build_native_source_fmu3(dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                             keep_from: tuple[Path, ...] = ()) -> Path:
    """Write the FMI 3.0 twin ``EhssSourceNative3.fmu`` (every output 0) into ``dest_dir``;
    return its path (fmu_common/fmi3.py)."""
    from fmu_common.fmi3 import build_native3

    return build_native3(native_spec(), "native", dest_dir, platforms,
                         resources={TABLE_MEMBER.split("/", 1)[1]: table_bytes(_zero_table())},
                         keep_from=keep_from)


def native_source_fmu(signals: SignalTable, built: Path, dest_dir: Path) -> Path:
    """``EhssSourceNative.fmu`` (or its FMI 3.0 twin ``EhssSourceNative3.fmu``, whichever
    ``built`` is) playing back ``signals``: the built FMU ``built`` with its table replaced,
    written into ``dest_dir``."""
    if not Path(built).is_file():
        raise UserInputError(f"{built}: the native source FMU is missing (run `ehss build`)")
    members = read_fmu_members(built)
    if TABLE_MEMBER not in members:
        raise UserInputError(f"{built}: not an EhssSourceNative FMU (no {TABLE_MEMBER})")
    members[TABLE_MEMBER] = table_bytes(signals)
    fmi3 = b'fmiVersion="3.0"' in members["modelDescription.xml"]
    identifier = fmi3_identifier(MODEL_IDENTIFIER) if fmi3 else MODEL_IDENTIFIER
    return write_fmu(Path(dest_dir) / f"{identifier}.fmu", members)
