"""Sweeps on real Dask LocalClusters, through the real master on the project's FMUs.

One reference sweep (2 workers) is the ground truth the other tests compare against: the
same sweep with 1 worker, a sweep with a run that crashes its worker process, and a sweep
killed half-way (SIGKILL of the whole process group) and then resumed. Stop times are short
so that the module runs in well under a minute on 2 cores.
"""

from __future__ import annotations

import ctypes
import operator
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cloudpickle
import dask
import pandas as pd
import pytest
from distributed import Client
from distributed.scheduler import KilledWorker

from orchestration.api import simulate
from orchestration.apps.sweep import SweepStore, generate_runs, load_sweep, run_sweep
from orchestration.apps.sweep.cluster import open_client
from orchestration.apps.sweep.store import STATUS_OK, STATUS_WORKER_DIED
from orchestration.apps.sweep.worker import RunJob, RunOutcome, execute_run
from orchestration.scenario import load_scenario
from support.scenarios import sine_scenario

pytestmark = pytest.mark.integration

# The crashing run function below must travel to the workers by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

SWEEP = """
[sweep]
name = "cluster_test"
scenario = "base.toml"
controllers = ["asmc", "pid"]
samples = {samples}
seed = 42
sampling = "latin_hypercube"
set = {{ stop_time = {stop_time} }}

[parameters."plant.parameters.beta_e"]
distribution = "uniform"
low = 6e8
high = 1e9

[parameters."plant.parameters.m"]
distribution = "normal"
mean = 4.0
std = 0.4
min = 3.0
max = 5.0

[output]
decimate = 2
"""


def write_sweep(folder: Path, plant: Path, controller: Path, samples: int = 3,
                stop_time: float = 0.2) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "base.toml").write_text(sine_scenario("sweep_test_base", 1.0, step=0.001,
                                                    fmus=(plant, controller)))
    path = folder / "sweep.toml"
    path.write_text(SWEEP.format(samples=samples, stop_time=stop_time))
    return path


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory: pytest.TempPathFactory, plant_fmu_path: Path,
               controller_fmu_path: Path) -> Path:
    return write_sweep(tmp_path_factory.mktemp("sweep"), plant_fmu_path, controller_fmu_path)


@pytest.fixture(scope="module")
def client2() -> Iterator[Client]:
    """A LocalCluster of 2 worker processes, shared by the tests of this module."""
    with open_client(None, 2) as client:
        yield client


@pytest.fixture(scope="module")
def reference(sweep_file: Path, tmp_path_factory: pytest.TempPathFactory,
              client2: Client) -> SweepStore:
    """The sweep on 2 worker processes."""
    outcome = run_sweep(load_sweep(sweep_file), tmp_path_factory.mktemp("ref") / "out",
                        client=client2, progress=False)
    assert outcome.report.ran == 6 and outcome.report.failed == 0
    return outcome.store


def results_of(store: SweepStore) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Manifest metrics by run id, and every run's series."""
    frame = store.manifest_frame().set_index("run_id").sort_index()
    metrics = frame[[c for c in frame.columns if c.startswith(("metric.", "param."))]]
    series = {rid: store.read_series(rid) for rid in frame.index
              if frame.loc[rid, "status"] == STATUS_OK}
    return metrics, series


def test_small_sweep_on_a_local_cluster(reference: SweepStore, sweep_file: Path) -> None:
    spec = load_sweep(sweep_file)
    runs = generate_runs(spec)
    frame = reference.manifest_frame()
    assert sorted(frame["run_id"]) == sorted(r.run_id for r in runs)
    assert (frame["status"] == STATUS_OK).all()
    assert reference.manifest_lines() == list(frame["run_id"])  # each run exactly once
    # both workers took part, and neither reloaded its FMUs during the sweep: each run was
    # the next use of the same runner (1, 2, 3 ... on fresh workers)
    assert frame["worker"].nunique() == 2
    for _, group in frame.groupby("worker"):
        uses = sorted(group["runner_use"])
        assert uses == list(range(uses[0], uses[0] + len(uses)))
    assert frame.groupby("worker").size().max() >= 3  # 6 runs on 2 workers
    # a stored run is exactly the master's run of that variant, decimated by 2
    run = runs[1]
    overrides = {"stop_time": 0.2, "controller.algorithm": run.controller, **run.parameters}
    direct = simulate(load_scenario(sweep_file.parent / "base.toml", overrides))
    stored = reference.read_series(run.run_id)
    expected = direct.frame.iloc[::2].reset_index(drop=True)
    pd.testing.assert_frame_equal(stored.drop(columns="run_id"), expected)
    assert frame.set_index("run_id").loc[run.run_id, "metric.rms_e"] == direct.metrics["rms_e"]
    # the summary files exist and cover both controllers
    fails = pd.read_csv(reference.root / "summary_failures.csv")
    assert sorted(fails["controller"]) == ["asmc", "pid"] and (fails["failure_rate"] == 0).all()
    assert (reference.root / "summary_boxplots.png").stat().st_size > 0


def test_same_seed_same_results_with_one_worker(reference: SweepStore, sweep_file: Path,
                                                tmp_path: Path) -> None:
    one = run_sweep(load_sweep(sweep_file), tmp_path / "one", workers=1, progress=False)
    assert one.store.manifest_frame()["worker"].nunique() == 1
    ref_metrics, ref_series = results_of(reference)
    metrics, series = results_of(one.store)
    pd.testing.assert_frame_equal(metrics, ref_metrics)
    assert series.keys() == ref_series.keys()
    for rid, frame in series.items():
        pd.testing.assert_frame_equal(frame, ref_series[rid])


@dataclass(frozen=True)
class CrashOn:
    """A run function that dereferences NULL, as a crashing native FMU would, on one run."""

    run_id: str

    def __call__(self, job: RunJob) -> RunOutcome:
        if job.run.run_id == self.run_id:
            ctypes.string_at(0)  # SIGSEGV: the worker process dies here
        return execute_run(job)


def test_a_run_that_kills_its_worker_loses_no_other_run(reference: SweepStore,
                                                        sweep_file: Path, client2: Client,
                                                        tmp_path: Path) -> None:
    spec = load_sweep(sweep_file)
    culprit = generate_runs(spec)[2].run_id
    outcome = run_sweep(spec, tmp_path / "crash", client=client2,
                        run_function=CrashOn(culprit), progress=False)
    frame = outcome.store.manifest_frame().set_index("run_id")
    assert sorted(outcome.store.manifest_lines()) == sorted(r.run_id for r in outcome.runs)
    assert frame.loc[culprit, "status"] == STATUS_WORKER_DIED
    assert "worker process died" in frame.loc[culprit, "reason"]
    others = frame.drop(index=culprit)
    assert (others["status"] == STATUS_OK).all()
    ref_metrics, ref_series = results_of(reference)
    metrics, series = results_of(outcome.store)
    pd.testing.assert_frame_equal(metrics.drop(index=culprit), ref_metrics.drop(index=culprit))
    for rid, frame_ in series.items():
        pd.testing.assert_frame_equal(frame_, ref_series[rid])
    failures = pd.read_csv(outcome.store.root / "summary_failures.csv").set_index("controller")
    culprit_controller = frame.loc[culprit, "controller"]
    assert failures.loc[culprit_controller, STATUS_WORKER_DIED] == 1


def test_batches_store_the_same_results_and_a_dead_batch_keeps_its_finished_runs(
        reference: SweepStore, sweep_file: Path, client2: Client, tmp_path: Path) -> None:
    spec = load_sweep(sweep_file)
    runs = generate_runs(spec)
    ref_metrics, ref_series = results_of(reference)  # one run per task
    batched = run_sweep(spec, tmp_path / "batched", client=client2, progress=False, batch=4)
    metrics, series = results_of(batched.store)
    pd.testing.assert_frame_equal(metrics, ref_metrics)  # bit for bit, whatever the batching
    assert series.keys() == ref_series.keys()
    for rid, frame_ in series.items():
        pd.testing.assert_frame_equal(frame_, ref_series[rid])
    # batches of 3: the second run of the first batch kills its worker, every time
    culprit = runs[1].run_id
    outcome = run_sweep(spec, tmp_path / "crash", client=client2, batch=3,
                        run_function=CrashOn(culprit), progress=False)
    frame = outcome.store.manifest_frame().set_index("run_id")
    lines = outcome.store.manifest_lines()
    assert sorted(lines) == sorted(r.run_id for r in runs) and len(set(lines)) == len(lines)
    assert frame.loc[culprit, "status"] == STATUS_WORKER_DIED
    # the run finished before the crash is kept from the dead batch's spool, not rerun;
    # the run after the culprit never ran in the batch and is rerun alone
    assert frame.loc[runs[0].run_id, "attempts"] == 1
    assert frame.loc[runs[2].run_id, "attempts"] == 2
    assert (frame.drop(index=culprit)["status"] == STATUS_OK).all()
    metrics, series = results_of(outcome.store)
    pd.testing.assert_frame_equal(metrics.drop(index=culprit), ref_metrics.drop(index=culprit))
    for rid, frame_ in series.items():
        pd.testing.assert_frame_equal(frame_, ref_series[rid])
    assert not any(outcome.store.spool_dir.iterdir())  # spools go once handled


def test_a_worker_restarted_late_is_kept_by_the_cluster() -> None:
    """Dask closes a worker's nanny when the worker is not back ``lost-worker-timeout``
    after it left (15 s by default); a nanny that restarted a crashed worker slower than
    that on a loaded machine was closed with the run it had just been given, which the
    sweep then recorded as worker-died. The sweep's cluster waits: with the timeout at
    0 s outside it, a worker that crashes is restarted and runs the next task."""
    with dask.config.set({"distributed.deploy.lost-worker-timeout": "0s"}), \
            open_client(None, 1) as client:
        with pytest.raises(KilledWorker):
            client.submit(ctypes.string_at, 0, pure=False).result(timeout=120)
        assert client.submit(operator.add, 1, 2, pure=False).result(timeout=120) == 3


def test_resume_after_a_kill_half_way_runs_each_run_exactly_once(
        tmp_path: Path, plant_fmu_path: Path, controller_fmu_path: Path,
        client2: Client) -> None:
    sweep = write_sweep(tmp_path / "files", plant_fmu_path, controller_fmu_path, samples=8,
                        stop_time=1.0)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "orchestration.cli", "sweep", str(sweep), "-o", str(out),
           "--quiet"]
    # the sweep on its own embedded cluster, killed with SIGKILL (CLI, scheduler, workers)
    proc = subprocess.Popen([*cmd, "--workers", "2"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    manifest = out / "manifest.jsonl"
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if manifest.exists() and manifest.read_bytes().count(b"\n") >= 3:
                break
            time.sleep(0.005)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finished_before = SweepStore(out).manifest_lines()
    assert 3 <= len(finished_before) < 16, "the kill did not land half-way"

    # resumed on an existing cluster through --scheduler
    address = client2.scheduler.address
    result = subprocess.run([*cmd, "--resume", "--scheduler", address], capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert f"{16 - len(finished_before)} runs in" in result.stderr
    assert f"{len(finished_before)} were already recorded" in result.stderr
    store = SweepStore(out)
    lines = store.manifest_lines()
    assert sorted(lines) == sorted(r.run_id for r in generate_runs(load_sweep(sweep)))
    assert len(lines) == len(set(lines)) == 16
    assert lines[: len(finished_before)] == finished_before  # nothing redone
    data = pd.read_parquet(out / "results")
    assert sorted(data["run_id"].unique()) == sorted(lines)
    assert len(data) == 16 * 501  # 1000 steps + 1 rows, every 2nd kept: 501 per run
    # a second resume has nothing left to do
    again = run_sweep(load_sweep(sweep), out, resume=True, client=client2, progress=False)
    assert again.report.ran == 0 and again.report.already_done == 16
    assert SweepStore(out).manifest_lines() == lines


def test_cli_records_an_fmu_failure_and_exits_1(tmp_path: Path, sweep_file: Path,
                                                client2: Client,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """A 200 kN spring preload makes the real plant FMU fail (state out of range); the
    other run is unaffected."""
    from orchestration.cli import main

    grid = tmp_path / "grid.toml"
    grid.write_text(f'[sweep]\nscenario = "{sweep_file.parent / "base.toml"}"\n'
                    'controllers = ["asmc"]\nset = {stop_time = 0.1}\n'
                    '[parameters."plant.parameters.F_spring0"]\nvalues = [0.0, 2.0e5]\n')
    status = main(["sweep", str(grid), "-o", str(tmp_path / "out"), "--quiet",
                   "--scheduler", client2.scheduler.address])
    assert status == 1, capsys.readouterr().err
    frame = SweepStore(tmp_path / "out").manifest_frame().set_index(
        "param.plant.parameters.F_spring0")
    assert frame.loc[0.0, "status"] == STATUS_OK
    assert frame.loc[2.0e5, "status"] == "error"
    assert "fmi2DoStep returned fmi2" in frame.loc[2.0e5, "reason"]
    assert "2 runs in" in capsys.readouterr().err
