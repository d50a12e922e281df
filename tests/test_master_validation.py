"""``orchestration.master.validation``: one FMU's problems as a list (``ehss validate``),
and the project's interface contracts it is given, read from the variable tables."""

from __future__ import annotations

import tomllib
import zipfile
from pathlib import Path
from types import SimpleNamespace

import pytest

from orchestration.master.validation import contract_problems, validate_fmu
from support.tiny_fmus import build_tiny_plant

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny_plant(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build_tiny_plant(tmp_path_factory.mktemp("validation"), suffix="Valid")


@pytest.fixture(autouse=True)
def own_probe_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test probes afresh (the record of FMUs that passed lives under tmp_path)."""
    from orchestration.master import probe

    monkeypatch.setattr(probe, "cache_dir", lambda: tmp_path / "cache")


def description(identifier: str | None, **variables: tuple[str, str]) -> SimpleNamespace:
    """A model description with ``name=(type, causality)`` variables."""
    cs = None if identifier is None else SimpleNamespace(modelIdentifier=identifier)
    return SimpleNamespace(coSimulation=cs, modelVariables=[
        SimpleNamespace(name=n, type=t, causality=c) for n, (t, c) in variables.items()])


def test_contract_problems_name_each_missing_or_mistyped_variable() -> None:
    md = description("Servo", u=("Real", "input"), x=("Integer", "output"),
                     v=("Real", "parameter"))
    contract = {"Servo": {"u": "input", "x": "output", "v": "output", "a": "output"}}
    assert contract_problems(md, contract) == [
        "contract variable 'x' is Integer output, expected Real output",
        "contract variable 'v' is Real parameter, expected Real output",
        "contract variable 'a' missing"]
    assert contract_problems(md, {"Other": {"a": "output"}}) == []
    assert contract_problems(description(None), contract) == []


def test_a_valid_fmu_has_no_problems_and_its_contract_is_checked(tiny_plant: Path) -> None:
    assert validate_fmu(tiny_plant) == []
    assert validate_fmu(tiny_plant, {"TinyPlantValid": {"u": "input", "x": "output"}}) == []
    assert validate_fmu(tiny_plant, {"TinyPlantValid": {"u": "output", "y": "output"}}) == [
        "contract variable 'u' is Real input, expected Real output",
        "contract variable 'y' missing"]


def test_broken_files_are_problems_not_exceptions(tiny_plant: Path, tmp_path: Path) -> None:
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip archive")
    nobin = tmp_path / "nobin.fmu"
    with zipfile.ZipFile(tiny_plant) as zin, zipfile.ZipFile(nobin, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
    for path, reason in ((junk, "not a usable FMU"), (nobin, "cannot be loaded here")):
        problems = validate_fmu(path)
        assert len(problems) == 1 and reason in problems[0], problems
        assert "\n" not in problems[0] and not problems[0].startswith(str(path))


def test_project_contracts_are_the_tables_inputs_and_outputs() -> None:
    """Every input and output row of each table, under each model identifier it builds
    (the native variant: the rows with a native value reference)."""
    from orchestration.scenario.project_models import project_contracts

    contracts = project_contracts()
    for half in ("plant_fmu", "controller_fmu"):
        doc = tomllib.loads((ROOT / half / "variables.toml").read_text())
        rows = [r for r in doc["variable"] if r["causality"] in ("input", "output")]
        assert rows
        assert contracts[doc["fmu"]["model_identifier"]] == {
            r["name"]: r["causality"] for r in rows}
        assert contracts[doc["variants"]["native"]["model_identifier"]] == {
            r["name"]: r["causality"] for r in rows if "native_vr" in r}
    assert contracts["EhssPlant"]["u"] == "input" and contracts["EhssPlant"]["x"] == "output"
