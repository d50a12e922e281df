"""Execution: instantiate the FMUs of a system once, reset and re-run them, collect results.

:class:`Runner` owns one :class:`~orchestration.master.fmi.Instance` per component (a new
fmpy ``FMU2Slave`` per instance, since ``freeInstance`` unloads the library) and reuses it
between runs through ``fmi2Reset``, so studies and sweeps pay for extraction and
instantiation once; an FMI 1.0 co-simulation FMU
(:class:`~orchestration.master.fmi.Instance1`) is instantiated again for each run after
its first instead (FMI 1.0: no reset). :meth:`Runner.simulate` resolves value references
and buffers for the run, sets up the experiment, sets the parameters (after fmi2SetupExperiment, see
:mod:`orchestration.master.start_values`) and the inputs sampled before step 0,
initialises, reads the parameters back (a run whose FMU changed one stops), and hands
the steps to :func:`run_steps`, which calls the algorithm
(:mod:`orchestration.master.algorithm`) chunk by chunk and the observers
(:mod:`orchestration.master.observers`) after each chunk; the record is returned as a
pandas DataFrame.
"""

from __future__ import annotations

import ctypes
import functools
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from orchestration.errors import UserInputError
from orchestration.master import fmu_cache
from orchestration.master.actions import SampledInputs
from orchestration.master.algorithm import (
    GAUSS_SEIDEL,
    JACOBI,
    StepProfile,
    fixed_step_loop,
    initial_get,
)
from orchestration.master.fmi import (
    FMI2_FATAL,
    ComponentStep,
    FmuLoadError,
    Instance,
    SimulationError,
    extract_for_loading,
    open_instance,
)
from orchestration.master.limits import DEFAULT_LIMITS, Limits
from orchestration.master.model_description import (
    FmuInfo,
    check_system,
    output_names,
)
from orchestration.master.observers import NanCheck, Observer, RealtimePacer, RecordView
from orchestration.master.probe import probe_problem
from orchestration.master.rules import NO_RULES, ModelRules
from orchestration.master.start_values import StartValues
from orchestration.master.system import SystemStructure

#: How many steps run between two observer calls (NaN check, progress): milliseconds of
#: wall time for the project's FMUs. Each chunk costs one foreign call and the observers
#: (some microseconds), which long chunks keep out of the per-step cost of a native pair.
CHUNK_STEPS = 2000

OK = "ok"
FAILED = "failed"


@dataclass
class SimulationResult:
    """What one run produced.

    Attributes:
        frame: one row per communication point, ``time`` (s) first, then the driven inputs
            and the recorded outputs as ``component.variable`` (canonical names).
        status: ``"ok"`` or ``"failed"``; ``message`` says why it failed.
        wall_time: seconds spent in the stepping loop; ``realtime_factor`` = simulated
            time / wall_time.
        fmus: per component: path, GUID, SHA-256, model identifier.
        overruns: steps that ended later than the wall clock allowed (``realtime`` only).
        parameters: per component, the start values the master set, as the FMU holds
            them after initialisation (read back); a component whose initialisation
            failed before the read-back is missing.
    """

    frame: pd.DataFrame
    status: str
    message: str
    wall_time: float
    realtime_factor: float
    fmus: dict[str, dict[str, str]]
    log: dict[str, list[str]] = field(default_factory=dict)
    overruns: int = 0
    parameters: dict[str, dict[str, Any]] = field(default_factory=dict)


class Runner:
    """Instantiates the FMUs of ``system`` once; :meth:`simulate` runs them repeatedly.

    Use as a context manager (or call :meth:`close`). ``system`` is checked at
    construction (all problems in one ``UserInputError``) unless ``infos``, the result of
    :func:`~.model_description.check_system` on it, says it was; each FMU file is probed in
    a child process before it is loaded into this one (:mod:`.probe`); an FMU that cannot
    be loaded or instantiated is a ``UserInputError`` naming its path and the reason, and
    leaves nothing behind. Each :meth:`simulate` call may bring new parameter values and
    driven inputs, checked again against the FMUs unless the caller checked them.
    ``release_gil``: drop the GIL during the per-step FMI calls (off by default, see
    :func:`orchestration.master.fmi.void_pointer_function`).
    """

    def __init__(self, system: SystemStructure, context: str = "system",
                 release_gil: bool = False, infos: dict[str, FmuInfo] | None = None):
        self.system = system
        self.context = context
        self.release_gil = release_gil
        self.instances: dict[str, Instance] = {}
        self._matrix: np.ndarray | None = None
        self.infos = infos if infos is not None else check_system(system, context=context)
        self._sha = {name: info.sha256 for name, info in self.infos.items()}
        order = system.stepping_order()
        problems = []
        for name in order:
            path = self.infos[name].path
            problem = probe_problem(path, self._sha[name])
            if problem is not None:
                problems.append(f"{name}: {path} cannot be loaded: {problem}")
        if problems:
            raise UserInputError(context, problems)
        self._tmp: str | None = None
        self._leases: list[fmu_cache.Lease] = []
        try:
            for index, name in enumerate(order):
                info = self.infos[name]
                unzip = self._extracted(index, info.path, self._sha[name])
                self.instances[name] = open_instance(name, info, unzip, release_gil)
        except FmuLoadError as exc:
            self.close()
            raise UserInputError(f"{context}: {name}: {info.path} cannot be loaded: "
                                 f"{exc}") from None
        except Exception:
            self.close()
            raise

    def _extracted(self, index: int, path: Path, sha256: str) -> str:
        """The folder to load the ``index``-th component's FMU ``path`` from: its entry in
        the extraction cache (:mod:`.fmu_cache`), leased until :meth:`close`, else a
        private extraction in this runner's temporary folder."""
        leased = fmu_cache.lease(path, sha256)
        if leased is not None:
            self._leases.append(leased)
            return leased.folder
        if self._tmp is None:
            self._tmp = tempfile.mkdtemp(prefix="ehss-fmus-")
        # a folder per index: a component's name never becomes a path
        return extract_for_loading(path, Path(self._tmp) / str(index))

    def compatible(self, system: SystemStructure) -> bool:
        """True if ``system`` has the same components on the same FMU files as this one."""
        if system is self.system:
            return True
        mine, theirs = self.system.components, system.components
        return mine.keys() == theirs.keys() and all(
            mine[n].fmu_path == theirs[n].fmu_path
            or mine[n].fmu_path.resolve() == theirs[n].fmu_path.resolve() for n in mine)

    def fmu_provenance(self) -> dict[str, dict[str, str]]:
        """Per component: FMU path, GUID, SHA-256 and model identifier."""
        out = {}
        for name, info in self.infos.items():
            if name not in self._sha:
                self._sha[name] = info.sha256
            out[name] = {"path": str(info.path), "guid": info.guid, "sha256": self._sha[name],
                         "model_identifier": info.model_identifier}
        return out

    def close(self) -> None:
        """Free every instance, release the cached extractions, delete the private ones."""
        for inst in self.instances.values():
            inst.free()
        self.instances.clear()
        for leased in getattr(self, "_leases", ()):
            leased.release()
        self._leases = []
        if getattr(self, "_tmp", None):
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- one run ------------------------------------------------------------------------
    def _vr(self, comp: str, canonical: str) -> tuple[int, str]:
        fmu_name = self.system.components[comp].fmu_name(canonical)
        var = self.infos[comp].variables[fmu_name]
        return var.valueReference, var.type

    def simulate(self, system: SystemStructure | None, inputs: Sequence[SampledInputs],
                 times: np.ndarray, step: float, algorithm: str = GAUSS_SEIDEL,
                 record: Sequence[str] | None = None, observers: Sequence[Observer] = (),
                 realtime: float | None = None, limits: Limits = DEFAULT_LIMITS, *,
                 rules: Mapping[str, ModelRules] = NO_RULES,
                 infos: dict[str, FmuInfo] | None = None) -> SimulationResult:
        """Run once over ``times`` (t_0 .. t_n, step ``step`` s) and return the result:
        :meth:`compile`, then :meth:`CompiledRun.run`.

        Args:
            system: the system to run, with this run's parameter values (same components
                and FMU files as the runner's, see :meth:`compatible`); None = the runner's.
            inputs: the scenario-driven inputs, sampled at every t_k.
            record: ``component.variable`` names to record; None records every Real output.
            realtime: pace to the wall clock at this many times real time (None: free run).
            limits: the work this run may ask for (checked before anything runs, as are
                the parameter values: a ``UserInputError`` if it asks for more).
            rules: model identifier -> the accept rules of such FMUs (:mod:`.rules`).
            infos: :func:`~.model_description.check_system`'s result for ``system`` with
                these inputs, grid, limits and rules: given, the check is not repeated.
        """
        system = system or self.system
        if infos is None:
            targets: dict[str, list[str]] = {}
            for sampled in inputs:
                targets.setdefault(sampled.component, []).extend(sampled.variables)
            check_system(system, action_targets=targets, context=self.context,
                         grid=(len(times) - 1, step), limits=limits, rules=rules)
        return self.compile(system, inputs, times, step, algorithm, record,
                            limits).run(observers=observers, realtime=realtime)

    def compile(self, system: SystemStructure, inputs: Sequence[SampledInputs],
                times: np.ndarray, step: float, algorithm: str = GAUSS_SEIDEL,
                record: Sequence[str] | None = None,
                limits: Limits = DEFAULT_LIMITS) -> CompiledRun:
        """``system`` (checked, same FMU files as this runner's) with its driven ``inputs``
        on ``times`` resolved into a :class:`CompiledRun`: value references, record
        columns and step plans, once; its :meth:`~CompiledRun.run` executes it any number
        of times. A record above ``limits`` is a ``UserInputError``."""
        if not self.compatible(system):
            raise ValueError("system has other components or FMU files than this runner")
        return CompiledRun(self, system, inputs, times, step, algorithm, record, limits)

    def _record_matrix(self, rows: int, cols: int) -> np.ndarray:
        """The run's record matrix, zeroed: kept between runs of the same shape (the
        results frame is a copy of its recorded columns, so the next run may reuse it)."""
        matrix = self._matrix
        if matrix is None or matrix.shape != (rows, cols):
            matrix = self._matrix = np.zeros((rows, cols))
        else:
            matrix.fill(0.0)
        return matrix

    def _renew(self) -> None:
        """Instantiate again what cannot run as it is: an instance that returned
        fmi2Fatal (abandoned, not freed) and a used one that cannot be reset (FMI 1.0:
        fmiTerminateSlave came at the end of its run; fmiFreeSlaveInstance now, then
        fmiInstantiateSlave)."""
        for name, inst in list(self.instances.items()):
            if not (inst.fatal or (inst.used and not inst.can_reset)):
                continue
            inst.free()  # after fmi2Fatal: only forgotten
            del self.instances[name]
            try:
                self.instances[name] = inst.renewed()
            except FmuLoadError as exc:
                raise UserInputError(f"{self.context}: {name}: {inst.info.path} cannot "
                                     f"be instantiated again: {exc}") from None

    def prepare(self, system: SystemStructure, inputs: Sequence[SampledInputs],
                times: np.ndarray, algorithm: str = GAUSS_SEIDEL,
                record: Sequence[str] | None = None
                ) -> tuple[list[str], list[ComponentStep], np.ndarray]:
        """Plan, fill the scenario inputs, initialise and get row 0 (for benchmarks).

        Returns (column names, step plans, record matrix) ready for :func:`run_steps`.
        :meth:`CompiledRun.run` does the same itself.
        """
        step = float(times[1] - times[0]) if len(times) > 1 else 0.0
        compiled = self.compile(system, inputs, times, step, algorithm, record)
        matrix = np.zeros((len(times), len(compiled.columns)))
        compiled.start(matrix)
        return compiled.columns, compiled.comps, matrix

    def output_names(self, system: SystemStructure | None = None) -> dict[str, list[str]]:
        """Per component (stepping order), the canonical names of its Real outputs: what a
        run can record."""
        return output_names(system or self.system, self.infos)

    def _plan(self, system: SystemStructure, inputs: Sequence[SampledInputs],
              record: Sequence[str] | None, algorithm: str = GAUSS_SEIDEL
              ) -> tuple[list[str], list[ComponentStep], list[int]]:
        """Columns of the record matrix, the per-component step plans, recorded columns."""
        order = system.stepping_order()
        wanted = set(record) if record is not None else None
        known_outputs = self.output_names(system)
        if wanted is not None:
            driven = {f"{s.component}.{v}" for s in inputs for v in s.variables}
            unknown = sorted(w for w in wanted - driven
                             if w.split(".", 1)[0] not in known_outputs
                             or w.split(".", 1)[-1] not in known_outputs[w.split(".", 1)[0]])
            if unknown:
                raise UserInputError(f"{self.context}: key 'record.variables': no output "
                                     f"{', '.join(unknown)}")
        connected = {(c.source, c.source_var) for c in system.connections}
        columns: list[str] = []
        record_cols: list[int] = []
        blocks: dict[str, tuple[int, list[str], int, list[str]]] = {}
        for name in order:
            act_vars = [v for s in inputs if s.component == name for v in s.variables]
            in_names = act_vars + [c.target_var for c in system.connections
                                   if c.target == name]
            in_col = len(columns)
            columns.extend(f"{name}.{v}" for v in in_names)
            outs = [v for v in known_outputs[name]
                    if wanted is None or f"{name}.{v}" in wanted or (name, v) in connected]
            out_col = len(columns)
            for v in outs:
                if wanted is None or f"{name}.{v}" in wanted:
                    record_cols.append(len(columns))
                columns.append(f"{name}.{v}")
            blocks[name] = (in_col, in_names, out_col, outs)
        n_cols = len(columns)
        position = {name: i for i, name in enumerate(order)}
        steps = []
        for name in order:
            inst = self.instances[name]
            in_col, in_names, out_col, outs = blocks[name]
            n_act = sum(len(s.variables) for s in inputs if s.component == name)
            links, scaled = [], []
            for idx, conn in enumerate(c for c in system.connections if c.target == name):
                src_in, _, src_out, src_outs = blocks[conn.source]
                stepped = algorithm != JACOBI and position[conn.source] < position[name]
                link = (in_col + n_act + idx, src_out + src_outs.index(conn.source_var)
                        + (n_cols if stepped else 0))
                if conn.factor == 1.0 and conn.offset == 0.0:
                    links.append(link)
                else:
                    scaled.append((*link, float(conn.factor), float(conn.offset)))
            in_vrs = (ctypes.c_uint * len(in_names))(*[self._vr(name, v)[0] for v in in_names])
            out_vrs = (ctypes.c_uint * len(outs))(*[self._vr(name, v)[0] for v in outs])
            steps.append(ComponentStep(
                name=name, handle=inst.handle,
                set_real=inst.set_real, do_step=inst.do_step, get_real=inst.get_real,
                in_vrs=in_vrs,
                n_in=len(in_names), in_col=in_col, out_vrs=out_vrs, n_out=len(outs),
                out_col=out_col, links=links, messages=inst.messages,
                release_gil=self.release_gil, scaled=scaled,
                fmi_version=inst.FMI_VERSION,
                fmi3_calls=getattr(inst, "calls", None)))
        return columns, steps, record_cols

    @staticmethod
    def prefill(matrix: np.ndarray, comps: Sequence[ComponentStep],
                inputs: Sequence[SampledInputs]) -> None:
        """Copy the scenario inputs into their record columns (all rows), once per run."""
        for comp in comps:
            col = comp.in_col
            for sampled in inputs:
                if sampled.component == comp.name:
                    width = len(sampled.variables)
                    matrix[:, col:col + width] = sampled.values
                    col += width

    def _initialise(self, comps: Sequence[ComponentStep], values: Mapping[str, StartValues],
                    driven: Mapping[str, tuple[list[int], list[float]]], start: float,
                    stop: float, held: dict[str, dict[str, Any]] | None = None) -> None:
        """Reset (after a first run), set up, set the start ``values``, initialise with the
        ``driven`` inputs of t_0 (component -> value references, values), then read the
        start values back into ``held`` (component -> name -> value the FMU holds) and
        refuse the run if the FMU changed one (:mod:`orchestration.master.start_values`).

        The sequence is the instance's (:class:`~orchestration.master.fmi.Instance`): FMI
        2.0's fmi2Reset, fmi2SetupExperiment, parameters, fmi2EnterInitializationMode,
        inputs, fmi2ExitInitializationMode; FMI 1.0's parameters, inputs,
        fmiInitializeSlave (on an instance just instantiated, see :meth:`_renew`)."""
        for comp in comps:
            inst = self.instances[comp.name]
            slave = inst.slave
            call = inst.RESET
            inst.messages.clear()
            try:
                if inst.used:
                    inst.reset()
                inst.used = True
                call = inst.SETUP
                inst.setup_experiment(start, stop)
                call = "setting parameters"
                values[comp.name].apply(slave)
                call = inst.ENTER
                inst.enter_initialization()
                call = "setting initial inputs"
                if comp.name in driven:
                    slave.setReal(*driven[comp.name])
                call = inst.EXIT
                inst.exit_initialization()
                call = "reading parameters back"
                now = values[comp.name].held(slave)
            except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException
                if getattr(exc, "status", 0) >= FMI2_FATAL:
                    inst.fatal = True  # no further FMI call on it (pythonfmu would crash)
                detail = inst.messages[-1] if inst.messages else str(exc)
                raise _InitError(f"{comp.name}: {call} failed at t = {start:g} s: "
                                   f"{detail}") from None
            if held is not None:
                held[comp.name] = now
            changed = values[comp.name].changed(now)
            if changed:
                raise _InitError(f"{comp.name}: after {inst.EXIT} the FMU "
                                 f"holds other values than the master set: "
                                 f"{', '.join(map(str, changed))}")


class CompiledRun:
    """One run of a :class:`Runner`, resolved once and executed any number of times.

    Made by :meth:`Runner.compile`: the record columns, the per-component step plans
    (:class:`~orchestration.master.fmi.ComponentStep`), the value references of the
    parameters and of the driven inputs of t_0 are resolved here, once. Each
    :meth:`run` then sets parameters (the system's, or those of a system of the same
    shape with other values), initialises, steps in the algorithm's loop and returns the
    results as columns; nothing is looked up by name on the way.
    """

    def __init__(self, runner: Runner, system: SystemStructure,
                 inputs: Sequence[SampledInputs], times: np.ndarray, step: float,
                 algorithm: str, record: Sequence[str] | None, limits: Limits):
        self.runner, self.system, self.inputs = runner, system, list(inputs)
        self.times, self.step, self.algorithm, self.record = times, step, algorithm, record
        runner.system = system
        self._resolve()
        #: component -> the driven inputs' value references and values at t_0
        self.driven: dict[str, tuple[list[int], list[float]]] = {}
        for sampled in self.inputs:
            vrs, row0 = self.driven.setdefault(sampled.component, ([], []))
            vrs.extend(runner._vr(sampled.component, v)[0] for v in sampled.variables)
            row0.extend(float(x) for x in sampled.values[0])
        #: component -> canonical parameter -> (value reference, FMI type)
        self._refs: dict[str, dict[str, tuple[int, str]]] = {n: {} for n in system.components}
        #: component -> the inputs the scenario drives (set by the master, not read back)
        self._driven_names = {n: {v for s in self.inputs if s.component == n
                                  for v in s.variables} for n in system.components}
        #: component -> (names, value objects, StartValues) of the last run
        self._values: dict[str, tuple[tuple[str, ...], tuple[Any, ...], StartValues]] = {}
        limits.check_record(len(times), len(self.columns) + len(self.record_cols),
                            runner.context)

    def _resolve(self) -> None:
        """The columns and step plans for the runner's instances as they are now."""
        self.columns, self.comps, self.record_cols = self.runner._plan(
            self.system, self.inputs, self.record, self.algorithm)
        self._instances = dict(self.runner.instances)

    def start_values(self, system: SystemStructure) -> dict[str, StartValues]:
        """Per component, the parameter values of ``system`` to set; all are read back
        after initialisation except the inputs the scenario drives (the master sets those
        itself in initialisation mode). A component whose parameters are the very objects
        of the last run (the same system run again) gets that run's StartValues."""
        out = {}
        for name, comp in system.components.items():
            names, objects = tuple(comp.parameters), tuple(comp.parameters.values())
            last = self._values.get(name)
            if last is not None and last[0] == names and all(
                    a is b for a, b in zip(last[1], objects, strict=True)):
                out[name] = last[2]
                continue
            refs, driven = self._refs[name], self._driven_names[name]
            for canonical in comp.parameters.keys() - refs.keys():
                refs[canonical] = self.runner._vr(name, canonical)
            out[name] = StartValues(((c, *refs[c], v) for c, v in comp.parameters.items()),
                                    checked=[c for c in comp.parameters if c not in driven])
            self._values[name] = (names, objects, out[name])
        return out

    def start(self, matrix: np.ndarray, system: SystemStructure | None = None,
              held: dict[str, dict[str, Any]] | None = None) -> None:
        """Renew what cannot run as it is, fill the driven inputs into ``matrix``,
        initialise with ``system``'s values (default: the compiled system's) and get row
        0 (``held``: the values read back, see :meth:`Runner._initialise`)."""
        runner = self.runner
        runner.system = self.system  # the name maps the value references are looked up by
        runner._renew()
        if any(runner.instances[n] is not inst for n, inst in self._instances.items()):
            self._resolve()  # an instance was instantiated again: new handles
        runner.prefill(matrix, self.comps, self.inputs)
        runner._initialise(self.comps, self.start_values(system or self.system), self.driven,
                           float(self.times[0]), float(self.times[-1]), held)
        initial_get(self.comps, matrix)

    def run(self, system: SystemStructure | None = None, observers: Sequence[Observer] = (),
            realtime: float | None = None) -> SimulationResult:
        """Execute once: with the parameter values of ``system`` (the compiled one's by
        default; else one of the same shape, :meth:`SystemStructure.with_start_values`,
        whose values the caller has checked), paced at ``realtime`` times the wall clock
        if given, ``observers`` called between chunks."""
        runner, times = self.runner, self.times
        status, message, wall = OK, "", 0.0
        pacer = RealtimePacer(times, realtime) if realtime else None
        rows = len(times)
        matrix = runner._record_matrix(rows, len(self.columns))
        held: dict[str, dict[str, Any]] = {}
        try:
            self.start(matrix, system, held)
            began = time.perf_counter()
            try:
                run_steps(self.comps, matrix, times, self.step, self.algorithm, observers,
                          self.columns, pace=pacer.pace if pacer else None)
            finally:
                wall = time.perf_counter() - began
        except SimulationError as failure:
            status, message, rows = FAILED, str(failure), max(failure.rows, 1)
            if failure.status >= FMI2_FATAL:
                runner.instances[failure.component].fatal = True
        except _InitError as failure:
            status, message, rows = FAILED, str(failure), 0
        for comp in self.comps:
            runner.instances[comp.name].terminate()
        frame = results_frame(times, self.inputs, matrix, self.columns, self.record_cols, rows)
        simulated = float(times[rows - 1] - times[0]) if rows > 1 else 0.0
        return SimulationResult(
            frame=frame, status=status, message=message, wall_time=wall,
            realtime_factor=simulated / wall if wall > 0 else float("inf"),
            fmus=runner.fmu_provenance(),
            log={n: list(i.messages) for n, i in runner.instances.items()},
            overruns=pacer.overruns if pacer else 0, parameters=held)


def results_frame(times: np.ndarray, inputs: Sequence[SampledInputs], matrix: np.ndarray,
                  columns: Sequence[str], record_cols: Sequence[int], rows: int
                  ) -> pd.DataFrame:
    """The results of a run as one float64 block: ``time`` [s], the driven inputs, then the
    recorded columns of ``matrix``, rows 0 .. ``rows`` - 1.

    The values are gathered into one C-ordered array, which the frame then holds as its
    single block without a further copy (columnar: no per-row Python object; one
    allocation per run, since the frame outlives the run).
    """
    names = ["time"]
    for sampled in inputs:
        names.extend(f"{sampled.component}.{var}" for var in sampled.variables)
    driven = len(names)
    names.extend(columns[col] for col in record_cols)
    # filled column by column in the frame's own layout: (columns, rows), C order
    block = np.empty((len(names), rows))
    block[0] = times[:rows]
    j = 1
    for sampled in inputs:
        width = len(sampled.variables)
        block[j:j + width] = sampled.values[:rows].T
        j += width
    for j, col in enumerate(record_cols, driven):
        block[j] = matrix[:rows, col]
    return pd.DataFrame(block.T, columns=_column_index(tuple(names)), copy=False)


@functools.lru_cache(maxsize=64)
def _column_index(names: tuple[str, ...]) -> pd.Index:
    """The (immutable, shareable) column index of a results frame: built once per set of
    names, since building one is most of the cost of a frame."""
    return pd.Index(names)


class _InitError(Exception):
    """An FMU refused a parameter or failed to initialise."""


def run_steps(components: Sequence[ComponentStep], record: np.ndarray, times: np.ndarray,
              step: float, algorithm: str = GAUSS_SEIDEL,
              observers: Sequence[Observer] = (), columns: Sequence[str] = (),
              pace: Callable[[int], None] | None = None,
              profile: StepProfile | None = None) -> int:
    """Run steps 0 .. n_steps - 1, writing record rows 1 .. n_steps; return steps done.

    ``record`` must be C-contiguous float64 with the scenario inputs already in their
    columns for every row. The algorithm (:func:`~orchestration.master.algorithm.
    fixed_step_loop`: the C loop, or the Python loop when ``pace`` is given) runs chunks
    of :data:`CHUNK_STEPS` steps; after each chunk the :class:`NanCheck` and then
    ``observers`` see the record through a :class:`RecordView` (``columns`` names its
    columns). ``pace(k)``, if given, is called after every step (real-time pacing).
    Raises :class:`SimulationError` on an FMU error status or a NaN (rows before the
    failure are valid; ``SimulationError.rows`` is the number of valid rows).
    ``profile``: accumulate the time inside the FMI calls (C loop only).
    """
    n_steps = len(times) - 1
    loop = fixed_step_loop(components, record, times, step, algorithm, pace, profile)
    view = RecordView(record, times, columns)
    nan_check = NanCheck()
    hooks = (nan_check, *observers)
    for obs in hooks:
        obs.on_start(n_steps)
    k_start = 0
    try:
        while k_start < n_steps:
            k_end = min(k_start + CHUNK_STEPS, n_steps)
            loop.run(k_start, k_end)
            for obs in hooks:
                obs.on_chunk(k_end, view)
            k_start = k_end
    except SimulationError as error:
        raise _first_failure(error, view, hooks) from None
    finally:
        loop.finish(k_start)
    for obs in hooks:
        obs.on_end(n_steps)
    return n_steps


def _first_failure(failure: SimulationError, view: RecordView,
                   hooks: Sequence[Observer]) -> SimulationError:
    """The failure to report for a run stopped by ``failure``: a NaN in the rows before it
    comes first (it appeared earlier). Tells the observers where the valid rows end."""
    if failure.rows > 1:  # a NaN may have appeared before the failing call
        try:
            NanCheck.check(view, 0, failure.rows - 1)
        except SimulationError as earlier:
            failure = earlier
    for obs in hooks:
        obs.on_end(failure.rows - 1)
    return failure


class ScenarioRunner:
    """Keeps FMU instances between runs: pass it as :func:`orchestration.api.simulate`'s
    ``runner``.

    One :class:`~orchestration.master.execution.Runner` per set of FMU files (path and
    modification time); use as a context manager, or call :meth:`close`.
    """

    def __init__(self) -> None:
        self._runners: dict[tuple, Runner] = {}
        #: compiled runs of systems that never change, newest last (:meth:`compiled`)
        self._compiled: list[tuple[tuple[Any, ...], tuple[Any, ...], CompiledRun]] = []

    #: Compiled runs kept per ScenarioRunner (:meth:`compiled`).
    COMPILED_MAX = 8

    def compiled(self, system: SystemStructure, inputs: Sequence[SampledInputs],
                 times: np.ndarray, step: float, algorithm: str,
                 record: Sequence[str] | None, limits: Limits, context: str,
                 infos: dict[str, FmuInfo] | None = None, *, fixed: bool = False
                 ) -> CompiledRun:
        """:meth:`Runner.compile` of ``system`` on the runner of its FMU files
        (:meth:`runner_for`). With ``fixed`` the caller guarantees that ``system``,
        ``inputs`` and ``times`` are never changed (a checked plan kept for reuse): the
        same objects compiled before with the same grid, record and limits on this
        ScenarioRunner give that compiled run again, resolved as it was (each run reads
        the system's parameter values anew)."""
        objects = (system, inputs, times)
        values = (step, algorithm, None if record is None else tuple(record), limits,
                  context)
        if fixed:
            for kept_objects, kept_values, run in reversed(self._compiled):
                if all(a is b for a, b in zip(kept_objects, objects, strict=True)) \
                        and kept_values == values and run.runner in self._runners.values():
                    return run
        run = self.runner_for(system, context, infos).compile(
            system, inputs, times, step, algorithm, record, limits)
        if fixed:
            self._compiled.append((objects, values, run))
            del self._compiled[:-self.COMPILED_MAX]
        return run

    def runner_for(self, system: SystemStructure, context: str,
                   infos: dict[str, FmuInfo] | None = None) -> Runner:
        """The runner of ``system``'s FMU files (instantiated on first use; ``infos``: the
        model descriptions of a system already checked)."""
        key = tuple(sorted((n, str(c.fmu_path.resolve()), c.fmu_path.stat().st_mtime_ns)
                           for n, c in system.components.items()
                           if c.fmu_path.is_file()))
        runner = self._runners.get(key)
        if runner is None or len(key) != len(system.components):
            runner = Runner(system, context=context, infos=infos)
            self._runners[key] = runner
        runner.context = context
        return runner

    def close(self) -> None:
        """Free every FMU instance."""
        for runner in self._runners.values():
            runner.close()
        self._runners.clear()
        self._compiled.clear()

    def __enter__(self) -> ScenarioRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
