"""``Table.with_starts``: a variable table with other start values, what an exported FMU
copy is built from; every generated file follows it, and its text (which the GUID hashes)
names the new values."""

from __future__ import annotations

import pytest

from controller_fmu.build import table as controller_table
from fmu_common.codegen import c_header, python_module
from fmu_common.model_description import model_description_xml
from fmu_common.variables import TableError
from plant_fmu.build import table as plant_table


def test_the_starts_reach_every_generated_file() -> None:
    table = plant_table()
    copy = table.with_starts({"Kv": 1.25e-3, "seed": 9}, "a rig")
    assert copy["Kv"].start == 1.25e-3 and copy["seed"].start == 9
    assert table["Kv"].start != 1.25e-3  # the original is untouched
    assert copy.description == "a rig" and copy.variants["native"].description == "a rig"
    assert copy.text.startswith(table.text) and "Kv = 0.00125" in copy.text
    assert "0.00125" in c_header(copy, "PLANT", "x") and "0.00125" not in c_header(
        table, "PLANT", "x")
    assert "'Kv', 'Real', 0.00125" in python_module(copy, "x")
    xml = model_description_xml(copy, "{g}", model_identifier="M", description="a rig",
                                variant="native", cosimulation={}, generation_tool="t")
    assert b'start="0.00125"' in xml


def test_an_integer_is_kept_an_integer_and_a_real_a_float() -> None:
    copy = controller_table().with_starts({"algorithm": 3, "Kp": 12}, "c")
    assert copy["algorithm"].start == 3 and isinstance(copy["algorithm"].start, int)
    assert copy["Kp"].start == 12.0 and isinstance(copy["Kp"].start, float)


@pytest.mark.parametrize(("starts", "message"), [
    ({"nope": 1.0}, r"start 'nope': not a parameter"),
    ({"x": 0.01}, r"start 'x': not a parameter"),  # an output
    ({"Kv": float("nan")}, r"start 'Kv': expected a finite Real, got nan"),
    ({"Kv": "1e-3"}, r"start 'Kv': expected a finite Real"),
    ({"seed": 1.5}, r"start 'seed': expected a finite Integer, got 1.5"),
    ({"seed": True}, r"start 'seed': expected a finite Integer"),
])
def test_bad_starts_are_refused(starts: dict, message: str) -> None:
    with pytest.raises(TableError, match=message):
        plant_table().with_starts(starts, "d")
