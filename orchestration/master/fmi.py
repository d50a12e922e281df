"""The raw FMI calls of the master: one logger, instances, call plans, status errors.

Every FMU instance of the project (and of its tests) is instantiated with the callbacks of
:func:`logging_callbacks`: fmpy's varargs proxy (``fmpy.logging.addLoggerProxy``) formats
an FMU's ``printf``-style message in C and forwards it to *one* C-global target, the
Python logger of the struct it was applied to last. A logger callback that is
garbage-collected while that global still points to it makes the next FMU that logs (any
FMU, in any later code) jump into freed memory and crash the process. So this module owns
the only Python logger callback, keeps it alive for the life of the process, and
dispatches each message on the ``componentEnvironment`` pointer to the sink registered
for that instance; never build a logger callback of your own.

FMI 1.0's logger has no component environment: its first argument is the
``fmiComponent``, known only once ``fmiInstantiateSlave`` has returned it. So an FMI 1.0
instance's sink is registered under that pointer after instantiation, and a message that
comes during ``fmiInstantiateSlave`` (with a pointer not yet known) goes to the sink of
the instance being instantiated. An FMI 2.0 instance's key is the address of its own
callback struct, which the instance keeps alive: it can never equal an FMI 1.0
component's pointer, which points to other live memory.

:class:`Instance` is one ``FMU2Slave`` with its log and its three per-step functions,
resolved once when it is instantiated; :class:`Instance1` is the same for an FMI 1.0
co-simulation FMU (``FMU1Slave``, FMI 1.0's call sequence; :func:`open_instance` picks
the class by the FMU's ``fmiVersion``). :class:`ComponentStep` is one component's work in
the 1 ms loop, resolved once per run, and :class:`CallArgs` the ctypes arguments of its
calls. A status worse than fmi2Warning becomes a :class:`SimulationError` in one place,
:func:`status_error`.
"""

from __future__ import annotations

import ctypes
import os
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, BinaryIO

from fmpy import calloc, free
from fmpy.fmi1 import FMICallException, fmi1CallbackFunctions
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

#: The fmi2Status (and fmiStatus) after which no FMI call is allowed on the instance.
FMI2_FATAL = 4
#: Names of the statuses worse than fmi2Warning (a call that returns one has failed).
FAILURE_NAMES = {2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal"}
#: The same for FMI 1.0 and 3.0 (the numbers are FMI 2.0's).
FMI1_FAILURE_NAMES = {2: "fmiDiscard", 3: "fmiError", 4: "fmiFatal"}
FMI3_FAILURE_NAMES = {2: "fmi3Discard", 3: "fmi3Error", 4: "fmi3Fatal"}
#: FMI version -> the C names of the per-step calls fmi*SetReal, fmi*DoStep, fmi*GetReal
#: (FMI 3.0: those fmi3_calls.c makes for them).
STEP_CALLS = {"2.0": ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal"),
              "1.0": ("fmiSetReal", "fmiDoStep", "fmiGetReal"),
              "3.0": ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64")}
#: fmi3DoStep's flags -> their fields in orchestration.master.fmi3.Fmi3Calls.
FMI3_FLAGS = {"terminateSimulation": "terminate_simulation",
              "eventHandlingNeeded": "event_handling_needed", "earlyReturn": "early_return"}

# -- the one logger ------------------------------------------------------------------------

#: A sink gets (status, message) for each message of its instance (status: fmi2Status).
LogSink = Callable[[int, str], None]

_SINKS: dict[int, LogSink] = {}
_CALLBACK: list[object] = []
#: The sink of the FMI 1.0 instance inside ``fmiInstantiateSlave`` (its pointer unknown).
_INSTANTIATING: list[LogSink] = []
_FMI1_INSTANTIATION = threading.Lock()


def _dispatch(env: int | None, _instance: bytes, status: int, _category: bytes,
              message: bytes) -> None:
    """The logger of every instance: hand the message to its instance's sink (``env``:
    an FMI 2.0 componentEnvironment, or an FMI 1.0 fmiComponent)."""
    sink = _SINKS.get(env or 0)
    if sink is None and _INSTANTIATING:
        sink = _INSTANTIATING[-1]
    if sink is not None:
        sink(int(status), message.decode("utf-8", "replace") if message else "")


def _shared_callback() -> object:
    """The one ctypes logger callback of the process (created once, never freed)."""
    if not _CALLBACK:
        _CALLBACK.append(fmi2CallbackLoggerTYPE(_dispatch))
    return _CALLBACK[0]


def logging_callbacks(sink: LogSink) -> tuple[fmi2CallbackFunctions, int]:
    """Callback struct for one ``FMU2Slave.instantiate``, and the key to release it.

    Keep the returned struct alive as long as the instance (FMI 2.0 lets the FMU keep a
    pointer to it); call :func:`release` with the key after ``fmi2FreeInstance``. The
    key (the componentEnvironment) is the struct's own address.
    """
    callbacks = fmi2CallbackFunctions()
    key = ctypes.addressof(callbacks)
    _SINKS[key] = sink
    callbacks.logger = _shared_callback()
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = key
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks, key


def fmi1_logging_callbacks() -> fmi1CallbackFunctions:
    """Callback struct for one ``FMU1Slave.instantiate`` (the one logger, fmpy's memory
    functions, no ``stepFinished``: the master steps synchronously). Instantiate inside
    :func:`instantiating` and :func:`bind` the sink to the returned component; keep the
    struct alive as long as the instance."""
    callbacks = fmi1CallbackFunctions()
    callbacks.logger = _shared_callback()
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.stepFinished = None
    from fmpy.logging import addLoggerProxy

    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks


class instantiating:  # noqa: N801 - used as a statement: ``with instantiating(sink):``
    """Route the messages of an unknown component to ``sink`` during an FMI 1.0
    ``fmiInstantiateSlave``; FMI 1.0 instantiations in several threads take turns."""

    def __init__(self, sink: LogSink) -> None:
        self.sink = sink

    def __enter__(self) -> None:
        _FMI1_INSTANTIATION.acquire()
        _INSTANTIATING.append(self.sink)

    def __exit__(self, *exc: object) -> None:
        _INSTANTIATING.remove(self.sink)
        _FMI1_INSTANTIATION.release()


def bind(component: int, sink: LogSink) -> int:
    """Route the messages of the FMI 1.0 ``component`` to ``sink``; returns the key for
    :func:`release`."""
    _SINKS[component] = sink
    return component


def release(key: int) -> None:
    """Forget the sink of a freed instance (later messages with its key are dropped)."""
    _SINKS.pop(key, None)
    _ANCHORS.pop(key, None)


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


def status_error(component: str, messages: list[str], call: str, status: int, t: float,
                 rows: int, fmi_version: str = "2.0") -> SimulationError:
    """The error of ``call`` returning ``status`` at ``t``, with the FMU's last message
    (status names of FMI ``fmi_version``)."""
    names = {"1.0": FMI1_FAILURE_NAMES, "3.0": FMI3_FAILURE_NAMES}.get(fmi_version,
                                                                       FAILURE_NAMES)
    label = names.get(status, str(status))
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
        fmi_version: ``"2.0"``, or ``"1.0"`` (``fmiDoStep``'s last argument is then an
            fmiBoolean, a char; only the Python loop steps such a component), or ``"3.0"``
            (the handle and the three functions are those of fmi3_calls.c, in FMI 2.0's
            signatures: both loops step it).
        fmi3_calls: an FMI 3.0 component's :class:`~.fmi3.Fmi3Calls` (its failures then
            name the flags fmi3DoStep returned), else None.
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
    fmi_version: str = "2.0"
    fmi3_calls: Any = None

    @property
    def calls(self) -> tuple[str, str, str]:
        """The C names of this component's fmi*SetReal, fmi*DoStep, fmi*GetReal."""
        return STEP_CALLS[self.fmi_version]

    def failure(self, call: str | int, status: int, t: float, rows: int) -> SimulationError:
        """:func:`status_error` of this component's ``call`` (a name, or the index of a
        per-step call in :attr:`calls`)."""
        name = self.calls[call] if isinstance(call, int) else call
        if self.fmi_version == "3.0" and not isinstance(call, int):
            name = dict(zip(STEP_CALLS["2.0"], STEP_CALLS["3.0"], strict=True)).get(name, name)
        messages = self.messages
        flags = [flag for flag, slot in FMI3_FLAGS.items()
                 if self.fmi3_calls is not None and getattr(self.fmi3_calls, slot)]
        if name == "fmi3DoStep" and flags:
            messages = [*messages, f"fmi3DoStep returned {' and '.join(flags)} = true (this "
                                   "master runs without event mode and early return)"]
        return status_error(self.name, messages, name, status, t, rows, self.fmi_version)


class CallArgs:
    """The ctypes arguments of one component's FMI calls, built once per run.

    ``in_buf`` and ``out_buf`` are re-pointed at the record row of each step (``.value``
    assignment, no new object); the rest is fixed. ``new_step`` is fmi*DoStep's last
    argument, true: fmi2DoStep's ``noSetFMUStatePriorToCurrentPoint`` (an int), FMI 1.0's
    ``newStep`` (an fmiBoolean, a char).
    """

    __slots__ = ("handle", "in_vrs", "n_in", "in_buf", "out_vrs", "n_out", "out_buf",
                 "new_step")

    def __init__(self, comp: ComponentStep) -> None:
        self.handle = ctypes.c_void_p(comp.handle)
        self.in_vrs = ctypes.c_void_p(ctypes.addressof(comp.in_vrs))
        self.n_in = ctypes.c_size_t(comp.n_in)
        self.in_buf = ctypes.c_void_p()
        self.out_vrs = ctypes.c_void_p(ctypes.addressof(comp.out_vrs))
        self.n_out = ctypes.c_size_t(comp.n_out)
        self.out_buf = ctypes.c_void_p()
        self.new_step = ctypes.c_char(1) if comp.fmi_version == "1.0" else ctypes.c_int(1)


# -- instances -------------------------------------------------------------------------------

def extract_for_loading(path: str | os.PathLike[str] | BinaryIO,
                        folder: str | os.PathLike[str]) -> str:
    """Unzip what loading the FMU ``path`` (a file, or its bytes as a binary file object)
    needs into ``folder`` and return it: the model description, this platform's binaries
    (the FMI 1.0/2.0 folder, ``linux64``, and the FMI 3.0 one, ``x86_64-linux``) and the
    resources (fmuResourceLocation); the sources, the documentation and other platforms'
    binaries stay in the archive."""
    from fmpy import extract, platform, platform_tuple

    wanted = ("modelDescription.xml", f"binaries/{platform}/", f"binaries/{platform_tuple}/",
              "resources/")
    source = path if hasattr(path, "read") else str(path)
    return str(extract(source, unzipdir=str(folder),
                       include=lambda name: name.startswith(wanted)))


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

    The initialisation sequence, as :class:`~orchestration.master.execution.Runner` calls
    it: :meth:`reset` (after a first run), :meth:`setup_experiment`, the parameters,
    :meth:`enter_initialization`, the initial inputs, :meth:`exit_initialization`; the
    attributes ``RESET``, ``SETUP``, ``ENTER``, ``EXIT`` name those calls in messages.
    """

    FMI_VERSION = "2.0"
    #: fmi2Reset puts the instance back to its state after instantiation.
    can_reset = True
    RESET, SETUP = "fmi2Reset", "fmi2SetupExperiment"
    ENTER, EXIT = "fmi2EnterInitializationMode", "fmi2ExitInitializationMode"
    INSTANTIATE = "fmi2Instantiate"

    def __init__(self, name: str, info: Any, unzip_dir: str, release_gil: bool = False):
        self.name = name
        self.info = info
        self.unzip_dir = unzip_dir
        self.release_gil = release_gil
        self.messages: list[str] = []
        self.last_error = ""  # the last message logged with fmi2Error or fmi2Fatal
        cwd, path = os.getcwd(), list(sys.path)
        try:
            self.slave = self._load()
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception
            reason = str(exc).replace(os.path.abspath(unzip_dir), "<FMU>")
            raise FmuLoadError(f"cannot load its shared library: {reason}") from None
        finally:
            if os.getcwd() != cwd:
                os.chdir(cwd)
        try:
            self._env_key = self._instantiate()
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception
            sys.path[:] = path
            detail = self.last_error or (self.messages[-1] if self.messages else str(exc))
            raise FmuLoadError(f"{self.INSTANTIATE} failed: {detail}") from None
        self.set_real, self.do_step, self.get_real = self._step_functions_of(release_gil)
        self.used = False
        self.fatal = False
        #: fmi2ExitInitializationMode succeeded (and no reset or terminate since): only
        #: then is fmi2Terminate a legal call (FMI 2.0, 4.2.4)
        self.initialised = False

    #: fmpy's names of the raw fmi*SetReal, fmi*DoStep, fmi*GetReal.
    _STEP_FUNCTIONS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")

    def _raw_step_functions(self) -> tuple[Any, Any, Any]:
        """The C functions of fmi*SetReal, fmi*DoStep, fmi*GetReal (after instantiation)."""
        return tuple(self.slave._functions[n] for n in self._STEP_FUNCTIONS)

    def _step_functions_of(self, release_gil: bool) -> tuple[Any, Any, Any]:
        """The per-step functions the loops call: the raw C ones, untyped
        (:func:`void_pointer_function`)."""
        set_real, do_step, get_real = self._raw_step_functions()
        return (void_pointer_function(set_real, release_gil),
                do_step_function(do_step, release_gil),
                void_pointer_function(get_real, release_gil))

    def _load(self) -> Any:
        """The fmpy slave of the FMU (its library loaded)."""
        from fmpy.fmi2 import FMU2Slave

        md = self.info.model_description
        return FMU2Slave(guid=md.guid, unzipDirectory=self.unzip_dir,
                         modelIdentifier=self.info.model_identifier, instanceName=self.name)

    def _instantiate(self) -> int:
        """fmi2Instantiate with the one logger; returns the key of the log sink."""
        # one process-wide logger routes each message to this instance's list
        self._callbacks, key = logging_callbacks(self._record_message)
        try:
            self.slave.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception:
            release(key)
            raise
        return key

    @property
    def handle(self) -> int:
        """The instance pointer (fmi2Component, fmiComponent)."""
        return self.slave.component

    def renewed(self) -> Instance:
        """A fresh instance of the same FMU (after fmi2Fatal the old one is abandoned)."""
        return type(self)(self.name, self.info, self.unzip_dir, self.release_gil)

    # -- the initialisation sequence ----------------------------------------------------
    def reset(self) -> None:
        """fmi2Reset."""
        self.slave.reset()
        self.initialised = False

    def setup_experiment(self, start: float, stop: float) -> None:
        """fmi2SetupExperiment(start, stop), s."""
        self.slave.setupExperiment(startTime=start, stopTime=stop)

    def enter_initialization(self) -> None:
        """fmi2EnterInitializationMode."""
        self.slave.enterInitializationMode()

    def exit_initialization(self) -> None:
        """fmi2ExitInitializationMode."""
        self.slave.exitInitializationMode()
        self.initialised = True

    # -- the end ------------------------------------------------------------------------
    def terminate(self) -> None:
        """fmi2Terminate of an initialised instance (one whose initialisation did not
        complete, e.g. because another component's failed, is only reset or freed: FMI 2.0
        allows fmi2Terminate only after initialisation); never after fmi2Fatal. An FMU in
        error state may refuse."""
        if self.fatal or not self.initialised:
            return  # after fmi2Fatal no FMI call is allowed (pythonfmu would crash)
        self.initialised = False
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


#: fmiInitializeSlave(fmiComponent, fmiReal tStart, fmiBoolean StopTimeDefined,
#: fmiReal tStop) -> fmiStatus (fmpy 0.3.32 declares its result a string).
_FMI1_INITIALIZE = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double,
                                    ctypes.c_char, ctypes.c_double)


class Instance1(Instance):
    """One FMI 1.0 co-simulation slave (fmpy's ``FMU1Slave``) with FMI 1.0's sequence.

    ``fmiInstantiateSlave`` (the one logger: its messages are routed by the returned
    fmiComponent, see the module docs), the parameters and the initial inputs,
    ``fmiInitializeSlave(tStart, StopTimeDefined = fmiTrue, tStop)``, ``fmiDoStep``
    (``newStep`` fmiTrue), ``fmiTerminateSlave``, ``fmiFreeSlaveInstance``. FMI 1.0 has
    no initialisation mode and no setup call: :meth:`setup_experiment` only keeps the
    times for :meth:`exit_initialization`, which calls ``fmiInitializeSlave``, and
    :meth:`enter_initialization` does nothing. ``fmiResetSlave`` is not used (FMI 1.0
    leaves what it restores to the FMU): ``can_reset`` is False, so the runner
    re-instantiates the FMU for every run after the first. ``fmiInitializeSlave`` and
    ``fmiDoStep`` are called through prototypes of their own (fmpy 0.3.32 declares their
    result a string and would not check their status).
    """

    FMI_VERSION = "1.0"
    can_reset = False
    #: the calls that can fail (setup and enter are no calls in FMI 1.0)
    RESET = SETUP = ENTER = EXIT = "fmiInitializeSlave"
    INSTANTIATE = "fmiInstantiateSlave"
    _STEP_FUNCTIONS = ("fmi1SetReal", "fmi1DoStep", "fmi1GetReal")

    def __init__(self, name: str, info: Any, unzip_dir: str, release_gil: bool = False):
        self._times = (0.0, 0.0)  # (tStart, tStop) for fmiInitializeSlave, s
        self.initialised = False  # fmiInitializeSlave succeeded (and no terminate since)
        super().__init__(name, info, unzip_dir, release_gil)

    def _load(self) -> Any:
        from fmpy.fmi1 import FMU1Slave

        md = self.info.model_description
        return FMU1Slave(guid=md.guid, unzipDirectory=self.unzip_dir,
                         modelIdentifier=self.info.model_identifier, instanceName=self.name)

    def _instantiate(self) -> int:
        """fmiInstantiateSlave with the one logger; returns the key of the log sink."""
        self._callbacks = fmi1_logging_callbacks()
        with instantiating(self._record_message):
            self.slave.instantiate(functions=self._callbacks, loggingOn=True)
        if not self.slave.component:
            raise FMICallException("fmiInstantiateSlave", 3)
        raw = self.slave._functions["fmi1InitializeSlave"]
        self._initialize = _FMI1_INITIALIZE(ctypes.cast(raw, ctypes.c_void_p).value)
        return bind(self.slave.component, self._record_message)

    def reset(self) -> None:
        raise RuntimeError("an FMI 1.0 instance is instantiated again, not reset")

    def setup_experiment(self, start: float, stop: float) -> None:
        """Keep (start, stop) [s] for fmiInitializeSlave (FMI 1.0 has no setup call)."""
        self._times = (float(start), float(stop))

    def enter_initialization(self) -> None:
        """Nothing: FMI 1.0 has no initialisation mode."""

    def exit_initialization(self) -> None:
        """fmiInitializeSlave(tStart, fmiTrue, tStop); FMICallException above fmiWarning."""
        start, stop = self._times
        status = self._initialize(self.slave.component, start, b"\x01", stop)
        if status > 1:
            raise FMICallException("fmiInitializeSlave", status)
        self.initialised = True

    def terminate(self) -> None:
        """fmiTerminateSlave after a successful fmiInitializeSlave (FMI 1.0 allows it only
        then), unless the instance is fatal."""
        if self.fatal or not self.initialised:
            return
        self.initialised = False
        try:
            self.slave.terminate()
        except Exception:  # noqa: BLE001 - an FMU in error state may refuse
            pass


def fmi3_logging_callback(sink: LogSink) -> tuple[object, int]:
    """The one FMI 3.0 logger callback (created once, never freed) and the key, the
    instance environment to instantiate with, that routes its messages to ``sink``; call
    :func:`release` with the key after ``fmi3FreeInstance``. FMI 3.0's logger receives a
    finished message (no varargs), so no proxy is needed."""
    from fmpy.fmi3 import fmi3LogMessageCallback

    anchor = ctypes.c_int64()  # its address is the key: unique while the instance lives
    key = ctypes.addressof(anchor)
    _ANCHORS[key] = anchor
    _SINKS[key] = sink
    if not _CALLBACK3:
        _CALLBACK3.append(fmi3LogMessageCallback(
            lambda env, status, category, message: _dispatch(env, b"", status, category,
                                                             message)))
    return _CALLBACK3[0], key


_CALLBACK3: list[object] = []
#: The objects whose addresses are the FMI 3.0 instances' keys (kept until release).
_ANCHORS: dict[int, object] = {}


class Instance3(Instance):
    """One FMI 3.0 co-simulation instance (fmpy's ``FMU3Slave`` behind
    :class:`~orchestration.master.fmi3.Fmi3Slave`, which gives it the calls of an
    ``FMU2Slave``) with FMI 3.0's sequence: ``fmi3InstantiateCoSimulation`` without event
    mode, early return or intermediate update, ``fmi3Reset``, the parameters,
    ``fmi3EnterInitializationMode(start, stop)`` (FMI 3.0 has no setup call:
    :meth:`setup_experiment` keeps the times), the initial inputs,
    ``fmi3ExitInitializationMode`` (straight to Step Mode), ``fmi3DoStep``. The per-step
    functions are fmi3_calls.c's, over the instance's ``Fmi3Calls`` (the handle), or
    without a C compiler their Python twins over the instance itself (Python loop only)."""

    FMI_VERSION = "3.0"
    RESET, SETUP = "fmi3Reset", "fmi3EnterInitializationMode"
    ENTER, EXIT = "fmi3EnterInitializationMode", "fmi3ExitInitializationMode"
    INSTANTIATE = "fmi3InstantiateCoSimulation"

    def _load(self) -> Any:
        from orchestration.master.fmi3 import Fmi3Slave

        md = self.info.model_description
        return Fmi3Slave(guid=md.guid, unzipDirectory=self.unzip_dir,
                         modelIdentifier=self.info.model_identifier, instanceName=self.name)

    def _instantiate(self) -> int:
        """fmi3InstantiateCoSimulation with the one FMI 3.0 logger; returns the key of the
        log sink. The per-step functions become fmi3_calls.c's."""
        callback, key = fmi3_logging_callback(self._record_message)
        try:
            self.slave.instantiate(callback, key)
        except Exception:
            release(key)
            raise
        self._callbacks = callback
        self._step_functions = self.slave.step_functions
        return key

    def _raw_step_functions(self) -> tuple[Any, Any, Any]:
        return self._step_functions

    def _step_functions_of(self, release_gil: bool) -> tuple[Any, Any, Any]:
        """fmi3_calls.c's functions, untyped; without the adapter (no C compiler) the
        Python ones of :func:`~orchestration.master.fmi3.python_step_functions`, which only
        the Python loop calls."""
        if not all(isinstance(f, ctypes._CFuncPtr) for f in self._step_functions):
            return self._step_functions
        return super()._step_functions_of(release_gil)

    @property
    def handle(self) -> int:
        """The address of the instance's Fmi3Calls (the step loop's handle)."""
        return self.slave.component

    @property
    def calls(self) -> Any:
        """The instance's :class:`~orchestration.master.fmi3.Fmi3Calls`."""
        return self.slave.calls


def open_instance(name: str, info: Any, unzip_dir: str,
                  release_gil: bool = False) -> Instance:
    """The instance of the extracted FMU ``unzip_dir``: :class:`Instance1` for an FMI 1.0
    co-simulation FMU, :class:`Instance3` for an FMI 3.0 one, else :class:`Instance`
    (FMI 2.0)."""
    version = info.model_description.fmiVersion
    cls = {"1.0": Instance1, "3.0": Instance3}.get(version, Instance)
    return cls(name, info, unzip_dir, release_gil)
