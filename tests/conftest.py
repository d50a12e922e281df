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
                          "native_plant_fmu_path", "native_controller_fmu_path",
                          "native_source_fmu_path", "wine", "native_package",
                          "interop_package", "tiny", "tiny_fmus", "tiny_dir", "source_fmu",
                          "native_fmus", "native", "ext"})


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
def native_plant_fmu_path(fmu_dir: Path) -> Path:
    """``EhssPlantNative.fmu`` built from the current sources."""
    from plant_fmu.build import build_native_fmu

    return build_native_fmu(fmu_dir)


@pytest.fixture(scope="session")
def native_controller_fmu_path(fmu_dir: Path) -> Path:
    """``EhssControllerNative.fmu`` built from the current sources."""
    from controller_fmu.build import build_native_fmu

    return build_native_fmu(fmu_dir)


@pytest.fixture(scope="session")
def native_source_fmu_path(fmu_dir: Path) -> Path:
    """``EhssSourceNative.fmu`` built from the current sources."""
    from orchestration.apps.ssp.source_fmu.native import build_native_source_fmu

    return build_native_source_fmu(fmu_dir)


@pytest.fixture(scope="session")
def wine() -> str:
    """The ``wine`` command, its prefix initialised (the first run of Wine creates it,
    about 15 s; later runs take a fraction of a second). Wine and MinGW-w64 are test
    dependencies (.ci/run installs them): missing, the test fails."""
    import os
    import shutil
    import subprocess

    exe = shutil.which("wine")
    assert exe is not None, "wine not found (Debian: apt-get install wine wine64)"
    assert shutil.which("x86_64-w64-mingw32-gcc"), \
        "x86_64-w64-mingw32-gcc not found (Debian: apt-get install gcc-mingw-w64-x86-64)"
    subprocess.run([exe, "wineboot", "--init"], env={**os.environ, "WINEDEBUG": "-all"},
                   capture_output=True, timeout=300, check=True)
    return exe


@pytest.fixture(scope="session")
def interop_package(plant_fmu_path: Path, controller_fmu_path: Path,
                    tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference case (tests/support/reference_case.py), 0.3 s, as an SSP package."""
    from orchestration.apps.ssp.export import export_scenario
    from support.reference_case import interop_scenario

    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=0.3)
    return export_scenario(scenario, tmp_path_factory.mktemp("interop") / "loop.ssp",
                           fmus="scenario")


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


_EXIT_STATUS: list[int] = []


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Keep the session's exit status for :func:`pytest_unconfigure`."""
    _EXIT_STATUS.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config: pytest.Config) -> None:
    """End the test process without its exit-time destructors, with pytest's status.

    The suite loads pythonfmu 0.7 FMUs in this process, among them plain pythonfmu FMUs
    built by the tests (tests/support/tiny_fmus.py) that lack the project's teardown
    workarounds. pythonfmu's library destroys its global interpreter state twice in
    ``exit()`` (docs/interop.md, "pythonfmu's teardown"; docs/hosts.md), which aborts the
    process now and then with ``corrupted double-linked list`` after every test has passed.
    Everything pytest reports is written by now; this runs after the other plugins'
    unconfigure hooks.
    """
    if not _EXIT_STATUS:
        return
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS[-1])
