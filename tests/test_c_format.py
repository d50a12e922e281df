"""The project's own C sources follow one layout: ``.clang-format`` at the top of the tree,
applied by the clang-format that ``pyproject.toml`` pins in the test extra (the PyPI
wheel, so CI gets the same formatter from pip).

Checked: every ``.c`` and ``.h`` file of the tree (the FMUs' shared layer and models, the
master's step loop, the C host, the source FMU, the C files of tests/support) except the
pinned FMI 2.0 headers, which keep the standard's layout, and the headers generated from
the variable tables (fmu_common/codegen.py writes those). To reformat a file:
``.venv/bin/clang-format -i FILE``.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import clang_format

ROOT = Path(__file__).resolve().parents[1]
#: The FMI 2.0 and 3.0 standards' headers, pinned as published.
VENDORED = frozenset({"fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h",
                      "fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"})
#: The first line of every header fmu_common/codegen.py writes.
GENERATED = re.compile(r"generated from \S+ by\s+\*?\s*fmu_common/codegen\.py")
#: Folders that hold no source of the project's own.
SKIPPED = frozenset({".git", ".venv", "out", "build", "dist", "__pycache__", "node_modules"})


def project_c_sources() -> list[Path]:
    """Every C source and header of the project's own, sorted."""
    found = []
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in SKIPPED and not d.endswith(".egg-info")]
        for name in files:
            path = Path(folder) / name
            if path.suffix not in (".c", ".h") or name in VENDORED:
                continue
            if GENERATED.search(path.read_text(encoding="utf-8")[:300]):
                continue
            found.append(path)
    return sorted(found)


def pinned_version() -> str:
    """The clang-format version pyproject.toml pins."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    return re.search(r'"clang-format==([^"]+)"', text).group(1)


def test_the_sources_found_are_the_project_s() -> None:
    names = {p.relative_to(ROOT).as_posix() for p in project_c_sources()}
    assert {"fmu_common/c/fmi2_common.c", "fmu_common/c/pythonfmu_shim.c",
            "plant_fmu/c/plant_core.c", "orchestration/master/loop.c",
            "orchestration/apps/ssp/chost/ehss_host.c", "tests/support/fmi_host.c"} <= names
    assert not any(n.endswith(tuple(VENDORED)) or n.endswith("_variables.h") for n in names)


def test_clang_format_is_the_pinned_one() -> None:
    done = subprocess.run([clang_format.get_executable("clang-format"), "--version"],
                          capture_output=True, text=True, check=True)
    assert f"version {pinned_version()}" in done.stdout


def test_c_sources_follow_clang_format() -> None:
    files = project_c_sources()
    done = subprocess.run([clang_format.get_executable("clang-format"), "--dry-run",
                           "--Werror", "--style=file", *map(str, files)],
                          capture_output=True, text=True, cwd=ROOT, check=False)
    assert done.returncode == 0, (
        f"not formatted as .clang-format says (.venv/bin/clang-format -i FILE):\n"
        f"{done.stderr[:4000]}")
