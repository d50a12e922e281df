"""Load a C core compiled as a CPython extension module from its file (standard library only).

Each pythonfmu FMU bundles this file, byte for byte, into its core package
(``ehss_plant_core.extension``, ...; fmu_common/build.py, :data:`RUNTIME_MODULES`), beside
the compiled core it loads (``_plant_core.abi3.so``, ``_controller_core.abi3.so``: the
CPython stable ABI >= 3.10, built for the build machine's platform). In the project,
``plant_fmu.extension`` and ``controller_fmu.extension`` re-export it.

Where the module is missing or cannot be loaded (another platform, another interpreter),
:func:`load_extension` raises :class:`CoreUnavailableError` naming the reason; the caller
decides what to do (the FMUs' ``rk4_core`` and ``controller_core`` parameters).
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
from pathlib import Path
from types import ModuleType

__all__ = ["CoreUnavailableError", "load_extension"]


class CoreUnavailableError(ImportError):
    """The C core cannot be used here; the message says why."""


_loaded: dict[Path, ModuleType] = {}


def load_extension(path: Path, name: str) -> ModuleType:
    """The compiled module at ``path``, imported as ``name`` (its dotted name: the
    ``PyInit_`` function is that of its last part), loaded once per file.

    Raises :class:`CoreUnavailableError` when the file is missing or cannot be loaded by
    this interpreter.
    """
    path = Path(path).resolve()
    module = _loaded.get(path)
    if module is not None:
        return module
    if not path.is_file():
        raise CoreUnavailableError(f"{path.name} not found in {path.parent}")
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    try:
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
    except (ImportError, OSError) as exc:  # wrong platform, ABI or interpreter
        raise CoreUnavailableError(f"{path.name} cannot be loaded here: {exc}") from None
    _loaded[path] = module
    return module
