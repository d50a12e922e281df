"""Broken FMU files: one-line errors with the path and the reason, and a master untouched.

Each broken FMU is derived from the tiny plant (tests/support/tiny_fmus.py) by editing its
archive, or built from a few lines of C: no binaries, a garbage shared library, a library
that is an ELF file but no library, a wrong model identifier, no ``resources`` folder (the
pythonfmu binary dereferences a null pointer), a library that crashes or hangs while it
is loaded, a slave that raises in its constructor. The crash cases run the CLI in a child
process, so that a regression cannot take the test session down with it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from orchestration.cli import main
from support.tiny_fmus import _build, build_tiny_pair, plant_source
from support.tools import require

pytestmark = pytest.mark.integration

SCENARIO = """
name = "loading"
stop_time = 0.02
[controller]
algorithm = "asmc"
[trajectory]
type = "sine"
offset = 0.0
amplitude = 0.01
frequency = 1.0
[fmus]
plant = "{plant}"
controller = "{controller}"
"""

#: The tiny plant with a constructor that raises when the test asks it to (not while
#: pythonfmu builds the FMU, which instantiates the class once).
RAISING_PLANT = "import os\n" + plant_source("TinyPlantRefuses").replace(
    "super().__init__(**kwargs)",
    "super().__init__(**kwargs)\n        if os.environ.get('EHSS_TEST_SLAVE_REFUSES'):\n"
    "            raise RuntimeError('this slave refuses to start')", 1)

#: A shared library whose constructor runs when it is loaded (dlopen).
CONSTRUCTOR_C = """
#include <signal.h>
#include <unistd.h>
__attribute__((constructor)) static void on_load(void) { %s }
int fmi2GetVersion(void) { return 0; }
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    dest = tmp_path_factory.mktemp("loading")
    build_tiny_pair(dest, suffix="Load")
    return dest


@pytest.fixture(autouse=True)
def own_probe_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test probes afresh (the record of FMUs that passed lives under tmp_path)."""
    from orchestration.master import probe

    monkeypatch.setattr(probe, "cache_dir", lambda: tmp_path / "cache")


def rebuild(src: Path, dest: Path, drop=lambda name: False, replace=None) -> Path:
    """A copy of the archive ``src`` without the members ``drop`` selects, with the
    members in ``replace`` (name -> bytes, or a function of the old bytes) replaced."""
    replace = replace or {}
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for item in zin.infolist():
            if drop(item.filename):
                continue
            data = zin.read(item.filename)
            new = replace.get(item.filename)
            zout.writestr(item, new(data) if callable(new) else (data if new is None else new))
    return dest


def native_fmu(tiny: Path, dest: Path, identifier: str, body: str) -> Path:
    """The tiny plant's model description with a C library of ``identifier`` whose
    constructor runs ``body``."""
    source = dest / f"{identifier}.c"
    source.write_text(CONSTRUCTOR_C % body)
    library = dest / f"{identifier}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    xml = zipfile.ZipFile(tiny / "TinyPlantLoad.fmu").read("modelDescription.xml")
    xml = xml.replace(b'modelIdentifier="TinyPlantLoad"',
                      f'modelIdentifier="{identifier}"'.encode())
    path = dest / f"{identifier}.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        archive.write(library, f"binaries/linux64/{identifier}.so")
    return path


def scenario(tiny: Path, dest: Path, plant: Path) -> Path:
    path = dest / "loading.toml"
    path.write_text(SCENARIO.format(plant=plant, controller=tiny / "TinyPDLoad.fmu"))
    return path


def run_in_process(path: Path, out: Path, capsys) -> tuple[int, str]:
    cwd, search = os.getcwd(), list(sys.path)
    code = main(["run", str(path), "-o", str(out), "-q", "--no-plots"])
    assert os.getcwd() == cwd and sys.path == search  # a failed load leaves no trace
    return code, capsys.readouterr().err


def broken_variants(tiny: Path, dest: Path) -> dict[str, tuple[Path, str]]:
    """name -> (broken FMU, what its message must say)."""
    src = tiny / "TinyPlantLoad.fmu"
    lib = "binaries/linux64/TinyPlantLoad.so"
    not_zip = dest / "not_a_zip.fmu"
    not_zip.write_bytes(os.urandom(3000))
    return {
        "no binaries": (rebuild(src, dest / "nobin.fmu",
                                drop=lambda n: n.startswith("binaries/")),
                        "has no binaries/linux64/TinyPlantLoad.so"),
        "garbage library": (rebuild(src, dest / "garbage.fmu",
                                    replace={lib: os.urandom(4000)}),
                            "is not a shared library for linux64"),
        "ELF header, no library": (rebuild(src, dest / "badelf.fmu",
                                           replace={lib: b"\x7fELF\x02\x01\x01" +
                                                    os.urandom(4000)}),
                                   "cannot load its shared library"),
        "wrong model identifier": (rebuild(src, dest / "wrongid.fmu", replace={
            "modelDescription.xml": lambda b: b.replace(b'modelIdentifier="TinyPlantLoad"',
                                                        b'modelIdentifier="Elsewhere"')}),
            "has no binaries/linux64/Elsewhere.so"),
        "not a zip archive": (not_zip, "not a zip archive"),
        "no model description": (rebuild(src, dest / "nomd.fmu",
                                         drop=lambda n: n == "modelDescription.xml"),
                                 "has no modelDescription.xml"),
        "file outside the archive": (rebuild(src, dest / "slip.fmu", replace={}),
                                     "not a usable FMU"),
    }


def test_broken_fmus_are_one_line_errors_with_path_and_reason(tiny, tmp_path, capsys):
    variants = broken_variants(tiny, tmp_path)
    slip = variants["file outside the archive"][0]
    with zipfile.ZipFile(slip, "a") as archive:
        archive.writestr("../../escape.txt", "x")
    variants["file outside the archive"] = (slip, "holds a file outside its folder")
    for name, (fmu, reason) in variants.items():
        code, err = run_in_process(scenario(tiny, tmp_path, fmu), tmp_path / "out", capsys)
        assert code == 2, (name, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and len(lines[0]) <= 330, (name, err)
        assert str(fmu) in lines[0] and reason in lines[0], (name, lines[0])
        assert "Traceback" not in err


def test_an_oversized_archive_is_refused_before_extraction(tiny, tmp_path, monkeypatch,
                                                           capsys):
    from orchestration.master import model_description

    fmu = tiny / "TinyPlantLoad.fmu"
    monkeypatch.setattr(model_description, "MAX_FMU_UNZIPPED", fmu.stat().st_size - 1)
    model_description._CHECKED.clear()
    code, err = run_in_process(scenario(tiny, tmp_path, fmu), tmp_path / "out", capsys)
    model_description._CHECKED.clear()
    assert code == 2 and "larger than the limit of" in err, err
    # an archive small on disk that unpacks beyond the limit (a zip bomb in miniature)
    bomb = tmp_path / "bomb.fmu"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("modelDescription.xml", "<fmiModelDescription/>")
        archive.writestr("resources/zeros.bin", bytes(2_000_000))
    monkeypatch.setattr(model_description, "MAX_FMU_UNZIPPED", 1 << 20)
    assert bomb.stat().st_size < 1 << 20
    assert model_description.archive_problem(bomb) == (
        "its files are 1.91 MiB uncompressed, more than the limit of 1 MiB")


def cli(args: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    return subprocess.run([sys.executable, "-m", "orchestration.cli", *args],
                          capture_output=True, text=True, timeout=300, env=env,
                          cwd=tmp_path)


def test_fmu_without_resources_folder_does_not_crash_the_master(tiny, tmp_path):
    fmu = rebuild(tiny / "TinyPlantLoad.fmu", tmp_path / "nores.fmu",
                  drop=lambda n: n.startswith("resources/"))
    proc = cli(["run", str(scenario(tiny, tmp_path, fmu)), "-q", "--no-plots"], tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "SIGSEGV" in proc.stderr and str(fmu) in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_library_that_crashes_while_loading_does_not_crash_the_master(tiny, tmp_path):
    require("gcc")  # builds a Linux shared library
    fmu = native_fmu(tiny, tmp_path, "CrashOnLoad", "raise(SIGSEGV);")
    proc = cli(["run", str(scenario(tiny, tmp_path, fmu)), "-q", "--no-plots"], tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "SIGSEGV" in proc.stderr and "Traceback" not in proc.stderr


def test_library_that_hangs_while_loading_is_refused(tiny, tmp_path, monkeypatch, capsys):
    require("gcc")  # builds a Linux shared library
    from orchestration.master import probe

    monkeypatch.setattr(probe, "PROBE_TIMEOUT", 5.0)
    fmu = native_fmu(tiny, tmp_path, "HangOnLoad", "for (;;) pause();")
    code, err = run_in_process(scenario(tiny, tmp_path, fmu), tmp_path / "out", capsys)
    assert code == 2 and "did not finish loading and instantiating within 5 s" in err


def test_slave_that_raises_on_instantiate_is_a_clean_error(tmp_path, tiny, capsys,
                                                           monkeypatch):
    fmu = _build(RAISING_PLANT, "ehss_test_tiny_plant_refuses", tmp_path)
    monkeypatch.setenv("EHSS_TEST_SLAVE_REFUSES", "1")
    code, err = run_in_process(scenario(tiny, tmp_path, fmu), tmp_path / "out", capsys)
    assert code == 2, err
    assert "fmi2Instantiate failed" in err and str(fmu) in err


def test_a_failed_load_in_process_restores_the_working_directory(tiny, tmp_path):
    """fmpy changes directory to load a library and does not change back when it fails."""
    from fmpy import extract

    from orchestration.master.fmi import FmuLoadError, Instance
    from orchestration.master.model_description import read_fmu_info

    lib = "binaries/linux64/TinyPlantLoad.so"
    fmu = rebuild(tiny / "TinyPlantLoad.fmu", tmp_path / "badelf.fmu",
                  replace={lib: b"\x7fELF\x02\x01\x01" + os.urandom(4000)})
    info = read_fmu_info(fmu, [], "plant")
    cwd = os.getcwd()
    with pytest.raises(FmuLoadError, match="cannot load its shared library"):
        Instance("plant", info, extract(str(fmu), unzipdir=str(tmp_path / "x")))
    assert os.getcwd() == cwd


def test_a_probed_fmu_is_not_probed_again(tiny, tmp_path, monkeypatch):
    from orchestration.master import probe
    from orchestration.master.model_description import sha256_of

    fmu = tiny / "TinyPlantLoad.fmu"
    assert probe.probe_problem(fmu, sha256_of(fmu)) is None

    def no_child(*args, **kwargs):
        raise AssertionError("probed twice")

    monkeypatch.setattr(probe.subprocess, "run", no_child)
    assert probe.probe_problem(fmu, sha256_of(fmu)) is None


def test_model_descriptions_the_master_cannot_drive(tiny, tmp_path, capsys):
    """A value reference beyond fmi2ValueReference (ctypes would truncate it silently), a
    name declared twice, and a parameter below the FMU's declared min."""
    src = tiny / "TinyPlantLoad.fmu"
    md = "modelDescription.xml"
    big = rebuild(src, tmp_path / "bigvr.fmu", replace={md: lambda b: b.replace(
        b'valueReference="0"', b'valueReference="4294967301"', 1)})
    twice = rebuild(src, tmp_path / "twice.fmu", replace={md: lambda b: b.replace(
        b'name="gain"', b'name="m"', 1)})
    for fmu, reason in ((big, "expected an fmi2ValueReference"),
                        (twice, "declares a variable name twice")):
        code, err = run_in_process(scenario(tiny, tmp_path, fmu), tmp_path / "out", capsys)
        assert code == 2 and reason in err and str(fmu) in err, err
    bounded = rebuild(src, tmp_path / "bounded.fmu", replace={md: lambda b: b.replace(
        b'<Real start="2"/>', b'<Real start="6" min="5" max="10"/>', 1)})
    path = scenario(tiny, tmp_path, bounded)
    path.write_text(path.read_text() + "[plant.parameters]\nm = 3.0\n")
    code, err = run_in_process(path, tmp_path / "out", capsys)
    assert code == 2 and "parameter plant.m: expected >= 5.0 (the FMU's declared min)" in err


def test_validate_reports_what_cannot_be_loaded(tiny, tmp_path, capsys):
    src = tiny / "TinyPlantLoad.fmu"
    nobin = rebuild(src, tmp_path / "nobin.fmu", drop=lambda n: n.startswith("binaries/"))
    nores = rebuild(src, tmp_path / "nores.fmu", drop=lambda n: n.startswith("resources/"))
    assert main(["validate", str(src), str(nobin), str(nores)]) == 1
    out = capsys.readouterr().out
    assert f"{src}: OK" in out
    assert "has no binaries/linux64/TinyPlantLoad.so" in out and "SIGSEGV" in out


def test_hostile_ssp_packages(tiny, tmp_path, capsys):
    """Component names never become paths; duplicates and a NaN stop time are refused."""
    package = tmp_path / "loop.ssp"
    assert main(["export-ssp", str(scenario(tiny, tmp_path, tiny / "TinyPlantLoad.fmu")),
                 "-o", str(package)]) == 0
    ssd = "SystemStructure.ssd"

    def edit(name: str, old: bytes, new: bytes) -> Path:
        return rebuild(package, tmp_path / name,
                       replace={ssd: lambda b: b.replace(old, new)})

    escape = tmp_path / "escaped"
    dotdot = edit("dotdot.ssp", b'"plant"', f'"../../../../{escape}"'.encode())
    assert main(["run", str(dotdot), "-o", str(tmp_path / "o1"), "-q", "--no-plots"]) == 0
    assert not escape.exists()
    duplicate = edit("dup.ssp", b'Component name="plant"', b'Component name="controller"')
    assert main(["run", str(duplicate), "-o", str(tmp_path / "o2"), "-q"]) == 2
    assert "expected a name, unique in the system" in capsys.readouterr().err
    nan = edit("nan.ssp", b'stopTime="', b'stopTime="nan" x="')
    assert main(["run", str(nan), "-o", str(tmp_path / "o3"), "-q"]) == 2
    assert "nan s into a whole number of steps" in capsys.readouterr().err
    named = edit("named.ssp", b'version="1.0" name="', b'version="1.0" name="../../x')
    assert main(["run", str(named), "-q", "--no-plots"]) == 2
    assert "cannot be a folder name below out/" in capsys.readouterr().err
