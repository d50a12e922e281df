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

The controller is one :class:`fmu_common.half.FmuHalf`; everything goes through the one
builder, :mod:`fmu_common.build`. Build time only.
"""

from __future__ import annotations

from pathlib import Path

from fmu_common.docs_tables import (
    enumeration_table,
    equations_block,
    parameter_table,
    variable_table,
)
from fmu_common.generate import Generated, docs_file
from fmu_common.half import FmuHalf
from fmu_common.variables import Table


def _docs(t: Table, root: Path) -> list[Generated]:
    """The controller's tables in README.md and docs/controller.md (the laws and the
    estimators as enumerations)."""
    columns = ("module", "factory")
    return [*docs_file(root / "README.md", {"controller-variables": variable_table(
                t, ("input", "output"))}),
            *docs_file(root / "docs" / "controller.md", {
                "controller-equations": equations_block(t),
                "controller-variables": variable_table(t), "controller-parameters":
                parameter_table(t),
                "controller-laws": enumeration_table(t.enumerations["algorithm"], columns),
                "controller-estimators": enumeration_table(t.enumerations["estimator"],
                                                           columns)})]


CONTROLLER = FmuHalf(
    package=Path(__file__).resolve().parent, prefix="CONTROLLER", core="controller_core",
    core_package="ehss_controller_core", slave_module="ehss_controller_slave", docs=_docs,
    options={"canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true"})
CORE_PACKAGE, SLAVE_MODULE = CONTROLLER.core_package, CONTROLLER.slave_module
table, python_spec, native_spec = CONTROLLER.table, CONTROLLER.python_spec, CONTROLLER.native_spec
build_fmu, build_native_fmu = CONTROLLER.build_fmu, CONTROLLER.build_native_fmu
build_native_fmu3, generated_files = CONTROLLER.build_native_fmu3, CONTROLLER.generated_files

__all__ = ["CONTROLLER", "CORE_PACKAGE", "SLAVE_MODULE", "build_fmu", "build_native_fmu",
           "build_native_fmu3", "generated_files", "native_spec", "python_spec", "table"]


if __name__ == "__main__":  # pragma: no cover - the command line of generated_files
    CONTROLLER.main(__doc__.splitlines()[0])
