"""Build the plant FMUs from the sources, and the files generated from the plant's table.

* :func:`build_fmu`: ``EhssPlant.fmu``, the pythonfmu FMU: the slave ``slave.py`` (bundled
  as ``ehss_plant_slave.py``), the package ``ehss_plant_core`` (the model modules, the
  generated ``_variables.py``, ``fmu_common``'s runtime files and the C core compiled as a
  CPython extension) and the status shim as the linux64 binary.
* :func:`build_native_fmu`: ``EhssPlantNative.fmu`` and, with ``vendor=True``, the same
  binaries under the vendor's names, ``AcmeServoCylinder.fmu`` (docs/interop.md); linux64
  and win64 binaries in one FMU (fmu_common/platforms.py).
* :func:`generated_files`: the committed files generated from ``variables.toml``
  (``python -m plant_fmu.build --generate`` rewrites them; tests check them fresh).

Everything goes through the one builder, :mod:`fmu_common.build`. Build time only.
"""

from __future__ import annotations

import argparse
from functools import cache
from pathlib import Path

from fmu_common.build import (
    Extension,
    NativeFmu,
    PythonFmu,
    build_native,
    build_pythonfmu,
    model_modules,
)
from fmu_common.codegen import c_header, python_module
from fmu_common.docs_tables import (
    derived_table,
    equations_block,
    parameter_table,
    variable_table,
)
from fmu_common.generate import Generated, docs_file, main_generate
from fmu_common.platforms import NATIVE_PLATFORMS
from fmu_common.variables import Table, load_table

HERE = Path(__file__).resolve().parent
C_DIR = HERE / "c"
CORE_PACKAGE = "ehss_plant_core"
SLAVE_MODULE = "ehss_plant_slave"
PREFIX = "PLANT"

__all__ = ["CORE_PACKAGE", "SLAVE_MODULE", "VENDOR_NAMES", "build_fmu",
           "build_native_fmu", "build_native_fmu3", "build_native_fmus", "generated_files", "table"]


@cache
def table() -> Table:
    """The plant's variable table, ``plant_fmu/variables.toml``."""
    return load_table(HERE / "variables.toml")


#: Contract name -> the vendor variant's name (every input and output, some parameters).
VENDOR_NAMES: dict[str, str] = {v.name: v.vendor for v in table().variables if v.vendor}


def python_spec() -> PythonFmu:
    """What :func:`build_fmu` builds."""
    return PythonFmu(
        slave_script=HERE / "slave.py", slave_module=SLAVE_MODULE, core_package=CORE_PACKAGE,
        modules=model_modules(HERE), table=table(),
        extension=Extension("_plant_core", (C_DIR / "py_core.c", C_DIR / "plant_core.c"),
                            (C_DIR / "plant_core.h",), "plant_variables.h", PREFIX),
        options={"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
                 "canHandleVariableCommunicationStepSize": "true",
                 "canBeInstantiatedOnlyOncePerProcess": "false"})


def native_spec() -> NativeFmu:
    """What :func:`build_native_fmu` builds."""
    return NativeFmu(table(), PREFIX, (C_DIR / "model.c", C_DIR / "plant_core.c"),
                     (C_DIR / "plant_core.h",))


def build_fmu(dest_dir: Path) -> Path:
    """Write ``EhssPlant.fmu`` into ``dest_dir`` (created if missing) and return its path."""
    return build_pythonfmu(python_spec(), dest_dir)


def build_native_fmu(dest_dir: Path, vendor: bool = False,
                     platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                     keep_from: tuple[Path, ...] = ()) -> Path:
    """Write ``EhssPlantNative.fmu`` (``vendor``: ``AcmeServoCylinder.fmu``) with a binary
    per platform of ``platforms`` into ``dest_dir`` and return its path (``keep_from``:
    fmu_common.build.build_native)."""
    return build_native(native_spec(), "vendor" if vendor else "native", dest_dir,
                        platforms, keep_from=keep_from)


def build_native_fmu3(dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                      keep_from: tuple[Path, ...] = ()) -> Path:
    """Write the FMI 3.0 twin ``EhssPlantNative3.fmu`` into ``dest_dir`` and return its path
    (fmu_common/fmi3.py)."""
    from fmu_common.fmi3 import build_native3

    return build_native3(native_spec(), "native", dest_dir, platforms, keep_from=keep_from)


def build_native_fmus(dest_dir: Path) -> list[Path]:
    """Both native FMUs (contract names and vendor names) into ``dest_dir``."""
    return [build_native_fmu(dest_dir), build_native_fmu(dest_dir, vendor=True)]


def generated_files(root: Path) -> list[Generated]:
    """The files generated from the table, under the repository ``root``."""
    t = table()
    label = "plant_fmu/variables.toml"
    return [
        Generated(HERE / "_variables.py", python_module(t, label)),
        Generated(C_DIR / "plant_variables.h", c_header(t, PREFIX, label)),
        *docs_file(root / "README.md", {"plant-variables": variable_table(t, ("input",
                                                                                "output"))}),
        *docs_file(root / "docs" / "plant.md", {"plant-equations": equations_block(t),
                                                "plant-variables": variable_table(t),
                                                "plant-parameters": parameter_table(t),
                                                "plant-derived": derived_table(t)}),
    ]


if __name__ == "__main__":  # pragma: no cover - the command line of generated_files
    main_generate(generated_files, argparse.ArgumentParser(description=__doc__.splitlines()[0]))
