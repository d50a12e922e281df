"""Stepping algorithm: the fixed-step co-simulation loop over instantiated FMUs.

The second of the master's separated parts (system structure, *stepping algorithm*,
observers, scenario actions). It knows nothing about scenario files: it gets, per
component, the value references to set and get, the scenario's input samples on the time
grid, and the connections as buffer indices, all resolved once by
:mod:`orchestration.runner`.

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
loop runs in C (:mod:`orchestration.native_stepper`, one foreign call per chunk of
steps); the Python loop here makes the same calls in the same order (real-time pacing,
``EHSS_STEPPER=python``, or no C compiler), the raw C functions called untyped with
ctypes arguments built once per run (:class:`CallArgs`; fmpy's wrappers allocate per
call, typed prototypes convert each argument).
Gauss-Seidel (default) steps the components in order,
each reading the outputs its predecessors produced in this step; Jacobi sets every input
from the outputs at t_k first, then steps all, then gets all.
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from orchestration.native_stepper import (
    CALLS,
    Failure,
    NativeStepper,
    Plan,
    Profile,
    native_stepper,
)

GAUSS_SEIDEL = "gauss-seidel"
JACOBI = "jacobi"
ALGORITHMS = (GAUSS_SEIDEL, JACOBI)

#: How many steps run between two observer calls (NaN check, progress, pacing).
CHUNK_STEPS = 200

_DOUBLE = ctypes.sizeof(ctypes.c_double)


class SimulationError(Exception):
    """An FMU returned a status worse than fmi2Warning, or a recorded value became NaN."""

    def __init__(self, message: str, time: float, rows: int, component: str = "",
                 status: int = 0):
        super().__init__(message)
        self.time = time
        self.rows = rows
        self.component = component
        self.status = status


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
        messages: the FMU's log messages (filled by the logger callback).
        release_gil: the FMI functions drop the GIL while they run
            (:func:`void_pointer_function`); the C loop then drops it for its chunk.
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


def void_pointer_function(function: Callable, release_gil: bool = False) -> Callable:
    """The C function ``function`` (int f(handle, vrs*, size_t, double*)), untyped.

    The result declares no argument types: it is called with ctypes objects built once
    per run (:class:`CallArgs`: ``c_void_p`` handle and addresses, ``c_size_t`` count),
    which ctypes passes without the per-argument ``from_param`` conversion of a typed
    prototype (about 0.7 us per call here). Never pass a plain Python int: untyped, it
    would go as a C int. With ``release_gil`` False (the default) the call keeps the GIL,
    as ``ctypes.PyDLL`` does: pythonfmu FMUs take it back at once anyway; pass True when
    other Python threads must run while a native FMU computes.
    """
    factory = ctypes.CFUNCTYPE if release_gil else ctypes.PYFUNCTYPE
    return factory(ctypes.c_int)(ctypes.cast(function, ctypes.c_void_p).value)


def do_step_function(function: Callable, release_gil: bool = False) -> Callable:
    """``fmi2DoStep`` untyped like :func:`void_pointer_function`: call it with a
    ``c_void_p`` handle, two ``c_double`` and a ``c_int`` (:class:`CallArgs`)."""
    return void_pointer_function(function, release_gil)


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


def time_grid(n_steps: int, step_num: int, step_den: int, start: float = 0.0) -> np.ndarray:
    """t_k = start + (k step_num) / step_den for k = 0 .. n_steps, s (exact integer counter)."""
    k = np.arange(n_steps + 1, dtype=np.float64)
    return start + (k * step_num) / step_den


class Observer:
    """Called between chunks of steps; the base class does nothing.

    ``on_chunk(k_done, record)`` gets the number of steps done so far and the record
    matrix (rows 0 .. k_done are filled). Observers must not write the record.
    """

    def on_start(self, n_steps: int) -> None:
        """Before the first step."""

    def on_chunk(self, k_done: int, record: np.ndarray) -> None:
        """After steps up to ``k_done``."""

    def on_end(self, k_done: int) -> None:
        """After the last step (or the failure)."""


def _status_failure(comp: ComponentStep, call: str, status: int, t: float,
                    rows: int) -> SimulationError:
    label = {2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal"}.get(status, str(status))
    detail = comp.messages[-1] if comp.messages else "no message"
    return SimulationError(f"{comp.name}: {call} returned {label} at t = {t:.6g} s: {detail}",
                           t, rows, comp.name, status)


def _check_nan(record: np.ndarray, k_from: int, k_to: int, times: np.ndarray,
               columns: Sequence[str]) -> None:
    """Raise at the first row in k_from..k_to with a NaN output (inputs are copies)."""
    block = record[k_from:k_to + 1]
    bad = np.isnan(block)
    if bad.any():
        rows, cols = np.nonzero(bad)
        first = rows == rows[0]
        named = [columns[c] for c in cols[first]] if columns else [str(c) for c in cols[first]]
        k = k_from + int(rows[0])
        raise SimulationError(f"{', '.join(named)} is NaN at t = {times[k]:.6g} s",
                              float(times[k]), k)


def _run_native(stepper: NativeStepper, components: Sequence[ComponentStep],
                record: np.ndarray, times: np.ndarray, step: float, jacobi: bool,
                observers: Sequence[Observer], columns: Sequence[str],
                profile: StepProfile | None) -> int:
    """:func:`run_steps` through the C loop, chunk by chunk (same observers, NaN checks
    and failures as the Python loop)."""
    n_steps = len(times) - 1
    times = np.ascontiguousarray(times, dtype=np.float64)
    plan = Plan(components)
    failure = Failure()
    c_profile = Profile() if profile is not None else None
    for obs in observers:
        obs.on_start(n_steps)
    k_start = 0
    try:
        while k_start < n_steps:
            k_end = min(k_start + CHUNK_STEPS, n_steps)
            done = stepper.run(plan, record, times, k_start, k_end, step, jacobi, failure,
                               c_profile)
            if k_start + done < k_end:
                k = failure.k
                raise _status_failure(components[failure.component], CALLS[failure.call],
                                      failure.status, float(times[k]), k + 1)
            _check_nan(record, k_start + 1, k_end, times, columns)
            k_start = k_end
            for obs in observers:
                obs.on_chunk(k_end, record)
    except SimulationError as error:
        raise _first_failure(error, record, times, columns, observers) from None
    finally:
        if profile is not None and c_profile is not None:
            profile.do_step += c_profile.do_step_ns * 1e-9
            profile.other_fmi += c_profile.other_ns * 1e-9
            profile.steps += k_start
    for obs in observers:
        obs.on_end(n_steps)
    return n_steps


def _first_failure(failure: SimulationError, record: np.ndarray, times: np.ndarray,
                   columns: Sequence[str], observers: Sequence[Observer]) -> SimulationError:
    """The failure to report for a run stopped by ``failure``: a NaN in the rows before it
    comes first (it appeared earlier). Tells the observers where the valid rows end."""
    if failure.rows > 1:  # a NaN may have appeared before the failing call
        try:
            _check_nan(record, 0, failure.rows - 1, times, columns)
        except SimulationError as earlier:
            failure = earlier
    for obs in observers:
        obs.on_end(failure.rows - 1)
    return failure


def _cells(record: np.ndarray) -> memoryview:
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
            raise _status_failure(comp, "fmi2GetReal", status, 0.0, 0)


def run_steps(components: Sequence[ComponentStep], record: np.ndarray, times: np.ndarray,
              step: float, algorithm: str = GAUSS_SEIDEL,
              observers: Sequence[Observer] = (), columns: Sequence[str] = (),
              pace: Callable[[int], None] | None = None,
              profile: StepProfile | None = None) -> int:
    """Run steps 0 .. n_steps - 1, writing record rows 1 .. n_steps; return steps done.

    ``record`` must be C-contiguous float64 with the scenario inputs already in their
    columns for every row. ``pace(k)``, if given, is called after every step (real-time
    pacing). Raises :class:`SimulationError` on an FMU error status or a NaN (rows before
    the failure are valid; ``SimulationError.rows`` is the number of valid rows).

    The steps run in the C loop (:mod:`orchestration.native_stepper`, one foreign call
    per chunk of :data:`CHUNK_STEPS` steps) unless it is unavailable, disabled
    (``EHSS_STEPPER=python``) or ``pace`` is given (a Python call per step); the Python
    loop below makes the same calls in the same order (same results, bit for bit).
    ``profile``: accumulate the time inside the FMI calls (C loop only).
    """
    n_steps = len(times) - 1
    n_cols = record.shape[1]
    row_bytes = n_cols * _DOUBLE
    base = record.ctypes.data
    cells = _cells(record)
    jacobi = algorithm == JACOBI
    stepper = native_stepper() if pace is None or profile is not None else None
    if stepper is None and profile is not None:
        raise RuntimeError("a profiled run needs the C step loop (native_stepper)")
    if stepper is not None:
        return _run_native(stepper, components, record, times, step, jacobi, observers,
                           columns, profile)
    plan = []
    for c in components:
        a = CallArgs(c)
        plan.append((c, a.handle, c.set_real, c.do_step, c.get_real, a.in_vrs, a.n_in,
                     a.in_buf, c.in_col * _DOUBLE, tuple(c.links), a.out_vrs, a.n_out,
                     a.out_buf, c.out_col * _DOUBLE, c.n_in > 0))
    plan = tuple(plan)
    t_arg, step_arg, no_set_prior = ctypes.c_double(), ctypes.c_double(step), ctypes.c_int(1)
    for obs in observers:
        obs.on_start(n_steps)
    tlist = times.tolist()
    k_start = 0
    try:
        while k_start < n_steps:
            k_end = min(k_start + CHUNK_STEPS, n_steps)
            for k in range(k_start, k_end):
                t = tlist[k]
                t_arg.value = t
                r0 = k * n_cols
                row = base + k * row_bytes
                row_next = row + row_bytes
                if jacobi:
                    for (comp, h, set_real, _ds, _gr, in_vrs, n_in, in_buf, in_off, links,
                         _ov, _no, _ob, _oo, has_in) in plan:
                        for i, j in links:
                            cells[r0 + i] = cells[r0 + j]
                        if has_in:
                            in_buf.value = row + in_off
                            status = set_real(h, in_vrs, n_in, in_buf)
                            if status > 1:
                                raise _status_failure(comp, "fmi2SetReal", status, t, k + 1)
                    for entry in plan:
                        status = entry[3](entry[1], t_arg, step_arg, no_set_prior)
                        if status > 1:
                            raise _status_failure(entry[0], "fmi2DoStep", status, t, k + 1)
                    for (comp, h, _sr, _ds, get_real, _iv, _ni, _ib, _io, _l, out_vrs, n_out,
                         out_buf, out_off, _hi) in plan:
                        out_buf.value = row_next + out_off
                        status = get_real(h, out_vrs, n_out, out_buf)
                        if status > 1:
                            raise _status_failure(comp, "fmi2GetReal", status, t, k + 1)
                else:
                    for (comp, h, set_real, do_step, get_real, in_vrs, n_in, in_buf, in_off,
                         links, out_vrs, n_out, out_buf, out_off, has_in) in plan:
                        for i, j in links:
                            cells[r0 + i] = cells[r0 + j]
                        if has_in:
                            in_buf.value = row + in_off
                            status = set_real(h, in_vrs, n_in, in_buf)
                            if status > 1:
                                raise _status_failure(comp, "fmi2SetReal", status, t, k + 1)
                        status = do_step(h, t_arg, step_arg, no_set_prior)
                        if status > 1:
                            raise _status_failure(comp, "fmi2DoStep", status, t, k + 1)
                        out_buf.value = row_next + out_off
                        status = get_real(h, out_vrs, n_out, out_buf)
                        if status > 1:
                            raise _status_failure(comp, "fmi2GetReal", status, t, k + 1)
                if pace is not None:
                    pace(k + 1)
            _check_nan(record, k_start + 1, k_end, times, columns)
            k_start = k_end
            for obs in observers:
                obs.on_chunk(k_end, record)
    except SimulationError as error:
        raise _first_failure(error, record, times, columns, observers) from None
    for obs in observers:
        obs.on_end(n_steps)
    return n_steps


@dataclass
class StepProfile:
    """Time spent inside FMI calls during a profiled run, s."""

    do_step: float = 0.0
    other_fmi: float = 0.0
    steps: int = 0


def run_steps_profiled(components: Sequence[ComponentStep], record: np.ndarray,
                       times: np.ndarray, step: float) -> StepProfile:
    """Gauss-Seidel loop with every FMI call timed (for ``benchmarks/bench_master.py``).

    Same calls as :func:`run_steps`; the timers add their own overhead, so the master's own
    time is taken as the free-running wall time minus the FMI times measured here.
    """
    clock = time.perf_counter
    prof = StepProfile()
    n_cols = record.shape[1]
    base = record.ctypes.data
    cells = _cells(record)
    n_steps = len(times) - 1
    tlist = times.tolist()
    args = [CallArgs(c) for c in components]
    t_arg, step_arg, no_set_prior = ctypes.c_double(), ctypes.c_double(step), ctypes.c_int(1)
    for k in range(n_steps):
        t_arg.value = tlist[k]
        r0 = k * n_cols
        for c, a in zip(components, args, strict=True):
            for i, j in c.links:
                cells[r0 + i] = cells[r0 + j]
            a.in_buf.value = base + (r0 + c.in_col) * _DOUBLE
            a.out_buf.value = base + (r0 + n_cols + c.out_col) * _DOUBLE
            t0 = clock()
            c.set_real(a.handle, a.in_vrs, a.n_in, a.in_buf)
            t1 = clock()
            c.do_step(a.handle, t_arg, step_arg, no_set_prior)
            t2 = clock()
            c.get_real(a.handle, a.out_vrs, a.n_out, a.out_buf)
            t3 = clock()
            prof.do_step += t2 - t1
            prof.other_fmi += (t1 - t0) + (t3 - t2)
    prof.steps = n_steps
    return prof
