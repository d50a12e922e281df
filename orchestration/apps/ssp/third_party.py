"""Run an SSP package in third-party masters: the ecos engine (CLI and ecospy in process),
libcosim (libcosimpy), fmpy's SSP runner (libcosimpy) and a container FMU made by fmu-manipulation-
toolbox's ``fmucontainer``. Used by the interop tests, the host matrix
(docs/hosts.md) and ``benchmarks/bench_masters.py``. libcosimpy and
fmu-manipulation-toolbox are in the ``test`` extra, imported only by their runners.

Step semantics of each (docs/interop.md):

* ecos (``fixed_step_algorithm``): Jacobi. Initial outputs are propagated to the inputs
  during and after initialisation; each step sets every input from the outputs at t_k,
  steps every instance (in parallel threads), then transfers. Time is accumulated,
  t_{k+1} = t_k + h. The CLI's CSV prints every value with six decimals
  (``std::to_string``), so traces are compared in process at full precision.
* libcosim (``CosimExecution.from_ssp_file``, ``fixed_step_algorithm``): Jacobi, as ecos
  (ecos derives from it); time in integer nanoseconds. The project's packages name
  libcosim's algorithm in a ``com.opensimulationplatform`` annotation (fixed step, no
  worker threads: every slave stepped in the calling thread), which libcosim takes when
  no step size is passed; with a step size it builds its own fixed-step algorithm, whose
  thread pool steps the slaves.
  libcosim loads the linux64 (win64) binary itself: a pythonfmu FMU also needs the
  interpreter in the process, the native FMUs nothing.
* fmpy's ``simulate_ssp``: Jacobi, but every connector starts at 0.0 (the outputs after
  initialisation are not propagated before the first step), ``ParameterBindings`` are not
  applied (a parameter set may be passed, names ``component.variable``; the project's
  packages need none, their FMUs' start values are the package's values), time is
  accumulated, and row k is labelled with the step's start time t_k while it holds the
  values after the step, at t_{k+1}.
* libcosim (``cosim_ssp_fixed_step_execution_create``): Jacobi, like ecos; time is an
  integer count of nanoseconds, and each ``fmi2DoStep`` gets t_k and
  h_k = t_{k+1} - t_k, both converted to double (``cosim/time.hpp: to_double_duration``),
  so h_k differs from the nominal step in the last bit at most steps.
* ``fmucontainer`` (a container FMU of the package's FMUs, run by fmpy's ``simulate_fmu``):
  Jacobi inside the container; it exposes only the connected variables (as locals named
  ``<fmu name in lower case>.<variable>``) and applies none of the package's
  ``ParameterBindings``: the embedded FMUs run on their start values.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestration.apps.ssp.xml_names import OSP_ANNOTATION_TYPE, OSP_NS, SSD_FILE, q


def ecos_binary(work_dir: Path) -> Path:
    """Path of an executable ``ecos`` CLI from the ecospy wheel.

    The wheel installs ``ecospy/binaries/ecos`` without the execute bit; if it is not
    executable it is copied to ``work_dir`` and made executable there.
    """
    import ecospy

    src = Path(ecospy.__file__).resolve().parent / "binaries" / "ecos"
    if os.access(src, os.X_OK):
        return src
    work_dir.mkdir(parents=True, exist_ok=True)
    dst = work_dir / "ecos"
    if not dst.exists() or dst.stat().st_size != src.stat().st_size:
        shutil.copy2(src, dst)
    dst.chmod(dst.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return dst


def run_ecos_cli(ssp: Path, step: float, stop_time: float, work_dir: Path,
                 parameter_set: str = "scenario", timeout: float = 300.0
                 ) -> dict[str, np.ndarray]:
    """Run ``ecos simulate`` on ``ssp``; return the CSV columns (``instance::var`` names).

    Runs without ``LD_PRELOAD`` (removed from the environment if set): the pythonfmu FMUs'
    binary loads and starts libpython itself in a host without Python (docs/interop.md). The CLI
    stops one step short of ``--stopTime`` (0.5 s at 1 ms gives 499 steps), so it is
    given ``stop_time + step / 2`` to run the whole horizon. Raises ``RuntimeError`` with
    ecos's output if it fails.
    """
    exe = ecos_binary(work_dir)
    work_dir.mkdir(parents=True, exist_ok=True)
    local = work_dir / Path(ssp).name
    if Path(ssp).resolve() != local.resolve():
        shutil.copy2(ssp, local)
    env = {key: value for key, value in os.environ.items() if key != "LD_PRELOAD"}
    cmd = [str(exe), "simulate", "--path", str(local), "--stepSize", repr(step),
           "--stopTime", repr(stop_time + 0.5 * step), "--parameterSet", parameter_set,
           "-l", "warn"]
    proc = subprocess.run(cmd, cwd=work_dir, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)
    csv = local.with_suffix(".csv")
    if proc.returncode != 0 or not csv.is_file():
        raise RuntimeError(f"ecos failed (exit {proc.returncode}): {proc.stdout[-2000:]}"
                           f"{proc.stderr[-2000:]}")
    header = [h.strip() for h in csv.read_text().splitlines()[0].split(",")]
    data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    return {name.split("[")[0]: data[:, i] for i, name in enumerate(header)}


def run_ecos_inprocess(ssp: Path, step: float, n_steps: int, variables: Sequence[str],
                       parameter_set: str = "scenario",
                       zero_inputs: Sequence[str] = ()) -> np.ndarray:
    """Run ``ssp`` with ecospy in this process; return (n_steps + 1, len(variables)).

    Row 0 holds the values after initialisation, row k those after step k (full double
    precision, read through a post-step listener). ``variables`` are ``instance::name``.
    ``zero_inputs`` (``instance::name``) are set to 0.0 before the first step, which is
    how fmpy's SSP runner starts (used to show that this is its only difference).
    """
    from ecospy import EcosSimulation, SimulationListener

    out = np.empty((n_steps + 1, len(variables)))

    class Recorder(SimulationListener):
        def __init__(self, sim: EcosSimulation):
            self.sim = sim
            self.k = 0

        def post(self, info: object) -> None:
            self.k += 1
            get = self.sim.get_real
            row = out[self.k]
            for j, name in enumerate(variables):
                row[j] = get(name)

    sim = EcosSimulation(ssp_path=str(ssp), step_size=step)
    try:
        recorder = Recorder(sim)
        sim.add_listener("ehss_recorder", recorder)
        if not sim.init(parameter_set=parameter_set):
            raise RuntimeError("ecos: simulation init failed")
        for j, name in enumerate(variables):
            out[0, j] = sim.get_real(name)
        for name in zero_inputs:
            sim.set_real(name, 0.0)
        sim.step(n_steps)
        sim.terminate()
        if recorder.k != n_steps:
            raise RuntimeError(f"ecos ran {recorder.k} steps, expected {n_steps}")
    finally:
        sim.free()
    return out


def run_ecos_unrecorded(ssp: Path, step: float, n_steps: int,
                        parameter_set: str = "scenario") -> float:
    """Run ``ssp`` with ecospy without any listener; return the final ``plant::x``."""
    from ecospy import EcosSimulation

    sim = EcosSimulation(ssp_path=str(ssp), step_size=step)
    try:
        if not sim.init(parameter_set=parameter_set):
            raise RuntimeError("ecos: simulation init failed")
        sim.step(n_steps)
        x = sim.get_real("plant::x")
        sim.terminate()
    finally:
        sim.free()
    return x


@dataclass
class LibcosimRun:
    """What :func:`run_libcosim` measured: the recorded values (row k - 1 after step k: the
    time-series samples of step 0, after initialisation, are dropped by libcosimpy 0.0.6,
    which trims every sample whose step number is 0), the wall time of ``step(n)``
    alone [s], and libcosim's time points of the rows (integer nanoseconds, as its clock
    counts; empty when nothing was recorded)."""

    values: np.ndarray
    step_seconds: float
    time_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


def osp_base_step(ssp: Path) -> float | None:
    """The ``baseStepSize`` [s] of the package's libcosim algorithm annotation
    (``com.opensimulationplatform``, ``osp:FixedStepAlgorithm``), or None without one."""
    with zipfile.ZipFile(ssp) as zf:
        root = ET.fromstring(zf.read(SSD_FILE))
    path = (f"{q('ssd', 'DefaultExperiment')}/{q('ssd', 'Annotations')}/"
            f"{q('ssc', 'Annotation')}[@type='{OSP_ANNOTATION_TYPE}']/"
            f"{{{OSP_NS}}}Algorithm/{{{OSP_NS}}}FixedStepAlgorithm")
    algorithm = root.find(path)
    return None if algorithm is None else float(algorithm.get("baseStepSize", "nan"))


def run_libcosim(ssp: Path, step: float, n_steps: int, variables: Sequence[str],
                 record: bool = True, package_algorithm: bool = True) -> LibcosimRun:
    """Run ``ssp`` with libcosim (libcosimpy) in this process; ``variables`` are
    ``instance.name`` Reals. ``record`` False: only a last-value observer (the cost of the
    stepping alone); then ``values`` holds one row, the values after the last step.
    ``package_algorithm``: the algorithm the package's annotation names, when it has one
    at ``step`` (:func:`osp_base_step`); False, or without it: libcosim's fixed-step
    algorithm at ``step`` with its default thread pool."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    if package_algorithm and osp_base_step(ssp) == step:
        execution = CosimExecution.from_ssp_file(str(ssp))
    else:
        execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(step * 1e9))
    last = CosimObserver.create_last_value()
    execution.add_observer(last)
    refs = []
    for name in variables:
        instance, variable = name.split(".", 1)
        index = execution.slave_index_from_instance_name(instance)
        vr = next((v.reference for v in execution.slave_variables(index)
                   if v.name.decode() == variable), None)
        if vr is None:
            raise KeyError(f"libcosim: no variable {variable!r} in {instance!r}")
        refs.append((index, vr))
    series = None
    if record:
        series = CosimObserver.create_time_series(buffer_size=n_steps + 2)
        execution.add_observer(series)
        for index, vr in refs:
            series.start_time_series(index, vr, CosimVariableType.REAL)
    start = time.perf_counter()
    if not execution.step(n_steps):
        raise RuntimeError(f"libcosim: stepping {ssp} failed")
    seconds = time.perf_counter() - start
    time_ns = np.zeros(0, dtype=np.int64)
    if series is None:
        values = np.array([[last.last_real_values(i, [vr])[0] for i, vr in refs]])
    else:
        values = np.empty((n_steps, len(refs)))
        for j, (index, vr) in enumerate(refs):
            points, steps, samples = series.time_series_real_samples(index, vr, 1, n_steps)
            time_ns = np.array(points, dtype=np.int64)
            if list(steps) != list(range(1, n_steps + 1)):
                raise RuntimeError(f"libcosim returned the samples of steps {steps[:3]}.. "
                                   f"of {variables[j]}, expected 1 .. {n_steps}")
            values[:, j] = samples
    return LibcosimRun(values, seconds, time_ns)


def fmpy_parameter_set(ssp: Path) -> object:
    """The package's component parameter bindings as one fmpy ``ParameterSet``.

    fmpy's ``simulate_ssp`` ignores ``ParameterBindings``; it takes one parameter set whose
    names are ``component.variable``. This reads the package's own ``.ssv`` files with
    fmpy's reader and prefixes the names.
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(str(ssp))
    params = []
    for element in ssd.system.elements:
        for binding in element.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    value = p.value
                    if p.type == "Boolean":  # fmpy sets Booleans as value != 0.0
                        value = 1.0 if value in ("true", "1") else 0.0
                    params.append(Parameter(name=f"{element.name}.{p.name}", type=p.type,
                                            value=value, unit=p.unit))
    return ParameterSet(name="scenario", parameters=params)


def run_fmpy_ssp(ssp: Path, step: float, stop_time: float, parameters: bool = True
                 ) -> np.ndarray:
    """Run ``ssp`` with ``fmpy.ssp.simulation.simulate_ssp``: with the package's parameters
    as one parameter set (:func:`fmpy_parameter_set`), or, ``parameters=False``, plainly as
    a new user calls it, the FMUs on their start values."""
    from fmpy.ssp.simulation import simulate_ssp

    if not parameters:
        return simulate_ssp(str(ssp), stop_time=stop_time, step_size=step)
    return simulate_ssp(str(ssp), stop_time=stop_time, step_size=step,
                        parameter_set=fmpy_parameter_set(ssp))


def build_container(ssp: Path, step: float, work_dir: Path) -> Path:
    """The container FMU that ``fmucontainer -container PACKAGE.ssp:STEP`` builds from
    ``ssp`` in ``work_dir``; raises ``RuntimeError`` with its log if it fails."""
    work_dir.mkdir(parents=True, exist_ok=True)
    local = work_dir / Path(ssp).name
    if Path(ssp).resolve() != local.resolve():
        shutil.copy2(ssp, local)
    exe = Path(sys.executable).with_name("fmucontainer")
    cmd = [str(exe) if exe.is_file() else "fmucontainer", "-container",
           f"{local.name}:{step!r}", "-fmu-directory", str(work_dir)]
    proc = subprocess.run(cmd, cwd=work_dir, capture_output=True, text=True, timeout=300,
                          check=False)
    fmu = local.with_suffix(".fmu")
    if proc.returncode != 0 or not fmu.is_file():
        raise RuntimeError(f"fmucontainer failed (exit {proc.returncode}): "
                           f"{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
    return fmu


def run_container(fmu: Path, step: float, stop_time: float, variables: Sequence[str]
                  ) -> np.ndarray:
    """Simulate the container ``fmu`` with fmpy's ``simulate_fmu`` at ``step``; return
    (rows, len(variables)), row k at t_k (row 0 after initialisation)."""
    from fmpy import simulate_fmu

    result = simulate_fmu(str(fmu), stop_time=stop_time, step_size=step,
                          output_interval=step, output=list(variables))
    return np.column_stack([result[name] for name in variables])
