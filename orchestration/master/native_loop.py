"""The step loop in C (``loop.c`` beside this module), compiled, loaded and called here for
:mod:`orchestration.master.algorithm`.

The Python loop pays a ctypes foreign call per FMI function (six per step for two FMUs)
plus its own bookkeeping per step (``benchmarks/bench_master.py`` with
``EHSS_STEPPER=python`` measures it). The C loop makes the same calls in the same order
from C: one ctypes call per chunk of :data:`orchestration.master.execution.CHUNK_STEPS`
steps. Results are the same bit for bit (``tests/test_master_native_stepper.py``).

The library is compiled on first use with the C compiler Python was built with
(``sysconfig`` ``CC``, else ``cc``) into ``$XDG_CACHE_HOME/ehss-cosim`` (default
``~/.cache/ehss-cosim``), named by the source's SHA-256, so every process and sweep worker
shares one build. Without a compiler the master warns once and keeps the Python loop;
``EHSS_STEPPER=python`` selects the Python loop on purpose.
"""

from __future__ import annotations

import ctypes
import os
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.master.c_build import compile_library
from orchestration.master.fmi import c_address

SOURCE = Path(__file__).with_name("loop.c")
#: Its types and entry, included by loop.c (and by the C host, which compiles loop.c in).
HEADER = SOURCE.with_name("loop.h")
#: Environment variable: ``python`` selects the Python loop, anything else the C loop.
STEPPER_VARIABLE = "EHSS_STEPPER"
#: FMI call names by the C loop's call index.
CALLS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")


class _Component(ctypes.Structure):
    _fields_ = [("handle", ctypes.c_void_p), ("set_real", ctypes.c_void_p),
                ("do_step", ctypes.c_void_p), ("get_real", ctypes.c_void_p),
                ("in_vrs", ctypes.c_void_p), ("n_in", ctypes.c_size_t),
                ("in_col", ctypes.c_int64), ("out_vrs", ctypes.c_void_p),
                ("n_out", ctypes.c_size_t), ("out_col", ctypes.c_int64),
                ("links", ctypes.c_void_p), ("n_links", ctypes.c_int64)]


class Failure(ctypes.Structure):
    """Where the C loop stopped: step index ``k``, ``component`` index, ``call`` (index
    into :data:`CALLS`) and the FMI ``status``."""

    _fields_ = [("k", ctypes.c_int64), ("component", ctypes.c_int32),
                ("call", ctypes.c_int32), ("status", ctypes.c_int32)]


class Profile(ctypes.Structure):
    """Nanoseconds inside fmi2DoStep and inside the other FMI calls (profiled runs)."""

    _fields_ = [("do_step_ns", ctypes.c_int64), ("other_ns", ctypes.c_int64)]


class Plan:
    """The C descriptors of a run's components, built once per run (kept alive here).

    The C loop makes FMI 2.0 calls: a component of another FMI version is refused with a
    ``ValueError`` (:func:`orchestration.master.algorithm.fixed_step_loop` gives such a
    run to the Python loop), but for FMI 3.0, whose per-step functions are
    fmi3_calls.c's, in FMI 2.0's signatures.
    """

    def __init__(self, components: Sequence[Any]) -> None:
        other = [c.name for c in components
                 if getattr(c, "fmi_version", "2.0") not in ("2.0", "3.0")]
        if other:
            raise ValueError(f"the C step loop steps FMI 2.0 and 3.0 FMUs only, not "
                             f"{other[0]}: run it in the Python loop (EHSS_STEPPER=python)")
        n = len(components)
        self.components = (_Component * n)()
        self._keep: list[Any] = []
        for slot, comp in zip(self.components, components, strict=True):
            links = np.array([v for pair in comp.links for v in pair] or [0], dtype=np.int64)
            self._keep.append(links)
            slot.handle = comp.handle
            slot.set_real = c_address(comp.set_real)
            slot.do_step = c_address(comp.do_step)
            slot.get_real = c_address(comp.get_real)
            slot.in_vrs = ctypes.addressof(comp.in_vrs)
            slot.n_in = comp.n_in
            slot.in_col = comp.in_col
            slot.out_vrs = ctypes.addressof(comp.out_vrs)
            slot.n_out = comp.n_out
            slot.out_col = comp.out_col
            slot.links = links.ctypes.data
            slot.n_links = len(comp.links)
        self.n = n
        self.release_gil = all(c.release_gil for c in components)


class NativeStepper:
    """The loaded C loop: :meth:`run` steps a chunk, :meth:`noop_functions` for benchmarks."""

    def __init__(self, library: Path) -> None:
        self.library = library
        argtypes = [ctypes.c_void_p, ctypes.c_int32, ctypes.c_void_p, ctypes.c_int64,
                    ctypes.c_void_p, ctypes.c_int64, ctypes.c_int64, ctypes.c_double,
                    ctypes.c_int32, ctypes.POINTER(Failure), ctypes.POINTER(Profile)]
        # PyDLL keeps the GIL (pythonfmu FMUs take it at once anyway); CDLL drops it
        self._holding, self._releasing = ctypes.PyDLL(str(library)), ctypes.CDLL(str(library))
        self._run = {}
        for release, lib in ((False, self._holding), (True, self._releasing)):
            fn = lib.ehss_run_steps
            fn.argtypes = argtypes
            fn.restype = ctypes.c_int64
            self._run[release] = fn

    def run(self, plan: Plan, record: np.ndarray, times: np.ndarray, k_start: int,
            k_end: int, step: float, jacobi: bool, failure: Failure,
            profile: Profile | None = None) -> int:
        """Steps ``k_start .. k_end - 1``; returns how many completed (fewer: ``failure``
        says where). ``record`` C-contiguous float64, ``times`` float64 (checked by the
        caller once per run)."""
        return self.chunks(plan, record, times, step, jacobi, failure, profile)(k_start,
                                                                              k_end)

    def chunks(self, plan: Plan, record: np.ndarray, times: np.ndarray, step: float,
               jacobi: bool, failure: Failure, profile: Profile | None = None
               ) -> Callable[[int, int], int]:
        """:meth:`run` of one run's arguments, converted to C once: ``chunk(k_start,
        k_end)`` then costs one foreign call with two integers converted (the per-chunk
        cost of the master's own time, benchmarks/bench_native.py)."""
        fn = self._run[plan.release_gil]
        head = (ctypes.c_void_p(ctypes.addressof(plan.components)), ctypes.c_int32(plan.n),
                ctypes.c_void_p(record.ctypes.data), ctypes.c_int64(record.shape[1]),
                ctypes.c_void_p(times.ctypes.data))
        tail = (ctypes.c_double(step), ctypes.c_int32(1 if jacobi else 0),
                ctypes.byref(failure), ctypes.byref(profile) if profile is not None else None)
        return partial(_call_chunk, fn, head, tail)

    def noop_functions(self) -> tuple[Any, Any, Any]:
        """C no-op fmi2SetReal, fmi2DoStep, fmi2GetReal (the loop's own cost alone)."""
        lib = self._holding
        return lib.ehss_noop_set_real, lib.ehss_noop_do_step, lib.ehss_noop_get_real


def _call_chunk(fn: Any, head: tuple, tail: tuple, k_start: int, k_end: int) -> int:
    return fn(*head, k_start, k_end, *tail)


def compile_stepper(dest_dir: Path | None = None) -> Path:
    """Compile :data:`SOURCE` with :data:`HEADER` (once per version of the two) and return
    the library's path.

    Raises ``RuntimeError`` with the compiler's message when it fails.
    """
    return compile_library(SOURCE, HEADER, "ehss_stepper", dest_dir)


_loaded: NativeStepper | None = None
_unavailable: str | None = None


def native_stepper() -> NativeStepper | None:
    """The C loop, compiled and loaded on first use; None when ``EHSS_STEPPER=python`` or
    when it cannot be built (then a warning names the reason, once per process)."""
    global _loaded, _unavailable
    if os.environ.get(STEPPER_VARIABLE, "").lower() == "python":
        return None
    if _loaded is not None:
        return _loaded
    if _unavailable is not None:
        return None
    try:
        _loaded = NativeStepper(compile_stepper())
    except (RuntimeError, OSError) as exc:
        _unavailable = str(exc)
        warnings.warn(f"ehss: the C step loop is unavailable ({exc}); using the Python "
                      f"loop (same results, slower)", RuntimeWarning, stacklevel=2)
        return None
    return _loaded
