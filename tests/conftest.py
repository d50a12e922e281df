"""Shared fixtures: the project's FMUs, built once per test session from the sources; the
two tiers of the suite; and how the suite splits over parallel workers.

Every test is ``unit`` or ``integration`` (markers declared in pyproject.toml): a test that
uses a fixture of :data:`FMU_FIXTURES` (or names one as a parameter) builds or runs FMUs,
or compiles their C code, and is ``integration``, as is every test marked so itself or by
its module (Dask clusters, subprocesses, third-party masters); all others are ``unit``.
``make test`` runs both, ``make test-fast`` the unit tier.

``make test`` runs the suite on two pytest-xdist workers (``-n 2 --dist loadgroup``,
pyproject.toml). Each worker is a process of its own, so what tests share is shared on
purpose:

* The FMUs of the session fixtures are built once per session, by whichever worker asks
  first, into one folder that all workers read (:func:`shared_dir`, under a file lock).
* The tests of a module that share a module- or class-scoped fixture (a Dask cluster, a
  built package, a fresh venv) form one group and run on one worker, so the fixture is
  made once (:func:`pytest_collection_modifyitems`).
* The Wine prefix is initialised under a file lock; Wine itself serves several processes.

Without ``-n`` (``pytest tests/test_x.py``) everything runs in this one process as before.

A test whose system tool is missing fails with one line naming the Debian package to
install (:func:`pytest_runtest_makereport`, tests/support/tools.py); nothing is skipped.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

# A pythonfmu FMU run in a test process puts its resources/ first on sys.path, and they
# bundle pythonfmu's Python runtime without its binaries: a later first import of
# pythonfmu's builder (building a pythonfmu FMU, e.g. the SSP export's source) would take
# that copy and build an FMU without binaries. So every process imports the installed
# builder before any FMU runs (docs/hosts.md, the pythonfmu row of the host bugs).
import pythonfmu.builder  # noqa: F401 - before any FMU runs
from filelock import FileLock

#: Fixtures that build FMUs or compile their native code (here and in test modules).
FMU_FIXTURES = frozenset({"fmu_dir", "plant_fmu_path", "controller_fmu_path",
                          "native_plant_fmu_path", "native_controller_fmu_path",
                          "native_source_fmu_path", "wine", "native_package",
                          "interop_package", "tiny", "tiny_fmus", "tiny_dir", "source_fmu",
                          "native_fmus", "native", "ext", "native_plant3_fmu_path",
                          "native_controller3_fmu_path", "native_source3_fmu_path"})
#: Fixture scopes that tie the tests of a module to one worker.
SHARED_SCOPES = frozenset({"module", "class", "package"})


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist reads the groups
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test ``unit`` or ``integration`` (see the module docstring), and put the
    tests of a module that share a module- or class-scoped fixture into one
    ``xdist_group`` named after the module."""
    for item in items:
        spec = getattr(item, "callspec", None)
        named = {v for v in spec.params.values() if isinstance(v, str)} if spec else set()
        if FMU_FIXTURES & (set(item.fixturenames) | named):
            item.add_marker(pytest.mark.integration)
        if item.get_closest_marker("integration") is None:
            item.add_marker(pytest.mark.unit)
        info = getattr(item, "_fixtureinfo", None)
        defs = info.name2fixturedefs.values() if info is not None else ()
        if any(d.scope in SHARED_SCOPES for chain in defs for d in chain):
            item.add_marker(pytest.mark.xdist_group(item.path.stem))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """A test or fixture stopped by a missing build tool (PlatformError: a compiler or
    Python.h, the message naming its Debian package) is reported as that one line, not a
    traceback through the build (tests/support/tools.py has the tests' own checks)."""
    from fmu_common.platforms import PlatformError

    outcome = yield
    report = outcome.get_result()
    if call.excinfo is not None and call.excinfo.errisinstance(PlatformError):
        report.longrepr = f"{item.nodeid}: {call.excinfo.value}"


def shared_dir(tmp_path_factory: pytest.TempPathFactory, name: str) -> Path:
    """The folder ``name`` that every process of this test session sees: under the
    session's base temporary folder (with xdist, the one that holds each worker's)."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    folder = root / name
    folder.mkdir(exist_ok=True)
    return folder


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh directory for FMUs built from the current sources, shared by the session's
    workers."""
    return shared_dir(tmp_path_factory, "fmus")


#: The session FMU fixtures: name -> (module, its builder taking the folder, what it gives).
SESSION_FMUS = {
    "plant_fmu_path": ("plant_fmu.build", "build_fmu",
                       "``EhssPlant.fmu`` built from the current sources (never the committed "
                       "copy)."),
    "controller_fmu_path": ("controller_fmu.build", "build_fmu",
                            "``EhssController.fmu`` built from the current sources (never the "
                            "committed copy)."),
    "native_plant_fmu_path": ("plant_fmu.build", "build_native_fmu",
                              "``EhssPlantNative.fmu`` built from the current sources."),
    "native_controller_fmu_path": ("controller_fmu.build", "build_native_fmu",
                                   "``EhssControllerNative.fmu`` built from the current "
                                   "sources."),
    "native_source_fmu_path": ("orchestration.apps.ssp.source_fmu.native",
                               "build_native_source_fmu",
                               "``EhssSourceNative.fmu`` built from the current sources."),
    "native_plant3_fmu_path": ("plant_fmu.build", "build_native_fmu3",
                               "``EhssPlantNative3.fmu`` (FMI 3.0) built from the current "
                               "sources."),
    "native_controller3_fmu_path": ("controller_fmu.build", "build_native_fmu3",
                                    "``EhssControllerNative3.fmu`` (FMI 3.0) built from the "
                                    "current sources."),
    "native_source3_fmu_path": ("orchestration.apps.ssp.source_fmu.native",
                                "build_native_source_fmu3",
                                "``EhssSourceNative3.fmu`` (FMI 3.0) built from the current "
                                "sources."),
}


def _session_fmu(name: str, module: str, builder: str, doc: str) -> Callable[[Path], Path]:
    """The session fixture ``name``: ``module.builder(fmu_dir)``, run once per session (the
    first worker to ask builds, under a file lock; the others take its file)."""

    def fixture(fmu_dir: Path) -> Path:
        record = fmu_dir / f"{name}.path"
        with FileLock(fmu_dir / f"{name}.lock"):
            if not record.is_file():
                built = getattr(importlib.import_module(module), builder)(fmu_dir)
                record.write_text(str(built))
        return Path(record.read_text())

    fixture.__doc__ = doc
    return pytest.fixture(scope="session", name=name)(fixture)


for _name, (_module, _builder, _doc) in SESSION_FMUS.items():
    globals()[_name] = _session_fmu(_name, _module, _builder, _doc)


@pytest.fixture(scope="session")
def wine(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The ``wine`` command, its prefix initialised (the first run of Wine creates it,
    about 15 s; later runs take a fraction of a second; one worker at a time). Wine and
    MinGW-w64 are test dependencies (.ci/run installs them): missing, the test fails with
    one line naming the package (tests/support/tools.py)."""
    import subprocess

    from support.tools import require

    exe = require("wine")
    require("x86_64-w64-mingw32-gcc")
    with FileLock(shared_dir(tmp_path_factory, "wine") / "wineboot.lock"):
        subprocess.run([exe, "wineboot", "--init"], env={**os.environ, "WINEDEBUG": "-all"},
                       capture_output=True, timeout=300, check=True)
    return exe


@pytest.fixture(scope="session")
def interop_package(plant_fmu_path: Path, controller_fmu_path: Path,
                    tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference case (tests/support/reference_case.py), 0.3 s, as an SSP package."""
    from orchestration.apps.ssp.export import export_scenario
    from support.reference_case import PACKAGE_STOP, interop_scenario

    scenario = interop_scenario(plant_fmu_path, controller_fmu_path, stop_time=PACKAGE_STOP)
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
    unconfigure hooks. An xdist worker ends the same way: it has sent its last report to
    the controller (in ``pytest_sessionfinish``), and the controller's status is the run's.
    """
    if not _EXIT_STATUS:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS[-1])
