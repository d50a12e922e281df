"""The platforms native binaries are built for, and how (compiler, flags, file names).

Every native FMU carries one binary per platform in ``binaries/<platform>/``, all built by
:func:`fmu_common.build.compile_library` from the same sources with the same C flags
(:data:`fmu_common.build.CFLAGS`) plus the few each platform needs:

* ``linux64``: gcc, position-independent, hidden symbols but the FMI API;
* ``win64``: the MinGW-w64 cross compiler (Debian package ``gcc-mingw-w64-x86-64``), the
  FMI API exported by the standard headers' ``__declspec(dllexport)``, libgcc linked
  statically (the DLL needs only KERNEL32.dll and msvcrt.dll, and no maths from msvcrt:
  fmu_common/c/ehss_math.h), MinGW's C99 ``printf``/``strtod`` (the same messages as on
  Linux) and no time stamp in the PE header (the same bytes from the same sources).
  Tested on this machine under Wine (tests/test_chost.py);
* ``darwin64`` is not built: no cross compiler here, and untested (docs/hosts.md). A host
  on macOS can compile each FMU from its ``sources/`` (``<SourceFiles>`` in its
  modelDescription.xml).

On a machine without a platform's compiler, :func:`fmu_common.build.native_binaries`
keeps that platform's binary from an FMU built before from the same sources (``ehss
build``: the one in the output folder, else the committed ``fmus/``), so the archive is
byte for byte what a full build writes; with none to keep, the build stops with one line
naming the compiler's Debian package.

Build time only.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

__all__ = ["NATIVE_PLATFORMS", "PLATFORMS", "Platform", "PlatformError", "missing_compilers",
           "path_without"]


@dataclass(frozen=True)
class Platform:
    """One FMI 2.0 platform: its ``binaries/`` folder name and its C toolchain."""

    name: str
    compiler: str
    library_suffix: str
    executable_suffix: str
    #: flags of every compilation for this platform (after the common CFLAGS)
    flags: tuple[str, ...]
    #: flags of a shared library (an FMU binary)
    library_flags: tuple[str, ...]
    #: flags of an executable (the project's C host), and its libraries
    executable_flags: tuple[str, ...]
    #: the Debian package that has the compiler
    package: str
    #: the command prefix that runs an executable of this platform here ((): natively)
    runner: tuple[str, ...] = ()


PLATFORMS: dict[str, Platform] = {
    "linux64": Platform(
        name="linux64", compiler="gcc", library_suffix=".so", executable_suffix="",
        flags=("-fPIC",), library_flags=("-shared", "-fvisibility=hidden"),
        executable_flags=("-ldl",), package="gcc"),
    "win64": Platform(
        name="win64", compiler="x86_64-w64-mingw32-gcc", library_suffix=".dll",
        executable_suffix=".exe", flags=("-D__USE_MINGW_ANSI_STDIO=1",),
        library_flags=("-shared", "-static-libgcc", "-Wl,--no-insert-timestamp"),
        executable_flags=("-static-libgcc", "-Wl,--no-insert-timestamp"),
        package="gcc-mingw-w64-x86-64", runner=("wine",)),
}

#: The platforms of every native FMU, in the order their binaries are built.
NATIVE_PLATFORMS: tuple[str, ...] = ("linux64", "win64")


class PlatformError(RuntimeError):
    """A build tool is missing (a platform's compiler, the interpreter's C headers); the
    message is one line naming the Debian package that has it."""


def missing_compilers(platforms: tuple[str, ...]) -> list[str]:
    """One line per platform of ``platforms`` whose compiler is not on PATH (empty: all
    present): the compiler and the Debian package to install."""
    return [f"{name}: {PLATFORMS[name].compiler} not found (Debian: apt-get install "
            f"{PLATFORMS[name].package})" for name in platforms
            if shutil.which(PLATFORMS[name].compiler) is None]


def path_without(prefixes: tuple[str, ...], dest: Path) -> str:
    """A ``PATH`` of one folder, ``dest``, holding a symbolic link to every command on the
    current PATH (the first of each name) except those whose name starts with one of
    ``prefixes``: ``("x86_64-w64-mingw32-",)`` is a machine without MinGW-w64, to show
    what a build does there (tests/test_build_without_mingw.py,
    benchmarks/bench_quickstart.py)."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    for folder in os.environ.get("PATH", "").split(os.pathsep):
        if not folder or not Path(folder).is_dir():
            continue
        for entry in Path(folder).iterdir():
            link = dest / entry.name
            if not entry.name.startswith(prefixes) and not os.path.lexists(link):
                link.symlink_to(entry)
    return str(dest)
