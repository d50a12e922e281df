"""pythonfmu's teardown and resources, as the FMUs work around them (fmu_common/c/
pythonfmu_loader.h, fmu_common/pythonfmu_entry.py; docs/interop.md).

A C host of the project's own (tests/support/fmi_host.c, no Python, no LD_PRELOAD) loads
the pythonfmu FMUs together and must exit 0 every time: instantiate + free with nothing
between, a full run, and instances freed by an atexit handler during exit() (a host whose
instances are owned by a static object). The exit-time double free of pythonfmu 0.7
depends on the heap layout (address-space randomisation), so every mode runs several
times, and so does a full run in a Python host (fmpy), where that abort showed most. The
leak test runs 1,000 instantiate/initialise/step/free cycles and bounds the growth of the
resident set per instance: pythonfmu alone keeps about 35 kB of every instance of our
slaves; with the entry module about 2 kB remain (pythonfmu's strings of the one class).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

pytestmark = pytest.mark.integration

HOST_SOURCE = Path(__file__).resolve().parent / "support" / "fmi_host.c"
C_DIR = Path(__file__).resolve().parents[1] / "fmu_common" / "c"
#: The C hosts' loader (fmi2_loader.h).
LOADER_DIR = Path(__file__).resolve().parents[1] / "orchestration" / "apps" / "ssp" / "chost"
#: Runs of each mode (the exit-time abort was intermittent: 2 to 13 in 20 runs).
REPEATS = 8
#: Leak cycles, and the bound on the resident-set growth per instance, kB.
CYCLES = 1000
LEAK_BOUND_KB = 5.0


@pytest.fixture(scope="module")
def host(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The C host, compiled with the pinned FMI headers and the C hosts' loader."""
    exe = tmp_path_factory.mktemp("host") / "fmi_host"
    subprocess.run(["gcc", "-O2", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                    f"-I{C_DIR}", f"-I{LOADER_DIR}", str(HOST_SOURCE), "-o", str(exe),
                    "-ldl"], check=True)
    return exe


@pytest.fixture(scope="module")
def unzipped(plant_fmu_path: Path, controller_fmu_path: Path,
             tmp_path_factory: pytest.TempPathFactory) -> dict[str, list[str]]:
    """{model identifier: [folder, identifier, GUID]} of the pythonfmu FMUs, unpacked."""
    from orchestration.apps.ssp.source_fmu import build_source_fmu
    from orchestration.apps.ssp.source_table import SignalTable

    root = tmp_path_factory.mktemp("teardown")
    source = build_source_fmu(SignalTable(0.0, 1e-3, {"x_ref": [0.035] * 20},
                                          units={"x_ref": "m"}), root / "source")
    out = {}
    for fmu in (plant_fmu_path, controller_fmu_path, source):
        md = read_model_description(str(fmu))
        identifier = md.coSimulation.modelIdentifier
        out[identifier] = [extract(str(fmu), str(root / identifier)), identifier, md.guid]
    return out


def _environment() -> dict[str, str]:
    """The test process's environment without any preloaded library."""
    env = dict(os.environ)
    env.pop("LD_PRELOAD", None)
    return env


def _run_host(host: Path, mode: str, n: int, fmus: list[list[str]]) -> subprocess.CompletedProcess:
    args = [str(host), mode, str(n), *(a for fmu in fmus for a in fmu)]
    return subprocess.run(args, capture_output=True, text=True, timeout=300,
                          env=_environment(), check=False)


@pytest.mark.parametrize("mode", ["instfree", "full", "static"])
def test_c_host_without_python_exits_cleanly(host: Path, unzipped: dict[str, list[str]],
                                             mode: str) -> None:
    """Every pythonfmu FMU in one C process, REPEATS times: exit status 0, no failed call."""
    for run in range(REPEATS):
        done = _run_host(host, mode, 20, list(unzipped.values()))
        assert done.returncode == 0, (f"run {run}: exit {done.returncode}\n{done.stderr}")
        assert "0 failures" in done.stderr, done.stderr
    if mode == "static":  # the instances were freed by the atexit handler, during exit()
        assert "freed at exit, 0 failures" in done.stderr


def test_python_host_full_run_exits_cleanly(unzipped: dict[str, list[str]],
                                            tmp_path: Path) -> None:
    """A full run of every pythonfmu FMU in fmpy, REPEATS times, output to a file (where
    pythonfmu's exit-time double free aborted most runs): exit status 0."""
    driver = Path(__file__).resolve().parent / "support" / "fmi_sequences.py"
    for run in range(REPEATS):
        for folder, identifier, _guid in unzipped.values():
            out = tmp_path / f"{identifier}_{run}.txt"
            with out.open("w") as handle:
                done = subprocess.run([sys.executable, str(driver), folder, "full_run",
                                       "instantiate_then_free"], stdout=handle,
                                      stderr=subprocess.STDOUT, timeout=300, check=False)
            assert done.returncode == 0, f"{identifier} run {run}: exit {done.returncode}\n" \
                                         f"{out.read_text()[-2000:]}"


@pytest.mark.parametrize("identifier", ["EhssPlant", "EhssController"])
def test_instances_do_not_leak(host: Path, unzipped: dict[str, list[str]],
                               identifier: str) -> None:
    """1,000 instantiate/initialise/step/terminate/free cycles in the C host: the resident
    set grows by less than LEAK_BOUND_KB per instance from cycle 100 to cycle 1,000."""
    done = _run_host(host, "cycles", CYCLES, [unzipped[identifier]])
    assert done.returncode == 0, done.stderr
    rss = {int(c): int(kb) for c, kb in re.findall(r"^rss (\d+) (\d+)$", done.stdout, re.M)}
    first, last = CYCLES // 10, CYCLES
    per_instance = (rss[last] - rss[first]) / (last - first)
    print(f"{identifier}: {per_instance:.2f} kB per instance "
          f"({rss[first]} kB at cycle {first}, {rss[last]} kB at cycle {last})")
    assert per_instance < LEAK_BOUND_KB
