"""docs/ARCHITECTURE.md names only paths that exist: every path in backticks or links, every
entry of its tree (nested as drawn), and every file name it mentions, so the map cannot
drift from the code without this test going red."""

from __future__ import annotations

import re
import subprocess
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "ARCHITECTURE.md"
#: Where a relative path of the page is looked up: the repository, the page's own folder
#: (links such as controller.md) and the orchestrator (the page's ``master/system.py``).
BASES = (ROOT, ROOT / "docs", ROOT / "orchestration")
#: A file name: a word with one of the project's source and document extensions (not the
#: files a run writes, such as metrics.json).
FILE_NAME = re.compile(r"(?<![\w./-])([A-Za-z_][\w-]*(?:\.[\w-]+)*\.(?:py|c|h|toml|md))\b")
#: Indentation of the tree's continued descriptions (its names are indented less).
TREE_DESCRIPTION_INDENT = 20
#: A line of the tree: indentation, the names (up to two spaces), the description.
TREE_LINE = re.compile(r"^( *)(\S(?:.*?\S)?)(?:  |$)")


def text() -> str:
    return PAGE.read_text()


def tracked_names() -> set[str]:
    """The base name of every file git tracks, and of every member of the committed FMUs
    (names the page gives to files inside an FMU, such as ``ehss_plant_slave.py``)."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    names = {Path(f).name for f in files}
    for fmu in (ROOT / "fmus").glob("*.fmu"):
        with zipfile.ZipFile(fmu) as zf:
            names |= {Path(n).name for n in zf.namelist()}
    return names


def exists(path: str) -> bool:
    return any((base / path).exists() for base in BASES)


def named_paths() -> list[str]:
    """Paths with a slash in backticks (``master/system.py``, ``fmu_common/c/``; the part
    before a ``:`` that names an object) and the targets of relative links."""
    spans = [s.split(":")[0] for s in re.findall(r"`([^`\s]+)`", text())]
    links = re.findall(r"\]\(([^)#\s:]+)(?:#[^)]*)?\)", text())
    return sorted({s for s in spans if "/" in s and not s.startswith("-")} | set(links))


def tree_paths() -> list[str]:
    """The entries of the first ``text`` block (the tree), each joined to its parents by
    indentation: ``orchestration/master/system.py``."""
    block = re.search(r"^## The tree\n+```text\n(.*?)^```$", text(), re.M | re.S)
    assert block is not None, "no tree block under '## The tree'"
    stack: list[tuple[int, str]] = []
    paths = []
    for line in block.group(1).splitlines():
        match = TREE_LINE.match(line)
        if match is None or len(match.group(1)) >= TREE_DESCRIPTION_INDENT:
            continue
        indent = len(match.group(1))
        names = [n.strip() for n in match.group(2).split(",") if n.strip()]
        while stack and stack[-1][0] >= indent:
            stack.pop()
        parent = stack[-1][1] if stack else ""
        for name in names:
            paths.append(parent + name)
        if names[-1].endswith("/"):
            stack.append((indent, parent + names[-1]))
    return paths


def test_every_path_named_exists() -> None:
    missing = [p for p in named_paths() if not exists(p)]
    assert not missing, f"{PAGE.name} names paths that do not exist: {missing}"


def test_every_tree_entry_exists() -> None:
    paths = tree_paths()
    assert "orchestration/master/system.py" in paths  # the tree is read as drawn
    missing = [p for p in paths if not (ROOT / p).exists()]
    assert not missing, f"{PAGE.name}'s tree names paths that do not exist: {missing}"


def test_every_file_name_exists() -> None:
    names = tracked_names()
    missing = sorted({n for n in FILE_NAME.findall(text()) if Path(n).name not in names})
    assert not missing, f"{PAGE.name} names files that do not exist: {missing}"


def test_every_c_source_is_on_the_map() -> None:
    """Each C source of the FMU halves and the master is named on the page (the map
    shows where the numerics run in C, the controller's core among them)."""
    sources = [p for folder in ("plant_fmu/c", "controller_fmu/c", "fmu_common/c",
                                "orchestration/master") for p in (ROOT / folder).glob("*.c")]
    assert sources
    named = set(FILE_NAME.findall(text()))
    missing = sorted(str(p.relative_to(ROOT)) for p in sources if p.name not in named)
    assert not missing, f"{PAGE.name} does not name these C sources: {missing}"
