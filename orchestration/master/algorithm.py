"""The fixed-step algorithm: the time grid, and Gauss-Seidel or Jacobi steps of the FMUs.

The algorithm only copies connections and steps the components; it knows neither the
scenario nor the observers (:mod:`orchestration.master.execution` calls it chunk by chunk
and the observers between chunks). It gets, per component, the value references to set
and get and the connections as record columns, all resolved once per run
(:class:`~orchestration.master.fmi.ComponentStep`).

Time grid: an integer step counter k = 0 .. n_steps with t_k = (k p) / q for the step
h = p / q as a ratio of integers, so 10 s at 1 ms is exactly 10,000 steps and the last row
is at t = 10.0 (the division of two exact integers is correctly rounded).

Row k of the record holds every recorded output as got at communication point t_k (row 0
after initialisation, row k + 1 after ``doStep(t_k, h)``) and every scenario-driven input
as set for the step that starts at t_k.

Per step each FMU gets exactly one ``fmi2SetReal`` (scenario inputs then connected inputs,
one contiguous block of the record row) and one ``fmi2DoStep`` and one ``fmi2GetReal``
(connected and recorded outputs, written straight into the next record row), and the
only per-step copies are the connections, cell to cell within the record matrix. The
steps run in C (:mod:`orchestration.master.native_loop`, one foreign call per chunk of
steps); the Python loop here makes the same calls in the same order (real-time pacing,
``EHSS_STEPPER=python``, or no C compiler), the raw C functions called untyped with
ctypes arguments built once per run (:class:`~orchestration.master.fmi.CallArgs`; fmpy's
wrappers allocate per call, typed prototypes convert each argument).
Gauss-Seidel (default) steps the components in order,
each reading the outputs its predecessors produced in this step; Jacobi sets every input
from the outputs at t_k first, then steps all, then gets all.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from orchestration.master.fmi import CallArgs, ComponentStep
from orchestration.master.native_loop import (
    Failure,
    NativeStepper,
    Plan,
    Profile,
    native_stepper,
)

GAUSS_SEIDEL = "gauss-seidel"
JACOBI = "jacobi"
ALGORITHMS = (GAUSS_SEIDEL, JACOBI)

_DOUBLE = ctypes.sizeof(ctypes.c_double)


def time_grid(n_steps: int, step_num: int, step_den: int, start: float = 0.0) -> np.ndarray:
    """t_k = start + (k step_num) / step_den for k = 0 .. n_steps, s (exact integer counter)."""
    k = np.arange(n_steps + 1, dtype=np.float64)
    return start + (k * step_num) / step_den


def exact_steps(start: float, stop: float, step: float) -> tuple[int, int, int] | None:
    """(n_steps, step_num, step_den) if ``step`` divides ``stop - start`` exactly, else None.

    Each time is read as the shortest decimal that round-trips (``repr``), so 0.001 is
    1/1000 and step_num / step_den == step. None too for a time that is not finite or a
    step that is not > 0.
    """
    if not all(math.isfinite(x) for x in (start, stop, step)) or not step > 0:
        return None
    h = Fraction(repr(step))
    n = (Fraction(repr(stop)) - Fraction(repr(start))) / h
    if n.denominator != 1:
        return None
    return int(n), h.numerator, h.denominator


@dataclass
class StepProfile:
    """Time spent inside FMI calls during a profiled run, s."""

    do_step: float = 0.0
    other_fmi: float = 0.0
    steps: int = 0


def record_cells(record: np.ndarray) -> memoryview:
    """The record as one flat float64 memoryview (its items read and write faster than a
    ctypes array's); the FMI calls write the same memory through its address."""
    if record.dtype != np.float64 or not record.flags.c_contiguous:
        raise ValueError("record must be a C-contiguous float64 array")
    return memoryview(record.reshape(-1))


def initial_get(components: Sequence[ComponentStep], record: np.ndarray) -> None:
    """Fill the output columns of record row 0 with the values after initialisation."""
    base = record.ctypes.data
    for comp in components:
        args = CallArgs(comp)
        args.out_buf.value = base + comp.out_col * _DOUBLE
        status = comp.get_real(args.handle, args.out_vrs, args.n_out, args.out_buf)
        if status > 1:
            raise comp.failure(2, status, 0.0, 0)


class FixedStepLoop:
    """Steps chunks of the grid: :meth:`run` does steps k_start .. k_end - 1.

    Made by :func:`fixed_step_loop`; :meth:`run` raises
    :class:`~orchestration.master.fmi.SimulationError` on an FMU status worse than
    fmi2Warning, and :meth:`finish` is called once after the last chunk.
    """

    def run(self, k_start: int, k_end: int) -> None:
        raise NotImplementedError

    def finish(self, k_done: int) -> None:
        """After the last chunk (or the failure); ``k_done`` steps were completed."""


def fixed_step_loop(components: Sequence[ComponentStep], record: np.ndarray,
                    times: np.ndarray, step: float, algorithm: str = GAUSS_SEIDEL,
                    pace: Callable[[int], None] | None = None,
                    profile: StepProfile | None = None) -> FixedStepLoop:
    """The loop that steps ``components`` over ``times`` writing ``record``.

    ``record`` must be C-contiguous float64 with the scenario inputs already in their
    columns for every row. The C loop (one foreign call per chunk) unless it is
    unavailable, disabled (``EHSS_STEPPER=python``), ``pace`` is given, or the run needs
    what only the Python loop does (:func:`python_loop_reason`: a linear transformation,
    an FMI 1.0 component):
    ``pace(k)`` is then called after every step (real-time pacing) by the Python loop,
    which makes the same calls in the same order (same results, bit for bit).
    ``profile``: accumulate the time inside the FMI calls (C loop only).
    """
    record_cells(record)  # both loops address the record as C-contiguous float64
    jacobi = algorithm == JACOBI
    python_only = python_loop_reason(components)
    if python_only and profile is not None:
        raise RuntimeError(f"a profiled run needs the C step loop, which steps no "
                           f"{python_only}")
    stepper = native_stepper() if (pace is None or profile is not None) \
        and not python_only else None
    if stepper is None and profile is not None:
        raise RuntimeError("a profiled run needs the C step loop (native_loop)")
    if stepper is not None:
        return _NativeLoop(stepper, components, record, times, step, jacobi, profile)
    return _PythonLoop(components, record, times, step, jacobi, pace)


def python_loop_reason(components: Sequence[ComponentStep]) -> str:
    """What of ``components`` only the Python loop steps, for a message ("" if nothing):
    a connection with a linear transformation (``ComponentStep.scaled``: the C loop copies
    values only), an FMI 1.0 component (the C loop makes FMI 2.0 calls only: its
    fmi2DoStep passes an int where fmiDoStep takes an fmiBoolean), per-step functions that
    are Python ones (an FMI 3.0 component without the C call adapter: no C compiler). An
    FMI 3.0 component steps in both otherwise: its calls are fmi3_calls.c's, in FMI 2.0's
    signatures."""
    for comp in components:
        if comp.scaled:
            return f"linear transformations ({comp.name}'s inputs have one)"
        if comp.fmi_version not in ("2.0", "3.0"):
            return f"FMI {comp.fmi_version} FMUs ({comp.name} is one)"
        if not all(isinstance(f, ctypes._CFuncPtr)
                   for f in (comp.set_real, comp.do_step, comp.get_real)):
            return f"Python step functions ({comp.name}'s: no FMI 3.0 call adapter)"
    return ""


class _NativeLoop(FixedStepLoop):
    """Each chunk in one call of the C loop (:mod:`orchestration.master.native_loop`)."""

    def __init__(self, stepper: NativeStepper, components: Sequence[ComponentStep],
                 record: np.ndarray, times: np.ndarray, step: float, jacobi: bool,
                 profile: StepProfile | None) -> None:
        self.stepper = stepper
        self.components = components
        self.record = record
        self.times = np.ascontiguousarray(times, dtype=np.float64)
        self.step = step
        self.jacobi = jacobi
        self.plan = Plan(components)
        self.failure = Failure()
        self.profile = profile
        self.c_profile = Profile() if profile is not None else None
        self._chunk = stepper.chunks(self.plan, record, self.times, step, jacobi,
                                     self.failure, self.c_profile)

    def run(self, k_start: int, k_end: int) -> None:
        done = self._chunk(k_start, k_end)
        if k_start + done < k_end:
            failure = self.failure
            k = failure.k
            raise self.components[failure.component].failure(
                int(failure.call), failure.status, float(self.times[k]), k + 1)

    def finish(self, k_done: int) -> None:
        if self.profile is not None and self.c_profile is not None:
            self.profile.do_step += self.c_profile.do_step_ns * 1e-9
            self.profile.other_fmi += self.c_profile.other_ns * 1e-9
            self.profile.steps += k_done


#: Where a schedule entry of the Python loop holds fmi2SetReal, fmi2DoStep, fmi2GetReal.
_CALLS = (2, 3, 4)


def _only(entry: tuple, call: int) -> tuple:
    """``entry`` with only its call at position ``call`` kept (the others None)."""
    return tuple(None if i in _CALLS and i != call else v for i, v in enumerate(entry))


class _PythonLoop(FixedStepLoop):
    """The same calls from Python (ctypes arguments built once, see the module docs).

    One step runs a schedule fixed per run, of entries that each set, step and get one
    component, or only some of the three: Gauss-Seidel has one entry per component with
    all three calls, Jacobi one entry per component that sets, then one per component
    that steps, then one per component that gets. A component without inputs (and so
    without connections to it) is not set. Each entry carries its component's last
    argument of fmi*DoStep (``CallArgs.new_step``: an int for FMI 2.0, a char for 1.0).
    """

    def __init__(self, components: Sequence[ComponentStep], record: np.ndarray,
                 times: np.ndarray, step: float, jacobi: bool,
                 pace: Callable[[int], None] | None) -> None:
        self.n_cols = record.shape[1]
        self.base = record.ctypes.data
        self.cells = record_cells(record)
        self.pace = pace
        entries = []
        for c in components:
            a = CallArgs(c)
            entries.append((c, a.handle, c.set_real if c.n_in > 0 else None, c.do_step,
                            c.get_real, a.in_vrs, a.n_in, a.in_buf, c.in_col * _DOUBLE,
                            tuple(c.links), a.out_vrs, a.n_out, a.out_buf,
                            c.out_col * _DOUBLE, tuple(c.scaled), a.new_step))
        if jacobi:  # every component sets, then every one steps, then every one gets
            entries = [_only(e, call) for call in _CALLS for e in entries
                       if e[call] is not None]
        self.schedule = tuple(entries)
        self.t_arg, self.step_arg = ctypes.c_double(), ctypes.c_double(step)
        self.tlist = times.tolist()

    def run(self, k_start: int, k_end: int) -> None:
        schedule, cells, tlist, pace = self.schedule, self.cells, self.tlist, self.pace
        n_cols, base = self.n_cols, self.base
        row_bytes = n_cols * _DOUBLE
        t_arg, step_arg = self.t_arg, self.step_arg
        for k in range(k_start, k_end):
            t = tlist[k]
            t_arg.value = t
            r0 = k * n_cols
            row = base + k * row_bytes
            row_next = row + row_bytes
            for (comp, h, set_real, do_step, get_real, in_vrs, n_in, in_buf, in_off, links,
                 out_vrs, n_out, out_buf, out_off, scaled, new_step) in schedule:
                if set_real is not None:
                    for i, j in links:
                        cells[r0 + i] = cells[r0 + j]
                    for i, j, factor, offset in scaled:
                        cells[r0 + i] = factor * cells[r0 + j] + offset
                    in_buf.value = row + in_off
                    status = set_real(h, in_vrs, n_in, in_buf)
                    if status > 1:
                        raise comp.failure(0, status, t, k + 1)
                if do_step is not None:
                    status = do_step(h, t_arg, step_arg, new_step)
                    if status > 1:
                        raise comp.failure(1, status, t, k + 1)
                if get_real is not None:
                    out_buf.value = row_next + out_off
                    status = get_real(h, out_vrs, n_out, out_buf)
                    if status > 1:
                        raise comp.failure(2, status, t, k + 1)
            if pace is not None:
                pace(k + 1)
