"""The C core of the plant, as the CPython extension module ``_plant_core``.

Standard library only, no FMI; bundled into ``EhssPlant.fmu`` as ``ehss_plant_core.core``
next to the compiled module it loads, ``_plant_core.abi3.so`` (CPython stable ABI >= 3.10,
built for the build machine's platform from ``plant_fmu/c/py_core.c`` over the plant core
``plant_core.c`` that the native plant FMU is built from too). Its functions are listed in
``py_core.c``; :mod:`.physics` is the reference it transcribes (tests/test_plant_core.py).

Where the module is missing or cannot be loaded (another platform, another interpreter),
:func:`load` raises :class:`CoreUnavailableError` naming the reason; the caller decides what
to do (the FMU's ``rk4_core`` parameter).
"""

from __future__ import annotations

from ._variables import ENUMERATIONS
from .extension import CoreUnavailableError, bundled_core

__all__ = ["MODULE_FILE", "MODULE_NAME", "RK4_CORES", "CoreUnavailableError", "bundled_path",
           "load"]

#: Name of the extension module (its init function is ``PyInit__plant_core``).
MODULE_NAME = "_plant_core"
#: File name of the compiled module, beside this file in the FMU.
MODULE_FILE = f"{MODULE_NAME}.abi3.so"
#: The values of the FMU's ``rk4_core`` (auto, python, native): which core steps the plant.
RK4_CORES: dict[str, int] = {name: value for name, value, _, _ in ENUMERATIONS["rk4_core"]}


#: ``bundled_path()``: the compiled module beside this file; ``load(path=None)``: that
#: module (or the one at ``path``), loaded once per file (CoreUnavailableError when it is
#: missing or cannot be loaded here).
bundled_path, load = bundled_core(__file__, __package__, MODULE_NAME)
