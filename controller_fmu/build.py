"""Build the controller FMUs from the sources, and the files generated from its table.

* :func:`build_fmu`: ``EhssController.fmu``, the pythonfmu FMU: the slave ``slave.py``
  (bundled as ``ehss_controller_slave.py``) and the package ``ehss_controller_core`` (the
  model modules, the generated ``_variables.py``, ``fmu_common``'s runtime files and the C
  core compiled as a CPython extension), with the status shim as the linux64 binary.
* :func:`build_native_fmu`: ``EhssControllerNative.fmu``, the same controller core
  (``c/controller_core.c``) with the model hooks ``c/model.c`` on the shared FMI 2.0 API;
  linux64 and win64 binaries in one FMU (fmu_common/platforms.py).
* :func:`generated_files`: the committed files generated from ``variables.toml``
  (``python -m controller_fmu.build --generate`` rewrites them).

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
    enumeration_table,
    equations_block,
    parameter_table,
    variable_table,
)
from fmu_common.generate import Generated, docs_file, main_generate
from fmu_common.platforms import NATIVE_PLATFORMS
from fmu_common.variables import Table, load_table

HERE = Path(__file__).resolve().parent
C_DIR = HERE / "c"
CORE_PACKAGE = "ehss_controller_core"
SLAVE_MODULE = "ehss_controller_slave"
PREFIX = "CONTROLLER"

__all__ = ["CORE_PACKAGE", "SLAVE_MODULE", "build_fmu", "build_native_fmu", "build_native_fmu3",
           "generated_files", "native_spec", "table"]


@cache
def table() -> Table:
    """The controller's variable table, ``controller_fmu/variables.toml``."""
    return load_table(HERE / "variables.toml")


def python_spec() -> PythonFmu:
    """What :func:`build_fmu` builds."""
    return PythonFmu(slave_script=HERE / "slave.py", slave_module=SLAVE_MODULE,
                     core_package=CORE_PACKAGE, modules=model_modules(HERE), table=table(),
                     extension=Extension("_controller_core",
                                         (C_DIR / "py_core.c", C_DIR / "controller_core.c"),
                                         (C_DIR / "controller_core.h",),
                                         "controller_variables.h", PREFIX),
                     options={"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true"})


def native_spec() -> NativeFmu:
    """What :func:`build_native_fmu` builds."""
    return NativeFmu(table(), PREFIX, (C_DIR / "model.c", C_DIR / "controller_core.c"),
                     (C_DIR / "controller_core.h",))


def build_fmu(dest_dir: Path) -> Path:
    """Write ``EhssController.fmu`` into ``dest_dir`` and return its path."""
    return build_pythonfmu(python_spec(), dest_dir)


def build_native_fmu(dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                     keep_from: tuple[Path, ...] = ()) -> Path:
    """Write ``EhssControllerNative.fmu`` with a binary per platform of ``platforms`` into
    ``dest_dir`` and return its path (``keep_from``: fmu_common.build.build_native)."""
    return build_native(native_spec(), "native", dest_dir, platforms, keep_from=keep_from)


def build_native_fmu3(dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                      keep_from: tuple[Path, ...] = ()) -> Path:
    """Write the FMI 3.0 twin ``EhssControllerNative3.fmu`` into ``dest_dir`` and return its
    path (fmu_common/fmi3.py)."""
    from fmu_common.fmi3 import build_native3

    return build_native3(native_spec(), "native", dest_dir, platforms, keep_from=keep_from)


def generated_files(root: Path) -> list[Generated]:
    """The files generated from the table, under the repository ``root``."""
    t = table()
    label = "controller_fmu/variables.toml"
    laws = enumeration_table(t.enumerations["algorithm"], ("module", "factory"))
    return [
        Generated(HERE / "_variables.py", python_module(t, label)),
        Generated(HERE / "c" / "controller_variables.h", c_header(t, PREFIX, label)),
        *docs_file(root / "README.md", {"controller-variables": variable_table(
            t, ("input", "output"))}),
        *docs_file(root / "docs" / "controller.md", {
            "controller-equations": equations_block(t),
            "controller-variables": variable_table(t), "controller-parameters":
            parameter_table(t), "controller-laws": laws,
            "controller-estimators": enumeration_table(t.enumerations["estimator"],
                                                       ("module", "factory"))}),
    ]


if __name__ == "__main__":  # pragma: no cover - the command line of generated_files
    main_generate(generated_files, argparse.ArgumentParser(description=__doc__.splitlines()[0]))
