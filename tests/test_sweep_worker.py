"""The worker-side run function: runner reuse, and every run fault turned into a record.

These drive :func:`execute_run` in-process with a small backend that counts what happens to
its runners; the real master on the real FMUs is exercised in ``test_sweep_cluster.py``.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from orchestration.apps.sweep.sampling import RunSpec
from orchestration.apps.sweep.store import STATUS_ERROR, STATUS_NAN, STATUS_OK
from orchestration.apps.sweep.worker import BackendResult, RunJob, execute_run
from support.scenarios import sine_scenario


@dataclass
class CountingBackend:
    """Opens numbered runners; ``mode`` of the overrides chooses how a run ends."""

    key: str = "counting"
    opened: list[int] = field(default_factory=list)
    closed: list[int] = field(default_factory=list)

    def cache_key(self) -> str:
        return self.key

    def open_runner(self) -> int:
        self.opened.append(len(self.opened))
        return self.opened[-1]

    def run(self, runner: int, controller: str | None, overrides: dict) -> BackendResult:
        mode = overrides["mode"]
        if mode == "raise":
            raise RuntimeError("fmi2DoStep returned fmi2Error\nat t = 0.1 s")
        if mode == "master-nan":  # what the master reports when it stops at a NaN
            return BackendResult(None, {"rows": 3.0}, ok=False,
                                 reason="plant.x, plant.v is NaN at t = 0.002 s")
        t = np.arange(10) * 1e-3
        x = np.sin(t)
        if mode == "nan":
            x[4] = np.nan
        frame = pd.DataFrame({"time": t, "plant.x": x})
        return BackendResult(frame, {"rms_e": 1e-3, "runner": float(runner)},
                             ok=(mode != "fail"), reason="stopped at t = 0.002 s")

    def close_runner(self, runner: int) -> None:
        self.closed.append(runner)


def job(backend: CountingBackend, mode: str, decimate: int = 1) -> RunJob:
    spec = RunSpec(run_id=f"id-{mode}", controller="asmc", overrides=(("mode", mode),),
                   sample=0, point=0)
    return RunJob(run=spec, backend=backend, decimate=decimate)


def test_runner_is_opened_once_and_reused() -> None:
    backend = CountingBackend(key="reuse")
    outcomes = [execute_run(job(backend, "ok")) for _ in range(3)]
    assert backend.opened == [0]
    assert [o.record.runner_use for o in outcomes] == [1, 2, 3]
    assert all(o.record.status == STATUS_OK and o.record.reason == "" for o in outcomes)
    assert all(o.record.metrics["runner"] == 0.0 for o in outcomes)


def test_each_fault_is_recorded_and_the_runner_replaced() -> None:
    backend = CountingBackend(key="faults")
    raised = execute_run(job(backend, "raise"))
    assert raised.record.status == STATUS_ERROR
    assert raised.record.reason == "RuntimeError: fmi2DoStep returned fmi2Error at t = 0.1 s"
    nan = execute_run(job(backend, "nan"))
    assert nan.record.status == STATUS_NAN
    assert nan.record.reason.startswith("non-finite value in plant.x at t = 0.004 s")
    failed = execute_run(job(backend, "fail"))
    assert failed.record.status == STATUS_ERROR
    assert failed.record.reason == "stopped at t = 0.002 s"
    master_nan = execute_run(job(backend, "master-nan"))
    assert master_nan.record.status == STATUS_NAN
    assert master_nan.record.reason == "plant.x, plant.v is NaN at t = 0.002 s"
    fine = execute_run(job(backend, "ok"))
    assert fine.record.status == STATUS_OK
    # every failure discarded its runner: five runs, five runners, four closed
    assert backend.opened == [0, 1, 2, 3, 4] and backend.closed == [0, 1, 2, 3]


def test_series_is_decimated_on_the_worker() -> None:
    out = execute_run(job(CountingBackend(key="decimate"), "ok", decimate=3))
    assert list(out.series["time"]) == list(np.arange(10)[::3] * 1e-3)
    # encoded on the worker, as the store writes it (run_id first)
    stored = pd.read_parquet(io.BytesIO(out.series_parquet))
    assert list(stored.columns)[0] == "run_id" and set(stored["run_id"]) == {out.record.run_id}


def test_real_fmu_error_is_recorded_and_the_next_run_gets_fresh_fmus(
        tmp_path, plant_fmu_path, controller_fmu_path) -> None:
    """Through the real master: a spring preload of 200 kN (valid: below the force the end
    stops hold) pulls the piston through the end stop, and the plant FMU stops with
    fmi2Error (state out of its physical range)."""
    from orchestration.apps.sweep import generate_runs, load_sweep
    from orchestration.apps.sweep.backend import MasterBackend

    (tmp_path / "base.toml").write_text(
        sine_scenario("fault", 0.05, fmus=(plant_fmu_path, controller_fmu_path)))
    (tmp_path / "s.toml").write_text('[sweep]\nscenario = "base.toml"\n'
                                     '[parameters."plant.parameters.F_spring0"]\n'
                                     'values = [0.0, 2.0e5, 100.0]\n')
    spec = load_sweep(tmp_path / "s.toml")
    runs = generate_runs(spec)
    backend = MasterBackend.for_sweep(spec, runs)
    good, bad, after = (execute_run(RunJob(run=r, backend=backend)) for r in runs)
    assert good.record.status == STATUS_OK and good.record.runner_use == 1
    assert good.series is not None and len(good.series) == 51
    # the plant stops with fmi2Error (its message names the state out of range)
    assert bad.record.status in (STATUS_ERROR, STATUS_NAN) and bad.record.runner_use == 2
    assert "plant: fmi2DoStep returned fmi2" in bad.record.reason
    assert after.record.status == STATUS_OK and after.record.runner_use == 1
    assert after.record.metrics["rms_e"] != good.record.metrics["rms_e"]


def test_a_sweep_without_series_records_less_and_stores_the_same_metrics() -> None:
    """native_mc stores no series: its runs record only the metrics' signals (and those
    its acceptance rules judge), and every stored metric and verdict is the full record's,
    bit for bit."""
    import dataclasses

    from orchestration.apps.sweep import generate_runs, load_sweep
    from orchestration.apps.sweep.backend import MasterBackend
    from orchestration.resources import SWEEPS_DIR

    spec = load_sweep(SWEEPS_DIR / "native_mc.toml")
    spec = dataclasses.replace(spec, samples=2, fixed={**spec.fixed, "stop_time": 2.0})
    runs = generate_runs(spec)
    lean = MasterBackend.for_sweep(spec, runs)
    assert lean.record is not None and "plant.p1" not in lean.record
    full = dataclasses.replace(lean, record=None)
    for run in runs:
        a = execute_run(RunJob(run=run, backend=lean, series=False))
        b = execute_run(RunJob(run=run, backend=full, series=False))
        assert a.record.status == b.record.status == STATUS_OK
        assert a.record.metrics == b.record.metrics and len(a.record.metrics) > 10
        assert (a.record.passed, a.record.failed_rules) == (b.record.passed,
                                                            b.record.failed_rules)


def test_a_parameter_sweep_runs_on_a_prepared_base_bit_for_bit() -> None:
    """native_mc varies plant parameters only: the client finds the parameter each key
    sets, the workers run every variant on the base prepared once, and each stored
    record is the one of the run loaded as a scenario of its own."""
    import dataclasses

    from orchestration.apps.sweep import generate_runs, load_sweep
    from orchestration.apps.sweep.backend import MasterBackend
    from orchestration.resources import SWEEPS_DIR

    spec = load_sweep(SWEEPS_DIR / "native_mc.toml")
    spec = dataclasses.replace(spec, samples=3, fixed={**spec.fixed, "stop_time": 2.0})
    runs = generate_runs(spec)
    prepared = MasterBackend.for_sweep(spec, runs)
    assert prepared.parameter_keys == {
        f"plant.parameters.{name}": ("plant", name) for name in ("beta_e", "Cd", "Ci", "m")}
    alone = dataclasses.replace(prepared, parameter_keys=None, key="alone")
    metrics = []
    for run in runs:
        a = execute_run(RunJob(run=run, backend=prepared, series=False))
        b = execute_run(RunJob(run=run, backend=alone, series=False))
        assert a.record.status == b.record.status == STATUS_OK
        assert a.record.metrics == b.record.metrics
        assert (a.record.passed, a.record.failed_rules) == (b.record.passed,
                                                            b.record.failed_rules)
        metrics.append(a.record.metrics["rms_e"])
    assert len(set(metrics)) == len(runs)  # the values did reach the FMUs


def test_a_sweep_of_other_keys_loads_each_run(tmp_path, native_plant_fmu_path,
                                              native_controller_fmu_path) -> None:
    """A varied key that is no parameter value (the stop time) leaves no base to prepare:
    each run is loaded as a scenario of its own."""
    from orchestration.apps.sweep import generate_runs, load_sweep
    from orchestration.apps.sweep.backend import MasterBackend

    (tmp_path / "base.toml").write_text(sine_scenario(
        "grid", 0.05, fmus=(native_plant_fmu_path, native_controller_fmu_path)))
    (tmp_path / "s.toml").write_text('[sweep]\nscenario = "base.toml"\n'
                                     '[parameters."stop_time"]\nvalues = [0.02, 0.03]\n')
    spec = load_sweep(tmp_path / "s.toml")
    runs = generate_runs(spec)
    backend = MasterBackend.for_sweep(spec, runs)
    assert backend.parameter_keys is None
    outcomes = [execute_run(RunJob(run=r, backend=backend)) for r in runs]
    assert [len(o.series) for o in outcomes] == [21, 31]
