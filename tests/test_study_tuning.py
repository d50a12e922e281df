"""The tuning's coordinates, robust cost and search; small tunings through the FMUs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.study.define.experiments import scenario_path
from orchestration.apps.study.define.plants import (
    GAIN_CHECK,
    GAIN_CHECK_CASE,
    GAIN_CHECK_LOW,
    gain_check_case,
)
from orchestration.apps.study.define.runs import RunSpec, RunSummary
from orchestration.apps.study.define.spaces import (
    PAPER_VEL_PER_VOLT,
    SEARCH_SPACES,
    Coordinate,
    Scales,
    at_bound,
    coordinate_record,
    coordinates_from_gains,
    default_start,
    gains_from_coordinates,
    reference_gammas,
    search_space,
)
from orchestration.apps.study.judge.convergence import (
    CONVERGED,
    NO_STABLE,
    NOT_CONVERGED,
    record_convergence,
)
from orchestration.apps.study.judge.cost import (
    CHATTER_CAP,
    DISQUALIFIED_COST,
    FAILED_COST,
    W_CHATTER,
    W_SAT,
    W_VIOLATION,
    cost_parts,
    tuning_cost,
)
from orchestration.apps.study.judge.oscillation import FAILED, LIMIT_CYCLE, STABLE
from orchestration.apps.study.run import tuning as tuning_module
from orchestration.apps.study.run.execute import run_spec
from orchestration.apps.study.run.presets import TuningOptions, load_preset, tune_to_preset
from orchestration.apps.study.run.session import StudySession
from orchestration.apps.study.run.tuning import (
    CandidateResult,
    CaseResult,
    TuningProblem,
    convergence,
    evaluate_candidate,
    series_evaluator,
    tune,
)
from orchestration.scenario import load_scenario

PAPER_NOMINAL = (0.0, 0.7440537574151553, 8.171924848052229e-06, 5.163852418828192e-07)
SCALES = Scales(vel_per_volt=PAPER_VEL_PER_VOLT, nominal=PAPER_NOMINAL)


def test_every_law_of_the_registry_has_one_search_space() -> None:
    """The study's and ehss tune's laws are the controller registry's; each has its space,
    and a name the registry does not hold, or a law without a space, is a clear error."""
    from controller_fmu.laws import LAWS
    from orchestration.apps.study.define.experiments import CONTROLLERS
    from orchestration.errors import UserInputError

    registry = tuple(entry.name for entry in LAWS.values())
    assert set(CONTROLLERS) == set(registry) == set(SEARCH_SPACES)
    for law in registry:
        space = search_space(law)
        assert space.law == law and space.coordinates and space.gain_names
        gains = space.to_gains({c.name: math.sqrt(c.low * c.high) for c in space.coordinates},
                               SCALES)
        assert set(space.gain_names) <= set(gains), law
        for c in space.coordinates:
            assert c.low < c.high and c.low_means and c.high_means, (law, c.name)
    with pytest.raises(UserInputError, match="controller registry"):
        search_space("lqr")
    missing = dict(SEARCH_SPACES)
    del missing["pid"]
    from orchestration.apps.study.define import spaces

    original = spaces.SEARCH_SPACES
    spaces.SEARCH_SPACES = missing
    try:
        with pytest.raises(UserInputError, match="no search space.*spaces.py"):
            search_space("pid")
    finally:
        spaces.SEARCH_SPACES = original


@pytest.mark.parametrize("controller", sorted(SEARCH_SPACES))
def test_coordinates_round_trip(controller: str) -> None:
    coords = {c.name: math.sqrt(c.low * c.high) for c in SEARCH_SPACES[controller].coordinates}
    gains = gains_from_coordinates(controller, coords, SCALES)
    back = coordinates_from_gains(controller, gains, SCALES)
    assert back == pytest.approx(coords, rel=1e-12)


@pytest.mark.parametrize("plant_set", ["paper", "realistic_valve"])
@pytest.mark.parametrize("controller", sorted(SEARCH_SPACES))
def test_every_corner_of_a_search_space_gives_gains_the_fmu_accepts(controller: str,
                                                                      plant_set: str) -> None:
    """The searched gains stay inside the controller table's ranges (a negative gain is
    refused): every corner of the coordinate box, with the scales of each plant set."""
    import itertools
    from dataclasses import replace

    from controller_fmu.controller import ControllerConfig, SampledController
    from controller_fmu.laws import LAWS
    from orchestration.apps.study.run.presets import scales_for

    scenario = load_scenario(scenario_path("no_load"),
                             [f'plant.parameter_set="{plant_set}"'])
    scales = scales_for(scenario)
    code = next(code for code, entry in LAWS.items() if entry.name == controller)
    space = SEARCH_SPACES[controller]
    for corner in itertools.product(*((c.low, c.high) for c in space.coordinates)):
        coords = dict(zip((c.name for c in space.coordinates), corner, strict=True))
        gains = gains_from_coordinates(controller, coords, scales)
        assert all(v >= 0.0 for v in gains.values()), (coords, gains)
        SampledController(replace(ControllerConfig(), algorithm=code, **gains))


def test_default_start_reproduces_the_fmu_defaults() -> None:
    from controller_fmu.controller import ControllerConfig

    cfg = ControllerConfig()
    gains = gains_from_coordinates("asmc", default_start("asmc"), SCALES)
    for name, value in gains.items():
        assert value == pytest.approx(getattr(cfg, name), rel=1e-9, abs=1e-30), name
    pid = gains_from_coordinates("pid", default_start("pid"), SCALES)
    assert pid == pytest.approx({"Kp": cfg.Kp, "Ki": cfg.Ki, "Kd": cfg.Kd, "Kff": cfg.Kff,
                                 "Tf": cfg.Tf}, rel=1e-9)


def test_the_pid_searches_its_feed_forward_and_derivative_filter() -> None:
    """Kff = kappa_ff / K_x (kappa_ff = 1: the command the linearised valve needs for
    dx_ref) and Tf = tau_f are coordinates of the PID's search, not fixed values."""
    names = [c.name for c in SEARCH_SPACES["pid"].coordinates]
    assert "kappa_ff" in names and "tau_f" in names
    g = gains_from_coordinates("pid", {"omega_c": 20.0, "omega_i": 2.0, "tau_d": 1e-3,
                                       "kappa_ff": 1.0, "tau_f": 5e-3}, SCALES)
    assert g["Kff"] * PAPER_VEL_PER_VOLT == pytest.approx(1.0)
    assert g["Tf"] == 5e-3 and "Kff" not in SEARCH_SPACES["pid"].gain_names


def test_every_law_gets_the_same_population_per_coordinate() -> None:
    from orchestration.apps.study.define.spaces import POPULATION_PER_COORDINATE, population

    for law, space in SEARCH_SPACES.items():
        assert population(law) == POPULATION_PER_COORDINATE * len(space.coordinates)
        assert population(law, 3) / len(space.coordinates) == 3
    assert (population("pid"), population("smc"), population("asmc")) == (20, 20, 24)


def test_reference_gammas_scale_with_the_nominal_coefficients() -> None:
    base = reference_gammas(PAPER_NOMINAL)
    scaled = reference_gammas(tuple(50.0 * p for p in PAPER_NOMINAL))
    assert base[0] == scaled[0] == 0.0
    for b, s in zip(base[1:], scaled[1:], strict=True):
        assert s == pytest.approx(50.0 * b, rel=1e-12)


def test_cost_terms() -> None:
    m = {"rms_e_after_transient": 0.5e-3, "saturation_share": 0.0, "chattering_ratio": 1.5}
    assert tuning_cost(m) == pytest.approx(0.5)
    assert tuning_cost({**m, "saturation_share": 0.1}) == pytest.approx(0.5 + 0.1 * W_SAT)
    assert tuning_cost({**m, "chattering_ratio": 12.0}) == pytest.approx(0.5 + 10 * W_CHATTER)
    assert tuning_cost({**m, "chattering_ratio": 1e9}) == pytest.approx(
        0.5 + CHATTER_CAP * W_CHATTER)
    assert tuning_cost({**m, "rms_e_after_transient": float("nan")}) == FAILED_COST
    parts = cost_parts({**m, "saturation_share": 0.1, "chattering_ratio": 12.0})
    assert parts == pytest.approx({"rms": 0.5, "saturation": 0.1 * W_SAT,
                                   "chattering": 10 * W_CHATTER})
    assert sum(parts.values()) == pytest.approx(
        tuning_cost({**m, "saturation_share": 0.1, "chattering_ratio": 12.0}), rel=1e-15)


def test_a_search_is_converged_only_when_its_last_generations_gain_under_one_percent(
) -> None:
    assert convergence([2.0, 1.0, 0.999, 0.998, 0.997])["converged"]
    late = convergence([2.0, 1.0, 1.0, 1.0, 0.95])
    assert not late["converged"] and late["improvement"] == pytest.approx(0.05)
    assert late["last_improving_generation"] == 4
    short = convergence([2.0, 1.0, 0.9])
    assert not short["converged"] and "fewer than 3" in short["reason"]
    assert [v["verdict"] for v in (late, short)] == [NOT_CONVERGED] * 2


def _all_disqualified(batch: list[dict]) -> list[CandidateResult]:
    """Every candidate of the rms objective disqualified: one unstable run (cost 101) or
    two (102, for about half of them), so the best cost is 101 throughout."""
    out = []
    for coords in batch:
        bad = 1 + int(coords["lambda"] * 1e3) % 2
        case = CaseResult("gains x1.3", 3.0, LIMIT_CYCLE,
                          {"rms": 3.0, "saturation": 0.0, "chattering": 0.0})
        out.append(CandidateResult(DISQUALIFIED_COST + bad, "gains x1.3", (case,) * bad,
                                   "rms"))
    return out


def test_a_search_with_no_stable_candidate_is_not_called_converged() -> None:
    """A flat history of penalties (every candidate disqualified) gains nothing over its
    last generations, which the 1 % rule alone would call converged."""
    flat = [DISQUALIFIED_COST + 1] * 5
    assert convergence(flat, objective="rms")["verdict"] == NO_STABLE
    assert convergence(flat, objective="rms")["converged"] is False
    # under the robust objective 101 is a stable candidate's cost unless counted otherwise
    assert convergence(flat)["verdict"] == CONVERGED
    assert convergence(flat, stable_candidates=0)["verdict"] == NO_STABLE
    assert convergence([FAILED_COST] * 5)["verdict"] == NO_STABLE
    res = tune("smc", _all_disqualified, SCALES, seed=1, population=6, generations=3,
               objective="rms")
    assert res.stable_candidates == 0 and set(res.history) == {DISQUALIFIED_COST + 1}
    record = res.as_dict()
    assert record["convergence"]["verdict"] == NO_STABLE
    assert record["convergence"]["converged"] is False and record["stable_candidates"] == 0
    assert record["objective"] == "rms" and record["cost_definition"].startswith(
        "Cost = the largest rms_e_after_transient")
    # a record written before the count: its verdict is recomputed from its history
    old = {k: v for k, v in record.items() if k != "stable_candidates"}
    old.update(objective="rms (robust)", objective_name="rms",
               convergence={"converged": True, "improvement": 0.0})
    assert record_convergence(old)["verdict"] == NO_STABLE


def test_the_stable_candidates_of_a_search_are_counted() -> None:
    def some_stable(batch: list[dict]) -> list[CandidateResult]:
        out = []
        for coords in batch:
            ok = coords["lambda"] < 100.0
            case = CaseResult("nominal", 0.5, STABLE if ok else LIMIT_CYCLE,
                              {"rms": 0.5, "saturation": 0.0, "chattering": 0.0})
            out.append(CandidateResult(0.5 if ok else DISQUALIFIED_COST + 1, "nominal",
                                       (case,), "rms"))
        return out

    res = tune("smc", some_stable, SCALES, seed=1, population=6, generations=3,
               objective="rms")
    expected = sum(1 for c in res.candidate_costs if c < DISQUALIFIED_COST)
    assert 0 < res.stable_candidates == expected < res.evaluations
    assert res.convergence()["verdict"] != NO_STABLE


def test_a_coordinate_on_a_bound_is_recorded_with_its_range_and_meaning() -> None:
    c = Coordinate("tau_d", 1e-6, 0.1, "s")
    assert at_bound(c, 1.05e-6) == "low" and at_bound(c, 0.099) == "high"
    assert at_bound(c, 1e-3) is None
    rec = coordinate_record("pid", {"omega_c": 50.0, "omega_i": 1.0, "tau_d": 1.0e-6,
                                    "kappa_ff": 0.5, "tau_f": 1e-3})
    assert set(rec) == {c.name for c in SEARCH_SPACES["pid"].coordinates}
    for name, r in rec.items():
        space = next(c for c in SEARCH_SPACES["pid"].coordinates if c.name == name)
        assert (r["low"], r["high"], r["unit"]) == (space.low, space.high, space.unit)
    assert rec["tau_d"]["at_bound"] == "low" and "no derivative" in rec["tau_d"]["finding"]
    assert rec["omega_c"]["at_bound"] is None and rec["omega_c"]["finding"] is None


def test_search_finds_a_known_optimum_with_the_stated_budget() -> None:
    """A synthetic 'plant' whose RMS error is a bowl in log(omega_c) with its floor at 40."""
    t = np.arange(0, 3001) * 1e-3
    calls: list[dict] = []

    def evaluate(gains):
        calls.append(dict(gains))
        wc = gains["Kp"] * PAPER_VEL_PER_VOLT
        amp = 1e-3 * (0.1 + math.log(wc / 40.0) ** 2)
        x_ref = np.sin(t)
        if wc > 150:
            return None  # "unstable"
        return {"t": t, "x": x_ref + amp * math.sqrt(2) * np.sin(2 * np.pi * t),
                "x_ref": x_ref, "u": 0.01 * np.cos(t)}

    batch = series_evaluator("pid", evaluate, SCALES, u_max=10.0, t_transient=1.0)
    res = tune("pid", batch, SCALES, seed=3, population=10, generations=10)
    assert res.evaluations == len(calls) == len(res.candidate_costs) == 10 * 11
    assert res.coordinates["omega_c"] == pytest.approx(40.0, rel=0.15)
    assert res.cost == pytest.approx(min(res.candidate_costs)) == res.history[-1]
    assert res.cost < 0.13
    # the best cost after the initial population and after each of the 10 generations
    assert len(res.history) == 11
    assert res.history == [min(res.candidate_costs[:10 * (k + 1)]) for k in range(11)]
    failed = [g["Kp"] * PAPER_VEL_PER_VOLT > 150 for g in calls]
    assert res.stable_candidates == failed.count(False)  # a failed run is not stable
    assert res.convergence() == convergence(res.history,
                                            stable_candidates=res.stable_candidates)
    assert any(failed)  # the search visited the "unstable" corner ...
    assert [h == FAILED_COST for h in res.candidate_costs] == failed  # ... priced as failed
    again = tune("pid", batch, SCALES, seed=3, population=10, generations=10)
    assert again.candidate_costs == res.candidate_costs  # seeded: the same search twice


def _problem() -> TuningProblem:
    base = RunSpec("no_load", "paper", "pid", horizon=2.0)
    return TuningProblem("pid", base, SCALES, (("Kv", 1e-3), ("beta_e", 8e8), ("m", 4.0),
                                               ("ps", 4e6)))


def test_the_robust_problem_runs_nominal_gain_check_then_the_perturbed_plants() -> None:
    problem = _problem()
    gains = {"Kp": 10.0, "Ki": 5.0, "Kd": 0.01}
    runs = problem.runs(gains)
    low = gain_check_case(GAIN_CHECK_LOW)
    assert [n for n, _ in runs][:3] == ["nominal", GAIN_CHECK_CASE, low] == [
        "nominal", "gains x1.3", "gains x0.7"]
    assert len(runs) == len(problem.cases) + 2
    by = dict(runs)
    assert dict(by[GAIN_CHECK_CASE].parameters) == pytest.approx(
        {k: GAIN_CHECK * v for k, v in gains.items()})
    assert dict(by[low].parameters) == pytest.approx(
        {k: GAIN_CHECK_LOW * v for k, v in gains.items()})
    assert dict(by["Kv x1.2"].plant) == {"Kv": pytest.approx(1.2e-3)}
    assert dict(by["Kv x1.2"].parameters) == gains
    assert by["spring"].experiment == "spring" and by["nominal"].plant == ()


def test_the_robust_cost_is_the_worst_case_plus_a_penalty_per_unstable_run(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Run outcomes faked per case: J = max J + W_VIOLATION x (unstable runs); a failed run
    costs FAILED_COST and ends the evaluation."""
    problem = _problem()
    outcome = {"nominal": (0.4, STABLE), "beta_e x0.8": (0.9, LIMIT_CYCLE),
               GAIN_CHECK_CASE: (5.0, LIMIT_CYCLE)}
    seen: list[str] = []

    def fake(session, spec):
        name = next(n for n, s in problem.runs(problem.gains(coords)) if s == spec)
        seen.append(name)
        j, status = outcome.get(name, (0.5, STABLE))
        if status == FAILED:
            return RunSummary(spec, FAILED, None)
        return RunSummary(spec, status, {"rms_e_after_transient": j * 1e-3, "saturation_share": 0.0,
                                         "chattering_ratio": 1.0})

    monkeypatch.setattr(tuning_module, "run_spec", fake)
    coords = {"omega_c": 10.0, "omega_i": 1.0, "tau_d": 1e-3, "kappa_ff": 0.5, "tau_f": 2e-3}
    r = evaluate_candidate(None, (problem, coords))
    assert r.worst_case == "beta_e x0.8"  # the gain check is not a plant of the set
    assert r.cost == pytest.approx(0.9 + 2 * W_VIOLATION)
    assert len(r.cases) == len(seen) == len(problem.cases) + 2
    # the parts of the cost: the worst case's J parts and the violations' penalty
    assert r.parts() == pytest.approx({"rms": 0.9, "saturation": 0.0, "chattering": 0.0,
                                       "violations": 2 * W_VIOLATION})
    assert sum(r.parts().values()) == pytest.approx(r.cost)
    # the lower gain margin counts too
    outcome[gain_check_case(GAIN_CHECK_LOW)] = (0.3, LIMIT_CYCLE)
    r = evaluate_candidate(None, (problem, coords))
    assert r.cost == pytest.approx(0.9 + 3 * W_VIOLATION)
    # the second objective: RMS alone, disqualified by any unstable run
    from dataclasses import replace

    rms = replace(problem, objective="rms")
    r = evaluate_candidate(None, (rms, coords))
    assert r.cost == DISQUALIFIED_COST + 3 == sum(r.parts().values())
    for name in ("beta_e x0.8", GAIN_CHECK_CASE, gain_check_case(GAIN_CHECK_LOW)):
        outcome[name] = (outcome[name][0], STABLE)
    r = evaluate_candidate(None, (rms, coords))
    assert r.cost == pytest.approx(0.9) and r.parts() == pytest.approx(
        {"rms": 0.9, "disqualification": 0.0})
    outcome["nominal"] = (0.0, FAILED)
    seen.clear()
    r = evaluate_candidate(None, (problem, coords))
    assert r.cost == FAILED_COST and seen == ["nominal"]


def test_tuning_through_the_fmus_writes_a_preset_and_its_record(
        tmp_path: Path, plant_fmu_path: Path, controller_fmu_path: Path) -> None:
    """A tiny robust tuning: the saved gains reproduce the saved robust cost on the same
    (reused) FMU instances; the record carries every coordinate's range."""
    preset_dir = tmp_path / "presets"
    options = TuningOptions(population=5, generations=0, horizon=1.5, h_max=2.5e-4)
    with StudySession(plant_fmu_path.parent) as session:
        res, path = tune_to_preset(session, scenario_path("no_load"), "smc", name="t_smc",
                                   param_set="paper", options=options,
                                   preset_dir=preset_dir, command="ehss tune ...")
        assert res.evaluations == 5
        assert res.cost <= res.start_cost  # the first initial point is the FMU defaults
        problem = tune_to_preset.__globals__["tuning_problem"](
            session, scenario_path("no_load"), "smc", "paper", options)
        again = evaluate_candidate(session, (problem, res.coordinates))
        assert again.cost == res.cost
        # the preset on its own (nominal estimates included) gives the nominal case's J
        sc = session.scenario("no_load", "paper", "smc", 1.5)
        spec = problem.runs(res.gains)[0][1]
        out = run_spec(session, spec.with_(parameters=load_preset("t_smc", preset_dir)[
            "parameters"]))
        assert tuning_cost(out.metrics) == again.cases[0].cost
        assert sc.stop_time == 1.5
    # the header says what wrote the preset, never when
    header = path.read_text().splitlines()
    assert header[0] == "# Written by `ehss tune`."
    assert header[1].startswith("# Cost J = ") and header[2] == "# Record: t_smc.tuning.json"
    record = json.loads((preset_dir / "t_smc.tuning.json").read_text())
    assert record["tuned_parameters"] == sorted(res.gains)
    assert record["cost"] == res.cost and record["runs_per_candidate"] == 12
    assert record["history"] == [res.cost] and record["convergence"]["converged"] is False
    assert record["start"]["cost"] == res.start_cost == pytest.approx(
        record["candidate_costs"][0], abs=1e-6)
    assert "documented default" in record["start"]["rule"]
    assert sum(record["cost_parts"].values()) == pytest.approx(res.cost, rel=1e-12)
    assert record["gain_check"] == [1.3, 0.7]
    assert record["plant_h_max_s"] == 2.5e-4 and record["command"] == "ehss tune ..."
    assert set(record["coordinates"]) == {c.name for c in SEARCH_SPACES["smc"].coordinates}
    for c in SEARCH_SPACES["smc"].coordinates:
        assert record["coordinates"][c.name]["low"] == c.low
        assert record["coordinates"][c.name]["high"] == c.high
    assert [c["case"] for c in record["robust_evaluation"]["cases"]][:2] == [
        "nominal", GAIN_CHECK_CASE]
    raw = {"name": "check", "stop_time": 1.0, "controller": {"algorithm": "smc",
                                                            "smc": {"preset": "t_smc"}},
           "trajectory": {"type": "sine", "offset": 0.035, "amplitude": 0.025,
                          "frequency": 0.25}}
    sc = load_scenario(raw, base_dir=tmp_path)
    for k, v in res.gains.items():
        assert sc.controller_parameters[k] == v
    assert sc.controller_parameters["phi2_0"] == pytest.approx(PAPER_NOMINAL[1], rel=1e-9)
    assert path.name == "t_smc.toml"


def test_tuning_on_the_sweep_cluster_gives_the_serial_tuning(
        tmp_path: Path, plant_fmu_path: Path, controller_fmu_path: Path) -> None:
    """``ehss tune --workers 2`` (the sweep engine's Dask cluster) and ``--workers 1``
    write the same preset and record, up to the wall time (each in its own process, as a
    user runs them)."""
    import subprocess
    import sys

    fmu_dir = plant_fmu_path.parent
    records = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        proc = subprocess.run(
            [sys.executable, "-m", "orchestration.cli", "tune", "scenarios/paper_no_load.toml",
             "--controller", "pid", "--param-set", "paper", "--horizon", "1.2",
             "--population", "5", "--generations", "1", "--seeds", "4", "--preset-dir",
             str(out), "--fmu-dir", str(fmu_dir), "--workers", str(workers), "--quiet"],
            capture_output=True, text=True, cwd=Path(__file__).resolve().parents[1])
        assert proc.returncode == 0, proc.stderr
        rec = json.loads((out / "tuned_paper_pid_s4.tuning.json").read_text())
        rec.pop("wall_time_s")
        records.append(rec)
        assert (out / "tuned_paper_pid_s4.toml").is_file()
    assert records[0] == records[1]
    assert len(records[0]["history"]) == 2 and len(records[0]["candidate_costs"]) == 10


def test_tune_all_tunes_every_law_of_the_registry(tmp_path: Path, plant_fmu_path: Path,
                                                   controller_fmu_path: Path,
                                                   capsys: pytest.CaptureFixture) -> None:
    """``ehss tune --controllers all``: one preset and record per law of the registry, each
    record with its own single-law command."""
    from orchestration.apps.study.define.experiments import CONTROLLERS
    from orchestration.cli import main

    assert main(["tune", "scenarios/paper_no_load.toml", "--controllers", "all",
                 "--param-set", "paper", "--horizon", "1.1", "--population", "5",
                 "--generations", "0", "--seeds", "7", "--nominal", "--preset-dir",
                 str(tmp_path), "--fmu-dir", str(plant_fmu_path.parent), "--quiet"]) == 0
    out = capsys.readouterr().out.splitlines()
    # the time estimate before the first search, the measured time after the last
    assert out[0].startswith("estimate: 15 candidates x 1 runs of 1.1 s") and " min " in out[0]
    assert out[-1].startswith("measured: ") and "(estimate " in out[-1]
    for law in CONTROLLERS:
        rec = json.loads((tmp_path / f"tuned_paper_{law}_s7.tuning.json").read_text())
        assert rec["controller"] == law and f"--controllers {law} " in rec["command"]
        assert set(rec["coordinates"]) == {c.name for c in SEARCH_SPACES[law].coordinates}
        # every search starts from its law's rule-based design, recorded with its rule
        assert rec["start"]["law"] == law and rec["start"]["rule"]
        assert rec["start"]["cost"] == pytest.approx(rec["candidate_costs"][0], abs=1e-6)
