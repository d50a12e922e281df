"""The README's two commands on a fresh machine: ``make paper`` and ``ehss study paper``
have the same defaults (the native pair, one worker process per core), ``make`` passes
the user's choices through, and the README's install line lists every system package
that the two commands and the tests need."""

from __future__ import annotations

import re
import shlex
import subprocess
from pathlib import Path

import pytest

from orchestration.cli.main import make_parser
from support.tools import PACKAGES, require

ROOT = Path(__file__).resolve().parents[1]


def make_dry_run(*args: str) -> list[list[str]]:
    """The commands ``make -n ARGS`` would run in the repository (the venv stamp made
    current first, so the venv recipe is not among them), one argument list per line."""
    make = require("make")
    proc = subprocess.run([make, "-n", "-o", ".venv/.installed", *args], cwd=ROOT,
                          capture_output=True, text=True, check=True)
    return [shlex.split(line) for line in proc.stdout.splitlines() if line.strip()]


def ehss_call(commands: list[list[str]], sub: str) -> list[str]:
    """The arguments of the one ``.venv/bin/ehss SUB ...`` command among ``commands``."""
    calls = [c[2:] for c in commands if c[:2] == [".venv/bin/ehss", sub]]
    assert len(calls) == 1, commands
    return calls[0]


def test_study_defaults_are_the_native_pair_on_every_core() -> None:
    args = make_parser().parse_args(["study", "paper"])
    assert args.fmus == "native" and args.workers is None


def test_no_workers_means_one_per_core(monkeypatch: pytest.MonkeyPatch) -> None:
    """``--workers`` unset: a cluster of default_worker_count() processes (1: the session
    itself, in this process)."""
    from orchestration.apps.sweep import cluster
    from orchestration.cli.commands import study

    opened: list[int] = []

    class Client:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

    def open_client(scheduler, n_workers):
        opened.append(n_workers)
        return Client()

    monkeypatch.setattr(cluster, "open_client", open_client)
    args = make_parser().parse_args(["study", "paper"])
    session = object()
    monkeypatch.setattr(cluster, "default_worker_count", lambda: 3)
    with study.study_executor(args, session) as executor:
        assert isinstance(executor, study.ClusterExecutor)
    assert opened == [3]
    monkeypatch.setattr(cluster, "default_worker_count", lambda: 1)
    with study.study_executor(args, session) as executor:
        assert executor is session
    args = make_parser().parse_args(["study", "paper", "--workers", "2"])
    with study.study_executor(args, session):
        pass
    assert opened == [3, 2]


def test_make_paper_uses_the_study_defaults() -> None:
    """``make paper`` passes neither ``--fmus`` nor ``--workers`` (the CLI's defaults are
    the Makefile's), and passes them, and ``--platforms`` to the build, when asked."""
    commands = make_dry_run("paper")
    assert ehss_call(commands, "build") == []
    assert ehss_call(commands, "study") == ["paper", "-o", "out/study", "--publish", "docs"]
    commands = make_dry_run("paper", "WORKERS=3", "PAPER_FMUS=python", "PLATFORMS=linux64")
    assert ehss_call(commands, "build") == ["--platforms", "linux64"]
    assert ehss_call(commands, "study")[-4:] == ["--fmus", "python", "--workers", "3"]


def readme_apt_packages() -> set[str]:
    """The packages of the README's one ``apt-get install`` line."""
    lines = [line for line in (ROOT / "README.md").read_text().splitlines()
             if re.match(r"^(sudo )?apt-get install ", line.strip())]
    assert len(lines) == 1, lines
    return {word for word in lines[0].split()[2:] if not word.startswith("-")} - {"install"}


def test_readme_installs_every_system_package() -> None:
    """Every package .ci/run installs, every package a test names for a missing tool,
    and the compilers, headers, venv, make and git of the two quick-start commands."""
    listed = readme_apt_packages()
    ci = re.search(r'^PACKAGES="([^"]*)"', (ROOT / ".ci" / "run").read_text(), re.M)
    assert ci is not None
    needed = {*ci.group(1).split(), *(p for v in PACKAGES.values() for p in v.split()),
              "gcc", "make", "git", "python3-dev", "python3-venv"}
    assert needed <= listed, sorted(needed - listed)


def test_readme_says_how_to_pick_the_interpreter() -> None:
    text = (ROOT / "README.md").read_text()
    assert "make PY=python3.11" in text
    assert "PY ?= python3" in (ROOT / "Makefile").read_text()


def test_readme_quotes_no_timings_and_links_the_measured_ones() -> None:
    """Minutes and test counts change with every change of the code and the machine: the
    README states none and links the benchmarks page, whose sections measure them (each
    link names a section of the page)."""
    import importlib.util
    import sys

    text = (ROOT / "README.md").read_text()
    assert not re.findall(r"\b\d+(?:\.\d+)?(?:\s*-\s*\d+)? minutes?\b", text)
    assert not re.findall(r"\b\d[\d,]* tests\b", text)
    spec = importlib.util.spec_from_file_location("bench_report_links",
                                                  ROOT / "benchmarks" / "report.py")
    report = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = report
    try:
        spec.loader.exec_module(report)
    finally:
        del sys.modules[spec.name]
    page = (ROOT / "docs" / "benchmarks.md").read_text()
    anchors = {report.anchor(t) for t in re.findall(r"^## (.+)$", page, re.M)}
    links = re.findall(r"\(docs/benchmarks\.md#([^)]+)\)", text)
    wanted = {report.anchor(b.title) for b in report.BENCHMARKS if b.name.startswith("quick")}
    assert wanted <= set(links)
    assert set(links) <= anchors, sorted(set(links) - anchors)
