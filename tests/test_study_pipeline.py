"""`ehss study paper` on a shortened horizon through the FMUs: the report is the results
file's, every explanation names its runs, the same command gives the same numbers (also
on the sweep engine's cluster), and the committed study is the committed presets'."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from orchestration.apps.study.define.experiments import CONTROLLERS
from orchestration.apps.study.define.runs import RunSpec
from orchestration.apps.study.judge.claims import CLAIMS
from orchestration.apps.study.run.execute import run_spec
from orchestration.apps.study.run.pipeline import INTEGRATION_TOLERANCE
from orchestration.apps.study.run.presets import TuningOptions, preset_name, tune_to_preset
from orchestration.apps.study.run.session import StudySession
from orchestration.apps.study.write.layout import read_json, results_path
from orchestration.apps.study.write.report import (
    parse_markdown_tables,
    render_report,
    verdict_lines,
)
from orchestration.cli import main
from support.study_report_checks import check_report_against_results

#: The fixture's study runs the plant at this h_max (s), not the plant's default 5e-4 (below
#: the h_stable of every case it runs: the leakiest valve of the load cases allows 2.4e-4).
H_MAX = 2.0e-4
SEEDS = (1, 2, 3)
ROOT = Path(__file__).resolve().parents[1]


def _study(root: Path, presets: Path, fmu_dir: Path, *extra: str) -> dict:
    status = main(["study", "paper", "-o", str(root), "--horizon", "1.2", "--param-sets",
                   "paper", "--preset-dir", str(presets), "--fmu-dir", str(fmu_dir),
                   "--h-max", str(H_MAX), "--fmus", "python", "--workers", "1", "--quiet",
                   *extra])
    assert status == 0
    return read_json(results_path(root))


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory: pytest.TempPathFactory, plant_fmu_path: Path,
              controller_fmu_path: Path, native_plant_fmu_path: Path) -> Path:
    """Tiny nominal-plant tunings (5 runs of 1.1 s per seed), then the whole study on a
    1.2 s horizon, on the paper set, published into a docs folder (with the native plant
    built beside the pythonfmu pair, for the pair check)."""
    root = tmp_path_factory.mktemp("study")
    presets = root / "presets"
    fmu_dir = plant_fmu_path.parent
    assert native_plant_fmu_path.parent == fmu_dir  # the pair check's other plant
    options = [TuningOptions(population=5, generations=0, horizon=1.1, seed=k, robust=False)
               for k in SEEDS]
    with StudySession(fmu_dir) as session:
        for c in CONTROLLERS:
            for opt in options:
                tune_to_preset(session, "no_load", c, name=preset_name("paper", c, opt.seed),
                               param_set="paper", options=opt, preset_dir=presets)
    _study(root / "out", presets, fmu_dir, "--publish", str(root / "docs"))
    return root


def test_report_numbers_are_the_results_numbers(study_dir: Path) -> None:
    out = study_dir / "out"
    results = read_json(results_path(out))
    text = (out / "report.md").read_text()
    assert text == render_report(results)
    assert check_report_against_results(text, results) == 2 * 2 * 3 * (len(SEEDS) + 1)
    groups = {r["group"] for r in results["runs"]}
    assert {"main", "ideal_state", "ablation", "chain", "robust", "conditions"} <= groups
    assert results["manifest"]["horizon_s"] == 1.2
    assert results["manifest"]["h_max_s"] == H_MAX


def test_report_has_every_verdict_across_seeds_figure_and_margin(study_dir: Path) -> None:
    out = study_dir / "out"
    results = read_json(results_path(out))
    text = (out / "report.md").read_text()
    tables = parse_markdown_tables(text)
    verdicts = [r for t in tables for r in t if "claim" in r and "paper: tuned" in r]
    assert [r["claim"] for r in verdicts] == [c.claim_id for c in CLAIMS]
    for r in verdicts:
        assert re.match(r"\*\*(supported|contradicted|undecided|no difference|not testable|"
                        r"holds by construction)\*\* \((\d/3 seeds; |seed distributions: )",
                        r["paper: tuned"]), r["paper: tuned"]
        assert "needs " in r["paper: tuned"]
    figures = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert len(figures) == len(set(results["figures"].values())) >= 6
    for name in figures:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # every explanation names its runs, and its figure when it has one
    because = [line for line in text.splitlines() if line.startswith("- **")
               and "runs: `" in line]
    assert because and all("[runs: " in line for line in because)
    # two margins per tuned preset, each bracketed or capped
    assert len(results["margins"]) == 2 * len(CONTROLLERS) * len(SEEDS)
    for m in results["margins"]:
        assert m["margin"] is None or m["margin"] >= 1.0
    integ = results["integration"]
    assert integ["h_max_check_s"] == H_MAX / 2
    assert integ["passed"] == (integ["worst_max_change"] <= INTEGRATION_TOLERANCE)
    # the published page is the report with its figures beside it
    docs = study_dir / "docs"
    published = read_json(docs / "study" / "results.json")
    assert (docs / "study.md").read_text() == render_report(published, "study/")
    for name in figures:
        assert (docs / "study" / name).is_file()


def test_the_same_command_gives_the_same_numbers_also_on_the_cluster(
        study_dir: Path, plant_fmu_path: Path) -> None:
    """The main runs again, on the sweep engine's cluster of two workers: every run's
    numbers are the same (fixed seeds, FMUs reset between runs), and so is the verdict
    table."""
    first = read_json(results_path(study_dir / "out"))
    again = _study(study_dir / "again", study_dir / "presets", plant_fmu_path.parent,
                   "--workers", "2", "--main-only", "--no-pair-check")

    def rows(r: dict) -> list[dict]:
        return [x for x in r["runs"] if x["group"] in ("main", "ideal_state")]

    assert rows(first) == rows(again)
    assert first["integration"] == again["integration"]
    assert verdict_lines(first) == verdict_lines(again)


def test_a_main_run_is_reproduced_from_its_spec(study_dir: Path, plant_fmu_path: Path) -> None:
    """One main run repeated by hand gives its results row exactly, and not at the plant's
    default h_max."""
    results = read_json(results_path(study_dir / "out"))
    row = next(r for r in results["runs"] if (r["group"], r["experiment"], r["controller"],
                                              r["tuning"]) == ("main", "spring", "asmc", "s2"))
    gains = results["manifest"]["presets"]["paper"]["asmc"]["s2"]["parameters"]
    spec = RunSpec("spring", "paper", "asmc", tuple(sorted(gains.items())), h_max=H_MAX,
                   horizon=1.2)
    with StudySession(plant_fmu_path.parent) as session:
        again = run_spec(session, spec)
        key = "max_abs_e_after_transient"
        assert again.metrics[key] == row["metrics"][key]
        other = run_spec(session, spec.with_(h_max=5e-4))
        assert other.metrics[key] != row["metrics"][key]


def test_the_native_plant_pair_gives_the_pythonfmu_pairs_numbers(study_dir: Path) -> None:
    results = read_json(results_path(study_dir / "out"))
    other = results["pairs"]["others"]["native-plant"]
    assert other["identical"] and other["runs"] == len(CONTROLLERS) * 2


def test_bad_input_is_one_line_and_status_2(tmp_path: Path,
                                            capsys: pytest.CaptureFixture) -> None:
    assert main(["study", "nope", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "expected one of paper" in err
    assert main(["study", "paper", "-o", str(tmp_path), "--preset-dir",
                 str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "ehss tune" in err
    assert main(["tune", str(tmp_path / "missing.toml"), "--controller", "pid"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "missing.toml" in err
    assert main(["study", "paper", "--horizon", "0.5", "-o", str(tmp_path)]) == 2
    assert "--horizon" in capsys.readouterr().err
    assert main(["study", "paper", "--h-max", "0", "-o", str(tmp_path)]) == 2
    assert "--h-max" in capsys.readouterr().err
    assert main(["tune", "scenarios/paper_no_load.toml", "--controller", "pid",
                 "--h-max", "0.01"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--h-max" in err
    assert main(["tune", "scenarios/paper_no_load.toml", "--controller", "pid",
                 "--seeds", "1,x"]) == 2
    assert "--seeds" in capsys.readouterr().err
    assert main(["study", "paper", "--fmus", "nope", "-o", str(tmp_path)]) == 2
    assert "--fmus" in capsys.readouterr().err
    for laws in ("lqr", "pid,pid", ""):
        assert main(["tune", "scenarios/paper_no_load.toml", "--controller", laws]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "--controller" in err and "asmc" in err
    (tmp_path / "tuned_paper_pid_s1.toml").write_text("# a shipped preset\n")
    assert main(["tune", "scenarios/paper_no_load.toml", "--controller", "pid",
                 "--preset-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--force" in err
    assert (tmp_path / "tuned_paper_pid_s1.toml").read_text() == "# a shipped preset\n"


def test_committed_presets_carry_their_ranges_and_the_committed_study_is_theirs() -> None:
    """Every shipped tuned preset has a record with each coordinate beside its search
    range (and what a bound means where it ends on one), three seeds per law and plant
    set, and docs/study/results.json was made from exactly these presets."""
    from orchestration.apps.study.define.experiments import PARAM_SETS
    from orchestration.apps.study.define.spaces import SEARCH_SPACES
    from orchestration.apps.study.run.presets import load_preset

    results = read_json(ROOT / "docs" / "study" / "results.json")
    for ps in PARAM_SETS:
        for c in CONTROLLERS:
            names = sorted((ROOT / "scenarios" / "presets").glob(f"tuned_{ps}_{c}_s*.toml"))
            assert len(names) >= 3, (ps, c)
            for path in names:
                pre = load_preset(path.stem)
                coords = pre["tuning"]["coordinates"]
                assert set(coords) == {x.name for x in SEARCH_SPACES[c].coordinates}
                for co in coords.values():
                    assert co["low"] <= co["value"] <= co["high"]
                    assert (co["at_bound"] is None) == (co["finding"] is None)
                seed = path.stem.rsplit("_s", 1)[1]
                committed = results["manifest"]["presets"][ps][c][f"s{seed}"]
                assert committed["parameters"] == pre["parameters"], path.name
                assert committed["record"]["cost"] == pre["tuning"]["cost"]
