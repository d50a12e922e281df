"""The C core of the controller, as the CPython extension module ``_controller_core``.

Standard library only, no FMI; bundled into ``EhssController.fmu`` as
``ehss_controller_core.core`` next to the compiled module it loads,
``_controller_core.abi3.so`` (CPython stable ABI >= 3.10, built for the build machine's
platform from ``controller_fmu/c/py_core.c`` over the controller core ``controller_core.c``
that the native controller FMU is built from too). Its functions are listed in
``py_core.c``; :mod:`.controller` (with the law modules) is the reference it transcribes
(tests/test_controller_core.py).

Where the module is missing or cannot be loaded (another platform, another interpreter),
:func:`load` raises :class:`CoreUnavailableError` naming the reason; the caller decides what
to do (the FMU's ``controller_core`` parameter).
"""

from __future__ import annotations

from ._variables import ENUMERATIONS
from .extension import CoreUnavailableError, bundled_core

__all__ = ["CONTROLLER_CORES", "MODULE_FILE", "MODULE_NAME", "CoreUnavailableError",
           "bundled_path", "load"]

#: Name of the extension module (its init function is ``PyInit__controller_core``).
MODULE_NAME = "_controller_core"
#: File name of the compiled module, beside this file in the FMU.
MODULE_FILE = f"{MODULE_NAME}.abi3.so"
#: The values of the FMU's ``controller_core`` (auto, python, native): which core samples.
CONTROLLER_CORES: dict[str, int] = {name: value for name, value, _, _
                                    in ENUMERATIONS["controller_core"]}


#: ``bundled_path()``: the compiled module beside this file; ``load(path=None)``: that
#: module (or the one at ``path``), loaded once per file (CoreUnavailableError when it is
#: missing or cannot be loaded here).
bundled_path, load = bundled_core(__file__, __package__, MODULE_NAME)
