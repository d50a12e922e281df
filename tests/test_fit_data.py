"""``ehss fit`` refuses bad measured data with one line naming the file, the row and the
column, and bad parameters with one line naming the option or the scenario key, before
anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestration.apps.fit import run_fit
from orchestration.apps.fit.data import read_measured
from orchestration.apps.fit.experiment import split_spec
from orchestration.cli.main import main
from orchestration.errors import UserInputError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "fit_example"
SCENARIO = EXAMPLE / "multisine.toml"
GOOD = "time,u,x\n0,0,0.052\n0.001,0.1,0.052\n0.002,0.2,0.0521\n"


def refusal(tmp_path: Path, text: str) -> str:
    path = tmp_path / "m.csv"
    path.write_text(text)
    with pytest.raises(UserInputError) as info:
        read_measured(path, 0.001, 10.0, "exp.toml")
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    return message.removeprefix(f"{path}: ")


def test_good_data_are_read_on_the_grid(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_text("time,u,x,p1\n0,0,0.05,1e6\n0.002,0.5,0.051,1.1e6\n0.005,1,0.052,1.2e6\n")
    data = read_measured(path, 0.001, 10.0, "exp.toml")
    assert data.rows.tolist() == [0, 2, 5]
    assert data.fitted == ("x", "p1")
    assert data.signals["u"].tolist() == [0.0, 0.5, 1.0]


@pytest.mark.parametrize(("text", "expected"), [
    ("time,u,x,q\n0,0,0\n0.001,0,0\n", "row 1, column 'q': unknown column"),
    ("time,u\n0,0\n0.001,0\n", "row 1, column 'x': missing"),
    ("time,u,x,x\n0,0,0,0\n0.001,0,0,0\n", "row 1, column 'x': given twice"),
    ("time,u,x\n0,0,0\n0.002,0,0\n0.002,0,0\n", "row 4, column 'time': 0.002 s is not after"),
    ("time,u,x\n0,0,0\n0.002,0,0\n0.001,0,0\n", "row 4, column 'time': 0.001 s is not after"),
    ("time,u,x\n0,0,0\n0.0015,0,0\n", "row 3, column 'time': 0.0015 s is not on the grid"),
    ("time,u,x\n0,0,0\n0.001,nan,0\n", "row 3, column 'u': 'nan' is not a finite number"),
    ("time,u,x\n0,0,0\n0.001,0,inf\n", "row 3, column 'x': 'inf' is not a finite number"),
    ("time,u,x\n0,0,0\n0.001,0,\n", "row 3, column 'x': '' is not a finite number"),
    ("time,u,x\n0,0,0\n0.001,0,abc\n", "row 3, column 'x': 'abc' is not a finite number"),
    ("time,u,x\n-0.001,0,0\n0.001,0,0\n", "row 2, column 'time': -0.001 s is before the start"),
    ("time,u,x\n0,0,0\n10.001,0,0\n", "row 3, column 'time': 10.001 s is after the end"),
    ("time,u,x\n0,0,0\n", "row 3: expected at least 2 data rows, got 1"),
])
def test_bad_data_name_the_file_row_and_column(tmp_path: Path, text: str,
                                                expected: str) -> None:
    assert refusal(tmp_path, text).startswith(expected)


def test_a_missing_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(UserInputError, match="no such file"):
        read_measured(tmp_path / "none.csv", 0.001, 1.0, "exp.toml")


def test_split_spec_reads_scenario_and_data() -> None:
    assert split_spec("a/b.toml:c/d.csv") == (Path("a/b.toml"), Path("c/d.csv"))
    assert split_spec("d.csv") == (None, Path("d.csv"))


def data_file(tmp_path: Path) -> Path:
    path = tmp_path / "m.csv"
    path.write_text(GOOD)
    return path


@pytest.mark.parametrize(("names", "expected"), [
    (["nope"], "--parameters: 'nope' is not a Real plant parameter"),
    (["Kv", "Kv"], "--parameters: 'Kv' is given twice"),
    ([], "--parameters: expected at least one plant parameter"),
])
def test_bad_parameter_names_are_refused(tmp_path: Path, names: list[str],
                                         expected: str) -> None:
    with pytest.raises(UserInputError) as info:
        run_fit([(SCENARIO, data_file(tmp_path))], names, tmp_path / "out")
    assert str(info.value).startswith(expected)
    assert not (tmp_path / "out").exists()


def test_an_initial_guess_outside_its_table_bound_is_refused(tmp_path: Path) -> None:
    # without a parameter set the scenario keeps the value to the FMU; the fit checks it
    # against the variable table's bound before any run
    scenario = tmp_path / "exp.toml"
    scenario.write_text(SCENARIO.read_text().replace('parameter_set = "realistic_valve"',
                                                     "[plant.parameters]\nB = -5.0"))
    with pytest.raises(UserInputError) as info:
        run_fit([(scenario, data_file(tmp_path))], ["B"], tmp_path / "out")
    assert str(info.value) == (f"{scenario}: key 'plant.parameters.B': the initial value -5.0 "
                               f"N.s/m violates the bound B >= 0.0 of the plant's variable "
                               f"table")


def test_the_cli_reports_bad_data_in_one_line(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "m.csv"
    path.write_text("time,u,x\n0,0,0\n0.001,0,nan\n")
    status = main(["fit", str(SCENARIO), "--data", str(path), "--parameters", "Kv",
                   "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert err == (f"ehss fit: error: {path}: row 3, column 'x': 'nan' is not a finite "
                   f"number")
