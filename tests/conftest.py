"""Shared fixtures: the project's FMUs, built once per test session from the sources; and
the two tiers of the suite.

Every test is ``unit`` or ``integration`` (markers declared in pyproject.toml): a test that
uses a fixture of :data:`FMU_FIXTURES` (or names one as a parameter) builds or runs FMUs,
or compiles their C code, and is ``integration``, as is every test marked so itself or by
its module (Dask clusters, subprocesses, third-party masters); all others are ``unit``.
``make test`` runs both, ``make test-fast`` the unit tier.
"""

from __future__ import annotations

from pathlib import Path

import pytest

#: Fixtures that build FMUs or compile their native code (here and in test modules).
FMU_FIXTURES = frozenset({"fmu_dir", "plant_fmu_path", "controller_fmu_path",
                          "interop_package", "tiny", "tiny_fmus", "tiny_dir", "source_fmu",
                          "native_fmus", "native"})


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test ``unit`` or ``integration`` (see the module docstring)."""
    for item in items:
        spec = getattr(item, "callspec", None)
        named = {v for v in spec.params.values() if isinstance(v, str)} if spec else set()
        if FMU_FIXTURES & (set(item.fixturenames) | named):
            item.add_marker(pytest.mark.integration)
        if item.get_closest_marker("integration") is None:
            item.add_marker(pytest.mark.unit)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh directory for FMUs built from the current sources."""
    return tmp_path_factory.mktemp("fmus")


@pytest.fixture(scope="session")
def plant_fmu_path(fmu_dir: Path) -> Path:
    """``EhssPlant.fmu`` built from the current sources (never the committed copy)."""
    from plant_fmu.build import build_fmu

    return build_fmu(fmu_dir)


@pytest.fixture(scope="session")
def controller_fmu_path(fmu_dir: Path) -> Path:
    """``EhssController.fmu`` built from the current sources (never the committed copy)."""
    from controller_fmu.build import build_fmu

    return build_fmu(fmu_dir)


@pytest.fixture(scope="session")
def interop_package(plant_fmu_path: Path, controller_fmu_path: Path,
                    tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference case (tests/support/reference_case.py), 0.3 s, as an SSP package."""
    from orchestration.apps.ssp.export import export_scenario
    from support.reference_case import interop_scenario

    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.3)
    return export_scenario(scenario, tmp_path_factory.mktemp("interop") / "loop.ssp")


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Print the lines tests recorded with ``record_property("host_matrix", line)``: each
    cell of tests/test_hosts_matrix.py with its max |dx| (docs/hosts.md)."""
    reports = [r for key in ("passed", "failed") for r in terminalreporter.stats.get(key, [])]
    lines = [value for r in reports if getattr(r, "when", "") == "call"
             for name, value in r.user_properties if name == "host_matrix"]
    if lines:
        terminalreporter.section("host matrix: max |dx| of plant.x against this master")
        for line in lines:
            terminalreporter.write_line(line)
