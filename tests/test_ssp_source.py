"""The scenario source: the plain signal table and the generated EhssSource FMU."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from orchestration.apps.ssp.source_table import SignalTable
from support.fmpy_slave import initialised_slave


def make_table(n: int = 201, h: float = 1e-3) -> SignalTable:
    t = [k * h for k in range(n)]
    return SignalTable(0.0, h, {
        "x_ref": [0.035 + 0.025 * math.sin(math.pi * s / 2) for s in t],
        "F_ext": [0.0 if s < 0.1005 else 50.0 for s in t]},
        units={"x_ref": "m", "F_ext": "N"}, descriptions={"x_ref": "desired position"})


def test_grid_points_are_exact_under_accumulated_time():
    table = make_table()
    t_acc = 0.0
    for k in range(table.n_rows):
        assert table.values_at(t_acc) == [table.columns["x_ref"][k], table.columns["F_ext"][k]]
        t_acc += 1e-3  # drifts from k h by a few ulps, as ecos and fmpy's runner do


def test_between_points_interpolates_and_ends_hold():
    table = make_table()
    col = table.columns["x_ref"]
    mid = table.values_at(0.0105)[0]
    assert mid == pytest.approx(0.5 * (col[10] + col[11]), rel=1e-12)
    assert table.values_at(-1.0)[0] == col[0]
    assert table.values_at(5.0)[0] == col[-1]


def test_json_round_trip_is_exact():
    table = make_table()
    back = SignalTable.from_json_dict(json.loads(json.dumps(table.to_json_dict())))
    assert back.columns == table.columns and back.h == table.h and back.units == table.units


@pytest.mark.parametrize("kwargs, message", [
    ({"h": 0.0}, "positive"),
    ({"columns": {"a": [1.0], "b": [1.0, 2.0]}}, "different lengths"),
    ({"columns": {"a": []}}, "at least one row"),
])
def test_bad_tables_are_rejected(kwargs, message):
    args = {"t0": 0.0, "h": 1e-3, "columns": {"a": [1.0]}} | kwargs
    with pytest.raises(ValueError, match=message):
        SignalTable(**args)


@pytest.fixture(scope="module")
def source_fmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from orchestration.apps.ssp.source_fmu import build_source_fmu

    return build_source_fmu(make_table(), tmp_path_factory.mktemp("source"))


def test_source_fmu_is_valid_for_fmpy_and_fmutool(source_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(source_fmu)) == []
    md = read_model_description(str(source_fmu))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units == {"x_ref": "m", "F_ext": "N"}
    fmutool = Path(sys.executable).parent / "fmutool"
    proc = subprocess.run([str(fmutool), "-input", str(source_fmu), "-check"],
                          capture_output=True, text=True, check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "compliant with FMI-2.0" in out and "No semantic error" in out, out


def test_source_fmu_plays_the_table_back(source_fmu, tmp_path):
    table = make_table()
    md, fmu, unzip = initialised_slave(str(source_fmu), "src", str(tmp_path / "u"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    got = [fmu.getReal([vr["x_ref"], vr["F_ext"]])]
    t = 0.0
    for _ in range(table.n_rows - 1):
        fmu.doStep(t, 1e-3)
        t += 1e-3
        got.append(fmu.getReal([vr["x_ref"], vr["F_ext"]]))
    state = fmu.getFMUstate()
    fmu.doStep(t, 1e-3)
    fmu.setFMUstate(state)
    after_restore = fmu.getReal([vr["x_ref"]])[0]
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzip, ignore_errors=True)
    assert [g[0] for g in got] == table.columns["x_ref"]
    assert [g[1] for g in got] == table.columns["F_ext"]
    assert after_restore == table.columns["x_ref"][-1]
