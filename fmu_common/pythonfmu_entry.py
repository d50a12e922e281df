"""Entry module of a pythonfmu FMU of ehss-cosim: the slave class, and nothing else.

fmu_common/build.py copies this file, byte for byte, into each pythonfmu FMU as
``resources/<slave module>.py`` (the module pythonfmu's ``slavemodule.txt`` names) and
the slave script beside it as ``<slave module>_impl.py``; the script's ``__all__`` names
its slave class.

Why: on every fmi2Instantiate, pythonfmu 0.7 (``findClass``) executes the entry module's
source again, with the module's globals and fresh locals, and keeps the ``__mro__`` list
and two repr strings per base of every class it finds in those locals, so every class that
the module defines or imports, with its methods, is re-created and kept per instance (about
35 kB for the project's slaves). Here the re-executed code makes no class and binds one,
``Slave``: what stays per instance is pythonfmu's strings for one class. findClass also
releases one reference to the module's globals that it never took, which would free them
after the first instance: each execution takes one (a list entry) to balance it. And it
inserts the resources folder into ``sys.path`` once per instance: the copies after the
first are removed.
"""

import importlib as _importlib
import sys as _sys

globals().setdefault("_balance_pythonfmu_decref", []).append(globals())
_first = _sys.path[0]
while _sys.path.count(_first) > 1:
    del _sys.path[_sys.path.index(_first, 1)]
_impl = _importlib.import_module(__name__ + "_impl")
Slave = getattr(_impl, _impl.__all__[0])
