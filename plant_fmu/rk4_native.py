"""The native RK4 core of the plant: C steppers, bit for bit those of :mod:`.rk4_steppers`.

Standard library only, no FMI; bundled into ``EhssPlant.fmu`` as
``ehss_plant_core.rk4_native``, next to the compiled extension module it loads,
``_ehss_rk4.abi3.so`` (CPython stable ABI >= 3.10, built for the build machine's platform by
``plant_fmu/native/build.py``, ``compile_rk4_module``, from ``ehss_rk4_module.c`` and the
plant core ``ehss_plant_core.h`` that the native plant FMU shares).

:class:`NativeSteppers` is a drop-in for :func:`.rk4_steppers.make_steppers`: the same two
callables with the same arguments and results, computed in C with the same floating-point
operations in the same order (docs/plant.md, "Native RK4 core"). ``HydraulicPlant(p,
make_steppers=NativeSteppers(load(path)))`` therefore integrates exactly as the Python core
does, several times faster. Where the module is missing or cannot be loaded (another
platform, another interpreter), :func:`load` raises :class:`NativeCoreUnavailableError` naming
the reason; the caller decides what to do (the FMU's ``rk4_core`` parameter).
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import math
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from .parameters import PlantParameters
from .rk4_steppers import MAX_SUBSTEPS, RK4_STABLE_HL, _constants

__all__ = ["MODULE_NAME", "MODULE_FILE", "NativeCoreUnavailableError", "NativeSteppers",
           "bundled_path", "load"]

#: Name of the extension module (its init function is ``PyInit__ehss_rk4``).
MODULE_NAME = "_ehss_rk4"
#: File name of the compiled module, beside this file in the FMU.
MODULE_FILE = f"{MODULE_NAME}.abi3.so"


class NativeCoreUnavailableError(ImportError):
    """The native RK4 core cannot be used here; the message says why."""


def bundled_path() -> Path:
    """Where the compiled module sits when bundled: beside this file."""
    return Path(__file__).resolve().with_name(MODULE_FILE)


_loaded: dict[Path, ModuleType] = {}


def load(path: Path | None = None) -> ModuleType:
    """The compiled module at ``path`` (default :func:`bundled_path`), loaded once per file.

    Raises :class:`NativeCoreUnavailableError` when the file is missing, cannot be loaded by this
    interpreter, or was built with other RK4 constants than :mod:`.rk4_steppers`.
    """
    path = Path(path).resolve() if path is not None else bundled_path()
    module = _loaded.get(path)
    if module is not None:
        return module
    if not path.is_file():
        raise NativeCoreUnavailableError(f"{path.name} not found in {path.parent}")
    package = __package__ or ""
    name = f"{package}.{MODULE_NAME}" if package else MODULE_NAME
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    try:
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
    except (ImportError, OSError) as exc:  # wrong platform, ABI or interpreter
        raise NativeCoreUnavailableError(f"{path.name} cannot be loaded here: {exc}") from None
    if module.RK4_STABLE_HL != RK4_STABLE_HL or module.MAX_SUBSTEPS != MAX_SUBSTEPS:
        raise NativeCoreUnavailableError(
            f"{path.name} was built with RK4_STABLE_HL = {module.RK4_STABLE_HL}, MAX_SUBSTEPS "
            f"= {module.MAX_SUBSTEPS}; rk4_steppers has {RK4_STABLE_HL}, {MAX_SUBSTEPS}")
    _loaded[path] = module
    return module


class NativeSteppers:
    """``make_steppers`` of the native core: ``NativeSteppers(module)(p)`` returns
    ``(static_step, spool_step)`` for the parameter set ``p``, with the signatures and
    results of :func:`.rk4_steppers.make_steppers` (bit for bit)."""

    def __init__(self, module: ModuleType) -> None:
        self.module = module
        self._names: tuple[str, ...] = tuple(module.CONSTANT_NAMES)

    def __call__(self, p: PlantParameters) -> tuple[Callable[..., tuple], Callable[..., tuple]]:
        constants = _constants(p)
        missing = [name for name in self._names if name not in constants]
        if missing:
            raise NativeCoreUnavailableError(f"the native core expects constants {missing} that "
                                        "rk4_steppers does not define")
        values = tuple(float(constants[name]) for name in self._names)
        if any(math.isnan(value) for value in values):
            raise ValueError("the plant constants must not be NaN")
        steppers = self.module.Steppers(values)
        return steppers.static_step, steppers.spool_step
