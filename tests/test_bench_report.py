"""The benchmarks page generator (benchmarks/report.py): commands, capture, page, CLI.

Runs no benchmark: the real scripts take minutes. What runs is the generator itself, on a
dry run and on small stand-in scripts.
"""

from __future__ import annotations

import importlib.util
import platform
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REPORT = ROOT / "benchmarks" / "report.py"


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location("bench_report", REPORT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while building
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


def test_every_script_in_benchmarks_is_on_the_page(report):
    scripts = {p.name for p in (ROOT / "benchmarks").glob("*.py")} - {"report.py"}
    assert scripts == {b.script for b in report.BENCHMARKS}
    names = [b.name for b in report.BENCHMARKS]
    assert len(names) == len(set(names))


def test_commands_name_the_script_and_the_fmu_dir(report, tmp_path):
    fmu_dir = ROOT / "fmus"
    by_name = {b.name: b for b in report.BENCHMARKS}
    full = report.command_for(by_name["plant"], False, fmu_dir,
                              python=str(ROOT / ".venv/bin/python"))
    assert full == (".venv/bin/python", "benchmarks/bench_plant.py", "--fmu",
                    "fmus/EhssPlant.fmu")
    quick = report.command_for(by_name["plant"], True, fmu_dir)
    assert "--steps" in quick and quick[1] == "benchmarks/bench_plant.py"
    outside = report.command_for(by_name["master_native_plant"], False, tmp_path)
    assert f"{tmp_path}/EhssPlantNative.fmu" in outside
    for bench in report.BENCHMARKS:
        for quick_run in (False, True):
            command = report.command_for(bench, quick_run, fmu_dir)
            assert not any(report.FMU_DIR in part for part in command)
            assert (ROOT / command[1]).is_file()


def _empty_fmus(tmp_path: Path) -> Path:
    """``tmp_path/fmus`` with empty stand-ins for the FMUs the benchmarks name."""
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for name in ("EhssPlant.fmu", "EhssController.fmu", "EhssPlantNative.fmu"):
        (fmus / name).write_bytes(b"")
    return fmus


def _stand_in(tmp_path: Path, name: str, body: str):
    script = tmp_path / f"{name}.py"
    script.write_text(body)
    return script


def test_run_captures_output_exit_status_and_stderr(report, tmp_path):
    good = _stand_in(tmp_path, "good", "print('figure 1: 12.5 us')\nprint('figure 2: 3x')\n")
    bad = _stand_in(tmp_path, "bad", "import sys\nprint('partial')\n"
                    "print('boom: no FMU', file=sys.stderr)\nsys.exit(3)\n")
    bench = report.BENCHMARKS[0]
    ok = report.run_benchmark(bench, [sys.executable, str(good)], cwd=tmp_path)
    assert ok.returncode == 0 and ok.stdout.splitlines() == ["figure 1: 12.5 us", "figure 2: 3x"]
    assert ok.seconds > 0
    failed = report.run_benchmark(bench, [sys.executable, str(bad)], cwd=tmp_path)
    assert failed.returncode == 3 and failed.stdout == "partial\n"
    assert "boom: no FMU" in failed.stderr
    slow = _stand_in(tmp_path, "slow", "import time\ntime.sleep(30)\n")
    timed_out = report.run_benchmark(bench, [sys.executable, str(slow)], timeout=0.5,
                                     cwd=tmp_path)
    assert timed_out.returncode != 0 and "timed out" in timed_out.stderr


def test_page_holds_machine_commands_figures_and_failures(report):
    import datetime

    a, b = report.BENCHMARKS[0], report.BENCHMARKS[1]
    outcomes = [
        report.Outcome(a, ("python", "benchmarks/x.py", "--n", "3"), 0, 4.2,
                       "speed 81.2x real time\n", ""),
        report.Outcome(b, ("python", "benchmarks/y.py"), 1, 1.0, "",
                       "Traceback\nValueError: no such FMU\n"),
    ]
    machine = report.machine_info()
    versions = report.package_versions()
    page = report.render(machine, versions, outcomes,
                         datetime.datetime(2030, 1, 2, 3, 4, tzinfo=datetime.UTC),
                         False, "0.10 0.20 0.30", "1.00 1.00 1.00", "make bench")
    assert "| date (UTC) | 2030-01-02 03:04 |" in page
    assert f"| CPU | {machine['CPU']} |" in page and machine["CPU"] != "unknown"
    assert "| load average (1, 5, 15 min) before / after | 0.10 0.20 0.30 / 1.00 1.00 1.00 |" \
        in page
    assert f"fmpy {versions['fmpy']}" in page and versions["fmpy"] != "not installed"
    assert f"| Python | {platform.python_implementation()} {platform.python_version()}" in page
    assert "python benchmarks/x.py --n 3" in page and "speed 81.2x real time" in page
    assert "ratios taken within one run" in page and "shared" in page
    assert "**Failed.**" in page and "ValueError: no such FMU" in page
    assert f"](#{report.anchor(a.title)})" in page and f"## {a.title}" in page


def test_dry_run_writes_every_command_and_runs_nothing(report, tmp_path, capsys):
    out = tmp_path / "page.md"
    assert report.main(["--dry-run", "-o", str(out)]) == 0
    page = out.read_text()
    for bench in report.BENCHMARKS:
        assert f"## {bench.title}" in page
        assert " ".join(report.command_for(bench, False, ROOT / "fmus")[1:]) in page
    assert page.count("Not run (dry run).") == len(report.BENCHMARKS)
    assert "written by `make bench`" in page


def test_bad_arguments_exit_2(report, tmp_path, capsys):
    with pytest.raises(SystemExit) as unknown:
        report.main(["--only", "no_such_bench", "--dry-run", "-o", str(tmp_path / "p.md")])
    assert unknown.value.code == 2
    assert "unknown benchmark no_such_bench" in capsys.readouterr().err
    with pytest.raises(SystemExit) as no_fmus:
        report.main(["--fmu-dir", str(tmp_path), "-o", str(tmp_path / "p.md")])
    assert no_fmus.value.code == 2
    assert "missing EhssPlant.fmu" in capsys.readouterr().err
    assert not (tmp_path / "p.md").exists()


def test_quick_subset_runs_the_scripts_it_names(report, tmp_path, monkeypatch):
    """--only with a stand-in benchmark: the page is written from what the script printed,
    and a failing benchmark makes the exit status 1."""
    good = _stand_in(tmp_path, "bench_good", "import sys\nprint('args', sys.argv[1:])\n")
    bad = _stand_in(tmp_path, "bench_bad", "raise SystemExit('broken')\n")
    stand_ins = (
        report.Benchmark("good", "Good one", good.name, ("--full",), ("--short",), "ok"),
        report.Benchmark("bad", "Bad one", bad.name, (), (), "fails"),
    )
    monkeypatch.setattr(report, "BENCHMARKS", stand_ins)
    monkeypatch.setattr(report, "BENCH_DIR", tmp_path)
    fmus = _empty_fmus(tmp_path)
    out = tmp_path / "quick.md"
    assert report.main(["--quick", "--only", "good", "--fmu-dir", str(fmus),
                        "-o", str(out)]) == 0
    page = out.read_text()
    assert "args ['--short']" in page and "Bad one" not in page
    assert "quick run" in page
    assert report.main(["--fmu-dir", str(fmus), "-o", str(out)]) == 1
    page = out.read_text()
    assert "args ['--full']" in page and "broken" in page and "**Failed.**" in page


def test_update_replaces_only_the_named_sections(report, tmp_path, monkeypatch):
    """--only B --update: B's section and summary row are the new run's (with the note of
    when it ran), A's stay as they were, and C, not on the page before, is added in page
    order."""
    scripts = {name: _stand_in(tmp_path, f"bench_{name}", f"print('{name} run')\n")
               for name in ("a", "b", "c")}
    stand_ins = tuple(report.Benchmark(n, f"Bench {n.upper()}", s.name, (), (), f"what {n}")
                      for n, s in scripts.items())
    monkeypatch.setattr(report, "BENCH_DIR", tmp_path)
    fmus = _empty_fmus(tmp_path)
    out = tmp_path / "page.md"
    monkeypatch.setattr(report, "BENCHMARKS", stand_ins[:2])
    assert report.main(["--fmu-dir", str(fmus), "-o", str(out)]) == 0
    before = out.read_text()
    scripts["a"].write_text("print('a again')\n")
    scripts["b"].write_text("print('b again')\n")
    monkeypatch.setattr(report, "BENCHMARKS", stand_ins)
    assert report.main(["--only", "b", "c", "--update", "--fmu-dir", str(fmus),
                        "-o", str(out)]) == 0
    page = out.read_text()
    assert page.split("## Summary")[0] == before.split("## Summary")[0]  # the machine
    assert "a run" in page and "a again" not in page
    assert "b again" in page and "b run" not in page and "c run" in page
    assert page.index("## Bench A") < page.index("## Bench B") < page.index("## Bench C")
    assert page.count("\n\n## ") == page.count("\n## ")  # a blank line before each
    summary = page.split("## Summary")[1].split("\n## ")[0]
    assert [line.split("]")[0] for line in summary.splitlines() if line.startswith("| [")
            ] == ["| [Bench A", "| [Bench B", "| [Bench C"]
    assert page.count("Measured on its own by `benchmarks/report.py --only b c --update") == 2
    with pytest.raises(SystemExit):
        report.main(["--update", "--dry-run", "-o", str(out)])  # --update needs --only


def test_quickstart_reads_pytest_summary_and_refuses_unknown_targets(capsys):
    spec = importlib.util.spec_from_file_location("bench_quickstart",
                                                  ROOT / "benchmarks" / "bench_quickstart.py")
    quickstart = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(quickstart)
    output = "....\n[100%]\n==== 1259 passed, 3 warnings in 401.20s (0:06:41) ====\n"
    assert quickstart.pytest_counts(output) == "1259 passed, 3 warnings in 401.20s (0:06:41)"
    assert quickstart.pytest_counts("ruff: error\n") == "none"
    with pytest.raises(SystemExit) as bad:
        quickstart.main(["--targets", "paper,bench"])
    assert bad.value.code == 2 and "--targets 'paper,bench'" in capsys.readouterr().err
