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

The plant is one :class:`fmu_common.half.FmuHalf`; everything goes through the one
builder, :mod:`fmu_common.build`. Build time only.
"""

from __future__ import annotations

from pathlib import Path

from fmu_common.docs_tables import derived_table, equations_block, parameter_table, variable_table
from fmu_common.generate import Generated, docs_file
from fmu_common.half import FmuHalf
from fmu_common.platforms import NATIVE_PLATFORMS
from fmu_common.variables import Table


def _docs(t: Table, root: Path) -> list[Generated]:
    """The plant's tables in README.md and docs/plant.md."""
    return [*docs_file(root / "README.md", {"plant-variables": variable_table(t, ("input",
                                                                                  "output"))}),
            *docs_file(root / "docs" / "plant.md", {"plant-equations": equations_block(t),
                                                    "plant-variables": variable_table(t),
                                                    "plant-parameters": parameter_table(t),
                                                    "plant-derived": derived_table(t)})]


PLANT = FmuHalf(
    package=Path(__file__).resolve().parent, prefix="PLANT", core="plant_core",
    core_package="ehss_plant_core", slave_module="ehss_plant_slave", docs=_docs,
    options={"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
             "canHandleVariableCommunicationStepSize": "true",
             "canBeInstantiatedOnlyOncePerProcess": "false"})
CORE_PACKAGE, SLAVE_MODULE = PLANT.core_package, PLANT.slave_module
table, python_spec, native_spec = PLANT.table, PLANT.python_spec, PLANT.native_spec
build_fmu, build_native_fmu3 = PLANT.build_fmu, PLANT.build_native_fmu3
generated_files = PLANT.generated_files

__all__ = ["CORE_PACKAGE", "PLANT", "SLAVE_MODULE", "VENDOR_NAMES", "build_fmu",
           "build_native_fmu", "build_native_fmu3", "build_native_fmus", "generated_files",
           "native_spec", "python_spec", "table"]

#: Contract name -> the vendor variant's name (every input and output, some parameters).
VENDOR_NAMES: dict[str, str] = {v.name: v.vendor for v in table().variables if v.vendor}


def build_native_fmu(dest_dir: Path, vendor: bool = False,
                     platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                     keep_from: tuple[Path, ...] = ()) -> Path:
    """Write ``EhssPlantNative.fmu`` (``vendor``: ``AcmeServoCylinder.fmu``) with a binary
    per platform of ``platforms`` into ``dest_dir`` and return its path (``keep_from``:
    fmu_common.build.build_native)."""
    return PLANT.build_native_fmu(dest_dir, platforms, keep_from,
                                  variant="vendor" if vendor else "native")


def build_native_fmus(dest_dir: Path) -> list[Path]:
    """Both native FMUs (contract names and vendor names) into ``dest_dir``."""
    return [build_native_fmu(dest_dir), build_native_fmu(dest_dir, vendor=True)]


if __name__ == "__main__":  # pragma: no cover - the command line of generated_files
    PLANT.main(__doc__.splitlines()[0])
