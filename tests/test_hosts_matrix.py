"""The host matrix (docs/hosts.md): every FMI host that installs from the package
registries runs the paper no-load scenario with each pair of FMUs, and its position trace
is compared with this project's master running the same FMUs.

Rows are :data:`HOSTS`, columns :data:`PAIRS`. Each host runs the SSP package that
``ehss export-ssp`` writes for the pair (2 s of ``scenarios/paper_no_load.toml``: 2000
steps of 1 ms, long enough for the adaptive law to act, short enough for CI); the
reference is :func:`orchestration.api.simulate` of the same scenario and FMUs in the
stepping order the host uses. Where the order is the same the trace must agree to
:data:`SAME_ORDER` (1e-12 m); where a host differs by design the bound and the reason are
stated in its row. Every cell's max |dx| is printed in the test summary ("host matrix").
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import simulate
from orchestration.apps.ssp import third_party as tp
from orchestration.apps.ssp.export import export_scenario
from orchestration.apps.ssp.reader import read_ssp
from orchestration.apps.ssp.run_ssp import run_package
from orchestration.resources import scenario_file
from orchestration.scenario import load_scenario
from plant_fmu.build import build_native_fmu

pytestmark = pytest.mark.integration

STOP = 2.0  # s
STEP = 1e-3  # s
N = 2000  # steps
#: m: the bound where host and reference step in the same order.
SAME_ORDER = 1e-12

#: Column -> (plant fixture, controller fixture). "mixed": the native C plant with the
#: pythonfmu controller.
PAIRS = {"pythonfmu": ("plant_fmu_path", "controller_fmu_path"),
         "mixed": ("native_plant_path", "controller_fmu_path")}

#: A run of one host on one package: (record rows it holds, plant x at those rows, m).
Trace = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Host:
    """One row: the host, the distribution that brings it, the stepping it does, the bound
    on max |dx| against the reference and why."""

    name: str
    distribution: str
    algorithm: str  # the reference run's order: "jacobi" or "gauss-seidel"
    tolerance: float  # m
    why: str
    run: Callable[[Path, Path, Path], Trace]  # (package, plant FMU, work dir) -> trace


def _ehss_ssp(ssp: Path, plant: Path, work: Path) -> Trace:
    frame = run_package(ssp).frame
    return np.arange(N + 1), frame["plant.x"].to_numpy()


def _ecospy(ssp: Path, plant: Path, work: Path) -> Trace:
    return np.arange(N + 1), tp.run_ecos_inprocess(ssp, STEP, N, ["plant::x"])[:, 0]


def _ecos_cli(ssp: Path, plant: Path, work: Path) -> Trace:
    return np.arange(N + 1), tp.run_ecos_cli(ssp, STEP, STOP, work)["plant::x"]


def _libcosim(ssp: Path, plant: Path, work: Path) -> Trace:
    return np.arange(1, N + 1), tp.run_libcosim(ssp, STEP, N, ["plant.x"]).values[:, 0]


def _container(ssp: Path, plant: Path, work: Path) -> Trace:
    # x itself is not connected, so the container does not expose it; x_meas is, and the
    # scenario's sensors are ideal (x_meas = x, checked in the test)
    fmu = tp.build_container(ssp, STEP, work)
    return np.arange(N + 1), tp.run_container(fmu, STEP, STOP,
                                              [f"{plant.stem.lower()}.x_meas"])[:, 0]


def _fmpy_ssp(ssp: Path, plant: Path, work: Path) -> Trace:
    x = tp.run_fmpy_ssp(ssp, STEP, STOP)["plant.x"]
    return np.arange(1, N + 1), x[:N]  # its row k holds the values after step k + 1


HOSTS = (
    Host("ehss run PACKAGE.ssp", "ehss-cosim", "gauss-seidel", SAME_ORDER,
         "this project's SSP import, in the package's Gauss-Seidel order", _ehss_ssp),
    Host("ecospy (in process)", "ecospy", "jacobi", SAME_ORDER,
         "Jacobi", _ecospy),
    Host("ecos CLI", "ecospy", "jacobi", 5e-7 + SAME_ORDER,
         "Jacobi; its CSV prints six decimals", _ecos_cli),
    Host("libcosimpy", "libcosimpy", "jacobi", SAME_ORDER,
         "Jacobi; h_k = t_k+1 - t_k from a nanosecond clock", _libcosim),
    Host("fmucontainer + fmpy", "fmu-manipulation-toolbox", "jacobi", SAME_ORDER,
         "Jacobi inside the container", _container),
    Host("fmpy simulate_ssp", "fmpy", "jacobi", 1e-3,
         "Jacobi, but every connector starts at 0 (the controller's first sample sees "
         "x = 0), so the loop takes another transient", _fmpy_ssp),
)


@pytest.fixture(scope="module")
def native_plant_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``EhssPlantNative.fmu`` built from the current sources."""
    return build_native_fmu(tmp_path_factory.mktemp("native"))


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
    """``cases(pair)``: the :class:`Case` of a column of :data:`PAIRS`, made once."""
    made: dict[str, Case] = {}

    def get(pair: str) -> Case:
        if pair not in made:
            plant, controller = (request.getfixturevalue(f) for f in PAIRS[pair])
            overrides = {"stop_time": STOP, "step": STEP, "fmus.plant": str(plant),
                         "fmus.controller": str(controller)}
            path = scenario_file("paper_no_load.toml")
            reference, x_meas_is_x = {}, True
            for algorithm in ("jacobi", "gauss-seidel"):
                frame = simulate(load_scenario(path, {**overrides,
                                                      "algorithm": algorithm})).frame
                reference[algorithm] = frame["plant.x"].to_numpy()
                x_meas_is_x &= bool(np.array_equal(frame["plant.x_meas"], frame["plant.x"]))
            ssp = export_scenario(load_scenario(path, overrides),
                                  tmp_path_factory.mktemp(pair) / f"paper_no_load_{pair}.ssp",
                                  fmus="scenario")
            made[pair] = Case(plant, controller, ssp, reference, x_meas_is_x)
        return made[pair]

    return get


def _version(distribution: str) -> str:
    return metadata.version(distribution)


@pytest.mark.parametrize("pair", list(PAIRS))
@pytest.mark.parametrize("host", HOSTS, ids=[h.name for h in HOSTS])
def test_host_runs_the_paper_scenario_like_this_master(host: Host, pair: str, cases,
                                                       tmp_path, record_property) -> None:
    case = cases(pair)
    rows, x = host.run(case.ssp, case.plant, tmp_path)
    reference = case.reference[host.algorithm][rows]
    assert x.shape == reference.shape
    dx = float(np.max(np.abs(x - reference)))
    record_property("host_matrix", f"{host.name:24s} {_version(host.distribution):9s} "
                    f"{pair:10s} vs {host.algorithm:12s} max |dx| = {dx:.3g} m "
                    f"(bound {host.tolerance:.3g} m: {host.why})")
    assert np.ptp(x) > 0.02  # the loop tracked the 25 mm sine, not a flat trace
    assert dx <= host.tolerance, f"{host.name} / {pair}: max |dx| = {dx} m"


def test_container_comparison_is_of_x_and_the_package_parameters_are_start_values(cases):
    """The container row compares x_meas and runs the FMUs on their start values: both are
    the same as x and the package's parameters for this scenario, checked here."""
    from fmpy import read_model_description

    for pair in PAIRS:
        case = cases(pair)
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


def test_jacobi_and_gauss_seidel_differ_by_the_one_step_delay(cases) -> None:
    """Why two references: the order changes the loop (one sample of delay in u)."""
    case = cases("pythonfmu")
    diff = np.max(np.abs(case.reference["jacobi"] - case.reference["gauss-seidel"]))
    assert 1e-5 < diff < 2e-3


def test_every_pair_packages_its_own_fmus(cases) -> None:
    for pair in PAIRS:
        case = cases(pair)
        with zipfile.ZipFile(case.ssp) as zf:
            names = set(zf.namelist())
        assert {f"resources/{case.plant.name}", f"resources/{case.controller.name}"} <= names
