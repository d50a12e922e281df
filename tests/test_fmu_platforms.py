"""Every native FMU carries linux64 and win64 binaries built from the same sources, takes no
maths from the platform's C library (fmu_common/c/ehss_math.h), and is a source FMU: its
``sources/`` folder, listed in ``<SourceFiles>``, compiles into a working binary alone. The
FMI 3.0 twins too (binaries under ``x86_64-linux`` and ``x86_64-windows``, the sources
listed in ``sources/buildDescription.xml``)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from fmu_common.build import FMI3_HEADERS, FMI_HEADERS
from support.tools import require

#: libm's functions (C99 <math.h>): none may be imported by a native binary.
MATH_FUNCTIONS = frozenset(
    "acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 frexp "
    "ldexp log log10 log1p log2 logb modf scalbn cbrt fabs hypot pow sqrt erf erfc lgamma "
    "tgamma ceil floor nearbyint rint lrint round lround trunc fmod remainder remquo "
    "copysign nan nextafter fdim fmax fmin fma sincos".split())
NATIVE = ("plant", "vendor", "controller", "source", "plant3", "controller3", "source3")


@pytest.fixture(scope="module")
def fmus(native_plant_fmu_path: Path, native_controller_fmu_path: Path,
         native_source_fmu_path: Path, native_plant3_fmu_path: Path,
         native_controller3_fmu_path: Path, native_source3_fmu_path: Path,
         tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    from plant_fmu.build import build_native_fmu

    vendor = build_native_fmu(tmp_path_factory.mktemp("vendor"), vendor=True)
    return {"plant": native_plant_fmu_path, "vendor": vendor,
            "controller": native_controller_fmu_path, "source": native_source_fmu_path,
            "plant3": native_plant3_fmu_path, "controller3": native_controller3_fmu_path,
            "source3": native_source3_fmu_path}


def identifier(fmu: Path) -> str:
    return read_model_description(str(fmu)).coSimulation.modelIdentifier


def folder(fmu: Path, platform: str) -> str:
    """The folder of ``platform``'s binary under ``binaries/`` (FMI 3.0: a platform tuple)."""
    if read_model_description(str(fmu)).fmiVersion == "3.0":
        return {"linux64": "x86_64-linux", "win64": "x86_64-windows"}[platform]
    return platform


def unpack(fmu: Path, dest: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(dest)
    return dest


def win64_imports(dll: Path) -> dict[str, set[str]]:
    """DLL name -> the functions imported from it (x86_64-w64-mingw32-objdump -p)."""
    text = subprocess.run([require("x86_64-w64-mingw32-objdump"), "-p", str(dll)], check=True,
                          capture_output=True, text=True).stdout
    imports: dict[str, set[str]] = {}
    current = None
    for line in text.splitlines():
        if "DLL Name:" in line:
            current = line.split("DLL Name:")[1].strip()
            imports[current] = set()
        elif current and line.strip() and line.startswith("\t") and len(line.split()) == 3:
            imports[current].add(line.split()[-1])
        elif not line.strip():
            current = None if current and imports[current] else current
    return imports


@pytest.mark.parametrize("name", NATIVE)
def test_both_platforms_are_in_one_fmu(fmus, name: str) -> None:
    ident = identifier(fmus[name])
    names = set(zipfile.ZipFile(fmus[name]).namelist())
    assert {f"binaries/{folder(fmus[name], 'linux64')}/{ident}.so",
            f"binaries/{folder(fmus[name], 'win64')}/{ident}.dll"} <= names
    assert not any(n.startswith("binaries/darwin") for n in names)


@pytest.mark.parametrize("name", NATIVE)
def test_win64_binary_imports_no_maths(fmus, name: str, tmp_path: Path) -> None:
    ident = identifier(fmus[name])
    dll = unpack(fmus[name], tmp_path) / "binaries" / folder(fmus[name], "win64") / \
        f"{ident}.dll"
    imports = win64_imports(dll)
    assert set(imports) == {"KERNEL32.dll", "msvcrt.dll"}, imports
    assert imports["msvcrt.dll"], "the import table was not read"
    assert not imports["msvcrt.dll"] & MATH_FUNCTIONS, imports["msvcrt.dll"] & MATH_FUNCTIONS


@pytest.mark.parametrize("name", NATIVE)
def test_linux64_binary_imports_no_maths(fmus, name: str, tmp_path: Path) -> None:
    ident = identifier(fmus[name])
    so = unpack(fmus[name], tmp_path) / "binaries" / folder(fmus[name], "linux64") / \
        f"{ident}.so"
    symbols = subprocess.run(["nm", "-D", "--undefined-only", str(so)], check=True,
                             capture_output=True, text=True).stdout
    undefined = {line.split()[-1].split("@")[0] for line in symbols.splitlines() if line}
    assert "snprintf" in undefined
    assert not undefined & MATH_FUNCTIONS, undefined & MATH_FUNCTIONS
    needed = subprocess.run(["readelf", "-d", str(so)], check=True, capture_output=True,
                            text=True).stdout
    assert "libm.so" not in needed


@pytest.mark.parametrize("name", NATIVE)
def test_source_files_are_listed_and_complete(fmus, name: str) -> None:
    md = read_model_description(str(fmus[name]))
    (build,) = md.buildConfigurations
    assert build.modelIdentifier == md.coSimulation.modelIdentifier
    listed = set(build.sourceFileSets[0].sourceFiles)
    members = {n.removeprefix("sources/") for n in zipfile.ZipFile(fmus[name]).namelist()
               if n.startswith("sources/")}
    assert listed == {n for n in members if n.endswith(".c")}
    assert set(FMI3_HEADERS if md.fmiVersion == "3.0" else FMI_HEADERS) <= members
    assert "fmu_variant.h" in members


def compile_sources(unzipped: Path, compiler: str, out: Path) -> Path:
    """A plain compiler call over ``sources/`` alone, as a host that builds source FMUs."""
    md = read_model_description(str(unzipped))  # FMI 3.0: sources/buildDescription.xml
    files = [str(unzipped / "sources" / f)
             for f in md.buildConfigurations[0].sourceFileSets[0].sourceFiles]
    cmd = [compiler, "-O2", "-std=c99", "-shared", *(["-fPIC"] if compiler == "gcc" else []),
           f"-I{unzipped / 'sources'}", *files, "-o", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out


@pytest.mark.parametrize("name", ["plant", "controller", "source", "plant3", "controller3",
                                  "source3"])
def test_an_fmu_compiled_from_its_sources_alone_gives_the_same_results(
        fmus, name: str, tmp_path: Path) -> None:
    fmu = fmus[name]
    ident = identifier(fmu)
    shipped = unpack(fmu, tmp_path / "shipped")
    rebuilt = unpack(fmu, tmp_path / "rebuilt")
    shutil.rmtree(rebuilt / "binaries")
    target = rebuilt / "binaries" / folder(fmu, "linux64")
    target.mkdir(parents=True)
    compile_sources(rebuilt, "gcc", target / f"{ident}.so")
    compile_sources(rebuilt, "x86_64-w64-mingw32-gcc", tmp_path / f"{ident}.dll")
    inputs = None
    if name.startswith("plant"):
        signal = np.array([(t, 0.5 * np.sin(9.0 * t), 0.0) for t in np.arange(0, 0.31, 1e-3)],
                          dtype=[("time", float), ("u", float), ("F_ext", float)])
        inputs = signal
    elif name.startswith("controller"):
        signal = np.array([(t, 0.035 + 0.01 * t, 0.01, 0.0, 0.0, 0.035, 0.0, 0.0, 1e6, 1e6)
                           for t in np.arange(0, 0.31, 1e-3)],
                          dtype=[("time", float)] + [(n, float) for n in (
                              "x_ref", "dx_ref", "ddx_ref", "dddx_ref", "x_meas", "v_meas",
                              "a_meas", "p1_meas", "p2_meas")])
        inputs = signal
    runs = [simulate_fmu(str(d), stop_time=0.3, step_size=1e-3, input=inputs,
                         fmi_call_logger=None) for d in (shipped, rebuilt)]
    assert runs[0].dtype.names == runs[1].dtype.names
    for column in runs[0].dtype.names:
        assert np.array_equal(runs[0][column], runs[1][column]), column


#: The FMI 2.0 functions of Model Exchange alone (fmi2Functions.h), which a host of that
#: interface resolves from the binary.
ME_FUNCTIONS = frozenset(
    "fmi2EnterEventMode fmi2NewDiscreteStates fmi2EnterContinuousTimeMode "
    "fmi2CompletedIntegratorStep fmi2SetTime fmi2SetContinuousStates fmi2GetDerivatives "
    "fmi2GetEventIndicators fmi2GetContinuousStates fmi2GetNominalsOfContinuousStates "
    "fmi2GetDirectionalDerivative".split())


@pytest.mark.parametrize("name", ("plant", "vendor"))
def test_both_binaries_export_the_model_exchange_functions(fmus, name: str,
                                                           tmp_path: Path) -> None:
    """The plant's model description offers Model Exchange on both platforms: each binary
    exports every function of that interface (nm -D for linux64, the DLL's export table
    for win64)."""
    md = read_model_description(str(fmus[name]))
    assert md.modelExchange is not None and md.modelExchange.providesDirectionalDerivative
    root = unpack(fmus[name], tmp_path / "u")
    stem = root / "binaries"
    linux = subprocess.run(["nm", "-D", "--defined-only",
                            str(stem / "linux64" / f"{identifier(fmus[name])}.so")],
                           check=True, capture_output=True, text=True).stdout.split()
    table = subprocess.run([require("x86_64-w64-mingw32-objdump"), "-p",
                            str(stem / "win64" / f"{identifier(fmus[name])}.dll")],
                           check=True, capture_output=True, text=True).stdout
    exported = table.split("[Ordinal/Name Pointer] Table")[1].split()
    assert ME_FUNCTIONS <= set(linux), sorted(ME_FUNCTIONS - set(linux))
    assert ME_FUNCTIONS <= set(exported), sorted(ME_FUNCTIONS - set(exported))
