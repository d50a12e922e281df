"""``ehss build`` on a machine without the MinGW-w64 cross compiler (PATH without
``x86_64-w64-mingw32-*``): linux64 is rebuilt, the win64 binaries are kept from the FMUs
built before from the same sources, so every archive is byte-identical to the committed
one; a platform is never dropped silently, and a tool that is missing gives one line
naming its Debian package."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from fmu_common.build import read_fmu_members
from fmu_common.platforms import PlatformError
from orchestration.resources import FMUS_DIR
from support.tools import path_without

pytestmark = pytest.mark.integration  # compiles the FMUs

NATIVE = ("EhssPlantNative.fmu", "AcmeServoCylinder.fmu", "EhssControllerNative.fmu",
          "EhssSourceNative.fmu", "EhssPlantNative3.fmu", "EhssControllerNative3.fmu",
          "EhssSourceNative3.fmu")
KEPT_LINE = ("native FMU platforms: linux64 rebuilt; win64 kept from the FMUs built before "
             "from the same sources (x86_64-w64-mingw32-gcc not found, apt-get install "
             "gcc-mingw-w64-x86-64 to rebuild it)")


@pytest.fixture(scope="module")
def no_mingw(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A PATH with every command of this one but MinGW-w64's."""
    return path_without(("x86_64-w64-mingw32-",), tmp_path_factory.mktemp("bin"))


def ehss_build(path: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestration.cli", "build", *args],
                          capture_output=True, text=True, check=False,
                          env={**os.environ, "PATH": path})


def test_build_keeps_the_committed_win64_binaries(no_mingw: str, tmp_path: Path) -> None:
    """Into an empty folder: the win64 binaries come from the committed fmus/, and every
    native FMU is the committed archive, byte for byte."""
    proc = ehss_build(no_mingw, "-o", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == KEPT_LINE
    for name in NATIVE:
        assert (tmp_path / name).read_bytes() == (FMUS_DIR / name).read_bytes(), name


def test_explicit_linux64_says_that_it_drops_win64(no_mingw: str, tmp_path: Path) -> None:
    proc = ehss_build(no_mingw, "-o", str(tmp_path), "--platforms", "linux64")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == (
        "native FMU platforms: linux64 rebuilt; win64 dropped (--platforms linux64): the "
        "native FMUs carry no win64 binary")
    for name in NATIVE:  # the FMI 3.0 twins name the folders by platform tuple
        linux, windows = (("x86_64-linux", "x86_64-windows") if name.endswith("3.fmu")
                          else ("linux64", "win64"))
        members = read_fmu_members(tmp_path / name)
        assert not [n for n in members if n.startswith(f"binaries/{windows}/")], name
        assert any(n.startswith(f"binaries/{linux}/") for n in members), name


def test_a_binary_of_other_sources_is_not_kept(no_mingw: str, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """An FMU whose sources differ from today's by one byte gives no binary to keep: the
    build stops with one line naming the package, and writes nothing."""
    from fmu_common.build import write_fmu
    from orchestration.apps.ssp.source_fmu.native import build_native_source_fmu

    name = "EhssSourceNative.fmu"
    members = read_fmu_members(FMUS_DIR / name)
    members["sources/model.c"] += b"\n"
    stale = write_fmu(tmp_path / "stale" / name, members)
    monkeypatch.setenv("PATH", no_mingw)
    with pytest.raises(PlatformError) as exc:
        build_native_source_fmu(tmp_path / "out", keep_from=(stale.parent,))
    assert str(exc.value) == (
        "cannot build the win64 binary of EhssSourceNative: win64: x86_64-w64-mingw32-gcc "
        "not found (Debian: apt-get install gcc-mingw-w64-x86-64), and no FMU built from "
        f"the same sources to keep it from ({stale})")
    assert not (tmp_path / "out" / name).exists()
    with pytest.raises(PlatformError, match=r"^cannot build the win64 binary of "
                                            r"EhssSourceNative: win64: .*gcc-mingw-w64-x86-64\)$"):
        build_native_source_fmu(tmp_path / "out")  # nothing to keep from


def test_without_gcc_the_build_names_the_package(tmp_path: Path) -> None:
    path = path_without(("gcc", "x86_64-w64-mingw32-"), tmp_path / "bin")
    proc = ehss_build(path, "-o", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert proc.stderr == ("ehss build: error: cannot build the FMUs' binaries: linux64: gcc "
                           "not found (Debian: apt-get install gcc)\n")


def test_a_test_whose_compiler_is_missing_fails_in_one_line(no_mingw: str) -> None:
    """A test whose session FMU needs MinGW-w64 (PlatformError from the build, in a
    fixture) is reported as one line naming the package, not a traceback (conftest.py)."""
    node = "tests/test_fmu_platforms.py::test_both_platforms_are_in_one_fmu[plant]"
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p",
                           "no:cacheprovider", node], capture_output=True, text=True,
                          check=False, cwd=Path(__file__).resolve().parents[1],
                          env={**os.environ, "PATH": no_mingw})
    assert proc.returncode == 1, proc.stdout
    assert (f"{node}: cannot build the win64 binary of EhssPlantNative: win64: "
            "x86_64-w64-mingw32-gcc not found (Debian: apt-get install gcc-mingw-w64-x86-64)"
            ) in proc.stdout.splitlines()
    assert "Traceback" not in proc.stdout and "raise PlatformError" not in proc.stdout


def test_a_missing_tool_fails_the_test_in_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    import ctypes

    from support.tools import require, require_library

    monkeypatch.setenv("PATH", "")
    with pytest.raises(pytest.fail.Exception) as exc:
        require("wine")
    assert str(exc.value) == "wine not found (Debian: apt-get install wine wine64)"
    assert exc.value.pytrace is False

    def no_library(name: str) -> None:
        raise OSError(f"{name}: cannot open shared object file")

    monkeypatch.setattr(ctypes, "CDLL", no_library)
    with pytest.raises(pytest.fail.Exception) as exc:
        require_library("libtbb.so.12")
    assert str(exc.value) == "libtbb.so.12 not found (Debian: apt-get install libtbb12)"
