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
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

from orchestration.master.c_build import compile_library

__all__ = ["HEADER", "SOURCE", "Fmi3Calls", "Fmi3Slave", "calls_library", "is_fmi3"]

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


def calls_library(dest_dir: Path | None = None) -> ctypes.CDLL:
    """fmi3_calls.c compiled (once per version of it, into the cache folder) and loaded.
    RuntimeError with the compiler's message when it cannot be built."""
    if _LIBRARY:
        return _LIBRARY[0]
    target = compile_library(SOURCE, HEADER, "ehss_fmi3_calls", dest_dir)
    _LIBRARY.append(ctypes.CDLL(str(target)))
    return _LIBRARY[0]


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
        lib = calls_library()
        self.calls.instance = handle
        for field, name in (("set_float64", "fmi3SetFloat64"), ("do_step", "fmi3DoStep"),
                            ("get_float64", "fmi3GetFloat64")):
            setattr(self.calls, field, ctypes.cast(self._functions[name], ctypes.c_void_p))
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
