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
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

__all__ = ["CoreUnavailableError", "bundled_core", "load_extension"]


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


def bundled_core(anchor: str, package: str | None, module_name: str
                 ) -> tuple[Callable[[], Path], Callable[[Path | None], ModuleType]]:
    """``(bundled_path, load)`` of the compiled module ``module_name`` that sits beside the
    module file ``anchor`` (a core module's ``__file__``; ``package``: its ``__package__``).

    ``bundled_path()`` is the file ``<module_name>.abi3.so`` beside ``anchor``;
    ``load(path=None)`` imports the module at ``path`` (default: ``bundled_path()``) once
    per file, as ``<package>.<module_name>``, and raises :class:`CoreUnavailableError` when
    the file is missing or cannot be loaded by this interpreter.
    """
    name = f"{package}.{module_name}" if package else module_name

    def bundled_path() -> Path:
        """Where the compiled module sits when bundled: beside its core module."""
        return Path(anchor).resolve().with_name(f"{module_name}.abi3.so")

    def load(path: Path | None = None) -> ModuleType:
        """The compiled module at ``path`` (default: bundled_path()), loaded once per file;
        CoreUnavailableError when it is missing or cannot be loaded here."""
        return load_extension(path if path is not None else bundled_path(), name)

    return bundled_path, load
