"""Load and instantiate an FMU in a child process before the master does it in its own.

A broken FMU can do worse than return an error: a shared library that crashes when it is
loaded, a pythonfmu FMU without its ``resources`` folder (its ``fmi2Instantiate``
dereferences a null pointer) kill the process that loads them, and one that hangs hangs
it. The master loads FMUs into its own process (the 1 ms loop calls them directly), so
before it loads an FMU *file* for the first time, a child process
(``python -m orchestration.master.probe FMU``) extracts, loads and instantiates it exactly
as :class:`~orchestration.master.execution.Runner` does, then exits without any further
call. A crash, a hang (:data:`PROBE_TIMEOUT`) or a refusal there becomes a one-line
:class:`~orchestration.errors.UserInputError` here, with the master untouched.

The cheap checks come first and need no child: :func:`~.model_description.check_system`
has already refused a file that is no zip archive, has no binary for this platform or a
binary that is not a shared library. An FMU that passed the probe is recorded under its
SHA-256 (with the platform and the Python and fmpy versions) in
``resources.cache_dir()/fmu-probes``, so each FMU file is probed once per machine, about
a second, and every later run starts at once.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from orchestration.errors import one_line
from orchestration.files import atomic_write_text
from orchestration.resources import cache_dir

#: Seconds the child may take to load and instantiate an FMU.
PROBE_TIMEOUT = 120.0
#: The child's last line when the FMU loaded and instantiated.
_OK = "ehss-probe: instantiated"
_REFUSED = 3


def _marker(sha256: str) -> Path:
    from fmpy import __version__ as fmpy_version
    from fmpy import platform

    version = f"py{sys.version_info.major}{sys.version_info.minor}-fmpy{fmpy_version}"
    return cache_dir() / "fmu-probes" / f"{sha256}-{platform}-{version}.ok"


def probe_problem(path: Path, sha256: str) -> str | None:
    """Why the FMU ``path`` (SHA-256 ``sha256``) cannot be loaded and instantiated, found
    in a child process; None if it can (remembered, so the next call is a file lookup)."""
    marker = _marker(sha256)
    if marker.is_file():
        return None
    command = [sys.executable, "-m", "orchestration.master.probe", str(path)]
    try:
        proc = subprocess.run(command, capture_output=True, text=True, errors="replace",
                              timeout=PROBE_TIMEOUT, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return (f"did not finish loading and instantiating within {PROBE_TIMEOUT:g} s in a "
                f"test process (not loaded here)")
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    if proc.returncode == 0 and lines and lines[-1] == _OK:
        try:
            marker.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(marker, f"{path}\n")
        except OSError:
            pass  # an unwritable cache only costs the next run another probe
        return None
    if proc.returncode == _REFUSED and lines:
        return one_line(lines[-1])
    if proc.returncode < 0:
        try:
            name = signal.Signals(-proc.returncode).name
        except ValueError:
            name = f"signal {-proc.returncode}"
        return (f"crashed a test process with {name} while it was loaded and instantiated "
                f"(a broken FMU; not loaded here)")
    detail = (proc.stderr.strip().splitlines() or ["no message"])[-1]
    return (f"a test process that loaded and instantiated it exited with status "
            f"{proc.returncode}: {one_line(detail, 120)}")


def _child(path: Path) -> int:
    """Extract, load and instantiate ``path`` as the runner does; print the outcome."""
    from fmpy import extract

    from orchestration.master.fmi import FmuLoadError, open_instance
    from orchestration.master.model_description import read_fmu_info

    problems: list[str] = []
    info = read_fmu_info(path, problems, "fmu", binaries=True)
    if info is None:
        print(problems[0].removeprefix("fmu: "), flush=True)
        return _REFUSED
    folder = tempfile.mkdtemp(prefix="ehss-probe-")
    try:
        unzip = extract(str(path), unzipdir=folder)
        open_instance("probe", info, unzip)
    except FmuLoadError as exc:
        print(exc, flush=True)
        return _REFUSED
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(_OK, flush=True)
    return 0


if __name__ == "__main__":
    # no fmi2FreeInstance nor interpreter teardown: the probe is about loading only
    sys.stdout.flush()
    os._exit(_child(Path(sys.argv[1])))
