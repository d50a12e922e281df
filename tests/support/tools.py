"""The system tools the tests need, the Debian package that has each, and the one-line
failure of a test whose tool is missing.

The suite skips nothing for a missing tool: CI installs every package (.ci/run, and the
README's ``apt-get install`` line). On a machine without one, the tests that need it fail
with one line naming the package to install, never a fixture traceback. The build's own
errors (:class:`fmu_common.platforms.PlatformError`: a missing compiler or ``Python.h``)
are shortened to their one line by ``tests/conftest.py``.

:func:`path_without` (from :mod:`fmu_common.platforms`) gives a ``PATH`` on which some
commands are hidden, to test what a machine without them does.
"""

from __future__ import annotations

import ctypes
import shutil

import pytest

from fmu_common.platforms import path_without

__all__ = ["PACKAGES", "missing_line", "path_without", "require", "require_library"]

#: Command or shared library -> the Debian package that installs it.
PACKAGES: dict[str, str] = {
    "gcc": "gcc",
    "make": "make",
    "git": "git",
    "x86_64-w64-mingw32-gcc": "gcc-mingw-w64-x86-64",
    "x86_64-w64-mingw32-objdump": "gcc-mingw-w64-x86-64",
    "wine": "wine wine64",
    "libtbb.so.12": "libtbb12",
}


def missing_line(name: str) -> str:
    """The one line of the missing tool ``name`` (a key of :data:`PACKAGES`)."""
    return f"{name} not found (Debian: apt-get install {PACKAGES[name]})"


def require(command: str) -> str:
    """The path of ``command`` on PATH; the test fails with :func:`missing_line` if none."""
    found = shutil.which(command)
    if found is None:
        pytest.fail(missing_line(command), pytrace=False)
    return found


def require_library(soname: str) -> None:
    """Fail the test with :func:`missing_line` unless the dynamic loader finds the shared
    library ``soname`` (``libtbb.so.12``, which the ecos CLI links)."""
    try:
        ctypes.CDLL(soname)
    except OSError:
        pytest.fail(missing_line(soname), pytrace=False)
