"""FMI 3.0 Co-Simulation FMUs in the master: fmpy's ``FMU3Slave`` behind the calls the
master makes of an FMI 2.0 one.

:class:`Fmi3Slave` gives an FMI 3.0 instance the methods :mod:`.execution` and
:mod:`.start_values` call on fmpy's ``FMU2Slave`` (``setupExperiment`` keeps the times for
``fmi3EnterInitializationMode``, ``setReal`` is ``fmi3SetFloat64``, ``setInteger``
``fmi3SetInt32``, ...), so the runner stays one code path. It instantiates without event
mode, early return or intermediate update (the master steps with fixed communication
points), with the one logger of :mod:`.fmi` (FMI 3.0's logger takes a finished message, so
no varargs proxy is needed: the one callback dispatches on the instance environment).

The per-step calls go through ``fmi3_calls.c`` beside this module, compiled on first use
like the C step loop (:mod:`.native_loop`): its ``ehss_fmi3_set_real``, ``ehss_fmi3_do_step``
and ``ehss_fmi3_get_real`` have the loop's FMI 2.0 signatures over a handle that is the
instance's :class:`Fmi3Calls`, so both loops step FMI 2.0 and FMI 3.0 FMUs alike.

Without a C compiler (the adapter cannot be built) the per-step calls are Python functions
of the same signatures over fmpy's raw ``fmi3SetFloat64``, ``fmi3DoStep`` and
``fmi3GetFloat64`` (:func:`python_step_functions`), the handle is the FMI 3.0 instance
itself, and the run goes to the Python loop (``algorithm.python_loop_reason``): the same
calls with the same arguments, so the same results bit for bit. The master says so once
per process, with the compiler's reason (a ``RuntimeWarning``).
"""

from __future__ import annotations

import ctypes
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from orchestration.master.c_build import compile_library

__all__ = ["HEADER", "SOURCE", "Fmi3Calls", "Fmi3Slave", "calls_library", "is_fmi3",
           "python_step_functions"]

SOURCE = Path(__file__).with_name("fmi3_calls.c")
#: Its struct and functions, included by fmi3_calls.c (and by the C host).
HEADER = SOURCE.with_name("fmi3_calls.h")


def is_fmi3(model_description: Any) -> bool:
    """True for an FMI 3.0 model description (fmpy's)."""
    return str(getattr(model_description, "fmiVersion", "")).startswith("3.")


class Fmi3Calls(ctypes.Structure):
    """The handle of an FMI 3.0 component in the step loop (``Fmi3Calls`` of
    fmi3_calls.c): the instance, its three per-step functions and the flags and time the
    last fmi3DoStep returned."""

    _fields_ = [("instance", ctypes.c_void_p), ("set_float64", ctypes.c_void_p),
                ("do_step", ctypes.c_void_p), ("get_float64", ctypes.c_void_p),
                ("last_successful_time", ctypes.c_double),
                ("event_handling_needed", ctypes.c_int32),
                ("terminate_simulation", ctypes.c_int32), ("early_return", ctypes.c_int32)]


_LIBRARY: list[ctypes.CDLL] = []
#: Why the adapter cannot be built (once known: the warning is given once per process).
_UNAVAILABLE: list[str] = []


def calls_library(dest_dir: Path | None = None) -> ctypes.CDLL:
    """fmi3_calls.c compiled (once per version of it, into the cache folder) and loaded.
    RuntimeError with the compiler's message when it cannot be built."""
    if _LIBRARY:
        return _LIBRARY[0]
    target = compile_library(SOURCE, HEADER, "ehss_fmi3_calls", dest_dir)
    _LIBRARY.append(ctypes.CDLL(str(target)))
    return _LIBRARY[0]


def _adapter() -> ctypes.CDLL | None:
    """The adapter library, or None (warned once) when it cannot be built."""
    if _LIBRARY:
        return _LIBRARY[0]
    if _UNAVAILABLE:
        return None
    try:
        return calls_library()
    except (RuntimeError, OSError) as exc:
        _UNAVAILABLE.append(str(exc))
        warnings.warn(f"ehss: the FMI 3.0 call adapter cannot be built ({exc}); FMI 3.0 "
                      f"FMUs step through fmpy's FMU3Slave in the Python loop (same "
                      f"results, slower)", RuntimeWarning, stacklevel=3)
        return None


def python_step_functions(functions: dict[str, Any], calls: Fmi3Calls
                          ) -> tuple[Callable[..., int], Callable[..., int],
                                     Callable[..., int]]:
    """fmi3_calls.c's three functions in Python over fmpy's raw FMI 3.0 functions
    ``functions`` (``FMU3Slave._functions``), for the handle that is the instance itself:
    ``set_real(h, vr, n, values)`` is ``fmi3SetFloat64(h, vr, n, values, n)``,
    ``get_real`` likewise, and ``do_step(h, t, dt, no_set_prior)`` is ``fmi3DoStep`` whose
    flags and last successful time land in ``calls`` (fmi3Discard, 2, when a flag is set,
    as in fmi3_calls.c). The raw functions are called untyped, with the loop's ctypes
    arguments, as the Python loop calls FMI 2.0 ones."""
    from orchestration.master.fmi import void_pointer_function

    set_f, step_f, get_f = (void_pointer_function(functions[name]) for name in
                            ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64"))
    event, terminate, early = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
    last = ctypes.c_double()
    pointers = (ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early),
                ctypes.byref(last))

    def set_real(h: Any, vr: Any, n: Any, values: Any) -> int:
        return set_f(h, vr, n, values, n)

    def get_real(h: Any, vr: Any, n: Any, values: Any) -> int:
        return get_f(h, vr, n, values, n)

    def do_step(h: Any, t: Any, dt: Any, no_set_prior: Any) -> int:
        status = step_f(h, t, dt, ctypes.c_bool(bool(no_set_prior.value)), *pointers)
        calls.event_handling_needed = event.value
        calls.terminate_simulation = terminate.value
        calls.early_return = early.value
        calls.last_successful_time = last.value
        return 2 if status <= 1 and (event.value or terminate.value or early.value) \
            else status

    return set_real, do_step, get_real


class Fmi3Slave:
    """One FMI 3.0 Co-Simulation instance with the methods of fmpy's ``FMU2Slave`` that the
    master calls. ``component`` is the address of its :class:`Fmi3Calls` (the step loop's
    handle); ``calls`` the struct itself."""

    def __init__(self, guid: str, unzipDirectory: str, modelIdentifier: str,
                 instanceName: str) -> None:
        from fmpy.fmi3 import FMU3Slave

        self._fmu = FMU3Slave(guid=guid, unzipDirectory=unzipDirectory,
                              modelIdentifier=modelIdentifier, instanceName=instanceName)
        self._functions = self._fmu._functions
        self._start = 0.0
        self._stop: float | None = None
        self.calls = Fmi3Calls()
        self.component: int | None = None

    def instantiate(self, logger: Any, environment: int) -> None:
        """fmi3InstantiateCoSimulation with the master's logger callback and the instance
        environment its dispatch keys on; raises Exception when it returns NULL."""
        from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3ValueReference

        fmu = self._fmu
        resources = str(Path(fmu.unzipDirectory) / "resources") + "/"
        handle = fmu.fmi3InstantiateCoSimulation(
            fmu.instanceName.encode("utf-8"), fmu.guid.encode("utf-8"),
            resources.encode("utf-8"), False, True, False, False,
            (fmi3ValueReference * 0)(), 0, ctypes.c_void_p(environment), logger,
            fmi3IntermediateUpdateCallback())
        if not handle:
            raise Exception("fmi3InstantiateCoSimulation returned NULL")
        fmu.component = handle
        self.calls.instance = handle
        for field, name in (("set_float64", "fmi3SetFloat64"), ("do_step", "fmi3DoStep"),
                            ("get_float64", "fmi3GetFloat64")):
            setattr(self.calls, field, ctypes.cast(self._functions[name], ctypes.c_void_p))
        lib = _adapter()
        if lib is None:  # no C compiler: the same calls from Python, in the Python loop
            self.component = handle
            self.step_functions = python_step_functions(self._functions, self.calls)
            return
        self.component = ctypes.addressof(self.calls)
        self.step_functions = (lib.ehss_fmi3_set_real, lib.ehss_fmi3_do_step,
                               lib.ehss_fmi3_get_real)

    # -- what execution.py and start_values.py call, as on an FMU2Slave ---------------------
    def reset(self) -> None:
        self._fmu.reset()

    def setupExperiment(self, startTime: float = 0.0, stopTime: float | None = None,
                        **_: Any) -> None:
        """FMI 3.0 has no fmi2SetupExperiment: the times go to
        :meth:`enterInitializationMode`."""
        self._start, self._stop = float(startTime), stopTime

    def enterInitializationMode(self) -> None:
        self._fmu.enterInitializationMode(startTime=self._start, stopTime=self._stop)

    def exitInitializationMode(self) -> None:
        self._fmu.exitInitializationMode()

    def setReal(self, vr: list[int], values: list[float]) -> None:
        self._fmu.setFloat64(vr, values)

    def getReal(self, vr: list[int]) -> list[float]:
        return self._fmu.getFloat64(vr)

    def setInteger(self, vr: list[int], values: list[int]) -> None:
        self._fmu.setInt32(vr, values)

    def getInteger(self, vr: list[int]) -> list[int]:
        return self._fmu.getInt32(vr)

    def terminate(self) -> None:
        self._fmu.terminate()

    def freeInstance(self) -> None:
        self._fmu.freeInstance()
