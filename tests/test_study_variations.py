"""The study's noise seeds, load and sensitivity cases, the refined paper-conditions grid,
the adaptation figure of merit and the report's figures and captions: on synthetic runs
whose answers are known, and on the committed study (no FMU run)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.study.define.chain import DEFAULT_CHAIN, NOISE_SEEDS, noise_seed
from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.plan import base_spec, slower, slower_surface
from orchestration.apps.study.define.plants import REALISTIC_FRICTION, ROBUST_PARAMETERS
from orchestration.apps.study.define.spaces import Scales
from orchestration.apps.study.define.variations import (
    WIDE_SPREAD,
    load_cases,
    noise_runs,
    sensitivity_cases,
)
from orchestration.apps.study.judge import conditions as cond
from orchestration.apps.study.judge.claims import (
    NO_DIFFERENCE,
    SENSOR_CODE,
    SUPPORTED,
    noise_spread,
    seed_verdict,
)
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.judge.metrics import late_range
from orchestration.apps.study.write.captions import caption
from orchestration.apps.study.write.report import render_report

MM = 1e-3
DOCS = Path(__file__).resolve().parents[1] / "docs"


def _spring_tables(asmc: list[float], other: list[float], offsets: list[float]) -> list:
    """Per tuning i, one C8 table per noise offset: ASMC max |e| asmc[i] + offset, SMC and
    PID other[i] + offset (m)."""
    key = "max_abs_e_after_transient"
    return [[{("spring", "asmc"): {key: a + o}, ("spring", "smc"): {key: b + o},
              ("spring", "pid"): {key: b + o}} for o in offsets]
            for a, b in zip(asmc, other, strict=True)]


def test_a_difference_inside_the_noise_seed_spread_is_no_difference() -> None:
    """ASMC below SMC and PID by 0.15 mm, two sensor codes, in every run: with noise seeds
    that move each preset by 0.3 mm the difference is inside what the noise alone makes,
    so no difference; with noise seeds that move it by 2 um, ASMC is below."""
    asmc, other = [0.20 * MM, 0.21 * MM, 0.22 * MM], [0.35 * MM, 0.36 * MM, 0.37 * MM]
    wide = _spring_tables(asmc, other, [-0.15 * MM, 0.0, 0.15 * MM])
    status, text = seed_verdict("C8", wide)
    assert status == NO_DIFFERENCE, text
    assert "noise-seed spread 0.300 mm" in text and "(9 vs 9 runs)" in text
    narrow = _spring_tables(asmc, other, [-1e-6, 0.0, 1e-6])
    status, text = seed_verdict("C8", narrow)
    assert status == SUPPORTED, text
    assert "noise-seed spread" not in text  # 2 um is below one sensor code
    assert noise_spread(wide, lambda t: t[("spring", "asmc")]["max_abs_e_after_transient"]) \
        == pytest.approx(0.3 * MM)
    # one table per tuning (no noise seeds): no spread, the sensor code alone
    assert noise_spread([[t[0]] for t in wide], lambda t: 1.0) == 0.0


class _Presets:
    """Two tuned seeds and the default gains of every law on one plant set."""

    representative = {"paper": {c: 1 for c in CONTROLLERS}}

    def tunings(self, ps: str) -> list[str]:
        return ["s1", "s2", "default"]

    def gains(self, ps: str, c: str, tuning: str) -> dict[str, float]:
        return {"Kp": 1.0 + int(tuning[1:]) if tuning != "default" else 1.0}


def test_every_tuned_main_run_gets_every_other_noise_seed() -> None:
    runs = noise_runs(_Presets(), ("paper",), base_spec, h_max=1e-4, horizon=None)
    assert len(NOISE_SEEDS) >= 3
    assert len(runs) == 2 * len(EXPERIMENTS) * len(CONTROLLERS) * (len(NOISE_SEEDS) - 1)
    for label, spec in runs:
        assert label.group == "noise" and label.tuning in ("s1", "s2")
        k = int(label.variant.split()[1])
        assert k in NOISE_SEEDS[1:]
        assert noise_seed(DEFAULT_CHAIN, dict(spec.plant)) == k
        assert dict(spec.parameters) == _Presets().gains("paper", label.controller,
                                                         label.tuning)


def test_committed_study_has_every_noise_seed_of_every_tuned_main_run() -> None:
    from orchestration.files import read_json

    results = read_json(DOCS / "study" / "results.json")
    ix = Index(results)
    assert ix.noise_seeds() == list(NOISE_SEEDS)
    for ps in ix.plant_sets:
        for t in ix.seeds(ps):
            for exp in EXPERIMENTS:
                for c in CONTROLLERS:
                    seeds = {ix.get("main", ps, exp, c, t)["noise_seed"]}
                    seeds |= {ix.get("noise", ps, exp, c, t, f"noise {k}")["noise_seed"]
                              for k in NOISE_SEEDS[1:]}
                    assert seeds == set(NOISE_SEEDS), (ps, t, exp, c)
                    assert len(ix.noise_values(ps, exp, c, "rms_e_after_transient", t)) \
                        == len(NOISE_SEEDS)


def test_the_pid_shortfall_measures_the_distance_to_the_papers_magnitudes() -> None:
    """A run pair inside both targets is 0 short; one whose spring error is 2.81 mm is
    0.19 mm short of T2; one whose no-load error also peaks 0.5 mm above 1.25 x 2.2 mm adds
    that."""
    no_load = {"min_e_after_transient": -2.0 * MM, "max_e_after_transient": 2.0 * MM}
    assert cond.shortfall(no_load, {"max_abs_e_after_transient": 3.2 * MM}) == 0.0
    assert cond.shortfall(no_load, {"max_abs_e_after_transient": 2.81 * MM}) \
        == pytest.approx(0.19 * MM)
    high = {**no_load, "max_e_after_transient": 3.25 * MM}
    assert cond.shortfall(high, {"max_abs_e_after_transient": 2.81 * MM}) \
        == pytest.approx(0.69 * MM)
    assert cond.shortfall(None, {"max_abs_e_after_transient": 1.0}) is None


def test_the_smc_arm_slows_the_reaching_law_and_keeps_the_surface() -> None:
    scales = Scales(vel_per_volt=1.3, nominal=(0.0, 0.7, 8e-6, 5e-7))
    g = {"c1": 6267.0, "c2": 22.9, "k_s": 1.56e-4, "eta": 0.0226, "sigma": 2.17}
    reach = slower("smc", g, 0.2, scales)
    assert reach["c1"] == g["c1"] and reach["c2"] == g["c2"] and reach["sigma"] == g["sigma"]
    assert reach["k_s"] == pytest.approx(0.2 * g["k_s"])
    assert reach["eta"] == pytest.approx(0.2 * g["eta"])
    surface = slower_surface("smc", g, 0.5, scales)
    assert surface["c1"] == pytest.approx(0.25 * g["c1"])
    assert surface["c2"] == pytest.approx(0.5 * g["c2"])
    assert surface["k_s"] == g["k_s"]
    pid = slower("pid", {"Kp": 10.0, "Ki": 100.0, "Kd": 0.1}, 0.1, scales)
    assert pid == pytest.approx({"Kp": 1.0, "Ki": 10.0, "Kd": 0.01})


def test_load_cases_range_friction_and_spring_around_each_set() -> None:
    paper = {c.name: c for c in load_cases("paper", {"F_c": 0.0}, 1e4)}
    assert set(paper) == {"friction x0.5", "friction x1", "friction x2", "k_spring x0.5",
                          "k_spring x2"}
    assert paper["friction x2"].plant["F_c"] == 2 * REALISTIC_FRICTION["F_c"]
    assert paper["friction x2"].plant["v_st"] == REALISTIC_FRICTION["v_st"]
    assert paper["k_spring x0.5"].plant == {"k_spring": 5e3}
    assert paper["k_spring x0.5"].experiments == ("spring",)
    realistic = {c.name for c in load_cases("realistic", REALISTIC_FRICTION, 1e4)}
    assert "friction x1" not in realistic and "friction x0" in realistic


def test_sensitivity_cases_change_one_thing_beyond_the_tuning_set() -> None:
    nominal = {p: 2.0 for p in ROBUST_PARAMETERS}
    cases = {c.name: c for c in sensitivity_cases(nominal, 1e-3)}
    assert cases["Ts x0.5"].step == pytest.approx(5e-4) and cases["Ts x2"].step == 2e-3
    assert cases["noise x3"].plant["x_noise"] == cases["noise x3"].controller["est_x_noise"]
    for p in ROBUST_PARAMETERS:
        assert cases[f"{p} x{1 - WIDE_SPREAD:g}"].plant == {p: pytest.approx(1.2)}
        assert cases[f"{p} x{1 + WIDE_SPREAD:g}"].plant == {p: pytest.approx(2.8)}
    assert all(c.experiments == ("no_load",) for c in cases.values())


def test_the_sample_time_case_sets_the_controllers_ts_to_the_step() -> None:
    from orchestration.apps.study.run.execute import controller_parameters

    class _Scenario:
        plant_parameters = {"m": 4.0, "A1": 4.9e-4, "A2": 2.9e-4}

    class _Session:
        def scenario(self, exp, ps, c, horizon, step=None):
            self.step = step
            return _Scenario()

    session = _Session()
    spec = base_spec("paper", "no_load", "pid", {"Kp": 1.0}, h_max=1e-4,
                     horizon=None).with_(step=2e-3)
    _sc, ctrl, _plant = controller_parameters(session, spec)
    assert session.step == 2e-3 and ctrl["Ts"] == 2e-3


def test_late_range_tells_a_settled_estimate_from_one_that_follows_the_excitation() -> None:
    t = np.linspace(0.0, 16.0, 16001)
    settled = 1.0 - np.exp(-t / 0.5)
    following = 1.0 + 0.1 * np.sin(np.pi * t / 2)
    assert late_range(settled) < 1e-3
    assert late_range(following) == pytest.approx(1.0, abs=0.01)
    assert late_range(np.ones_like(t)) == 0.0


def test_committed_report_opens_with_the_seed_summary_and_captions_every_figure() -> None:
    from orchestration.files import read_json

    results = read_json(DOCS / "study" / "results.json")
    text = (DOCS / "study.md").read_text()
    ix = Index(results)
    figs = results["figures"]
    assert text.index(figs["seed_summary"]) < text.index("## Verdicts")
    assert {f"convergence/{ps}" for ps in ix.plant_sets} <= set(figs)
    lines = text.splitlines()
    shown = [i for i, line in enumerate(lines) if line.startswith("![")]
    assert len(shown) == len(set(figs.values()))
    for i in shown:
        assert lines[i + 2].startswith("*") and lines[i + 2].endswith("*"), lines[i]
    for key in figs:
        assert not caption(key, ix).startswith("Figure `"), key
    # every new answer names its runs
    for group in ("noise", "load", "sensitivity", "conditions"):
        assert re.search(rf"runs [^.]*`{group}`", text), group
    assert "Persistency of excitation" in text


def test_report_names_the_closest_pid_of_the_refined_grid() -> None:
    from orchestration.files import read_json

    results = read_json(DOCS / "study" / "results.json")
    text = render_report(results)
    found = re.findall(r"Closest PID of the grid \((\w+) sensor\): x([0-9.]+) \(Kp", text)
    assert {c for c, _f in found} == {"default", "1mm_sensor"}
    factors = {float(f) for r in results["runs"] if r["group"] == "conditions"
               and r["controller"] == "pid" for f in [r["factor"]]}
    assert len(factors) >= 10 and {0.1, 0.12, 0.15, 0.05, 0.04, 0.03} <= factors
    assert SENSOR_CODE > 0


def test_leakage_cases_set_the_null_leakage_as_a_share_of_full_flow() -> None:
    """With the plant's leakage parameter, two cases whose null flow C_vl (ps - p0) is 1 %
    and 5 % of Cd w Kv u_max sqrt((ps - p0) / rho); without it, none."""
    from orchestration.apps.study.define.variations import LEAKAGE_SHARES, leakage

    nominal = {"F_c": 0.0, "ps": 4e6, "p0": 0.0, "Cd": 0.8, "w": 0.012, "Kv": 1.9e-5,
               "u_max": 10.0, "rho": 850.0}
    assert not [c for c in load_cases("paper", nominal, 1e4) if "C_vl" in c.plant]
    cases = [c for c in load_cases("paper", {**nominal, "C_vl": 0.0}, 1e4)
             if "C_vl" in c.plant]
    q_full = 0.8 * 0.012 * 1.9e-5 * 10.0 * (4e6 / 850.0) ** 0.5
    assert [c.plant["C_vl"] * 4e6 / q_full for c in cases] == pytest.approx(LEAKAGE_SHARES)
    assert all(c.experiments == EXPERIMENTS for c in cases)
    assert leakage(nominal, 0.01) == pytest.approx(0.01 * q_full / 4e6)


def _load_results(pid_spring_status: str) -> dict:
    """One plant set, one tuned seed: main runs and the runs of one load case ``leak``
    (max |e| after t0 per law and experiment, PID 3.5 mm with the spring), the PID's
    spring run of the case with ``pid_spring_status``."""
    amps = {("no_load", "asmc"): 0.4, ("no_load", "smc"): 1.5, ("no_load", "pid"): 2.0,
            ("spring", "asmc"): 0.42, ("spring", "smc"): 1.9, ("spring", "pid"): 3.5}
    rows = []
    for group, variant in (("main", ""), ("load", "leak")):
        for (exp, c), a in amps.items():
            status = pid_spring_status if (group, exp, c) == ("load", "spring", "pid") \
                else "stable"
            rows.append({"group": group, "plant_set": "paper", "experiment": exp,
                         "controller": c, "tuning": "s1", "variant": variant,
                         "status": status,
                         "metrics": {"max_abs_e_after_transient": a * MM}})
    manifest = {"plant_sets": {"paper": {}}, "representative": {"paper": {
        c: 1 for c in CONTROLLERS}}, "load_cases": {"paper": [
            {"name": "leak", "title": "a leaking valve", "plant": {}, "controller": {},
             "step": None, "experiments": list(EXPERIMENTS)}]}}
    return {"manifest": manifest, "runs": rows}


def test_a_load_case_whose_runs_lost_stability_does_not_judge_c5() -> None:
    """A diverged PID over 3 mm with the spring meets C5's number but is no evidence for
    it: the load table reads it as not judged; the same error from a stable PID counts."""
    from orchestration.apps.study.judge import variations as var

    def found(status: str) -> dict:
        return {f["case"]["name"]: f for f in var.load_verdicts(
            Index(_load_results(status)), "paper", SENSOR_CODE, {})}

    stable = found("stable")
    assert stable["leak"]["status"]["C5"] == stable["nominal"]["status"]["C5"] == SUPPORTED
    diverged = found("diverged")
    assert diverged["leak"]["status"]["C5"] == var.UNSTABLE
    assert diverged["leak"]["status"]["C6"] == var.UNSTABLE
    assert diverged["leak"]["unstable"] == {("spring", "pid"): "diverged"}
    assert diverged["nominal"]["status"]["C5"] == SUPPORTED
