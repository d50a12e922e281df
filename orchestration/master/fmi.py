"""The raw FMI 2.0 calls of the master: one logger, instances, call plans, status errors.

Every FMU instance of the project (and of its tests) is instantiated with the callbacks of
:func:`logging_callbacks`: fmpy's varargs proxy (``fmpy.logging.addLoggerProxy``) formats
an FMU's ``printf``-style message in C and forwards it to *one* C-global target, the
Python logger of the struct it was applied to last. A logger callback that is
garbage-collected while that global still points to it makes the next FMU that logs (any
FMU, in any later code) jump into freed memory and crash the process. So this module owns
the only Python logger callback, keeps it alive for the life of the process, and
dispatches each message on the ``componentEnvironment`` pointer to the sink registered
for that instance; never build a logger callback of your own.

:class:`Instance` is one ``FMU2Slave`` with its log and its three per-step functions,
resolved once when it is instantiated. :class:`ComponentStep` is one component's work in
the 1 ms loop, resolved once per run, and :class:`CallArgs` the ctypes arguments of its
calls. A status worse than fmi2Warning becomes a :class:`SimulationError` in one place,
:func:`status_error`.
"""

from __future__ import annotations

import ctypes
import itertools
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fmpy import calloc, free
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

#: The fmi2Status after which no FMI call is allowed on the instance.
FMI2_FATAL = 4
#: Names of the statuses worse than fmi2Warning (a call that returns one has failed).
FAILURE_NAMES = {2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal"}

# -- the one logger ------------------------------------------------------------------------

#: A sink gets (status, message) for each message of its instance (status: fmi2Status).
LogSink = Callable[[int, str], None]

_KEYS = itertools.count(1)
_SINKS: dict[int, LogSink] = {}
_CALLBACK: list[object] = []


def _dispatch(env: int | None, _instance: bytes, status: int, _category: bytes,
              message: bytes) -> None:
    """The logger of every instance: hand the message to its instance's sink."""
    sink = _SINKS.get(env or 0)
    if sink is not None:
        sink(int(status), message.decode("utf-8", "replace") if message else "")


def _shared_callback() -> object:
    """The one ctypes logger callback of the process (created once, never freed)."""
    if not _CALLBACK:
        _CALLBACK.append(fmi2CallbackLoggerTYPE(_dispatch))
    return _CALLBACK[0]


def _dispatch3(env: int | None, status: int, _category: bytes, message: bytes) -> None:
    """The FMI 3.0 logger of every instance: the message is complete (no varargs)."""
    _dispatch(env, b"", status, _category, message)


def fmi3_logging_callback(sink: LogSink) -> tuple[object, int]:
    """The one FMI 3.0 logger callback (created once, never freed) and the key, the
    instance environment to instantiate with, that routes its messages to ``sink``; call
    :func:`release` with the key after ``fmi3FreeInstance``."""
    from fmpy.fmi3 import fmi3LogMessageCallback

    key = next(_KEYS)
    _SINKS[key] = sink
    if len(_CALLBACK) < 2:
        _shared_callback()
        _CALLBACK.append(fmi3LogMessageCallback(_dispatch3))
    return _CALLBACK[1], key


def logging_callbacks(sink: LogSink) -> tuple[fmi2CallbackFunctions, int]:
    """Callback struct for one ``FMU2Slave.instantiate``, and the key to release it.

    Keep the returned struct alive as long as the instance (FMI 2.0 lets the FMU keep a
    pointer to it); call :func:`release` with the key after ``fmi2FreeInstance``.
    """
    key = next(_KEYS)
    _SINKS[key] = sink
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _shared_callback()
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = key
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks, key


def release(key: int) -> None:
    """Forget the sink of a freed instance (later messages with its key are dropped)."""
    _SINKS.pop(key, None)


# -- raw functions ---------------------------------------------------------------------------

def void_pointer_function(function: Callable, release_gil: bool = False) -> Callable:
    """The C function ``function`` (int f(handle, vrs*, size_t, double*)), untyped.

    The result declares no argument types: it is called with ctypes objects built once
    per run (:class:`CallArgs`: ``c_void_p`` handle and addresses, ``c_size_t`` count),
    which ctypes passes without the per-argument ``from_param`` conversion of a typed
    prototype. Never pass a plain Python int: untyped, it would go as a C int. With
    ``release_gil`` False (the default) the call keeps the GIL, as ``ctypes.PyDLL`` does:
    pythonfmu FMUs take it back at once anyway; pass True when other Python threads must
    run while a native FMU computes.
    """
    factory = ctypes.CFUNCTYPE if release_gil else ctypes.PYFUNCTYPE
    return factory(ctypes.c_int)(ctypes.cast(function, ctypes.c_void_p).value)


def do_step_function(function: Callable, release_gil: bool = False) -> Callable:
    """``fmi2DoStep`` untyped like :func:`void_pointer_function`: call it with a
    ``c_void_p`` handle, two ``c_double`` and a ``c_int`` (:class:`CallArgs`)."""
    return void_pointer_function(function, release_gil)


def c_address(function: Any) -> int:
    """The C address of a ctypes function object (TypeError for a Python callable)."""
    if not isinstance(function, ctypes._CFuncPtr):
        raise TypeError(f"{function!r} is not a C function")
    return ctypes.cast(function, ctypes.c_void_p).value


# -- status ----------------------------------------------------------------------------------

class SimulationError(Exception):
    """An FMU returned a status worse than fmi2Warning, or a recorded value became NaN.

    ``rows`` is the number of valid record rows (the run's results end there).
    """

    def __init__(self, message: str, time: float, rows: int, component: str = "",
                 status: int = 0):
        super().__init__(message)
        self.time = time
        self.rows = rows
        self.component = component
        self.status = status


#: The loop's FMI 2.0 call names -> an FMI 3.0 component's calls (orchestration/master/
#: fmi3_calls.c), and fmi3DoStep's flags -> their fields in Fmi3Calls.
FMI3_CALLS = {"fmi2SetReal": "fmi3SetFloat64", "fmi2DoStep": "fmi3DoStep",
              "fmi2GetReal": "fmi3GetFloat64"}
FMI3_FLAGS = {"terminateSimulation": "terminate_simulation",
              "eventHandlingNeeded": "event_handling_needed", "earlyReturn": "early_return"}


def status_error(component: str, messages: list[str], call: str, status: int, t: float,
                 rows: int, fmi: int = 2) -> SimulationError:
    """The error of ``call`` returning ``status`` at ``t``, with the FMU's last message
    (``fmi``: the FMU's FMI version, which names the status)."""
    label = FAILURE_NAMES.get(status, str(status)).replace("fmi2", f"fmi{fmi}")
    detail = messages[-1] if messages else "no message"
    return SimulationError(f"{component}: {call} returned {label} at t = {t:.6g} s: {detail}",
                           t, rows, component, status)


# -- one component's work per step -----------------------------------------------------------

@dataclass
class ComponentStep:
    """The resolved per-step work of one component (built once per run).

    The record matrix holds, per component, a block of input columns (scenario inputs
    first, then connected inputs) and a block of output columns. ``fmi2SetReal`` reads the
    input block of row k directly and ``fmi2GetReal`` writes the output block of row k + 1
    directly (the FMI functions are re-typed to take addresses), so no values are copied
    besides the connections.

    Attributes:
        name: component name (for messages).
        handle: the fmi2Component pointer.
        set_real, do_step, get_real: the raw FMI functions, untyped
            (:func:`void_pointer_function`: called with :class:`CallArgs`).
        in_vrs, n_in, in_col: value references, count and first record column of the inputs.
        out_vrs, n_out, out_col: the same for the outputs got after each step.
        links: per connection (input column, source output column + n_columns if the
            source has already stepped in this step (Gauss-Seidel), else + 0).
        scaled: the connections with a linear transformation, (input column, source
            column as in ``links``, factor, offset): input = factor * output + offset,
            set after the plain copies (by the Python loop: a run with any selects it).
        messages: the FMU's log messages (filled by the logger callback).
        release_gil: the FMI functions drop the GIL while they run
            (:func:`void_pointer_function`); the C loop then drops it for its chunk.
        fmi3_calls: an FMI 3.0 component's handle (:class:`~.fmi3.Fmi3Calls`: its
            failures are named in FMI 3.0's words, with the flags fmi3DoStep returned),
            else None.
    """

    name: str
    handle: object
    set_real: Callable
    do_step: Callable
    get_real: Callable
    in_vrs: ctypes.Array
    n_in: int
    in_col: int
    out_vrs: ctypes.Array
    n_out: int
    out_col: int
    links: list[tuple[int, int]]
    messages: list[str] = field(default_factory=list)
    release_gil: bool = False
    scaled: list[tuple[int, int, float, float]] = field(default_factory=list)
    fmi3_calls: Any = None

    def failure(self, call: str, status: int, t: float, rows: int) -> SimulationError:
        """:func:`status_error` of this component's ``call`` (named as the loop calls it,
        ``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal``; an FMI 3.0 component's in FMI
        3.0's names)."""
        if self.fmi3_calls is None:
            return status_error(self.name, self.messages, call, status, t, rows)
        flags = [name for name in ("terminateSimulation", "eventHandlingNeeded", "earlyReturn")
                 if getattr(self.fmi3_calls, FMI3_FLAGS[name])]
        messages = self.messages
        if call == "fmi2DoStep" and flags:
            messages = [*messages, f"fmi3DoStep returned {' and '.join(flags)} = true (this "
                                   "master runs without event mode and early return)"]
        return status_error(self.name, messages, FMI3_CALLS[call], status, t, rows, fmi=3)


class CallArgs:
    """The ctypes arguments of one component's FMI calls, built once per run.

    ``in_buf`` and ``out_buf`` are re-pointed at the record row of each step (``.value``
    assignment, no new object); the rest is fixed.
    """

    __slots__ = ("handle", "in_vrs", "n_in", "in_buf", "out_vrs", "n_out", "out_buf")

    def __init__(self, comp: ComponentStep) -> None:
        self.handle = ctypes.c_void_p(comp.handle)
        self.in_vrs = ctypes.c_void_p(ctypes.addressof(comp.in_vrs))
        self.n_in = ctypes.c_size_t(comp.n_in)
        self.in_buf = ctypes.c_void_p()
        self.out_vrs = ctypes.c_void_p(ctypes.addressof(comp.out_vrs))
        self.n_out = ctypes.c_size_t(comp.n_out)
        self.out_buf = ctypes.c_void_p()


# -- instances -------------------------------------------------------------------------------

class FmuLoadError(Exception):
    """An FMU's shared library could not be loaded, or ``fmi2Instantiate`` failed."""


class Instance:
    """One FMU2Slave with its logger callback, its log and its raw per-step functions.

    ``model_description`` and ``model_identifier`` come from the FMU's cached model
    description; ``unzip_dir`` is the extracted FMU. ``set_real``, ``do_step`` and
    ``get_real`` are resolved once here (:func:`void_pointer_function`). ``used`` says
    that the instance has run (the next run resets it first), ``fatal`` that it returned
    fmi2Fatal (no FMI call is allowed on it any more).

    A library that cannot be loaded or an ``fmi2Instantiate`` that fails raises
    :class:`FmuLoadError` with the reason (the FMU's last message logged as fmi2Error or
    fmi2Fatal, else its last log message, if it gave one), and
    leaves the process as it was: fmpy changes the working directory while it loads the
    library and a pythonfmu FMU extends ``sys.path``; both are restored.
    """

    def __init__(self, name: str, info: Any, unzip_dir: str, release_gil: bool = False):
        from fmpy.fmi2 import FMU2Slave

        from orchestration.master.fmi3 import Fmi3Slave, is_fmi3

        self.name = name
        self.info = info
        self.unzip_dir = unzip_dir
        self.release_gil = release_gil
        self.messages: list[str] = []
        self.last_error = ""  # the last message logged with fmi2Error or fmi2Fatal
        md = info.model_description
        self.fmi3 = is_fmi3(md)
        cwd, path = os.getcwd(), list(sys.path)
        try:
            kind = Fmi3Slave if self.fmi3 else FMU2Slave
            self.slave = kind(guid=md.guid, unzipDirectory=unzip_dir,
                              modelIdentifier=info.model_identifier, instanceName=name)
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception
            reason = str(exc).replace(os.path.abspath(unzip_dir), "<FMU>")
            raise FmuLoadError(f"cannot load its shared library: {reason}") from None
        finally:
            if os.getcwd() != cwd:
                os.chdir(cwd)
        # one process-wide logger routes each message to this instance's list
        try:
            if self.fmi3:
                self._callbacks, self._env_key = fmi3_logging_callback(self._record_message)
                self.slave.instantiate(self._callbacks, self._env_key)
            else:
                self._callbacks, self._env_key = logging_callbacks(self._record_message)
                self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception
            release(self._env_key)
            sys.path[:] = path
            detail = self.last_error or (self.messages[-1] if self.messages else str(exc))
            call = "fmi3InstantiateCoSimulation" if self.fmi3 else "fmi2Instantiate"
            raise FmuLoadError(f"{call} failed: {detail}") from None
        # FMI 3.0: the loop's signatures over the instance's Fmi3Calls (orchestration/
        # master/fmi3_calls.c); FMI 2.0: the FMU's own functions
        fn = self.slave._functions
        set_real, do_step, get_real = (self.slave.step_functions if self.fmi3 else
                                       (fn["fmi2SetReal"], fn["fmi2DoStep"],
                                        fn["fmi2GetReal"]))
        self.set_real = void_pointer_function(set_real, release_gil)
        self.do_step = do_step_function(do_step, release_gil)
        self.get_real = void_pointer_function(get_real, release_gil)
        self.used = False
        self.fatal = False

    def renewed(self) -> Instance:
        """A fresh instance of the same FMU (after fmi2Fatal the old one is abandoned)."""
        return Instance(self.name, self.info, self.unzip_dir, self.release_gil)

    def terminate(self) -> None:
        """fmi2Terminate unless the instance is fatal; an FMU in error state may refuse."""
        if self.fatal:
            return  # after fmi2Fatal no FMI call is allowed (pythonfmu would crash)
        try:
            self.slave.terminate()
        except Exception:  # noqa: BLE001 - terminating twice or after an error is harmless
            pass

    def free(self) -> None:
        """Terminate and free the instance (only forget it after fmi2Fatal)."""
        if not self.fatal:
            self.terminate()
            self.slave.freeInstance()
        release(self._env_key)

    def _record_message(self, status: int, text: str) -> None:
        """Keep the last 50 log messages of this instance, whitespace collapsed, and the
        last one of status fmi2Error or worse."""
        line = " ".join(text.split())
        self.messages.append(line)
        del self.messages[:-50]
        if status >= 3:
            self.last_error = line
