"""`ehss study paper` off a terminal: one progress for the whole study, its stage in
words, plain lines without carriage returns; the verdict printout names every claim."""

from __future__ import annotations

from pathlib import Path

from orchestration.apps.study.judge.claims import CLAIMS
from orchestration.cli import main


def test_one_progress_in_words_and_named_verdicts(tmp_path: Path, native_plant_fmu_path: Path,
                                                  native_controller_fmu_path: Path, capsys,
                                                  monkeypatch) -> None:
    assert native_plant_fmu_path.parent == native_controller_fmu_path.parent
    monkeypatch.setattr("orchestration.progress.PLAIN_INTERVAL", 0.0)  # a line per run
    assert main(["study", "paper", "-o", str(tmp_path / "study"), "--horizon", "1.2",
                 "--param-sets", "paper", "--main-only", "--no-pair-check", "--fmus",
                 "native", "--fmu-dir", str(native_plant_fmu_path.parent)]) == 0
    captured = capsys.readouterr()
    assert "\r" not in captured.err
    progress = [line for line in captured.err.splitlines()
                if line.startswith("study: ") and " runs (" in line]
    # one count over the whole study: 1, 2, ... up to the total, across the stages
    counts = [int(line.split(": ")[2].split("/")[0]) for line in progress]
    totals = {int(line.split(": ")[2].split("/")[1].split()[0]) for line in progress}
    assert counts == list(range(1, len(counts) + 1)) and totals == {len(counts)}
    stages = [line.split(": ")[1] for line in progress]
    assert stages[0] == "main runs" and stages[-1] == "integration check at h_max / 2"
    assert set(stages) == {"main runs", "integration check at h_max / 2"}
    assert progress[-1].startswith(f"study: integration check at h_max / 2: {len(counts)}/"
                                   f"{len(counts)} runs (100 %)")
    for claim in CLAIMS:
        assert f"\n  {claim.claim_id} {claim.name}: " in captured.out
    assert len({claim.name for claim in CLAIMS}) == len(CLAIMS)
