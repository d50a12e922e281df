"""The host matrix (docs/hosts.md): every FMI host that installs from the package
registries, and this project's C host on linux64 and on win64 under Wine, runs two
scenarios with each pair of FMUs, and its position trace is compared with this project's
master running the same FMUs.

Rows are :data:`HOSTS`, columns :data:`PAIRS`, once per scenario of :data:`SCENARIOS`: the
paper's no-load experiment (ASMC, the FMUs' own defaults) and a PID loop with the tension
spring (every value of it differs from some default: the law, the spring), so a host that
ignores the package's parameter bindings would run another system. Each host runs the
SSP package that ``ehss export-ssp`` writes for the pair (2 s of the scenario: 2000 steps
of 1 ms, long enough for the adaptive law to act, short enough for a matrix of 72 cells in
CI; :data:`PAIR_SCENARIOS` would name a column that runs fewer scenarios;
tests/test_chost.py runs the native package for the full 16 s on both platforms of the
C host); the reference is :func:`orchestration.api.simulate` of the same scenario and FMUs
in the stepping order the host uses. Where the order is the same the
trace must agree to :data:`SAME_ORDER` (1e-12 m); where a host differs by design the bound
and the reason are stated in its row. A cell that cannot run is a test too: it asserts the
failure and its reason (:attr:`Host.cannot_run`). Every cell's max |dx|, or why it cannot
run, is printed in the test summary ("host matrix").
"""

from __future__ import annotations

import subprocess
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import simulate
from orchestration.apps.ssp import third_party as tp
from orchestration.apps.ssp.chost.host import build_host, run_host, system_file
from orchestration.apps.ssp.export import export_scenario
from orchestration.apps.ssp.reader import read_ssp
from orchestration.apps.ssp.run_ssp import run_package
from orchestration.resources import scenario_file
from orchestration.scenario import load_scenario
from support.tools import require, require_library

pytestmark = pytest.mark.integration

STOP = 2.0  # s
STEP = 1e-3  # s
N = 2000  # steps
#: m: the bound where host and reference step in the same order.
SAME_ORDER = 1e-12
#: m: fmpy's ``simulate_ssp`` starts every connector at 0, so the controller's first
#: sample sees x = 0 and the loop takes a second start-up transient (docs/hosts.md).
CONNECTOR_START = 5e-4

#: The scenarios of the matrix: (scenario file, overrides) by name.
SCENARIOS: dict[str, tuple[str, dict[str, object]]] = {
    "paper_no_load": ("paper_no_load.toml", {}),
    "pid_spring": ("paper_spring.toml", {"controller.algorithm": "pid"}),
}


@dataclass(frozen=True)
class Pair:
    """One column: the plant and controller fixtures, and the FMUs ``ehss export-ssp``
    packs (``native``: the native twins and ``EhssSourceNative``, the command's default;
    ``scenario``: these FMUs and the pythonfmu ``EhssSource``)."""

    plant: str
    controller: str
    fmus: str
    fmi: int = 2  # the FMI version ``ehss export-ssp --fmi`` packs


#: The columns. "mixed": the native C plant with the pythonfmu controller; "fmi3": the
#: native pair's FMI 3.0 twins (``ehss export-ssp --fmi 3``).
PAIRS = {"native": Pair("native_plant_fmu_path", "native_controller_fmu_path", "native"),
         "pythonfmu": Pair("plant_fmu_path", "controller_fmu_path", "scenario"),
         "mixed": Pair("native_plant_fmu_path", "controller_fmu_path", "scenario"),
         "fmi3": Pair("native_plant3_fmu_path", "native_controller3_fmu_path", "native", 3)}
#: The scenarios of each column where it runs fewer than all: none. The FMI 3.0 package,
#: like the others, holds copies whose starts are the scenario's values (``ehss export-fmu
#: --fmi 3``), so the hosts that apply no parameter bindings run the same system in the PID
#: spring scenario too.
PAIR_SCENARIOS: dict[str, tuple[str, ...]] = {}


def pair_cells() -> list[tuple[str, str]]:
    """(pair, scenario) of every column in every scenario it runs."""
    return [(pair, scenario) for scenario in SCENARIOS for pair in PAIRS
            if scenario in PAIR_SCENARIOS.get(pair, tuple(SCENARIOS))]

#: A run of one host on one package: (record rows it holds, plant x at those rows, m).
Trace = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Cell:
    """What a host's runner gets: the package, its plant FMU, a work folder, and the C
    host's executable of a platform (built once per module)."""

    ssp: Path
    plant: Path
    work: Path
    executable: Callable[[str], Path]


@dataclass(frozen=True)
class Host:
    """One row: the host, the distribution that brings it, the stepping it does, the bound
    on max |dx| against the reference and why; the columns it cannot run, each with the
    reason and the error text its failure must show."""

    name: str
    distribution: str
    algorithm: str  # the reference run's order: "jacobi" or "gauss-seidel"
    tolerance: float  # m
    why: str
    run: Callable[[Cell], Trace]
    cannot_run: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    needs_wine: bool = False


def _ehss_ssp(cell: Cell) -> Trace:
    frame = run_package(cell.ssp).frame
    return np.arange(N + 1), frame["plant.x"].to_numpy()


def _ecospy(cell: Cell) -> Trace:
    return np.arange(N + 1), tp.run_ecos_inprocess(cell.ssp, STEP, N, ["plant::x"])[:, 0]


def _ecos_cli(cell: Cell) -> Trace:
    require_library("libtbb.so.12")  # the ecos CLI links it
    return np.arange(N + 1), tp.run_ecos_cli(cell.ssp, STEP, STOP, cell.work)["plant::x"]


def _libcosim(cell: Cell) -> Trace:
    return np.arange(1, N + 1), tp.run_libcosim(cell.ssp, STEP, N, ["plant.x"]).values[:, 0]


def _container(cell: Cell) -> Trace:
    # x itself is not connected, so the container does not expose it; x_meas is, and the
    # scenario's sensors are ideal (x_meas = x, checked in a test below)
    fmu = tp.build_container(cell.ssp, STEP, cell.work)
    return np.arange(N + 1), tp.run_container(fmu, STEP, STOP,
                                              [f"{cell.plant.stem.lower()}.x_meas"])[:, 0]


def _fmpy_ssp(parameters: bool) -> Callable[[Cell], Trace]:
    def run(cell: Cell) -> Trace:
        x = tp.run_fmpy_ssp(cell.ssp, STEP, STOP, parameters=parameters)["plant.x"]
        return np.arange(1, N + 1), x[:N]  # its row k holds the values after step k + 1

    return run


def _chost(platform: str) -> Callable[[Cell], Trace]:
    def run(cell: Cell) -> Trace:
        system, _ = system_file(cell.ssp, cell.work, platform)
        done = run_host(cell.executable(platform), system, cell.work / "out.csv", platform)
        return np.arange(N + 1), done.column("plant.x")

    return run


#: Why the win64 C host cannot run a pythonfmu FMU, and what its failure shows.
NEEDS_WINDOWS_PYTHON = (
    "the pythonfmu controller's win64 DLL imports python3.dll, a Windows CPython that "
    "this Wine prefix does not have", "cannot load .*EhssController.dll .*error 126")
#: Why libcosim and fmpy's SSP runner cannot run FMI 3.0 FMUs, and what their failure shows.
LIBCOSIM_FMI2_ONLY = ("libcosimpy 0.0.6 refuses the package: libcosim imports FMI 1.0 and "
                      "2.0 FMUs (through FMI Library)", "Unable to create execution")
FMPY_SSP_FMI2_ONLY = ("fmpy's simulate_ssp instantiates every FMU as FMI 2.0 and looks for "
                      "binaries/linux64", "Cannot find shared library .*binaries/linux64/")

HOSTS = (
    Host("ehss run PACKAGE.ssp", "ehss-cosim", "gauss-seidel", SAME_ORDER,
         "this project's SSP import, in the package's Gauss-Seidel order", _ehss_ssp),
    Host("ecospy (in process)", "ecospy", "jacobi", SAME_ORDER,
         "Jacobi", _ecospy),
    Host("ecos CLI", "ecospy", "jacobi", 5e-7 + SAME_ORDER,
         "Jacobi; its CSV prints six decimals", _ecos_cli),
    Host("libcosimpy", "libcosimpy", "jacobi", SAME_ORDER,
         "Jacobi; h_k = t_k+1 - t_k from a nanosecond clock", _libcosim,
         cannot_run={"fmi3": LIBCOSIM_FMI2_ONLY}),
    Host("fmucontainer + fmpy", "fmu-manipulation-toolbox", "jacobi", SAME_ORDER,
         "Jacobi inside the container", _container),
    Host("fmpy simulate_ssp", "fmpy", "jacobi", CONNECTOR_START,
         "Jacobi, but every connector starts at 0 (the controller's first sample sees "
         "x = 0), so the loop takes another transient", _fmpy_ssp(parameters=True),
         cannot_run={"fmi3": FMPY_SSP_FMI2_ONLY}),
    Host("fmpy simulate_ssp, plain", "fmpy", "jacobi", CONNECTOR_START,
         "as a new user calls it, no parameter set: the FMUs' start values are the "
         "package's; connectors start at 0", _fmpy_ssp(parameters=False),
         cannot_run={"fmi3": FMPY_SSP_FMI2_ONLY}),
    Host("C host linux64", "ehss-cosim", "gauss-seidel", SAME_ORDER,
         "Gauss-Seidel in the package's order; a pythonfmu FMU loads the machine's "
         "shared libpython itself", _chost("linux64")),
    Host("C host win64 (Wine)", "ehss-cosim", "gauss-seidel", SAME_ORDER,
         "Gauss-Seidel in the package's order, the MinGW-w64 build under Wine",
         _chost("win64"), cannot_run={"pythonfmu": NEEDS_WINDOWS_PYTHON,
                                      "mixed": NEEDS_WINDOWS_PYTHON}, needs_wine=True),
)


@dataclass
class Case:
    """One column: the scenario on a pair of FMUs, its package and reference traces."""

    plant: Path
    controller: Path
    ssp: Path
    reference: dict[str, np.ndarray]  # algorithm -> plant x at rows 0..N, m
    x_meas_is_x: bool


@pytest.fixture(scope="module")
def cases(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """``cases(pair, scenario)``: the :class:`Case` of a column of :data:`PAIRS` in a
    scenario of :data:`SCENARIOS`, made once."""
    made: dict[tuple[str, str], Case] = {}

    def get(pair: str, scenario: str = "paper_no_load") -> Case:
        if (pair, scenario) not in made:
            spec = PAIRS[pair]
            file, extra = SCENARIOS[scenario]
            plant, controller = (request.getfixturevalue(f)
                                 for f in (spec.plant, spec.controller))
            if spec.fmus == "native":  # export-ssp takes the source beside the controller
                request.getfixturevalue("native_source_fmu_path" if spec.fmi == 2
                                        else "native_source3_fmu_path")
            overrides = {"stop_time": STOP, "step": STEP, "fmus.plant": str(plant),
                         "fmus.controller": str(controller), **extra}
            path = scenario_file(file)
            reference, x_meas_is_x = {}, True
            for algorithm in ("jacobi", "gauss-seidel"):
                frame = simulate(load_scenario(path, {**overrides,
                                                      "algorithm": algorithm})).frame
                reference[algorithm] = frame["plant.x"].to_numpy()
                x_meas_is_x &= bool(np.array_equal(frame["plant.x_meas"], frame["plant.x"]))
            ssp = export_scenario(load_scenario(path, overrides),
                                  tmp_path_factory.mktemp(pair) / f"{scenario}_{pair}.ssp",
                                  fmus=spec.fmus, fmi=spec.fmi)
            made[pair, scenario] = Case(plant, controller, ssp, reference, x_meas_is_x)
        return made[pair, scenario]

    return get


@pytest.fixture(scope="module")
def executables(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """``executables(platform)``: the C host built for ``platform``, once per module."""
    built: dict[str, Path] = {}

    def get(platform: str) -> Path:
        if platform not in built:
            built[platform] = build_host(platform, tmp_path_factory.mktemp(f"chost-{platform}"))
        return built[platform]

    return get


def dll_imports(dll: Path) -> set[str]:
    """The DLL names a win64 library imports (x86_64-w64-mingw32-objdump -p)."""
    text = subprocess.run([require("x86_64-w64-mingw32-objdump"), "-p", str(dll)], check=True,
                          capture_output=True, text=True).stdout
    return {line.split("DLL Name:")[1].strip() for line in text.splitlines()
            if "DLL Name:" in line}


def _version(distribution: str) -> str:
    return metadata.version(distribution)


@pytest.mark.parametrize(("pair", "scenario"), pair_cells())
@pytest.mark.parametrize("host", HOSTS, ids=[h.name for h in HOSTS])
def test_host_runs_the_scenario_like_this_master(host: Host, pair: str, scenario: str,
                                                 cases, executables, request, tmp_path,
                                                 record_property) -> None:
    case = cases(pair, scenario)
    if host.needs_wine:
        request.getfixturevalue("wine")
    cell = Cell(case.ssp, case.plant, tmp_path, executables)
    label = f"{host.name:26s} {_version(host.distribution):9s} {scenario:14s} {pair:10s}"
    if pair in host.cannot_run:
        reason, error = host.cannot_run[pair]
        with pytest.raises(Exception, match=error):  # noqa: B017 - each host its own type
            host.run(cell)
        if host.cannot_run[pair] is NEEDS_WINDOWS_PYTHON:
            dll = tmp_path / "fmus" / "controller" / "binaries" / "win64" / \
                f"{case.controller.stem}.dll"
            assert "python3.dll" in dll_imports(dll)
        record_property("host_matrix", f"{label} cannot run: {reason}")
        return
    rows, x = host.run(cell)
    reference = case.reference[host.algorithm][rows]
    assert x.shape == reference.shape
    dx = float(np.max(np.abs(x - reference)))
    record_property("host_matrix", f"{label} vs {host.algorithm:12s} max |dx| = {dx:.3g} m "
                    f"(bound {host.tolerance:.3g} m: {host.why})")
    assert np.ptp(x) > 0.02  # the loop tracked the 25 mm sine, not a flat trace
    assert dx <= host.tolerance, f"{host.name} / {pair} / {scenario}: max |dx| = {dx} m"


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_container_comparison_is_of_x_and_the_package_parameters_are_start_values(
        cases, scenario: str) -> None:
    """The container row compares x_meas, and the container and plain simulate_ssp run
    the FMUs on their start values: x_meas is x in these scenarios, and every value the
    package binds is its FMU's start value (export-ssp packs FMUs exported with them)."""
    from fmpy import read_model_description

    for pair in (p for p, s in pair_cells() if s == scenario):
        case = cases(pair, scenario)
        assert case.x_meas_is_x
        system = read_ssp(case.ssp, case.ssp.parent / "x")
        for component in system.components:
            starts = {v.name: v.start for v in read_model_description(
                str(component.fmu)).modelVariables}
            for name, value in component.parameters.items():
                start = starts[name]
                typed = (start in ("true", "1")) if isinstance(value, bool) else \
                    type(value)(start)
                assert typed == value, f"{pair}: {component.name}.{name}"


def test_the_pid_spring_package_differs_from_the_fmus_defaults(cases) -> None:
    """The spring scenario is the test of the exported starts: its law and its spring
    differ from the start values of the pair's own FMUs, so a host that ignored the
    package's bindings on those FMUs would run another system; the packed copies declare
    the scenario's values and have GUIDs of their own."""
    from fmpy import read_model_description

    for pair in (p for p, s in pair_cells() if s == "pid_spring"):
        case = cases(pair, "pid_spring")
        system = read_ssp(case.ssp, case.ssp.parent / "y")
        for component, original, names in (("controller", case.controller, ("algorithm",)),
                                           ("plant", case.plant, ("k_spring", "F_spring0"))):
            packed = next(c for c in system.components if c.name == component)
            theirs = read_model_description(str(original))
            ours = read_model_description(str(packed.fmu))
            assert ours.guid != theirs.guid
            starts = {v.name: v.start for v in theirs.modelVariables}
            for name in names:
                assert float(starts[name]) != float(packed.parameters[name]), (pair, name)


def test_jacobi_and_gauss_seidel_differ_by_the_one_step_delay(cases) -> None:
    """Why two references: the order changes the loop (one sample of delay in u)."""
    case = cases("pythonfmu")
    diff = np.max(np.abs(case.reference["jacobi"] - case.reference["gauss-seidel"]))
    assert 1e-5 < diff < 2e-3


def test_every_pair_packages_its_own_fmus(cases, native_source_fmu_path: Path) -> None:
    """Each package holds its pair and its source: the native package only native FMUs,
    the native source built from the current sources (not the committed copy)."""
    for pair in PAIRS:
        case = cases(pair)
        source = "EhssSourceNative.fmu" if PAIRS[pair].fmus == "native" else "EhssSource.fmu"
        if PAIRS[pair].fmi == 3:
            source = "EhssSourceNative3.fmu"
        with zipfile.ZipFile(case.ssp) as zf:
            fmus = {n for n in zf.namelist() if n.endswith(".fmu")}
            if source == native_source_fmu_path.name:
                with zipfile.ZipFile(native_source_fmu_path) as built, \
                        zipfile.ZipFile(zf.open(f"resources/{source}")) as packed:
                    assert packed.read("binaries/linux64/EhssSourceNative.so") == \
                        built.read("binaries/linux64/EhssSourceNative.so")
        assert fmus == {f"resources/{case.plant.name}", f"resources/{case.controller.name}",
                        f"resources/{source}"}
