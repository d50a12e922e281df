"""What an FMU half (the plant, the controller) builds, described once.

A half is a package folder laid out the same way for both: ``variables.toml`` (its
table), ``slave.py`` (the pythonfmu slave), the model modules, and ``c/`` with the C core
``<core>.{c,h}``, the CPython glue ``py_core.c`` and the model hooks ``model.c``. From
that layout :class:`FmuHalf` makes the specs of the one builder (:mod:`fmu_common.build`)
and the files generated from the table (``_variables.py``, ``c/<prefix>_variables.h``,
:mod:`fmu_common.codegen`). ``plant_fmu/build.py`` and ``controller_fmu/build.py`` each
declare one :class:`FmuHalf` and add only what differs: the FMU's capability flags, the
docs tables and, for the plant, its vendor variant. Build time only.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from dataclasses import dataclass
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
from fmu_common.generate import Generated, main_generate
from fmu_common.platforms import NATIVE_PLATFORMS
from fmu_common.variables import Table, load_table

__all__ = ["FmuHalf"]


@cache
def _table(path: Path) -> Table:
    return load_table(path)


@dataclass(frozen=True)
class FmuHalf:
    """One FMU half, by the layout its folder follows (module docstring)."""

    #: the half's package folder (``plant_fmu/``)
    package: Path
    #: the prefix of the generated C header's names (``PLANT``); the header is
    #: ``c/<prefix in lower case>_variables.h``
    prefix: str
    #: the C core's name: ``c/<core>.c`` and ``c/<core>.h``, the extension ``_<core>``
    core: str
    #: the package the pythonfmu FMU bundles the model modules in (``ehss_plant_core``)
    core_package: str
    #: the name ``slave.py`` is bundled under (``ehss_plant_slave``)
    slave_module: str
    #: the pythonfmu FMU's ``<CoSimulation>`` capability flags
    options: Mapping[str, str]
    #: the docs tables generated from the table: ``docs(table, repository root)``
    docs: Callable[[Table, Path], list[Generated]]

    @property
    def c_dir(self) -> Path:
        """The half's C sources, ``<package>/c``."""
        return self.package / "c"

    @property
    def header(self) -> str:
        """The file name of the C header generated from the table."""
        return f"{self.prefix.lower()}_variables.h"

    def table(self) -> Table:
        """The half's variable table, ``<package>/variables.toml`` (read once)."""
        return _table(self.package / "variables.toml")

    def _core_sources(self, glue: str) -> tuple[tuple[Path, ...], tuple[Path, ...]]:
        """(sources, headers) of the C core compiled with the unit ``glue``."""
        return ((self.c_dir / glue, self.c_dir / f"{self.core}.c"),
                (self.c_dir / f"{self.core}.h",))

    def python_spec(self) -> PythonFmu:
        """What :meth:`build_fmu` builds: the slave, the model modules and the C core as a
        CPython extension."""
        sources, headers = self._core_sources("py_core.c")
        return PythonFmu(slave_script=self.package / "slave.py", slave_module=self.slave_module,
                         core_package=self.core_package, modules=model_modules(self.package),
                         table=self.table(),
                         extension=Extension(f"_{self.core}", sources, headers, self.header,
                                             self.prefix),
                         options=dict(self.options))

    def native_spec(self) -> NativeFmu:
        """What :meth:`build_native_fmu` builds: the C core under the model hooks
        ``c/model.c`` on the shared FMI 2.0 API."""
        return NativeFmu(self.table(), self.prefix, *self._core_sources("model.c"))

    def build_fmu(self, dest_dir: Path) -> Path:
        """Write the pythonfmu FMU into ``dest_dir`` (created if missing) and return its
        path."""
        return build_pythonfmu(self.python_spec(), dest_dir)

    def build_native_fmu(self, dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                         keep_from: tuple[Path, ...] = (), variant: str = "native") -> Path:
        """Write the native FMU of ``variant`` (a variant of the table) with a binary per
        platform of ``platforms`` into ``dest_dir`` and return its path (``keep_from``:
        fmu_common.build.build_native)."""
        return build_native(self.native_spec(), variant, dest_dir, platforms,
                            keep_from=keep_from)

    def build_native_fmu3(self, dest_dir: Path, platforms: tuple[str, ...] = NATIVE_PLATFORMS,
                          keep_from: tuple[Path, ...] = ()) -> Path:
        """Write the native FMU's FMI 3.0 twin into ``dest_dir`` and return its path
        (fmu_common/fmi3.py)."""
        from fmu_common.fmi3 import build_native3

        return build_native3(self.native_spec(), "native", dest_dir, platforms,
                             keep_from=keep_from)

    def generated_files(self, root: Path) -> list[Generated]:
        """The files generated from the table, under the repository ``root``: the Python
        module, the C header and the docs tables."""
        t = self.table()
        label = f"{self.package.name}/variables.toml"
        return [Generated(self.package / "_variables.py", python_module(t, label)),
                Generated(self.c_dir / self.header, c_header(t, self.prefix, label)),
                *self.docs(t, root)]

    def main(self, description: str) -> None:
        """The command line of :meth:`generated_files` (fmu_common.generate.main_generate)."""
        main_generate(self.generated_files, argparse.ArgumentParser(description=description))
