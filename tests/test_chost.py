"""The project's C host (orchestration/apps/ssp/chost) runs the SSP package that ``ehss
export-ssp`` writes by default - the native twins EhssControllerNative, EhssPlantNative and
EhssSourceNative of the scenario's pythonfmu FMUs - on linux64 and, under Wine, on win64,
and gives this project's master's trajectory of the same native pair: within 1e-12 m, and
in fact bit for bit, on the paper scenario for its full stop time (16 s) and on a case with
friction, sensor noise, the spring and the pressure estimator (tanh, log, sin, cos: the
portable maths of fmu_common/c/ehss_math.h). That is what a user with Windows and no Python
gets from the package."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import simulate
from orchestration.apps.ssp.chost.host import HostRun, build_host, run_host, system_file
from orchestration.apps.ssp.export import export_scenario, native_scenario
from orchestration.resources import scenario_file
from orchestration.scenario import load_scenario

#: The two cases: scenario file and overrides.
CASES = {
    "paper_no_load": ("paper_no_load.toml", {}),
    "friction_noise": ("paper_spring.toml", {
        "stop_time": 4.0, "plant.parameters.F_c": 40.0, "plant.parameters.v_c": 5e-3,
        "sensors.x_noise": 2e-6, "sensors.p_noise": 2e4, "sensors.seed": 7,
        "controller.parameters.estimator": 2}),
}


@pytest.fixture(scope="module")
def runs(plant_fmu_path: Path, controller_fmu_path: Path, native_plant_fmu_path: Path,
         native_controller_fmu_path: Path, native_source_fmu_path: Path, wine: str,
         tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, object]]:
    """Per case: the package (exported as ``ehss export-ssp`` does by default, from the
    scenario with the pythonfmu FMUs built from the sources: their native twins beside
    them go in), the master's frame of the scenario the package holds, and the host's run
    on each platform."""
    work = tmp_path_factory.mktemp("chost")
    hosts = {platform: build_host(platform, work / platform) for platform in
             ("linux64", "win64")}
    out: dict[str, dict[str, object]] = {}
    for case, (name, changes) in CASES.items():
        scenario = load_scenario(scenario_file(name), {
            **changes, "fmus.plant": str(plant_fmu_path),
            "fmus.controller": str(controller_fmu_path)})
        ssp = export_scenario(scenario, work / f"{case}.ssp")
        packaged = native_scenario(scenario)
        assert (packaged.plant_fmu, packaged.controller_fmu) == (native_plant_fmu_path,
                                                                 native_controller_fmu_path)
        result = {"ssp": ssp, "master": simulate(packaged).frame}
        for platform, exe in hosts.items():
            system, _ = system_file(ssp, work / case / platform, platform)
            result[platform] = run_host(exe, system, work / case / platform / "out.csv",
                                        platform)
        out[case] = result
    return out


def test_the_paper_case_runs_the_shipped_scenario_to_its_stop_time(runs) -> None:
    shipped = load_scenario(scenario_file("paper_no_load.toml"))
    assert shipped.stop_time == 16.0
    for platform in ("linux64", "win64"):
        time = runs["paper_no_load"][platform].column("time")
        assert len(time) == 16001 and time[-1] == shipped.stop_time


def test_the_package_holds_only_the_native_fmus(runs, native_source_fmu_path: Path) -> None:
    for case in CASES:
        with zipfile.ZipFile(runs[case]["ssp"]) as zf:
            fmus = {n for n in zf.namelist() if n.endswith(".fmu")}
        assert fmus == {"resources/EhssPlantNative.fmu", "resources/EhssControllerNative.fmu",
                        f"resources/{native_source_fmu_path.name}"}


def common(frame, run: HostRun) -> tuple[list[str], np.ndarray, np.ndarray]:
    names = [c for c in frame.columns if c in run.columns]
    return names, frame[names].to_numpy(), np.column_stack([run.column(c) for c in names])


@pytest.mark.parametrize("platform", ["linux64", "win64"])
@pytest.mark.parametrize("case", list(CASES))
def test_host_gives_the_masters_trajectory(runs, case: str, platform: str) -> None:
    frame, run = runs[case]["master"], runs[case][platform]
    names, ours, theirs = common(frame, run)
    assert {"time", "plant.x", "plant.v", "plant.p1", "controller.u", "controller.e",
            "plant.x_meas", "plant.p1_meas"} <= set(names)
    assert len(ours) == len(theirs) == len(frame)
    dx = np.max(np.abs(frame["plant.x"].to_numpy() - run.column("plant.x")))
    assert dx <= 1e-12
    assert np.array_equal(ours, theirs), [n for j, n in enumerate(names)
                                          if not np.array_equal(ours[:, j], theirs[:, j])]


@pytest.mark.parametrize("case", list(CASES))
def test_win64_under_wine_equals_linux64_bit_for_bit(runs, case: str) -> None:
    linux, win = runs[case]["linux64"], runs[case]["win64"]
    assert win.columns == linux.columns
    assert np.array_equal(win.values, linux.values)
    hash_line = [line for line in linux.stdout.splitlines() if "hash" in line]
    assert hash_line and hash_line == [line for line in win.stdout.splitlines()
                                       if "hash" in line]
    assert "ehss_host win64" in win.stdout and "ehss_host linux64" in linux.stdout


def test_the_noisy_case_exercises_friction_and_noise(runs) -> None:
    """The second case is not the paper case: friction acts and the measurements are
    noisy (their difference to the true values is not a quantisation step)."""
    frame = runs["friction_noise"]["master"]
    noise = frame["plant.x_meas"].to_numpy() - frame["plant.x"].to_numpy()
    assert np.std(noise) > 1e-6
    assert np.std(frame["plant.p1_meas"].to_numpy() - frame["plant.p1"].to_numpy()) > 1e4


def test_a_refused_call_inside_the_step_loop_ends_the_run(
        plant_fmu_path: Path, controller_fmu_path: Path, native_plant_fmu_path: Path,
        native_controller_fmu_path: Path, native_source_fmu_path: Path,
        tmp_path: Path) -> None:
    """The host steps with the master's C loop (loop.c): a status worse than fmi2Warning
    in a step ends the run at that step with the component and the call named, the FMU's
    reason on stderr and exit status 1. Here the controller's u is also connected to a
    fixed parameter of the plant, which fmi2SetReal refuses in step mode."""
    scenario = load_scenario(scenario_file("paper_no_load.toml"), {
        "stop_time": 0.01, "acceptance": [], "fmus.plant": str(plant_fmu_path),
        "fmus.controller": str(controller_fmu_path)})
    ssp = export_scenario(scenario, tmp_path / "case.ssp")
    exe = build_host("linux64", tmp_path / "host")
    system, _ = system_file(ssp, tmp_path / "case")
    lines = system.read_text(encoding="utf-8").splitlines()
    u = next(line for line in lines if line.startswith("connect") and "# u -> u" in line)
    parameter = next(line for line in lines if line.startswith("real plant "))
    fields = u.split()
    lines = [("steps 5" if line.startswith("steps ") else line) for line in lines]
    lines.append(f"connect {fields[1]} {fields[2]} plant {parameter.split()[2]}")
    system.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(RuntimeError) as refused:
        run_host(exe, system, tmp_path / "out.csv")
    assert "exited 1" in str(refused.value)
    assert "plant: fmi2SetReal failed (status 3)" in str(refused.value)
    assert "cannot be set in state StepComplete" in str(refused.value)
    rows = (tmp_path / "out.csv").read_text(encoding="utf-8").splitlines()
    assert len(rows) == 2  # the header and row 0: no step completed
