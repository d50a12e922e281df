"""One process-wide FMI 2.0 logger for every fmpy instance, routed per instance.

fmpy's varargs proxy (``fmpy.logging.addLoggerProxy``) formats an FMU's ``printf``-style
message in C and forwards it to *one* C-global target: the Python logger of the struct it
was applied to last. A logger callback that is garbage-collected while that global still
points to it makes the next FMU that logs (any FMU, in any later code) jump into freed
memory and crash the process. So this module owns the only Python logger callback, keeps
it alive for the life of the process, and dispatches each message on the
``componentEnvironment`` pointer to the sink registered for that instance.

Use :func:`logging_callbacks` for every ``FMU2Slave.instantiate`` in this project and its
tests; never build a logger callback of your own.
"""

from __future__ import annotations

import ctypes
import itertools
from collections.abc import Callable

from fmpy import calloc, free
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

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
