"""The wheel: what it carries, and what its ``ehss`` does in a fresh venv of every
supported Python.

The wheel is built by pip (build isolation, the pinned setuptools) from the files git
tracks, as from a clean clone. For each Python of :data:`PYTHONS` a new venv gets the
wheel and its pinned dependencies (tests/support/fresh_venv.py: from a cached folder of
wheels that ``pip download`` filled from the registry for that interpreter), and from an
empty folder ``ehss --version`` and ``ehss run paper_no_load`` must work with the FMUs,
scenario and presets the wheel carries. On 3.11 a scenario copied out alone finds the
shipped presets, and ``ehss build`` without ``-o`` writes into the working folder the same
bytes as the committed ``fmus/``.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tomllib
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

from support import fresh_venv

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
#: The Pythons the README says the package supports: each one is installed and run here.
PYTHONS = ("3.11", "3.12", "3.13")
#: Folders whose files the wheel carries, and where it puts them.
WHEEL_FOLDERS = {"fmu_common": "fmu_common", "plant_fmu": "plant_fmu",
                 "controller_fmu": "controller_fmu", "orchestration": "orchestration",
                 "scenarios": "orchestration/_scenarios", "fmus": "orchestration/_fmus"}
#: A run that passes every acceptance rule of paper_no_load (they judge t >= 1 s).
RUN_STOP = "1.2"


def source_files() -> list[str]:
    """The files of the source tree that git tracks or would track (not ignored)."""
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                         cwd=REPO, capture_output=True, text=True, check=True).stdout
    return sorted(f for f in out.splitlines() if (REPO / f).is_file())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel that ``pip wheel`` builds from a copy of the source files."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    for name in source_files():
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, src / name)
    python = REPO / ".venv" / "bin" / "python"
    fresh_venv.run([python if python.is_file() else "python3", "-m", "pip", "wheel", "--quiet",
                    "--disable-pip-version-check", "--no-deps", "-w", tmp / "dist", src])
    (found,) = (tmp / "dist").glob("ehss_cosim-*.whl")
    return found


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Python version -> the ``bin/`` of a new venv of that Python with the wheel and its
    pinned dependencies (one venv per Python and test module, made at the same time)."""
    requirements = PYPROJECT["project"]["dependencies"]

    def job(version: str) -> Path:
        python = fresh_venv.interpreter(version)
        venv = fresh_venv.make_venv(python, tmp_path_factory.mktemp(f"venv{version}"))
        fresh_venv.install_offline(venv, fresh_venv.wheelhouse(python, requirements), wheel)
        return venv.parent

    return fresh_venv.per_version(PYTHONS, job)


def test_wheel_carries_every_package_file_and_the_data(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as zf:
        names = {n for n in zf.namelist() if ".dist-info/" not in n}
    expected = set()
    for name in source_files():
        top, _, rest = name.partition("/")
        if top in WHEEL_FOLDERS and rest:
            expected.add(f"{WHEEL_FOLDERS[top]}/{rest}")
    assert names == expected
    assert {"orchestration/_fmus/EhssPlant.fmu", "orchestration/_fmus/EhssController.fmu",
            "orchestration/_scenarios/paper_no_load.toml",
            "orchestration/_scenarios/presets/paper_asmc.toml"} <= names


def test_wheel_metadata_states_the_pins_and_the_python(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as zf:
        meta_name = next(n for n in zf.namelist() if n.endswith(".dist-info/METADATA"))
        meta = Parser().parsestr(zf.read(meta_name).decode())
    project = PYPROJECT["project"]
    assert meta["Version"] == project["version"]
    assert meta["Requires-Python"] == project["requires-python"] == ">=3.11"
    required = [r for r in meta.get_all("Requires-Dist") if "extra ==" not in r]
    assert sorted(required) == sorted(project["dependencies"])


@pytest.mark.parametrize("version", PYTHONS)
def test_fresh_venv_runs_a_shipped_scenario_from_an_empty_folder(installed: dict[str, Path],
                                                                   version: str,
                                                                   tmp_path: Path) -> None:
    bin_dir = installed[version]
    ehss = bin_dir / "ehss"
    empty = tmp_path / "empty"
    empty.mkdir()

    shown = fresh_venv.run([ehss, "--version"], cwd=empty).stdout.strip()
    actual = fresh_venv.python_version(bin_dir / "python")
    assert actual.startswith(f"{version}.")
    assert shown == f"ehss-cosim {PYPROJECT['project']['version']} (Python {actual})"

    fresh_venv.run([ehss, "run", "paper_no_load", "--set", f"stop_time={RUN_STOP}", "-q"],
                   cwd=empty)
    out = empty / "out" / "paper_no_load"
    assert {"results.parquet", "results.csv", "metrics.json", "run.json",
            "tracking.png"} <= {p.name for p in out.iterdir()}
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "passed"
    data = (bin_dir.parent / "lib").resolve()  # the FMUs the wheel installed
    for component in ("plant", "controller"):
        path = Path(info["fmus"][component]["path"])
        assert path.parent.name == "_fmus" and path.resolve().is_relative_to(data), path
        assert path.read_bytes() == (REPO / "fmus" / path.name).read_bytes()


def test_installed_copy_finds_shipped_presets_and_builds_into_the_cwd(installed,
                                                                       tmp_path: Path) -> None:
    bin_dir = installed[PYTHONS[0]]
    ehss = bin_dir / "ehss"
    work = tmp_path / "work"
    work.mkdir()

    # a shipped scenario copied out alone: its preset (paper_asmc) comes from the wheel
    shutil.copy2(REPO / "scenarios" / "paper_no_load.toml", work / "copied.toml")
    shipped = (REPO / "scenarios" / "presets" / "paper_asmc.toml").read_text()

    def eta_of_run(out: str) -> float:
        fresh_venv.run([ehss, "run", "copied.toml", "--set", f"stop_time={RUN_STOP}", "-q",
                        "--no-plots", "-o", out], cwd=work)
        info = json.loads((work / out / "run.json").read_text())
        assert info["status"] == "passed" and info["scenario_source"].endswith("copied.toml")
        return info["parameters"]["controller"]["eta"]

    assert eta_of_run("alone") == tomllib.loads(shipped)["parameters"]["eta"] == 0.007
    # a preset of the same name in presets/ beside the scenario wins over the shipped one
    (work / "presets").mkdir()
    (work / "presets" / "paper_asmc.toml").write_text(
        shipped.replace("\neta = 0.007 ", "\neta = 0.0071 ", 1))
    assert eta_of_run("own_preset") == 0.0071

    # ehss build without -o: the working folder (never site-packages), the committed
    # deliverables' bytes
    data = next((bin_dir.parent / "lib").glob("python*/site-packages")) / "orchestration" / \
        "_fmus"
    before = {p.name: p.stat().st_mtime_ns for p in data.glob("*.*")}
    build = tmp_path / "build"
    build.mkdir()
    fresh_venv.run([ehss, "build"], cwd=build)
    assert {p.name: p.stat().st_mtime_ns for p in data.glob("*.*")} == before
    built = sorted(p.name for p in build.glob("*.fmu"))
    assert built == sorted(p.name for p in (REPO / "fmus").glob("*.fmu"))
    for name in built:
        assert (build / name).read_bytes() == (REPO / "fmus" / name).read_bytes(), name
