"""Fresh virtual environments for the install and host tests: interpreters, venvs, and a
cached folder of dependency wheels.

Interpreters are found as ``$PYENV_ROOT/versions/X.Y.*/bin/pythonX.Y`` (default
``~/.pyenv``), else ``pythonX.Y`` on PATH. A missing one is a test failure that says so,
never a skip: the Python support statement in README.md is what these tests show.

Resolving the project's ~60 dependencies against the package registry takes about a
minute per Python; installing from a local folder of wheels takes seconds of it. So the
dependency wheels of each Python are downloaded once (``pip download``, a real resolution
against the registry for that interpreter) into ``~/.cache/ehss-cosim/wheelhouse/``, keyed
by the Python version and a hash of the requirements, and each test then installs into a
new venv from that folder only (``--no-index --find-links``).

The new venvs are made and filled by uv (``uv venv``, ``uv pip install``; pinned in the
test extra, found beside this interpreter or on PATH): the same interpreter, the same
wheels and the same installed files as ``python -m venv`` and pip, in a fraction of the
time (no pip bootstrapped into every venv; unpacked wheels reused from uv's cache).
"""

from __future__ import annotations

import glob
import hashlib
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

#: The cache root, shared with the compile cache (orchestration/resources.py: cache_dir).
CACHE = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ehss-cosim"


def interpreter(version: str) -> Path:
    """The ``python`` of CPython ``version`` (``"3.12"``); if none, the test fails with one
    line saying how to install it."""
    root = Path(os.environ.get("PYENV_ROOT") or Path.home() / ".pyenv")
    found = sorted(glob.glob(str(root / "versions" / f"{version}.*" / "bin" /
                                 f"python{version}")))
    if found:
        return Path(found[-1])
    on_path = shutil.which(f"python{version}")
    if on_path:
        probe = subprocess.run([on_path, "-c", "print(1)"], capture_output=True, text=True,
                               check=False)
        if probe.returncode == 0:
            return Path(on_path)
    pytest.fail(f"no CPython {version} found (looked in {root}/versions and on PATH): "
                f"install it, e.g. `pyenv install {version}`", pytrace=False)


def run(cmd: Sequence[str | Path], timeout: float = 900.0, **kw) -> subprocess.CompletedProcess:
    """Run ``cmd``; AssertionError with its output if it fails."""
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, check=False,
                          timeout=timeout, **kw)
    assert proc.returncode == 0, (f"{' '.join(map(str, cmd))} -> exit {proc.returncode}\n"
                                  f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def python_version(python: Path) -> str:
    """``"3.12.1"`` of the interpreter ``python``."""
    return run([python, "-c", "import platform; print(platform.python_version())"]
               ).stdout.strip()


def uv() -> Path:
    """The ``uv`` command (the test extra's pin, beside this interpreter, else on PATH);
    AssertionError if none."""
    beside = Path(sys.executable).parent / "uv"
    found = beside if beside.is_file() else shutil.which("uv")
    assert found, f"uv not found beside {sys.executable} or on PATH: pip install -e '.[test]'"
    return Path(found)


def make_venv(python: Path, dest: Path) -> Path:
    """A new venv of the interpreter ``python`` at ``dest`` (``uv venv``, no pip in it);
    returns its ``bin/python``."""
    run([uv(), "venv", "--quiet", "--clear", "--no-config", "--python", python, dest])
    venv_python = dest / "bin" / "python"
    assert venv_python.is_file(), f"uv venv made no {venv_python}"
    return venv_python


def install(venv_python: Path, *args: str | Path) -> None:
    """``uv pip install`` ``args`` into the venv of ``venv_python``."""
    run([uv(), "pip", "install", "--quiet", "--no-config", "--python", venv_python, *args])


def wheelhouse(python: Path, requirements: Sequence[str]) -> Path:
    """A folder with a wheel of every distribution ``requirements`` resolve to for
    ``python``, downloaded from the registry on first use and cached."""
    version = python_version(python)
    key = hashlib.sha256("\n".join(sorted(requirements)).encode()).hexdigest()[:16]
    folder = CACHE / "wheelhouse" / f"py{version}-{key}"
    marker = folder / ".ehss-ready"
    if not marker.is_file():
        tmp = folder.with_name(folder.name + ".tmp")
        shutil.rmtree(tmp, ignore_errors=True)
        run([python, "-m", "venv", tmp / "venv"])  # with pip, for its resolver
        run([tmp / "venv" / "bin" / "python", "-m", "pip", "download", "--quiet",
             "--disable-pip-version-check", "--only-binary=:all:", "-d", tmp / "wheels",
             *requirements])
        shutil.rmtree(folder, ignore_errors=True)
        (tmp / "wheels").rename(folder)
        shutil.rmtree(tmp, ignore_errors=True)
        marker.write_text("\n".join(requirements) + "\n")
    return folder


def install_offline(venv_python: Path, wheels: Path, *targets: str | Path) -> None:
    """Install ``targets`` into the venv from the folder ``wheels`` only."""
    install(venv_python, "--no-index", "--find-links", wheels, *targets)


def per_version(versions: Sequence[str], job: Callable[[str], Path]) -> dict[str, Path]:
    """``job(version)`` for every Python version of ``versions``, run at the same time (the
    venv-making jobs wait on pip and the registry much more than on the CPU); their results
    by version, the first failure re-raised."""
    with ThreadPoolExecutor(max_workers=len(versions) or 1) as pool:
        futures = {version: pool.submit(job, version) for version in versions}
        return {version: future.result() for version, future in futures.items()}
