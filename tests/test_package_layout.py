"""The distribution's layout: every package listed in pyproject.toml, the data packages and
their lookups (orchestration/resources.py), and the CLI's defaults that depend on whether
the package runs from a source checkout or from a wheel.

What the built wheel carries and does is tested in tests/test_package_wheel.py.
"""

from __future__ import annotations

import fnmatch
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from orchestration import resources
from orchestration.cli import main
from orchestration.cli.commands.common import scenario_path
from orchestration.cli.main import version_text
from orchestration.errors import UserInputError
from orchestration.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
SETUPTOOLS = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
CODE_PACKAGES = ("fmu_common", "plant_fmu", "controller_fmu", "orchestration")


def test_pyproject_lists_every_package_of_the_tree() -> None:
    found = {".".join(p.parent.relative_to(REPO).parts)
             for top in CODE_PACKAGES for p in (REPO / top).rglob("__init__.py")
             if "__pycache__" not in p.parts}
    mapped = SETUPTOOLS["package-dir"]
    assert mapped == {resources.SCENARIOS_PACKAGE: "scenarios", resources.FMUS_PACKAGE: "fmus"}
    assert sorted(SETUPTOOLS["packages"]) == sorted(found | set(mapped))


@pytest.mark.parametrize("folder", ["scenarios", "fmus"])
def test_every_data_file_matches_a_package_data_pattern(folder: str) -> None:
    package = next(k for k, v in SETUPTOOLS["package-dir"].items() if v == folder)
    patterns = SETUPTOOLS["package-data"][package]
    files = [p.relative_to(REPO / folder).as_posix() for p in (REPO / folder).rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".py"]
    assert files
    assert [f for f in files if not any(fnmatch.fnmatch(f, pat) for pat in patterns)] == []


def test_data_packages_are_the_repository_folders_in_a_checkout() -> None:
    assert resources.SCENARIOS_DIR == REPO / "scenarios"
    assert resources.PRESETS_DIR == REPO / "scenarios" / "presets"
    assert resources.FMUS_DIR == REPO / "fmus"
    assert resources.fmu_file("EhssPlant.fmu").is_file()
    assert resources.is_source_checkout()
    assert resources.default_build_dir() == REPO / "fmus"
    assert resources.default_preset_dir() == REPO / "scenarios" / "presets"


def test_shipped_scenario_by_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    shipped = REPO / "scenarios" / "paper_no_load.toml"
    assert resources.shipped_scenarios() == ["multisine", "paper_no_load", "paper_spring",
                                             "point_to_point"]
    assert scenario_path("paper_no_load") == shipped
    assert scenario_path("paper_no_load.toml") == shipped
    # a file of that name in the working folder wins; a path is taken as it is
    (tmp_path / "paper_no_load.toml").write_text("name = 'mine'\n")
    assert scenario_path("paper_no_load.toml") == Path("paper_no_load.toml")
    assert scenario_path("sub/paper_no_load") == Path("sub/paper_no_load")
    assert scenario_path("x.ssp") == Path("x.ssp")
    with pytest.raises(UserInputError, match=r"nope: no such file, and no shipped scenario "
                                             r"of that name \(shipped: multisine, "):
        scenario_path("nope")


def test_unknown_scenario_name_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper_no_lod"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ehss run: error: paper_no_lod: no such file") and "\n" not in err


def test_copied_scenario_finds_presets_beside_it_then_the_shipped_ones(tmp_path: Path) -> None:
    text = (REPO / "scenarios" / "paper_no_load.toml").read_text()
    (tmp_path / "s.toml").write_text(text)
    alone = load_scenario(tmp_path / "s.toml")
    shipped = tomllib.loads((resources.PRESETS_DIR / "paper_asmc.toml").read_text())
    assert alone.controller_parameters["k_s"] == shipped["parameters"]["k_s"]
    (tmp_path / "presets").mkdir()
    (tmp_path / "presets" / "paper_asmc.toml").write_text(
        'algorithm = "asmc"\n[parameters]\nk_s = 2.5e-4\n')
    assert load_scenario(tmp_path / "s.toml").controller_parameters["k_s"] == 2.5e-4


def test_version(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    shown = capsys.readouterr().out.strip()
    assert shown == version_text()
    from importlib.metadata import version
    assert shown == (f"ehss-cosim {version('ehss-cosim')} "
                     f"(Python {'.'.join(map(str, sys.version_info[:3]))})")


@pytest.mark.integration
def test_version_of_the_console_script() -> None:
    ehss = Path(sys.executable).with_name("ehss")
    proc = subprocess.run([str(ehss), "--version"], capture_output=True, text=True,
                          check=False, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == version_text()
