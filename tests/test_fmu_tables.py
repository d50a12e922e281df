"""The variable tables (plant_fmu/variables.toml, controller_fmu/variables.toml) are the one
definition: the committed generated files equal a fresh generation, the parameter classes
equal the tables, the defaults that are derived elsewhere equal their derivations, and the
reader names the file, the row and the column of a malformed table."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import pytest

import controller_fmu.build as controller_build
import plant_fmu.build as plant_build
from controller_fmu.config import ControllerConfig
from controller_fmu.laws import ESTIMATORS, LAW_CODES, LAWS
from controller_fmu.nominal import (
    PAPER_HYDRAULICS,
    default_estimate_settings,
    nominal_model_parameters,
)
from fmu_common.docs_tables import replace_generated
from fmu_common.slave_support import ERROR_INTERNAL
from fmu_common.variables import TableError, load_table, parse_check
from plant_fmu.parameters import PlantParameters, null_pressures

ROOT = Path(__file__).resolve().parents[1]
HALVES = {"plant": plant_build, "controller": controller_build}


@pytest.mark.parametrize("half", sorted(HALVES))
def test_committed_generated_files_are_fresh(half: str) -> None:
    """_variables.py, the C header and the docs tables are what the table generates."""
    stale = [str(g.path.relative_to(ROOT)) for g in HALVES[half].generated_files(ROOT)
             if not g.is_fresh()]
    assert not stale, f"stale: {stale}; run `python -m {half}_fmu.build --generate`"


@pytest.mark.parametrize(("cls", "half"), [(PlantParameters, "plant"),
                                           (ControllerConfig, "controller")])
def test_parameter_classes_are_the_tables(cls: type, half: str) -> None:
    table = HALVES[half].table()
    expected = [(v.name, v.start, int if v.type == "Integer" else float)
                for v in table.model_parameters]
    assert [(f.name, f.default, f.type) for f in fields(cls)] == expected


def test_derived_plant_defaults_equal_their_derivations() -> None:
    p = PlantParameters()
    assert (p.p1_0, p.p2_0) == null_pressures(p.ps, p.p0, p.A1, p.A2)


def test_derived_controller_defaults_equal_their_derivations() -> None:
    cfg = ControllerConfig()
    nominal = default_estimate_settings(nominal_model_parameters(PAPER_HYDRAULICS))
    assert cfg.estimate_settings() == nominal
    assert (cfg.m_nom, cfg.A1_nom, cfg.A2_nom, cfg.B_nom) == (
        PAPER_HYDRAULICS.m, PAPER_HYDRAULICS.A1, PAPER_HYDRAULICS.A2, PAPER_HYDRAULICS.B)


def test_enumerations_and_registry() -> None:
    plant, controller = plant_build.table(), controller_build.table()
    for table, error in ((plant, "plant_error"), (controller, "controller_error")):
        codes = {item.name: item.value for item in table.enumerations[error]}
        assert codes["none"] == 0 and codes["internal"] == ERROR_INTERNAL
        assert table.error_variable == error and table[error].causality == "local"
    assert LAW_CODES == {"asmc": 1, "smc": 2, "pid": 3}  # the contract's algorithm values
    assert sorted(ESTIMATORS) == [0, 1, 2]
    for entry in (*LAWS.values(), *ESTIMATORS.values()):
        assert callable(entry.build), entry


def test_value_references_are_stable() -> None:
    """Rows are only ever appended: the value references of the contract stay."""
    plant = plant_build.table()
    assert [v.name for v in plant.variables[:18]] == [
        "u", "F_ext", "x", "v", "a", "p1", "p2", "pL", "q1", "q2", "xv", "F_spring", "x_meas",
        "p1_meas", "p2_meas", "plant_error", "rk4_core", "rk4_core_active"]
    assert (plant["m"].vr, plant["seed"].vr, plant["h_max"].vr) == (18, 54, 59)
    assert (plant["m"].native_vr, plant["seed"].native_vr, plant["h_max"].native_vr) == (
        15, 56, 55)
    controller = controller_build.table()
    assert (controller["algorithm"].vr, controller["x_ref"].vr, controller["u"].vr,
            controller["controller_error"].vr) == (0, 38, 47, 56)


def test_contracts_cover_every_variant() -> None:
    contracts = plant_build.table().contracts()
    assert set(contracts) == {"EhssPlant", "EhssPlantNative", "AcmeServoCylinder"}
    assert contracts["EhssPlant"] == contracts["EhssPlantNative"]
    assert contracts["AcmeServoCylinder"]["valve_cmd_V"] == "input"
    assert contracts["EhssPlant"]["x_meas"] == "output"


def test_check_syntax() -> None:
    check = parse_check("> -A1*x_min")
    assert (check.op, check.sign, check.refs, check.when) == (">", -1.0, ("A1", "x_min"), None)
    check = parse_check("> 0 if omega_v > 0")
    assert (check.number, check.when, check.is_numeric) == (0.0, ("omega_v", ">", 0.0), False)
    assert parse_check(">= 0").is_numeric
    for bad in ("0 <", "> x +", ">> 1", "> 1 when x > 0"):
        with pytest.raises(ValueError):
            parse_check(bad)


@pytest.mark.parametrize(("edit", "message"), [
    (('unit = "kg"', 'unit = "kg"\nweight = 1'), "variable[18] (m): unknown columns"),
    (('causality = "input"', 'causality = "inlet"'), "variable[0] (u): causality"),
    (('check = ["> 0"]', 'check = ["> nothing"]'), "'nothing' is not a model parameter"),
    (('check = ["> 0"]', 'check = ["=< 0"]'), "variable[18] (m): check"),
    (("native_vr = 56", "native_vr = 57"), "native_vr: expected the numbers 0 .. n-1"),
    (('start = 4.0', 'start = "4"'), "variable[18] (m): start"),
])
def test_a_malformed_table_is_refused_with_file_row_and_column(
        tmp_path: Path, edit: tuple[str, str], message: str) -> None:
    text = (ROOT / "plant_fmu" / "variables.toml").read_text()
    assert edit[0] in text
    broken = tmp_path / "variables.toml"
    broken.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(TableError) as err:
        load_table(broken)
    assert str(broken) in str(err.value) and message in str(err.value)


def test_generated_markers() -> None:
    text = "a\n<!-- generated:t -->\nold\n<!-- /generated:t -->\nb\n"
    assert replace_generated(text, "t", "new") == (
        "a\n<!-- generated:t -->\nnew\n<!-- /generated:t -->\nb\n")
    with pytest.raises(ValueError, match="generated:u"):
        replace_generated(text, "u", "new")


def test_numeric_bounds_become_min_and_max() -> None:
    table = controller_build.table()
    assert table["dac_bits"].numeric_bounds() == (0.0, 32.0)
    # a conditional rule is not written: dp_lam ">= 0", not ">= 1e-3 if dp_lam > 0"
    assert plant_build.table()["dp_lam"].numeric_bounds() == (0.0, None)
    # "> p0" (a reference) is not written, the floor ">= 1" is
    assert plant_build.table()["ps"].numeric_bounds() == (1.0, None)
    assert math.isclose(plant_build.table()["m"].numeric_bounds()[0], 0.0)
