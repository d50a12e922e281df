"""The ``ehss`` run/compare/validate/info commands on tiny FMUs: files, exit status, errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from orchestration.cli import main
from support.tiny_fmus import build_tiny_pair

SCENARIO = """
name = "tiny"
stop_time = 0.5
[controller]
algorithm = "asmc"
[controller.pid.parameters]
Kp = 80.0
[trajectory]
type = "smooth_step"
initial = 0.0
final = 0.01
start_time = 0.05
duration = 0.2
[[disturbance.force]]
type = "pulse"
value = 0.2
t_on = 0.3
duration = 0.05
[fmus]
plant = "{plant}"
controller = "{ctrl}"
[[acceptance]]
name = "settled"
signal = "controller.e"
after = 0.45
max_abs = {bound}
"""


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dest = tmp_path_factory.mktemp("tiny_cli")
    build_tiny_pair(dest, suffix="Cli")
    return dest


def scenario_file(tiny_dir: Path, bound: float = 1.0, name: str = "s.toml") -> Path:
    path = tiny_dir / name
    path.write_text(SCENARIO.format(plant="TinyPlantCli.fmu", ctrl="TinyPDCli.fmu",
                                    bound=bound))
    return path


def test_run_writes_every_result_file(tiny_dir, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(scenario_file(tiny_dir)), "-o", str(out)]) == 0
    assert "PASSED" in capsys.readouterr().out
    frame = pd.read_csv(out / "results.csv")
    assert frame.columns[0] == "time" and len(frame) == 501 and frame["time"].iloc[-1] == 0.5
    pd.testing.assert_frame_equal(frame, pd.read_parquet(out / "results.parquet"),
                                  check_exact=False, rtol=1e-11, check_dtype=False)
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("max_abs_e", "mean_abs_e", "rms_e", "max_abs_e_after_transient",
                "control_effort", "chattering", "acceptance"):
        assert key in metrics
    assert metrics["max_abs_e"] == pytest.approx(frame["controller.e"].abs().max())
    run = json.loads((out / "run.json").read_text())
    assert len(run["fmus"]["plant"]["sha256"]) == 64 and run["fmus"]["plant"]["guid"]
    assert run["versions"]["fmpy"] and run["wall_time_s"] > 0
    assert run["scenario"]["trajectory"]["type"] == "smooth_step"
    assert {p.name for p in out.glob("*.png")} >= {"tracking.png", "error.png",
                                                   "command.png"}


def test_failed_acceptance_exits_1_and_json_is_machine_readable(tiny_dir, tmp_path, capsys):
    path = scenario_file(tiny_dir, bound=1e-9, name="strict.toml")
    code = main(["run", str(path), "-o", str(tmp_path / "o"), "--json", "--no-plots"])
    assert code == 1
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["status"] == "rejected" and metrics["acceptance"][0]["passed"] is False


def test_set_override_changes_the_run(tiny_dir, tmp_path, capsys):
    path = scenario_file(tiny_dir)
    main(["run", str(path), "-o", str(tmp_path / "a"), "--json", "--no-plots"])
    base = json.loads(capsys.readouterr().out)
    # the acceptance window (t >= 0.45 s) lies outside a 0.25 s run: refused, named
    assert main(["run", str(path), "-o", str(tmp_path / "b"), "--json", "--no-plots",
                 "--set", "stop_time=0.25"]) == 2
    assert "key 'acceptance[0].after'" in capsys.readouterr().err
    main(["run", str(path), "-o", str(tmp_path / "b"), "--json", "--no-plots",
          "--set", "controller.asmc.parameters.Kp=5.0", "--set", "stop_time=0.25",
          "--set", "acceptance=[]"])
    changed = json.loads(capsys.readouterr().out)
    assert changed["rows"] == 251 and changed["max_abs_e"] != base["max_abs_e"]


def test_compare_writes_a_table_and_overlays(tiny_dir, tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare", str(scenario_file(tiny_dir)), "--controllers", "asmc,pid",
                 "-o", str(out)])
    assert code == 0
    table = pd.read_csv(out / "comparison.csv", index_col=0)
    assert list(table.index) == ["asmc", "pid"]
    # the pid table carries Kp = 80, so the laws differ even on the tiny PD
    assert table.loc["asmc", "max_abs_e"] != table.loc["pid", "max_abs_e"]
    assert (out / "asmc" / "results.csv").is_file() and (out / "compare_error.png").is_file()
    assert "max_abs_e" in capsys.readouterr().out


def test_compare_runs_every_law_of_the_registry_by_default_and_with_all(tiny_dir, tmp_path):
    from orchestration.scenario import CONTROLLER_ALGORITHMS

    for name, option in (("default", []), ("all", ["--controllers", "all"])):
        out = tmp_path / name
        assert main(["compare", str(scenario_file(tiny_dir)), *option, "-o", str(out),
                     "--quiet", "--no-plots"]) == 0
        table = pd.read_csv(out / "comparison.csv", index_col=0)
        assert list(table.index) == list(CONTROLLER_ALGORITHMS)


def test_compare_exits_1_and_names_every_law_that_failed_a_rule(tiny_dir, tmp_path,
                                                                 capsys):
    path = scenario_file(tiny_dir, bound=1e-12, name="strict.toml")
    code = main(["compare", str(path), "--controllers", "asmc,pid", "-o",
                 str(tmp_path / "cmp"), "--quiet", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 1
    assert "asmc: REJECTED: failed settled" in err and "pid: REJECTED: failed settled" in err


def test_a_rule_on_an_unrecorded_signal_records_it(tiny_dir, tmp_path, capsys):
    """[record] variables leaves the rule's signal out: it is recorded anyway, and judged."""
    path = scenario_file(tiny_dir, name="rec.toml")
    path.write_text(path.read_text() + '[record]\nvariables = ["plant.v"]\n')
    assert main(["run", str(path), "-o", str(tmp_path / "r"), "--json", "--no-plots"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["acceptance"][0]["passed"] and metrics["acceptance"][0]["value"]
    columns = pd.read_csv(tmp_path / "r" / "results.csv").columns
    assert {"plant.v", "controller.e"} <= set(columns) and "plant.x" not in columns


@pytest.mark.parametrize("argv, expected", [
    (["run", "{dir}/absent.toml"], "absent.toml: file not found"),
    (["run", "{dir}/s.toml", "--set", "stop_tim=1"], "did you mean 'stop_time'"),
    (["run", "{dir}/s.toml", "--set", "step=0.0007"], "does not divide stop_time"),
    (["run", "{dir}/s.toml", "--set", 'fmus.plant="gone.fmu"'], "gone.fmu not found"),
    (["run", "{dir}/s.toml", "--set", 'fmus.plant_name_map.u="cmd"'],
     "has no variable 'u' (mapped to 'cmd')"),
    (["run", "{dir}/s.txt"], "expected a file ending in"),
    (["compare", "{dir}/s.toml", "--controllers", "asmc,lqr"], "--controllers"),
    (["compare", "{dir}/s.toml", "--controllers", "pid,pid"], "expected distinct laws"),
    (["info", "{dir}/absent.fmu"], "absent.fmu not found"),
    (["validate", "{dir}/absent.fmu"], "absent.fmu: FMU file not found"),
])
def test_bad_input_is_one_line_and_exit_2(tiny_dir, capsys, argv, expected):
    scenario_file(tiny_dir)
    argv = [a.replace("{dir}", str(tiny_dir)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_input_from_the_console_script_has_no_traceback(tiny_dir, tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = [\n")
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "run", str(broken)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "malformed TOML" in proc.stderr and "Traceback" not in proc.stderr


def test_numerical_failure_writes_rows_and_exits_1(tiny_dir, tmp_path, capsys):
    out = tmp_path / "fail"
    code = main(["run", str(scenario_file(tiny_dir)), "-o", str(out), "--no-plots",
                 "--set", "plant.parameters.fail_at=0.2"])
    assert code == 1
    assert "FAILED" in capsys.readouterr().out
    frame = pd.read_csv(out / "results.csv")
    assert frame["time"].iloc[-1] == 0.2
    assert json.loads((out / "run.json").read_text())["status"] == "failed"


def test_info_and_validate(tiny_dir, capsys):
    assert main(["info", str(tiny_dir / "TinyPlantCli.fmu")]) == 0
    out = capsys.readouterr().out
    assert "x_meas" in out and "output" in out and "causality" in out
    assert main(["info", "--json", str(tiny_dir / "TinyPlantCli.fmu")]) == 0
    names = [v["name"] for v in json.loads(capsys.readouterr().out)["variables"]]
    assert "F_ext" in names
    assert main(["validate", str(tiny_dir / "TinyPlantCli.fmu")]) == 0
    assert "OK" in capsys.readouterr().out


def test_realtime_flag_paces_and_reports(tiny_dir, tmp_path, capsys):
    import time

    start = time.perf_counter()
    code = main(["run", str(scenario_file(tiny_dir)), "-o", str(tmp_path / "rt"),
                 "--no-plots", "--realtime", "4"])
    wall = time.perf_counter() - start
    assert code == 0 and wall >= 0.5 / 4 * 0.95
    printed = re.search(r"realtime x4: (\d+) overruns", capsys.readouterr().out)
    assert printed is not None
    run = json.loads((tmp_path / "rt" / "run.json").read_text())
    assert run["realtime"]["factor"] == 4.0
    # the overruns printed are those of run.json, a count of the run's 500 steps
    overruns = run["realtime"]["overruns"]
    assert isinstance(overruns, int) and overruns == int(printed.group(1))
    assert 0 <= overruns <= 500
    # paced: the loop ran no faster than 4 times real time
    assert run["realtime_factor"] <= 4.0 * 1.05
