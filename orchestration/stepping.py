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
one contiguous buffer), one ``fmi2DoStep`` and one ``fmi2GetReal`` (connected and recorded
outputs), into ctypes buffers allocated once; the ctypes functions are called directly
(fmpy's wrappers allocate per call). Gauss-Seidel (default) steps the components in order,
each reading the outputs its predecessors produced in this step; Jacobi sets every input
from the outputs at t_k first, then steps all, then gets all.
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

GAUSS_SEIDEL = "gauss-seidel"
JACOBI = "jacobi"
ALGORITHMS = (GAUSS_SEIDEL, JACOBI)

#: How many steps run between two observer calls (NaN check, progress, pacing).
CHUNK_STEPS = 200

_DOUBLE = ctypes.sizeof(ctypes.c_double)


class SimulationError(Exception):
    """An FMU returned a status worse than fmi2Warning, or a recorded value became NaN."""

    def __init__(self, message: str, time: float, rows: int):
        super().__init__(message)
        self.time = time
        self.rows = rows


@dataclass
class ComponentStep:
    """The resolved per-step work of one component (built once per run).

    Attributes:
        name: component name (for messages).
        handle: the fmi2Component pointer.
        set_real, do_step, get_real: the raw ctypes FMI functions.
        in_vrs, in_buf: value references and values of every Real input set each step;
            the first ``n_actions`` come from ``actions``, the rest from connections.
        actions: float64 array (n_steps + 1, n_actions), row k = scenario inputs at t_k.
        links: (input index, source output buffer, source output index) per connection.
        out_vrs, out_buf: value references and values got after each step.
        record_offset: column of ``out_buf[0]`` in the record matrix.
        messages: the FMU's log messages (filled by the logger callback).
    """

    name: str
    handle: object
    set_real: Callable
    do_step: Callable
    get_real: Callable
    in_vrs: ctypes.Array
    in_buf: ctypes.Array
    n_actions: int
    actions: np.ndarray
    links: list[tuple[int, ctypes.Array, int]]
    out_vrs: ctypes.Array
    out_buf: ctypes.Array
    record_offset: int
    messages: list[str] = field(default_factory=list)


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
                       t, rows)


def _check_nan(record: np.ndarray, k_from: int, k_to: int, times: np.ndarray,
               columns: Sequence[str]) -> None:
    block = record[k_from:k_to + 1]
    bad = np.isnan(block)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        k = k_from + int(row)
        raise SimulationError(f"{columns[col]} is NaN at t = {times[k]:.6g} s", float(times[k]), k)


def initial_get(components: Sequence[ComponentStep], record: np.ndarray) -> None:
    """Fill record row 0 with the outputs after initialisation (and inputs at t_0)."""
    row_addr = record.ctypes.data
    for comp in components:
        status = comp.get_real(comp.handle, comp.out_vrs, len(comp.out_vrs), comp.out_buf)
        if status > 1:
            raise _status_failure(comp, "fmi2GetReal", status, 0.0, 0)
        ctypes.memmove(row_addr + comp.record_offset * _DOUBLE, comp.out_buf,
                       len(comp.out_buf) * _DOUBLE)


def run_steps(components: Sequence[ComponentStep], record: np.ndarray, times: np.ndarray,
              step: float, algorithm: str = GAUSS_SEIDEL,
              observers: Sequence[Observer] = (), columns: Sequence[str] = (),
              pace: Callable[[int], None] | None = None) -> int:
    """Run steps 0 .. n_steps - 1, writing record rows 1 .. n_steps; return steps done.

    ``pace(k)``, if given, is called after every step (real-time pacing); otherwise the
    loop runs free. Raises :class:`SimulationError` on an FMU error status or a NaN (rows
    before the failure are valid; ``SimulationError.rows`` is the number of valid rows).
    """
    n_steps = len(times) - 1
    row_bytes = record.shape[1] * _DOUBLE
    base = record.ctypes.data
    memmove = ctypes.memmove
    jacobi = algorithm == JACOBI
    plan = tuple(
        (c, c.handle, c.set_real, c.do_step, c.get_real, c.in_vrs, len(c.in_vrs), c.in_buf,
         c.actions.ctypes.data if c.n_actions else 0, c.n_actions * _DOUBLE,
         tuple(c.links), c.out_vrs, len(c.out_vrs), c.out_buf, c.record_offset * _DOUBLE,
         len(c.out_buf) * _DOUBLE)
        for c in components)
    for obs in observers:
        obs.on_start(n_steps)
    tlist = times.tolist()
    k_start = 0
    try:
        while k_start < n_steps:
            k_end = min(k_start + CHUNK_STEPS, n_steps)
            for k in range(k_start, k_end):
                t = tlist[k]
                row_next = base + (k + 1) * row_bytes
                if jacobi:
                    for (comp, h, set_real, _ds, _gr, in_vrs, n_in, in_buf, act_addr,
                         act_bytes, links, _ov, _no, _ob, _off, _ob_bytes) in plan:
                        if act_bytes:
                            memmove(in_buf, act_addr + k * act_bytes, act_bytes)
                        for i, src, j in links:
                            in_buf[i] = src[j]
                        if n_in:
                            status = set_real(h, in_vrs, n_in, in_buf)
                            if status > 1:
                                raise _status_failure(comp, "fmi2SetReal", status, t, k + 1)
                    for entry in plan:
                        status = entry[3](entry[1], t, step, 1)
                        comp = entry[0]
                        if status > 1:
                            raise _status_failure(comp, "fmi2DoStep", status, t, k + 1)
                    for (comp, h, _sr, _ds, get_real, _iv, _ni, _ib, _aa, _ab, _l, out_vrs,
                         n_out, out_buf, off, ob_bytes) in plan:
                        status = get_real(h, out_vrs, n_out, out_buf)
                        if status > 1:
                            raise _status_failure(comp, "fmi2GetReal", status, t, k + 1)
                        memmove(row_next + off, out_buf, ob_bytes)
                else:
                    for (comp, h, set_real, do_step, get_real, in_vrs, n_in, in_buf,
                         act_addr, act_bytes, links, out_vrs, n_out, out_buf, off,
                         ob_bytes) in plan:
                        if act_bytes:
                            memmove(in_buf, act_addr + k * act_bytes, act_bytes)
                        for i, src, j in links:
                            in_buf[i] = src[j]
                        if n_in:
                            status = set_real(h, in_vrs, n_in, in_buf)
                            if status > 1:
                                raise _status_failure(comp, "fmi2SetReal", status, t, k + 1)
                        status = do_step(h, t, step, 1)
                        if status > 1:
                            raise _status_failure(comp, "fmi2DoStep", status, t, k + 1)
                        status = get_real(h, out_vrs, n_out, out_buf)
                        if status > 1:
                            raise _status_failure(comp, "fmi2GetReal", status, t, k + 1)
                        memmove(row_next + off, out_buf, ob_bytes)
                if pace is not None:
                    pace(k + 1)
            _check_nan(record, k_start + 1, k_end, times, columns)
            k_start = k_end
            for obs in observers:
                obs.on_chunk(k_end, record)
    except SimulationError as failure:
        if failure.rows > 1:  # a NaN may have appeared before the failing call
            try:
                _check_nan(record, 0, failure.rows - 1, times, columns)
            except SimulationError as earlier:
                failure = earlier
        for obs in observers:
            obs.on_end(failure.rows - 1)
        raise failure from None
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
    row_bytes = record.shape[1] * _DOUBLE
    base = record.ctypes.data
    n_steps = len(times) - 1
    tlist = times.tolist()
    for k in range(n_steps):
        t = tlist[k]
        for c in components:
            if c.n_actions:
                ctypes.memmove(c.in_buf, c.actions.ctypes.data + k * c.n_actions * _DOUBLE,
                               c.n_actions * _DOUBLE)
            for i, src, j in c.links:
                c.in_buf[i] = src[j]
            t0 = clock()
            c.set_real(c.handle, c.in_vrs, len(c.in_vrs), c.in_buf)
            t1 = clock()
            c.do_step(c.handle, t, step, 1)
            t2 = clock()
            c.get_real(c.handle, c.out_vrs, len(c.out_vrs), c.out_buf)
            t3 = clock()
            prof.do_step += t2 - t1
            prof.other_fmi += (t1 - t0) + (t3 - t2)
            ctypes.memmove(base + (k + 1) * row_bytes + c.record_offset * _DOUBLE, c.out_buf,
                           len(c.out_buf) * _DOUBLE)
    prof.steps = n_steps
    return prof
