"""The FMI 3.0 twins of the native FMUs (fmu_common/fmi3.py, fmu_common/c/fmi3_functions.c):
valid FMI 3.0, the interface of their FMI 2.0 twin, and the same results bit for bit.

- fmpy's validation finds no problem, and the archive is laid out as FMI 3.0 says
  (binaries under the platform tuples, the sources in ``sources/buildDescription.xml``);
- every variable is the FMI 2.0 twin's (name, value reference, causality, variability,
  unit, start, min, max), Real as Float64 and Integer as Int32, plus the independent
  variable ``time`` and, with Model Exchange (the plant), the event indicators;
- the master runs the FMI 3.0 pair (fmpy's FMI 3.0 slave, orchestration/master/fmi3.py) and
  a closed-loop paper run equals the FMI 2.0 pair's bit for bit, in the C step loop and in
  the Python one;
- the FMI 3.0 source plays back a scenario's table as the FMI 2.0 one does.
"""

from __future__ import annotations

import subprocess
import sys
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmu_common.fmi3 import FMI3_TYPES, TIME_VALUE_REFERENCE, event_indicator_vr
from orchestration.api import simulate
from orchestration.resources import scenario_file

PAIRS = {"plant": ("native_plant_fmu_path", "native_plant3_fmu_path"),
         "controller": ("native_controller_fmu_path", "native_controller3_fmu_path"),
         "source": ("native_source_fmu_path", "native_source3_fmu_path")}


@pytest.fixture(params=sorted(PAIRS))
def twins(request: pytest.FixtureRequest) -> tuple[Path, Path]:
    """(the FMI 2.0 FMU, its FMI 3.0 twin), built from the current sources."""
    two, three = PAIRS[request.param]
    return request.getfixturevalue(two), request.getfixturevalue(three)


@pytest.mark.integration
def test_fmpy_validate_is_clean(twins: tuple[Path, Path]) -> None:
    assert validate_fmu(str(twins[1])) == []


@pytest.mark.integration
def test_archive_is_laid_out_as_fmi3_says(twins: tuple[Path, Path]) -> None:
    md = read_model_description(str(twins[1]))
    identifier = md.coSimulation.modelIdentifier
    assert md.fmiVersion == "3.0"
    assert identifier == read_model_description(str(twins[0])).coSimulation.modelIdentifier + "3"
    with zipfile.ZipFile(twins[1]) as archive:
        names = set(archive.namelist())
        build = archive.read("sources/buildDescription.xml").decode()
    assert {f"binaries/x86_64-linux/{identifier}.so",
            f"binaries/x86_64-windows/{identifier}.dll"} <= names
    assert not any(n.startswith(("binaries/linux64", "binaries/win64")) for n in names)
    c_files = sorted(n.split("/", 1)[1] for n in names
                     if n.startswith("sources/") and n.endswith(".c"))
    assert "fmi3_functions.c" in c_files and "fmi2_functions.c" not in c_files
    for name in c_files:
        assert f'<SourceFile name="{name}" />' in build


@pytest.mark.integration
def test_variables_are_the_fmi2_twins(twins: tuple[Path, Path]) -> None:
    two = read_model_description(str(twins[0]))
    three = read_model_description(str(twins[1]))
    time = [v for v in three.modelVariables if v.causality == "independent"]
    assert [(v.name, v.valueReference, v.type, v.unit) for v in time] == \
        [("time", TIME_VALUE_REFERENCE, "Float64", "s")]

    def row(v: object, vtype: str) -> tuple:
        return (v.name, v.valueReference, vtype, v.causality, v.variability, v.initial,
                v.unit, v.start, v.min, v.max, v.description)

    indicators = {event_indicator_vr(i) for i in range(two.numberOfEventIndicators)}
    assert [row(v, FMI3_TYPES[v.type]) for v in two.modelVariables] == \
        [row(v, v.type) for v in three.modelVariables
         if v.causality != "independent" and v.valueReference not in indicators]
    assert {e.variable.valueReference for e in three.eventIndicators} == indicators
    assert three.numberOfContinuousStates == two.numberOfContinuousStates
    assert (three.modelExchange is None) == (two.modelExchange is None)
    assert [u.variable.valueReference for u in three.outputs] == \
        [u.variable.valueReference for u in two.outputs]
    assert two.defaultExperiment.stopTime == three.defaultExperiment.stopTime


def _run(plant: Path, controller: Path, scenario: str, law: str) -> np.ndarray:
    result = simulate(scenario_file(f"{scenario}.toml"),
                      overrides={"fmus.plant": str(plant), "fmus.controller": str(controller),
                                 "controller.algorithm": law})
    assert result.status in ("passed", "completed", "rejected"), result.message
    return result.frame


@pytest.mark.integration
@pytest.mark.parametrize(("scenario", "law"), [("paper_no_load", "asmc"),
                                               ("paper_spring", "pid")])
def test_closed_loop_equals_the_fmi2_pair_bit_for_bit(
        scenario: str, law: str, native_plant_fmu_path: Path, native_controller_fmu_path: Path,
        native_plant3_fmu_path: Path, native_controller3_fmu_path: Path) -> None:
    fmi2 = _run(native_plant_fmu_path, native_controller_fmu_path, scenario, law)
    fmi3 = _run(native_plant3_fmu_path, native_controller3_fmu_path, scenario, law)
    assert list(fmi3.columns) == list(fmi2.columns)
    assert len(fmi2) == 16001 if scenario == "paper_no_load" else len(fmi2) > 1000
    assert np.array_equal(fmi3.to_numpy(), fmi2.to_numpy())
    assert np.ptp(fmi2["plant.x"].to_numpy()) > 0.04  # the piston tracked the sinusoid


@pytest.mark.integration
def test_python_loop_steps_the_fmi3_pair_alike(monkeypatch: pytest.MonkeyPatch,
                                               native_plant3_fmu_path: Path,
                                               native_controller3_fmu_path: Path) -> None:
    overrides = {"fmus.plant": str(native_plant3_fmu_path),
                 "fmus.controller": str(native_controller3_fmu_path), "stop_time": 0.5,
                 "acceptance": []}
    c_loop = simulate(scenario_file("paper_no_load.toml"), overrides=overrides)
    monkeypatch.setenv("EHSS_STEPPER", "python")
    python_loop = simulate(scenario_file("paper_no_load.toml"), overrides=overrides)
    assert c_loop.status == python_loop.status == "completed", python_loop.message
    assert np.array_equal(c_loop.frame.to_numpy(), python_loop.frame.to_numpy())


@pytest.mark.integration
def test_without_a_c_compiler_fmpy_steps_the_fmi3_pair_alike_and_says_so(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path, native_plant3_fmu_path: Path,
        native_controller3_fmu_path: Path) -> None:
    from orchestration.master import c_build, fmi3, native_loop

    overrides = {"fmus.plant": str(native_plant3_fmu_path),
                 "fmus.controller": str(native_controller3_fmu_path), "stop_time": 0.5,
                 "acceptance": []}
    monkeypatch.delenv("EHSS_STEPPER", raising=False)
    with_compiler = simulate(scenario_file("paper_no_load.toml"), overrides=overrides)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # nothing compiled yet
    cc = (c_build.sysconfig.get_config_var("CC") or "cc").split()[0]
    assert "/" not in cc  # found on PATH: a PATH without it is a machine without it
    (tmp_path / "bin").mkdir()
    monkeypatch.setenv("PATH", str(tmp_path / "bin"))  # here and in the probe's child
    monkeypatch.setattr(fmi3, "_LIBRARY", [])
    monkeypatch.setattr(fmi3, "_UNAVAILABLE", [])
    monkeypatch.setattr(native_loop, "_loaded", None)
    monkeypatch.setattr(native_loop, "_unavailable", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        without = simulate(scenario_file("paper_no_load.toml"), overrides=overrides)
        again = simulate(scenario_file("paper_no_load.toml"), overrides=overrides)
    said = [str(w.message) for w in caught if "FMI 3.0 call adapter" in str(w.message)]
    assert len(said) == 1 and repr(cc) in said[0] and "FMU3Slave" in said[0]
    assert with_compiler.status == without.status == again.status == "completed"
    assert np.array_equal(with_compiler.frame.to_numpy(), without.frame.to_numpy())
    assert np.array_equal(without.frame.to_numpy(), again.frame.to_numpy())
    assert not fmi3._LIBRARY  # the adapter was never built: the Python functions stepped


def _ehss(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestration.cli", *args], cwd=cwd,
                          capture_output=True, text=True, check=False)


@pytest.mark.integration
def test_export_ssp_fmi3_packs_the_twins_and_runs_in_ehss_run(tmp_path: Path) -> None:
    """``ehss export-ssp --fmi 3`` packs the FMI 3.0 twins (from fmus/); ``ehss run`` of the
    package gives the FMI 2.0 package's results bit for bit."""
    frames = {}
    for fmi in ("2", "3"):
        ssp = tmp_path / f"loop{fmi}.ssp"
        done = _ehss("export-ssp", "paper_no_load", "-o", str(ssp), "--fmi", fmi,
                     "--set", "stop_time=2.0", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        with zipfile.ZipFile(ssp) as archive:
            fmus = sorted(n for n in archive.namelist() if n.endswith(".fmu"))
        suffix = "3" if fmi == "3" else ""
        assert fmus == [f"resources/EhssControllerNative{suffix}.fmu",
                        f"resources/EhssPlantNative{suffix}.fmu",
                        f"resources/EhssSourceNative{suffix}.fmu"]
        done = _ehss("run", str(ssp), "-o", str(tmp_path / f"out{fmi}"), "--no-plots",
                     "--quiet", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        frames[fmi] = pd.read_parquet(tmp_path / f"out{fmi}" / "results.parquet")
    assert list(frames["3"].columns) == list(frames["2"].columns)
    assert len(frames["3"]) == 2001
    assert np.array_equal(frames["3"].to_numpy(), frames["2"].to_numpy())


@pytest.mark.integration
def test_export_ssp_fmi3_refuses_an_fmu_without_a_twin(tmp_path: Path) -> None:
    done = _ehss("export-ssp", "paper_no_load", "-o", str(tmp_path / "x.ssp"), "--fmi", "3",
                 "--fmus", "scenario", cwd=tmp_path)
    assert done.returncode == 2
    assert "only the native FMUs have FMI 3.0 twins" in done.stderr


@pytest.mark.integration
@pytest.mark.parametrize("stepper", ["c", "python"])
def test_a_refused_step_of_an_fmi3_fmu_is_named_in_fmi3_words(
        stepper: str, native_plant3_fmu_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An infinite input makes the FMI 3.0 plant refuse its step: the run stops with
    fmi3DoStep, fmi3Error and the FMU's reason, in both step loops."""
    from orchestration.master.actions import SampledInputs
    from orchestration.master.algorithm import time_grid
    from orchestration.master.execution import Runner, run_steps
    from orchestration.master.fmi import SimulationError
    from orchestration.master.system import Component, SystemStructure

    if stepper == "python":
        monkeypatch.setenv("EHSS_STEPPER", "python")
    system = SystemStructure()
    system.add_component(Component("plant", native_plant3_fmu_path))
    times = time_grid(10, 1, 1000)
    inputs = [SampledInputs("plant", ["u", "F_ext"], np.zeros((11, 2)))]
    with Runner(system) as runner:
        _, comps, record = runner.prepare(system, inputs, times)
        record[3, 0] = np.inf  # u of the step from t_3 (inf: the NaN check stays out)
        with pytest.raises(SimulationError) as failure:
            run_steps(comps, record, times, 1e-3)
    text = str(failure.value)
    assert text.startswith("plant: fmi3DoStep returned fmi3Error at t = 0.003 s: ")
    assert "non-finite u = inf" in text
    assert failure.value.rows == 4
