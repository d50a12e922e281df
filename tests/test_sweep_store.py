"""The sweep store: each run stored whole or not at all, whatever instant a kill hits."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestration.apps.sweep.store import (
    STATUS_NAN,
    STATUS_OK,
    RunRecord,
    SweepStore,
    encode_series,
)
from orchestration.errors import UserInputError

META = {"scenario_digest": "abc", "scenario_file": "base.toml", "sweep_file": "s.toml"}


def record(run_id: str, status: str = STATUS_OK, rms: float = 1e-4) -> RunRecord:
    return RunRecord(run_id=run_id, controller="asmc", sample=0, point=0,
                     parameters={"plant.parameters.m": 4.0}, status=status,
                     metrics={"rms_e": rms})


def series(n: int = 5) -> pd.DataFrame:
    t = np.arange(n) * 1e-3
    return pd.DataFrame({"time": t, "plant.x": np.sin(t)})


def test_runs_round_trip_through_manifest_and_parquet(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    assert store.open(META, resume=False) == {}
    store.record(record("a"), series())
    store.record(record("b", STATUS_NAN, rms=math.nan), None)
    frame = store.manifest_frame()
    assert list(frame["run_id"]) == ["a", "b"]
    assert frame.loc[0, "param.plant.parameters.m"] == 4.0
    assert frame.loc[0, "metric.rms_e"] == 1e-4 and math.isnan(frame.loc[1, "metric.rms_e"])
    assert "null" in store.manifest_path.read_text()  # NaN is stored as JSON null
    got = store.read_series("a")
    assert list(got.columns) == ["run_id", "time", "plant.x"]
    pd.testing.assert_frame_equal(got.drop(columns="run_id"), series())
    # the whole dataset reads as one hive-partitioned table
    data = pd.read_parquet(tmp_path / "results")
    assert set(data["controller"].astype(str)) == {"asmc"} and len(data) == 5


def test_a_torn_last_line_is_cut_and_that_run_is_redone(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    store.record(record("a"), series())
    line_b = record("b").to_json()
    with store.manifest_path.open("a") as fh:  # killed in the middle of write()
        fh.write(line_b[: len(line_b) // 2])
    reopened = SweepStore(tmp_path)
    done = reopened.open(META, resume=True)
    assert set(done) == {"a"}
    reopened.record(record("b"), series())
    assert reopened.manifest_lines() == ["a", "b"]
    assert all(json.loads(line) for line in store.manifest_path.read_text().splitlines())


def test_data_without_its_manifest_line_is_not_a_finished_run(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    store.record(record("a"), series())
    orphan = store.series_path("asmc", "b")  # written, then killed before the manifest
    series().to_parquet(orphan)
    assert set(SweepStore(tmp_path).open(META, resume=True)) == {"a"}
    # and a manifest line whose data file vanished does not count either
    (tmp_path / store.read_manifest()["a"].series_file).unlink()
    assert SweepStore(tmp_path).open(META, resume=True) == {}


def test_compact_keeps_the_last_record_of_each_run(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    store.record(record("a", STATUS_NAN), None)
    store.record(record("b"), None)
    store.record(record("a"), None)
    store.compact()
    assert store.manifest_lines() == ["a", "b"]
    assert store.read_manifest()["a"].status == STATUS_OK


def test_existing_sweep_needs_resume_and_the_same_base_scenario(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    SweepStore(tmp_path).open(META, resume=False)  # nothing recorded yet: nothing to lose
    store.record(record("a"), None)
    with pytest.raises(UserInputError, match="already holds a sweep with 1 recorded runs"):
        SweepStore(tmp_path).open(META, resume=False)
    with pytest.raises(UserInputError, match="base scenario base.toml changed"):
        SweepStore(tmp_path).open({**META, "scenario_digest": "xyz"}, resume=True)


def test_an_output_path_that_is_a_file_is_bad_input(tmp_path: Path) -> None:
    target = tmp_path / "taken"
    target.write_text("not a directory")
    with pytest.raises(UserInputError, match="taken: cannot use as the sweep's output"):
        SweepStore(target).open(META, resume=False)


def test_a_series_encoded_by_a_worker_is_stored_byte_for_byte(tmp_path: Path) -> None:
    """Workers hand the client the Parquet bytes (encode_series); the store writes exactly
    those, and they read back as the series with its run_id."""
    store = SweepStore(tmp_path)
    store.open(META, resume=False)
    data = encode_series(series(7), "a")
    store.record(record("a"), data)
    assert (tmp_path / store.read_manifest()["a"].series_file).read_bytes() == data
    got = store.read_series("a")
    assert list(got.columns) == ["run_id", "time", "plant.x"] and set(got["run_id"]) == {"a"}
    pd.testing.assert_frame_equal(got.drop(columns="run_id"), series(7))
    store.record(record("b"), series(7))  # a frame is encoded the same way
    assert store.read_series("b").drop(columns="run_id").equals(series(7))


def test_opening_removes_what_a_killed_write_left(tmp_path: Path) -> None:
    store = SweepStore(tmp_path)
    store.open({"scenario_digest": "d"}, resume=False)
    store.record(record("a"), series())
    kept = store.root / store.read_manifest()["a"].series_file
    partition = kept.parent
    torn = [partition / ".b.parquet.123.0badc0de.tmp",  # killed inside atomic_write_bytes
            store.root / ".manifest.jsonl.123.0badc0de.tmp",
            store.spool_path("sweep-b-0badc0de-1")]  # a worker's spool of a batch
    for path in torn:
        path.write_bytes(b"partial")
    store = SweepStore(tmp_path)
    done = store.open({"scenario_digest": "d"}, resume=True)
    assert list(done) == ["a"] and kept.is_file()
    assert [path for path in torn if path.exists()] == []
