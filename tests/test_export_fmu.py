"""``ehss export-fmu``: copies of the plant and controller FMUs whose start values are a
scenario's, a preset's, a fit's or ``--set`` values.

The oracle of every copy is the values it was exported with: its modelDescription.xml
declares them, and the instance holds them after initialisation with nothing set, read
back through FMPy (linux64, the native and the pythonfmu copies) and through the project's
C host built with MinGW-w64 under Wine (the win64 binary of a native copy), where the
closed loop of the copies, run with no parameter set at all, also gives this project's
master's trajectory of the original FMUs with the scenario's values set.
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from orchestration.api import simulate
from orchestration.apps.export_fmu import (
    Values,
    export_fmu,
    fit_values,
    preset_values,
    read_back,
    scenario_values,
    with_sets,
)
from orchestration.apps.export_fmu.readback import check_in_child
from orchestration.apps.ssp.chost.host import build_host, run_host, system_file
from orchestration.apps.ssp.export import export_scenario
from orchestration.errors import UserInputError
from orchestration.resources import scenario_file
from orchestration.scenario import build_system, load_scenario

pytestmark = pytest.mark.integration

#: A PID loop with the tension spring and another start position: the law, the spring
#: and x0 all differ from the FMUs' own start values.
SPRING = ("paper_spring.toml", {"controller.algorithm": "pid", "stop_time": 0.5,
                                "acceptance": [], "plant.parameters.x0": 0.03})
#: The day SOURCE_DATE_EPOCH=1767225600 names (UTC).
EPOCH, DAY = "1767225600", "2026-01-01"


def spring_scenario(**fmus: Path):
    name, overrides = SPRING
    extra = {f"fmus.{key}": str(path) for key, path in fmus.items()}
    return load_scenario(scenario_file(name), {**overrides, **extra})


def starts(path: Path) -> dict[str, float | int]:
    """The declared start values of the parameters of the FMU ``path``."""
    return {v.name: (float(v.start) if v.type == "Real" else int(v.start))
            for v in read_model_description(str(path)).modelVariables
            if v.causality == "parameter"}


@pytest.fixture(scope="module")
def native_copies(tmp_path_factory: pytest.TempPathFactory, monkeypatch_module):
    """The native plant and controller copies of :data:`SPRING` (linux64 and win64), and
    the values they were exported with."""
    out = tmp_path_factory.mktemp("native-copies")
    scenario = spring_scenario()
    made = {}
    for half in ("plant", "controller"):
        values = scenario_values(half, scenario)
        made[half] = (export_fmu(values, out / f"Spring{half.title()}.fmu"), values)
    return made


@pytest.fixture(scope="module")
def monkeypatch_module():
    """SOURCE_DATE_EPOCH set for the module (the copies' date is then :data:`DAY`)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SOURCE_DATE_EPOCH", EPOCH)
        yield patch


def test_a_native_copy_declares_and_holds_the_scenario_values(native_copies,
                                                              native_plant_fmu_path: Path,
                                                              native_controller_fmu_path
                                                              ) -> None:
    originals = {"plant": native_plant_fmu_path, "controller": native_controller_fmu_path}
    for half, (done, values) in native_copies.items():
        declared = starts(done.path)
        held = read_back(done.path)  # FMPy: instantiate, initialise, get every parameter
        for name, value in values.values.items():
            assert declared[name] == value, (half, name)
            assert held[name] == (value, value), (half, name)
        assert set(held) == set(declared)
        original = read_model_description(str(originals[half]))
        assert done.guid == read_model_description(str(done.path)).guid != original.guid
        assert done.changed and all(starts(originals[half])[n] != v
                                    for n, v in done.changed.items())
    assert native_copies["controller"][0].changed["algorithm"] == 3  # pid
    assert native_copies["plant"][0].changed["k_spring"] == 1e4
    assert native_copies["plant"][0].changed["x0"] == 0.03


def test_a_native_copy_keeps_both_platforms_validates_and_says_where_it_came_from(
        native_copies) -> None:
    for half, (done, _values) in native_copies.items():
        identifier = done.model_identifier
        with zipfile.ZipFile(done.path) as zf:
            names = set(zf.namelist())
        assert {f"binaries/linux64/{identifier}.so",
                f"binaries/win64/{identifier}.dll"} <= names
        assert validate_fmu(str(done.path)) == []
        description = read_model_description(str(done.path)).description
        assert description == done.description
        assert "start values from scenario paper_spring (paper_spring.toml)" in description
        assert f"exported {DAY} with ehss-cosim" in description, half


def test_the_win64_binary_holds_the_values_under_wine(native_copies, wine: str,
                                                      native_source_fmu_path: Path,
                                                      native_plant_fmu_path: Path,
                                                      native_controller_fmu_path: Path,
                                                      tmp_path: Path) -> None:
    """The package of the spring scenario, run by the win64 C host with every parameter
    line dropped from its system file: the copies' binaries read back the scenario's
    values (recorded as columns), and the loop is the master's with the values set on
    the original FMUs."""
    scenario = spring_scenario(plant=native_plant_fmu_path,
                               controller=native_controller_fmu_path)
    ssp = export_scenario(scenario, tmp_path / "spring.ssp")
    system, _ = system_file(ssp, tmp_path / "win64", "win64")
    params = {}
    lines = []
    for line in system.read_text().splitlines():
        words = line.split()
        if words and words[0] in ("real", "integer") and words[1] in ("plant", "controller"):
            continue  # no parameter set: the FMUs run on their start values
        lines.append(line)
    for half in ("plant", "controller"):
        md = read_model_description(str(native_copies[half][0].path))
        for v in md.modelVariables:
            if v.causality == "parameter" and v.type == "Real":
                params[f"{half}.{v.name}"] = float(v.start)
                lines.append(f"record {half} {v.valueReference} {half}.{v.name}")
    system.write_text("\n".join(lines) + "\n")
    run = run_host(build_host("win64", tmp_path / "host"), system, tmp_path / "out.csv",
                   "win64")
    values = build_system(scenario)
    for column, start in params.items():
        half, name = column.split(".")
        assert np.all(run.column(column) == start), column
        if name in values.components[half].parameters:
            assert start == values.components[half].parameters[name], column
    master = simulate(scenario).frame
    dx = np.max(np.abs(run.column("plant.x") - master["plant.x"].to_numpy()))
    assert dx <= 1e-12
    assert np.ptp(run.column("plant.x")) > 1e-3


def test_pythonfmu_copies_hold_their_values(tmp_path: Path, monkeypatch) -> None:
    """The pythonfmu plant and controller copies: declared and held in a fresh process
    (FMPy's read back in a child, as the export checks), the setting rk4_core too."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", EPOCH)
    plant = export_fmu(with_sets(Values("plant", {}, ""), ["k_spring=5000.0", "rk4_core=1",
                                                           "seed=11"]),
                       tmp_path / "PyPlant.fmu", fmu="EhssPlant", check=False)
    controller = export_fmu(with_sets(preset_values("controller", "paper_pid"),
                                      ["Kp=12.5"]),
                            tmp_path / "PyPid.fmu", fmu="EhssController", check=False)
    assert plant.changed == {"k_spring": 5000.0, "rk4_core": 1, "seed": 11}
    assert controller.changed["Kp"] == 12.5 and controller.changed["algorithm"] == 3
    for done in (plant, controller):
        held = check_in_child(done.path)
        for name, value in done.changed.items():
            assert held[name] == (value, value)
        assert validate_fmu(str(done.path)) == []
        assert "--set" in done.description and DAY in done.description


def test_an_export_is_reproducible_and_its_guid_follows_the_values(tmp_path: Path,
                                                                   monkeypatch) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", EPOCH)
    one = with_sets(Values("controller", {}, ""), ["Kp=20.0"])
    two = with_sets(Values("controller", {}, ""), ["Kp=21.0"])
    a = export_fmu(one, tmp_path / "a.fmu", platforms=("linux64",), check=False)
    b = export_fmu(one, tmp_path / "b.fmu", platforms=("linux64",), check=False)
    c = export_fmu(two, tmp_path / "c.fmu", platforms=("linux64",), check=False)
    assert a.path.read_bytes() == b.path.read_bytes()
    assert a.guid == b.guid != c.guid


def test_a_plant_preset_and_a_fit_give_the_values(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", EPOCH)
    (tmp_path / "presets").mkdir()
    (tmp_path / "presets" / "rig.toml").write_text(
        'kind = "plant"\ndescription = "a rig"\nparameter_set = "realistic_valve"\n'
        '[parameters]\nbeta_e = 7.0e8\n')
    preset = preset_values("plant", "rig", tmp_path)
    assert preset.values["beta_e"] == 7.0e8 and preset.values["omega_v"] > 0.0  # the set's
    assert preset.origin == "plant preset rig (rig.toml)"
    (tmp_path / "fit_out").mkdir()  # ehss fit -o DIR writes DIR/NAME.toml
    (tmp_path / "fit_out" / "fitted.toml").write_text(
        (tmp_path / "presets" / "rig.toml").read_text())
    by_path = preset_values("plant", str(tmp_path / "fit_out" / "fitted.toml"))
    assert by_path.values == preset.values
    with pytest.raises(UserInputError, match="no preset file"):
        preset_values("plant", str(tmp_path / "nowhere.toml"))
    fit = tmp_path / "fit.json"
    fit.write_text(json.dumps({"parameters": {
        "Kv": {"value": 1.1e-3, "std": 1e-5, "low": 1e-4, "high": 1e-2, "initial": 1e-3},
        "F_c": {"value": 35.0, "std": 2.0, "low": 0.0, "high": 500.0, "initial": 20.0}},
        "rms": {"x": 1e-5}}))
    done = export_fmu(fit_values(fit), tmp_path / "Fitted.fmu", platforms=("linux64",))
    assert done.changed == {"Kv": 1.1e-3, "F_c": 35.0}
    assert done.read_back["Kv"] == (1.1e-3, 1.1e-3)
    assert "start values from fit fit.json" in done.description


def test_bad_values_are_refused_naming_where_they_came_from(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match=r"'Kvv' is not a parameter of EhssPlantNative"):
        export_fmu(with_sets(Values("plant", {}, ""), ["Kvv=1.0"]), tmp_path / "x.fmu")
    with pytest.raises(UserInputError, match=r"--set Kv=-1.0: the copy of EhssPlantNative "
                                             r"refuses these values: .*'Kv': must be >= 1e-9"):
        export_fmu(with_sets(Values("plant", {}, ""), ["Kv=-1.0"]), tmp_path / "x.fmu",
                   platforms=("linux64",))
    with pytest.raises(UserInputError, match=r"'rk4_core' is not a parameter of "
                                             r"EhssPlantNative"):
        export_fmu(with_sets(Values("plant", {}, ""), ["rk4_core=1"]), tmp_path / "x.fmu")
    with pytest.raises(UserInputError, match=r"--fmu EhssPlant: a plant FMU, but the values "
                                             r"are for the controller"):
        export_fmu(Values("controller", {}, ""), tmp_path / "x.fmu", fmu="EhssPlant")
    bad = tmp_path / "fit.json"
    bad.write_text(json.dumps({"parameters": {"Kv": {"value": "big"}}}))
    with pytest.raises(UserInputError, match=r"fit.json: key 'parameters.Kv.value': expected "
                                             r"a finite number, got 'big'"):
        fit_values(bad)
    with pytest.raises(UserInputError, match=r"no plant preset 'nope'"):
        preset_values("plant", "nope", tmp_path)
    assert not (tmp_path / "x.fmu").exists()


def test_the_command_line(tmp_path: Path) -> None:
    out = tmp_path / "MyPid.fmu"
    cmd = [sys.executable, "-m", "orchestration.cli", "export-fmu", "controller",
           "--preset", "paper_pid", "--set", "Kp=12.5", "-o", str(out),
           "--platforms", "linux64"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert f"wrote {out} (EhssControllerNative" in done.stdout
    assert "start values changed: Kp = 12.5, algorithm = 3" in done.stdout
    assert starts(out)["Kp"] == 12.5
    both = subprocess.run([*cmd[:5], "--preset", "paper_pid", "--scenario", "paper_spring",
                           "-o", str(out)], capture_output=True, text=True, check=False)
    assert both.returncode == 2 and "not allowed with argument" in both.stderr


def test_a_pythonfmu_copy_and_its_original_in_one_interpreter(tmp_path: Path,
                                                              controller_fmu_path: Path
                                                              ) -> None:
    """pythonfmu loads every FMU into the host's one interpreter, where a copy and its
    original share module names: each still holds its own declared values, whichever
    is loaded first (a fresh interpreter loads original, copy, original)."""
    copy = export_fmu(with_sets(Values("controller", {}, ""), ["Kp=33.0", "algorithm=3"]),
                      tmp_path / "Copy.fmu", fmu="EhssController", check=False).path
    script = ("import sys, json\n"
              "from orchestration.apps.export_fmu.readback import read_back, mismatches\n"
              "out = []\n"
              "for path in sys.argv[1:]:\n"
              "    held = read_back(path)\n"
              "    out.append([mismatches(held), held['Kp'][1], held['algorithm'][1]])\n"
              "print(json.dumps(out), flush=True)\n"
              "import os; os._exit(0)\n")
    done = subprocess.run([sys.executable, "-c", script, str(controller_fmu_path), str(copy),
                           str(controller_fmu_path)], capture_output=True, text=True,
                          check=False, timeout=300)
    line = [x for x in done.stdout.splitlines() if x.startswith("[")]
    assert line, done.stderr
    original, copied, again = json.loads(line[-1])
    assert copied == [[], 33.0, 3]
    assert original[0] == again[0] == [] and original[1:] == again[1:] != copied[1:]


def test_fmi3_copies_declare_and_hold_the_scenario_values(tmp_path: Path) -> None:
    """``--fmi 3``: copies of the FMI 3.0 twins, which declare the values and hold them after
    initialisation with nothing set (read back through fmpy's FMI 3.0 slave)."""
    scenario = spring_scenario()
    for half in ("plant", "controller"):
        values = scenario_values(half, scenario)
        done = export_fmu(values, tmp_path / f"Spring{half.title()}3.fmu", fmi=3,
                          platforms=("linux64",))
        md = read_model_description(str(done.path))
        assert md.fmiVersion == "3.0" and done.model_identifier.endswith("Native3")
        assert md.coSimulation.modelIdentifier == done.model_identifier
        assert validate_fmu(str(done.path)) == []
        declared = {v.name for v in md.modelVariables if v.causality == "parameter"}
        held = read_back(done.path)
        assert set(held) == declared
        for name, value in values.values.items():
            assert held[name] == (value, value), (half, name)
        assert done.changed  # the law, the spring, x0 differ from the twins' own starts
        if half == "controller":
            assert held["algorithm"] == (3, 3)  # pid, not the default law


def test_fmi3_is_refused_for_a_pythonfmu_fmu(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match=r"--fmi 3: EhssPlant \(pythonfmu\) has no FMI "
                                             r"3.0 twin"):
        export_fmu(Values("plant", {}, ""), tmp_path / "x.fmu", fmu="EhssPlant", fmi=3)
    assert not (tmp_path / "x.fmu").exists()
