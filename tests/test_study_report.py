"""The study's metrics, claims, verdicts across seeds and report, on synthetic runs whose
answers are known (no FMU)."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest

from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.judge.claims import (
    BY_CONSTRUCTION,
    CLAIMS,
    CONTRADICTED,
    NO_DIFFERENCE,
    NOT_TESTABLE,
    SUPPORTED,
    UNDECIDED,
    combine,
    compare_seeds,
    evaluate_claims,
    magnitude,
    seed_verdict,
)
from orchestration.apps.study.judge.index import Index, fmt_spread
from orchestration.apps.study.judge.metrics import chattering_ratio, compute_run_metrics
from orchestration.apps.study.judge.oscillation import STABLE, stability
from orchestration.apps.study.write.markdown import fmt_mm, parse_markdown_tables
from orchestration.apps.study.write.report import render_report
from support.study_report_checks import check_report_against_results

T = np.round(np.arange(0, 4001) * 1e-3, 9)  # 4 s at 1 ms
X_REF = 0.035 + 0.025 * np.sin(np.pi * T / 2)


def _series(err_amp: float, bias: float = 0.0, u_amp: float = 0.03) -> dict[str, np.ndarray]:
    """A run whose error is bias + err_amp sin(2 pi t) and whose u is a smooth sine."""
    e = bias + err_amp * np.sin(2 * np.pi * T)
    return {"t": T, "x": X_REF + e, "x_ref": X_REF, "u": u_amp * np.cos(np.pi * T / 2),
            "phi2_hat": 0.7 + 0.01 * np.sin(T)}


def test_run_metrics_of_a_known_error() -> None:
    m = compute_run_metrics(_series(2e-3, bias=0.5e-3), u_max=10.0, t_transient=1.0,
                            bounds={"phi2_hat": (0.69, 0.71)})
    assert m["max_e_after_transient"] == pytest.approx(2.5e-3, rel=1e-6)
    assert m["min_e_after_transient"] == pytest.approx(-1.5e-3, rel=1e-6)
    # whole periods after t0: RMS of bias + A sin is sqrt(bias^2 + A^2 / 2)
    assert m["rms_e_after_transient"] == pytest.approx(math.sqrt(0.5e-3**2 + 2e-3**2 / 2),
                                                       rel=1e-3)
    # |0.5 + 2 sin| <= 1 (mm) for sin in [-0.75, 0.25]: a share of 1/2 - asin(.25)/pi ... known
    share = (math.asin(0.25) + math.asin(0.75)) / math.pi
    assert m["frac_within_res_after_transient"] == pytest.approx(share, abs=2e-3)
    assert m["control_effort"] == pytest.approx(0.03**2 * 4 / 2, rel=1e-2)
    assert m["saturation_share"] == 0.0
    assert m["phi2_hat_max"] <= 0.71
    # 0.7 + 0.01 sin(t) for t in [1, 4] s reaches 0.71 - 0.00002 only near t = pi / 2
    assert 0.0 < m["phi2_hat_at_bound"] < 0.1
    assert not m["lc_flag"]


def test_chattering_ratio_separates_smooth_from_switching() -> None:
    smooth = np.sin(np.pi * T / 2)
    switching = smooth + 0.05 * (-1.0) ** np.arange(T.size)
    assert chattering_ratio(T, smooth) == pytest.approx(1.0, abs=0.05)
    assert chattering_ratio(T, switching) > 20


#: error amplitude (m) per (experiment, controller) in a study that agrees with the paper
AGREEING = {("no_load", "asmc"): 0.4e-3, ("no_load", "smc"): 1.5e-3,
            ("no_load", "pid"): 2.0e-3, ("spring", "asmc"): 0.42e-3,
            ("spring", "smc"): 1.9e-3, ("spring", "pid"): 3.5e-3}
BOUNDS = {"phi2_hat": (0.5, 1.0)}


def _table(amps: dict) -> dict:
    return {k: compute_run_metrics(_series(a), u_max=10.0, t_transient=1.0)
            for k, a in amps.items()}


def test_claims_supported_when_the_runs_agree_with_the_paper() -> None:
    verdicts = evaluate_claims(_table(AGREEING), BOUNDS)
    assert [v.status for v in verdicts] == [SUPPORTED] * len(CLAIMS)


def test_each_claim_fails_on_its_counterexample() -> None:
    cases = {
        "C1": {("no_load", "asmc"): 1.5e-3, ("spring", "asmc"): 1.5e-3},
        "C2": {("no_load", "pid"): 3.2e-3},
        "C3": {("no_load", "smc"): 2.4e-3},
        "C4": {("no_load", "smc"): 0.3e-3},
        "C5": {("spring", "pid"): 2.5e-3},
        "C6": {("spring", "smc"): 3.5e-3},
        "C7": {("spring", "asmc"): 0.9e-3},
        "C8": {("spring", "smc"): 0.3e-3},
    }
    for cid, change in cases.items():
        verdicts = {v.claim_id: v for v in evaluate_claims(_table({**AGREEING, **change}),
                                                           BOUNDS)}
        assert verdicts[cid].status == CONTRADICTED, (cid, verdicts[cid].reason)
    verdicts = {v.claim_id: v for v in evaluate_claims(_table(AGREEING), {"phi2_hat": (0.8, 1)})}
    assert verdicts["C9"].status == CONTRADICTED
    partial = dict(_table(AGREEING))
    del partial[("spring", "pid")]
    verdicts = {v.claim_id: v for v in evaluate_claims(partial, BOUNDS)}
    assert verdicts["C5"].status == "not evaluated"


def test_a_verdict_across_seeds_needs_every_seed() -> None:
    """All seeds agree: that verdict; a mix: undecided, with the spread of the figure."""
    agree = _table(AGREEING)
    refute = _table({**AGREEING, ("spring", "pid"): 2.5e-3})
    c5 = [v for t in (agree, agree, agree) for v in evaluate_claims(t, BOUNDS)
          if v.claim_id == "C5"]
    assert combine(c5).status == SUPPORTED and combine(c5).n == 3
    mixed = [v for t in (agree, refute, agree) for v in evaluate_claims(t, BOUNDS)
             if v.claim_id == "C5"]
    comb = combine(mixed)
    assert comb.status == UNDECIDED and comb.n_supported == 2
    assert comb.spread == pytest.approx((2.5, 3.5), rel=1e-3) and comb.unit == "mm"
    none = [v for t in (refute, refute, refute) for v in evaluate_claims(t, BOUNDS)
            if v.claim_id == "C5"]
    assert combine(none).status == CONTRADICTED
    assert fmt_spread((1e-3, 1e-3), 1e3) == "1.000"
    assert fmt_spread((1e-3, 2e-3), 1e3, signed=True) == "+1.000..+2.000"


@functools.cache
def _metrics(amp: float) -> dict:
    return compute_run_metrics(_series(amp), u_max=10.0, t_transient=1.0)


def _row(group: str, ps: str, exp: str, c: str, tuning: str, amp: float,
         variant: str = "") -> dict:
    m = dict(_metrics(amp))
    return {"group": group, "plant_set": ps, "experiment": exp, "controller": c,
            "tuning": tuning, "variant": variant, "status": stability(m), "metrics": m,
            "cost": 1.0}


def synthetic_results(seeds: tuple[str, ...] = ("s1", "s2", "s3"),
                      pid_spring: tuple[float, ...] = (3.5e-3, 3.5e-3, 2.5e-3)) -> dict:
    """A results file with two plant sets, three seeds and the default gains."""
    rows = []
    for ps in ("paper", "realistic"):
        for i, t in enumerate((*seeds, "default")):
            for (exp, c), amp in AGREEING.items():
                a = pid_spring[i % len(pid_spring)] if (exp, c) == ("spring", "pid") else amp
                rows.append(_row("main", ps, exp, c, t, a))
                rows.append(_row("ideal_state", ps, exp, c, t, 0.5 * a))
    presets = {ps: {c: {t: {"name": f"tuned_{ps}_{c}_{t}", "parameters": {"Kp": 2.0,
                                                                         "phi1_0": 0.0},
                            "record": {"cost": 0.5, "evaluations": 70,
                                       "coordinates": {"omega_c": {
                                           "value": 3141.0, "low": 0.3, "high": 3141.6,
                                           "unit": "rad/s", "at_bound": "high",
                                           "finding": "the crossover reaches Nyquist"}}}}
                        for t in seeds} for c in CONTROLLERS} for ps in ("paper", "realistic")}
    params = {"Kv": 1e-3, "w": 0.012, "Cd": 0.8, "ps": 4e6, "rho": 850.0, "A1": 4.9e-4,
              "A2": 2.9e-4, "u_max": 10.0, "dac_bits": 12, "x_res": 0.0, "V10": 4.5e-5,
              "V20": 4.5e-5, "beta_e": 8e8, "m": 4.0}
    sets = {ps: {"parameters": params, "description": ps, "base": ps, "overrides": {},
                 "speed_per_volt": {"extend": 1.73, "retract": 1.33, "symmetric": 1.344},
                 "bounds": {"phi2_hat": [0.5, 1.0]}} for ps in ("paper", "realistic")}
    manifest = {
        "horizon_s": 4.0, "step_s": 1e-3, "stepping": "gauss-seidel", "t_transient": 1.0,
        "h_max_s": 1e-4, "plant_sets": sets, "spring": None,
        "scenarios": {e: f"{e}.toml" for e in EXPERIMENTS},
        "chains": {"default": {"title": "a sensor", "plant": {"x_res": 7e-5},
                               "controller": {"estimator": 1}}},
        "default_chain": "default", "tuning_cost": "J", "gain_check": 1.3,
        "search_spaces": {c: {"gain_names": ["Kp"], "coordinates": [
            {"name": "omega_c", "low": 0.3, "high": 3141.6, "unit": "rad/s"}]}
            for c in CONTROLLERS},
        "robust_cases": [{"name": "nominal", "experiment": "no_load", "parameter": None,
                          "factor": 1.0}],
        "ablations": {}, "chain_variants": {}, "diagnoses": {}, "margin_kinds": {},
        "presets": presets, "default_gains": {},
        "representative": {ps: {c: int(seeds[0][1:]) for c in CONTROLLERS}
                           for ps in ("paper", "realistic")},
        "fmu_pair": "python", "fmus": {}}
    return {"manifest": manifest, "runs": rows, "margins": [], "integration": None,
            "pairs": None, "figures": {}}


def test_report_numbers_are_the_results_numbers() -> None:
    results = synthetic_results()
    text = render_report(results)
    assert check_report_against_results(text, results) == 2 * 2 * 4 * 6
    verdict_rows = [r for t in parse_markdown_tables(text) for r in t if "claim" in r]
    assert [r["claim"] for r in verdict_rows] == [c.claim_id for c in CLAIMS]
    c5 = next(r for r in verdict_rows if r["claim"] == "C5")
    # two seeds over 3 mm, one below: undecided, with the spread and the condition
    assert c5["paper: tuned"].startswith("**undecided** (2/3 seeds; 2.5..3.5 mm")
    assert "needs PID max |e| > 3 mm" in c5["paper: tuned"]
    assert c5["paper: default gains"].startswith("**supported**")
    c1 = next(r for r in verdict_rows if r["claim"] == "C1")
    assert c1["paper: tuned"].startswith("**supported** (3/3 seeds")
    assert "omega_c at its high bound (the crossover reaches Nyquist)" in text


def test_report_changes_when_a_result_changes() -> None:
    results = synthetic_results(pid_spring=(3.5e-3,))
    row = next(r for r in results["runs"] if (r["group"], r["plant_set"], r["experiment"],
                                              r["controller"], r["tuning"])
               == ("main", "paper", "spring", "pid", "s2"))
    row["metrics"]["max_abs_e_after_transient"] = 1.234e-3
    text = render_report(results)
    check_report_against_results(text, results)
    c5 = next(r for t in parse_markdown_tables(text) for r in t if r.get("claim") == "C5")
    assert c5["paper: tuned"].startswith("**undecided** (2/3 seeds; 1.23..3.5 mm")
    assert fmt_mm(1.234e-3) in text


def test_stability_classes() -> None:
    m = compute_run_metrics(_series(1e-3), u_max=10.0)
    assert stability(m) == STABLE
    assert stability({**m, "max_abs_e_after_transient": 6e-3}) == "diverged"
    assert stability({**m, "lc_flag": True}) == "limit cycle"
    assert stability(None) == "failed"


def test_docs_study_page_is_the_report_of_its_results() -> None:
    """docs/study.md is the report rendered from docs/study/results.json, byte for byte:
    no number on the page is typed by hand."""
    from orchestration.files import read_json

    docs = Path(__file__).resolve().parents[1] / "docs"
    results = read_json(docs / "study" / "results.json")
    assert (docs / "study.md").read_text() == render_report(results, "study/")
    for name in results["figures"].values():
        assert (docs / "study" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _committed_index() -> Index:
    from orchestration.files import read_json

    docs = Path(__file__).resolve().parents[1] / "docs"
    return Index(read_json(docs / "study" / "results.json"))


def test_every_shipped_tuned_preset_is_robust_in_the_committed_study() -> None:
    """Every tuned preset stays stable, without a limit cycle, with its gains x1.3 and
    x0.7 and under each plant perturbation of its tuning set, on the study's full
    horizon."""
    from orchestration.apps.study.define.plants import GAIN_CHECK_CASES, ROBUST_CASES

    ix = _committed_index()
    assert ix.manifest["horizon_s"] >= 16.0
    expected = {c.name for c in ROBUST_CASES} | set(GAIN_CHECK_CASES)
    for ps in ix.plant_sets:
        for c in CONTROLLERS:
            for t in ix.seeds(ps):
                rob = ix.robust(ps, c, t)
                assert {name for name, *_ in rob["cases"]} == expected, (ps, c, t)
                bad = [(name, status) for name, _j, status, _r in rob["cases"]
                       if status != STABLE]
                assert not bad, (ps, c, t, bad)


def test_every_explanation_names_its_runs_and_its_figure() -> None:
    """Each "because" of the committed report rests on named runs and shows a figure that
    the study drew; every verdict cell gives its seed count."""
    from orchestration.apps.study.write.explain import explanations

    ix = _committed_index()
    figures = set(ix.results["figures"].values())
    n = 0
    for ps in ix.plant_sets:
        for e in explanations(ix, ps):
            assert e.runs, e.topic
            if e.topic != "Failed run":
                assert e.figures and set(e.figures) <= figures, e.topic
            n += 1
    assert n >= 2 * 6


def _verdict(table: dict, cid: str, bounds: dict = BOUNDS) -> object:
    return next(v for v in evaluate_claims(table, bounds) if v.claim_id == cid)


def test_c7_whose_floor_exceeds_the_error_it_judges_is_not_testable() -> None:
    """ASMC's whole no-load error (0.05 mm) is below the 0.1 mm floor: any change up to
    the floor would pass, so the check says it cannot test the claim."""
    small = _table({**AGREEING, ("no_load", "asmc"): 0.05e-3, ("spring", "asmc"): 0.06e-3})
    v = _verdict(small, "C7")
    assert v.status == NOT_TESTABLE and "floor exceeds" in v.reason
    assert _verdict(_table(AGREEING), "C7").status == SUPPORTED


def test_c6_does_not_count_a_pid_whose_error_fell_with_the_spring() -> None:
    """SMC barely changes, PID's error halves with the spring: |change| SMC < |change| PID,
    yet the PID did not suffer from the spring the claim compares SMC against."""
    fell = _table({**AGREEING, ("spring", "smc"): 1.52e-3, ("spring", "pid"): 1.0e-3})
    v = _verdict(fell, "C6")
    assert v.status == CONTRADICTED and "fell" in v.reason
    assert _verdict(_table(AGREEING), "C6").status == SUPPORTED


def test_c9_held_by_the_projection_is_by_construction() -> None:
    """Estimates within their bounds because the projection holds one on a bound are
    reported as holding by construction, not as support."""
    table = _table(AGREEING)
    clipped = {k: {**m, "phi2_hat_at_bound": 0.9} if k[1] == "asmc" else m
               for k, m in table.items()}
    v = _verdict(clipped, "C9")
    assert v.status == BY_CONSTRUCTION and "90 %" in v.reason
    assert _verdict(table, "C9").status == SUPPORTED


def test_a_difference_below_one_sensor_code_is_no_difference() -> None:
    """C8 decided by 0.03 mm with a 71 um sensor code: no difference, not support."""
    close = _table({**AGREEING, ("spring", "smc"): 0.45e-3, ("spring", "pid"): 0.46e-3})
    assert _verdict(close, "C8").status == NO_DIFFERENCE
    near = _table({**AGREEING, ("no_load", "smc"): 0.42e-3, ("no_load", "pid"): 0.44e-3})
    assert _verdict(near, "C4").status == NO_DIFFERENCE
    assert _verdict(_table(AGREEING), "C8").status == SUPPORTED


def test_seed_distributions_decide_comparisons_not_seed_pairs() -> None:
    """ASMC below PID in each pair (seed i with seed i) by more than a code, but the
    distributions overlap: the rank rule leaves it undecided. A law beaten in every seed
    is contradicted, with the exact p-value of three seeds a side."""
    overlap = compare_seeds([0.1e-3, 0.5e-3, 0.9e-3], [0.2e-3, 0.6e-3, 1.0e-3])
    assert overlap.status == UNDECIDED and overlap.p_lower > 0.05
    beaten = compare_seeds([0.20e-3, 0.21e-3, 0.42e-3], [0.02e-3, 0.05e-3, 0.12e-3])
    assert beaten.status == CONTRADICTED
    assert beaten.p_higher == pytest.approx(0.05) and beaten.best == (0.20e-3, 0.02e-3)
    assert beaten.median == (0.21e-3, 0.05e-3)
    assert compare_seeds([1e-3] * 3, [1.05e-3] * 3).status == NO_DIFFERENCE
    assert compare_seeds([0.2e-3] * 3, [1.0e-3] * 3).status == SUPPORTED
    # C4 over three tunings: per seed supported, by the distributions undecided
    tables = [_table({**AGREEING, ("no_load", "asmc"): a, ("no_load", "pid"): p,
                      ("no_load", "smc"): p}) for a, p in ((0.1e-3, 0.3e-3),
                                                          (0.5e-3, 0.7e-3),
                                                          (0.9e-3, 1.1e-3))]
    per_seed = [_verdict(t, "C4").status for t in tables]
    assert per_seed == [SUPPORTED] * 3
    status, text = seed_verdict("C4", tables)
    assert status == UNDECIDED and "median" in text and "p = " in text


def test_magnitude_says_whether_the_paper_size_is_reproduced() -> None:
    claim = {c.claim_id: c for c in CLAIMS}
    ok, text = magnitude(claim["C1"], _table({**AGREEING, ("no_load", "asmc"): 0.8e-3}))
    assert ok and "0.800 mm" in text
    assert not magnitude(claim["C1"], _table({**AGREEING, ("no_load", "asmc"): 0.08e-3}))[0]
    assert magnitude(claim["C4"], _table(AGREEING)) is None
    text = render_report(synthetic_results())
    rows = [r for t in parse_markdown_tables(text) for r in t if "claim" in r]
    col = next(k for k in rows[0] if "magnitude" in k)
    c1 = next(r for r in rows if r["claim"] == "C1")[col]
    # the synthetic ASMC's 0.4 mm peak is under half the paper's 1 mm: 0 of 3 seeds
    assert "`paper`: tuned 0/3" in c1
    assert next(r for r in rows if r["claim"] == "C4")[col].startswith("no magnitude")


def test_a_slow_large_error_is_stable_with_large_error_not_diverged() -> None:
    """A 6 mm error that follows the 1 Hz trajectory (a velocity lag) is over the 5 mm
    bound but holds no oscillation: shown as stable with large error; the same error with
    a 1 mm, 30 Hz oscillation on it is diverged."""
    from orchestration.apps.study.judge.oscillation import LARGE_ERROR, shown_status

    lag = compute_run_metrics(_series(6e-3), u_max=10.0, t_transient=1.0)
    assert stability(lag) == "diverged"
    assert shown_status(stability(lag), lag) == LARGE_ERROR
    s = _series(6e-3)
    s["x"] = s["x"] + 1e-3 * np.sin(2 * np.pi * 30 * T)
    osc = compute_run_metrics(s, u_max=10.0, t_transient=1.0)
    assert shown_status(stability(osc), osc) == "diverged"


def test_boundary_layer_conclusion_follows_each_seeds_ratio() -> None:
    """Chattering rises 6x without the layer in every seed, while the seeds' ranges
    overlap (60..600 V against 10..100 V): the conclusion is that the layer keeps the
    command from chattering."""
    from orchestration.apps.study.write.explain import boundary_layer

    results = synthetic_results()
    for i, t in enumerate(("s1", "s2", "s3")):
        for r in results["runs"]:
            if (r["group"], r["plant_set"], r["experiment"], r["controller"], r["tuning"]) == (
                    "main", "paper", "no_load", "smc", t):
                r["metrics"] = {**r["metrics"], "chattering": 10.0 * 3 ** i}
                abl = {**r, "group": "ablation", "variant": "smc_sign",
                       "metrics": {**r["metrics"], "chattering": 60.0 * 3 ** i}}
        results["runs"].append(abl)
    text = next(e.text for e in boundary_layer(Index(results), "paper") if "SMC" in e.topic)
    assert "keeps the command from chattering" in text and "every seed" in text
    assert "x6.0 (s1)" in text


def test_noise_seed_of_each_chain_and_each_committed_run() -> None:
    from orchestration.apps.study.define.chain import (
        DEFAULT_CHAIN,
        FINE_SENSOR,
        IDEAL_STATE,
        NOISE_SEED,
        noise_seed,
    )

    assert noise_seed(DEFAULT_CHAIN) == NOISE_SEED
    assert noise_seed(DEFAULT_CHAIN, {"seed": 7}) == 7
    assert noise_seed(IDEAL_STATE) is None
    assert noise_seed(FINE_SENSOR) == NOISE_SEED  # its pressure sensors stay noisy
    assert noise_seed(FINE_SENSOR, {"p_noise": 0.0}) is None
    rows = _committed_index().results["runs"]
    assert rows and all("noise_seed" in r for r in rows)
    assert {r["noise_seed"] for r in rows if r["group"] == "main"} == {NOISE_SEED}


def test_report_states_the_replaced_table1_and_adaptation_gains() -> None:
    text = render_report(synthetic_results())
    sec = text.split("## Departures from the paper's printed values", 1)[1].split("\n## ")[0]
    assert "Table 1" in sec and "phi2 = 1025" in sec
    assert "cannot be derived" in sec and "gamma2 = 2e-06" in sec
    ix = _committed_index()
    committed = render_report(ix.results)
    sec = committed.split("## Departures from the paper's printed values", 1)[1]
    sec = sec.split("\n## ")[0]
    for ps in ix.plant_sets:  # every committed ASMC preset's gamma2, as the study used it
        for p in ix.manifest["presets"][ps]["asmc"].values():
            assert f"gamma2 = {p['parameters']['gamma2']:.3g}," in sec


def test_summary_flags_the_robust_runs_whose_stability_changes_with_the_noise_seed() -> None:
    """The summary of flags does not call every preset robust on seed 1 alone: each
    robust-set or gain-check run whose status differs at a later sensor-noise seed is
    named there, and a repeat turned into a limit cycle is named too."""
    import copy

    from orchestration.apps.study.define.runs import RunLabel
    from orchestration.apps.study.define.variations import is_noise_repeat
    from orchestration.apps.study.judge.oscillation import LIMIT_CYCLE
    from orchestration.apps.study.judge.variations import repeat_spread_rows
    from orchestration.files import read_json

    def flags(results: dict) -> str:
        text = render_report(results, "study/")
        return text.split("## Summary of flags", 1)[1].split("\n## ", 1)[0]

    def changed(ix: Index) -> list[str]:
        return [f"`{ps}` {lab.experiment} {lab.controller.upper()} {lab.tuning} "
                f"{lab.variant}: " for ps in ix.plant_sets for r in repeat_spread_rows(ix, ps)
                if r["group"] == "robust" for lab, _st in r["changed"]]

    docs = Path(__file__).resolve().parents[1] / "docs"
    results = read_json(docs / "study" / "results.json")
    text = flags(results)
    for name in changed(Index(results)):
        assert name in text, name
    # a repeat of a run that is stable at every seed, made a limit cycle: now flagged
    ix = Index(results)
    flagged = set(changed(ix))
    target = next(row for row in results["runs"]
                  if row["group"] == "robust" and is_noise_repeat(RunLabel.of_row(row))
                  and row["status"] == STABLE and not any(
                      n.startswith(f"`{row['plant_set']}` {row['experiment']} "
                                   f"{row['controller'].upper()} {row['tuning']} ")
                      for n in flagged))
    edited = copy.deepcopy(results)
    edited["runs"][results["runs"].index(target)]["status"] = LIMIT_CYCLE
    base = target["variant"].rsplit(" noise ", 1)[0]
    assert (f"`{target['plant_set']}` {target['experiment']} {target['controller'].upper()} "
            f"{target['tuning']} {base}: ") in flags(edited)
