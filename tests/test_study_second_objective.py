"""The study's second-objective runs and verdicts, the gain checks x1.3 and x0.7 of the
robust runs, and the noise-seed repeats of the ablation, chain and robust runs: the plans
(no FMU run), the judging rules on synthetic rows, and the committed study."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from orchestration.apps.study.define.chain import CHAINS, NOISE_SEEDS, noise_seed
from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.plan import (
    PlannedRun,
    base_spec,
    chain_runs,
    robust_runs,
    second_objective_runs,
)
from orchestration.apps.study.define.plants import GAIN_CHECK_CASES, ROBUST_CASES
from orchestration.apps.study.define.runs import RunLabel
from orchestration.apps.study.define.variations import (
    is_noise_repeat,
    noise_repeats,
    noise_variant,
)
from orchestration.apps.study.judge.claims import CLAIMS, NOT_EVALUATED, compared_laws
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.write import second_objective as so
from orchestration.apps.study.write.markdown import parse_markdown_tables
from orchestration.apps.study.write.report import claim_status, render_report, seed_tables

DOCS = Path(__file__).resolve().parents[1] / "docs"
GAINS = {"Kp": 2.0, "Ki": 10.0, "Kd": 0.0, "Kff": 1.0, "Tf": 1e-3, "k_s": 1.0, "eta": 0.1,
         "c1": 100.0, "c2": 20.0, "sigma": 0.01}


class _Presets:
    """Two tuned seeds and the default gains of every law on ``paper``."""

    representative = {"paper": {c: 1 for c in CONTROLLERS}}

    def tunings(self, ps: str) -> list[str]:
        return ["s1", "s2", "default"]

    def gains(self, ps: str, c: str, tuning: str) -> dict[str, float]:
        return dict(GAINS)


def test_every_second_objective_preset_runs_both_experiments_at_every_noise_seed() -> None:
    gains = {"paper": {"pid": {1: {"Kp": 1.0}, 2: {"Kp": 2.0}}, "smc": {1: {"k_s": 3.0}}}}
    runs = second_objective_runs(gains, ("paper",), h_max=1e-4, horizon=None)
    assert len(runs) == 3 * len(EXPERIMENTS) * len(NOISE_SEEDS)
    for run in runs:
        lab, spec = run.label, run.spec
        assert lab.group == "rms" and lab.plant_set == "paper"
        seed = noise_seed(CHAINS[spec.chain], dict(spec.plant))
        assert lab.variant == ("" if seed == NOISE_SEEDS[0] else f"noise {seed}")
        assert dict(spec.parameters) == gains["paper"][lab.controller][int(lab.tuning[1:])]
    assert {r.label.controller for r in runs} == {"pid", "smc"}  # no ASMC preset: no run
    assert second_objective_runs({}, ("paper",), h_max=1e-4, horizon=None) == []


def test_the_robust_runs_probe_the_gains_up_and_down() -> None:
    nominal = {"paper": {c.parameter: 1.0 for c in ROBUST_CASES if c.parameter}}
    runs = robust_runs(_Presets(), ("paper",), nominal, h_max=1e-4, horizon=None)
    for c in CONTROLLERS:
        for t in _Presets().tunings("paper"):
            checks = {r.label.variant: r.spec for r in runs if r.label.controller == c
                      and r.label.tuning == t and r.label.variant in GAIN_CHECK_CASES}
            assert set(checks) == set(GAIN_CHECK_CASES) == {"gains x1.3", "gains x0.7"}
            up, down = (dict(checks[n].parameters) for n in ("gains x1.3", "gains x0.7"))
            assert up != down


def test_ablation_chain_and_robust_runs_of_tuned_presets_are_repeated_per_noise_seed(
) -> None:
    chain = chain_runs(_Presets(), ("paper",), h_max=1e-4, horizon=None)
    main = [PlannedRun(RunLabel("main", "paper", "no_load", "pid", "s1"),
                       base_spec("paper", "no_load", "pid", GAINS, h_max=1e-4, horizon=None))]
    default = [PlannedRun(RunLabel("robust", "paper", "no_load", "pid", "default",
                                   "gains x1.3"), main[0].spec)]
    pairs = [(p.label, p.spec) for p in chain + main + default]
    repeats = noise_repeats(pairs)
    noisy = [p for p in chain if CHAINS[p.spec.chain].plant.get("x_noise")]
    assert 0 < len(noisy) < len(chain)  # the chains without position noise are left out
    assert len(repeats) == len(noisy) * (len(NOISE_SEEDS) - 1)
    by = {lab: spec for lab, spec in repeats}
    for p in noisy:
        for k in NOISE_SEEDS[1:]:
            lab = p.label.with_(variant=noise_variant(p.label.variant, k))
            assert is_noise_repeat(lab) and not is_noise_repeat(p.label)
            assert noise_seed(CHAINS[p.spec.chain], dict(by[lab].plant)) == k
            assert dict(by[lab].plant) == {**dict(p.spec.plant), "seed": k}
            assert replace(by[lab], plant=p.spec.plant) == p.spec
    assert not is_noise_repeat(RunLabel("sensitivity", "paper", "no_load", "pid", "s1",
                                        "noise x3"))


def _row(group: str, exp: str, c: str, tuning: str, err: float, variant: str = "") -> dict:
    m = {"max_abs_e_after_transient": err, "rms_e_after_transient": err / 2,
         "min_e_after_transient": -err, "max_e_after_transient": err,
         "frac_within_res_after_transient": 1.0}
    return {"group": group, "plant_set": "paper", "experiment": exp, "controller": c,
            "tuning": tuning, "variant": variant, "status": "stable", "metrics": m}


def _results(rms_laws: tuple[str, ...], rms_err: dict[str, float]) -> dict:
    """Main runs (3 seeds) where ASMC is 10x below the others in both experiments, and
    rms runs (1 seed) of ``rms_laws`` with the errors ``rms_err``; every noise seed."""
    err = {"asmc": 0.1e-3, "smc": 1.0e-3, "pid": 1.0e-3}
    runs = []
    for k, t in enumerate(("s1", "s2", "s3")):
        for exp in EXPERIMENTS:
            for c in CONTROLLERS:
                runs.append(_row("main", exp, c, t, err[c] * (1 + 0.01 * k)))
                runs += [_row("noise", exp, c, t, err[c] * (1 + 0.01 * k) + 1e-7 * n,
                              f"noise {n}") for n in NOISE_SEEDS[1:]]
    for exp in EXPERIMENTS:
        for c in rms_laws:
            runs.append(_row("rms", exp, c, "s1", rms_err[c]))
            runs += [_row("rms", exp, c, "s1", rms_err[c] + 1e-7 * n, f"noise {n}")
                     for n in NOISE_SEEDS[1:]]
    rec = {"history": [101.0, 101.0, 101.0, 101.0], "objective_name": "rms",
           "convergence": {"converged": True, "improvement": 0.0}}
    ok = {"history": [1.0, 0.5, 0.4, 0.39], "objective_name": "rms",
          "convergence": {"converged": False, "improvement": 0.2}}
    second = {"paper": {c: {"s1": {"name": f"rms_paper_{c}_s1",
                                   "record": ok if c in rms_laws else rec}}
                        for c in CONTROLLERS}}
    man = {"plant_sets": {"paper": {"bounds": {}}}, "noise_seeds": list(NOISE_SEEDS),
           "chains": {"default": {"plant": {"x_res": 7.1e-5}}}, "default_chain": "default",
           "second_objective": second}
    return {"manifest": man, "runs": runs}


def _status(ix: Index):
    return lambda ps, group, claim: claim_status(ix, ps, group, claim)


def test_a_comparison_verdict_holds_or_changes_under_the_second_objective() -> None:
    c4 = next(c for c in CLAIMS if c.claim_id == "C4")
    same = Index(_results(CONTROLLERS, {"asmc": 0.1e-3, "smc": 1e-3, "pid": 1e-3}))
    flipped = Index(_results(CONTROLLERS, {"asmc": 2e-3, "smc": 1e-3, "pid": 1e-3}))
    assert claim_status(same, "paper", "main", c4) == "supported"
    assert claim_status(same, "paper", "rms", c4) == "supported"
    assert claim_status(flipped, "paper", "rms", c4) == "contradicted"
    rows = {r[0]: r for r in so.verdict_rows(same, _status(same))}
    assert rows["C4"][2:] == ["supported", "supported", "holds"]
    rows = {r[0]: r for r in so.verdict_rows(flipped, _status(flipped))}
    assert rows["C4"][2:] == ["supported", "contradicted", "**changes**"]


def test_a_law_without_a_stable_candidate_leaves_its_claims_not_judged() -> None:
    ix = Index(_results(("smc", "pid"), {"smc": 1e-3, "pid": 2e-3}))
    assert so.no_stable(ix, "paper") == [("asmc", "rms_paper_asmc_s1")]
    rows = {r[0]: r for r in so.verdict_rows(ix, _status(ix))}
    for claim in ("C1", "C4", "C7", "C8"):  # read the ASMC
        assert rows[claim][3] == NOT_EVALUATED and rows[claim][4] == "not judged"
    assert rows["C6"][3] != NOT_EVALUATED  # SMC and PID only
    assert seed_tables(ix, "paper", "rms", "C4") == []
    assert len(seed_tables(ix, "paper", "rms", "C6")) == 1
    text = "\n".join(so.section(ix, _status(ix)))
    assert "**No stable candidate** in the search of ASMC (rms_paper_asmc_s1)" in text
    assert "rms_paper_smc_s1, rms_paper_pid_s1, each in both experiments" in text


def test_committed_study_judges_the_second_objective_on_its_runs() -> None:
    """Every stable second-objective preset of the committed study has its rms runs at
    every noise seed, the section's table has a row per claim, and a claim that reads
    only a law without a stable preset is not judged."""
    from orchestration.files import read_json

    results = read_json(DOCS / "study" / "results.json")
    ix = Index(results)
    text = render_report(results, "study/")
    assert "### Verdicts under the second objective" in text
    tables = parse_markdown_tables(text)
    table = next(t for t in tables if t and "in short" in t[0])
    assert [r["claim"] for r in table] == [c.claim_id for c in CLAIMS]
    for ps in ix.plant_sets:
        missing = {c for c, _name in so.no_stable(ix, ps)}
        for c, t, _p in so._presets(ix, ps):
            if c in missing:
                assert ix.get("rms", ps, "no_load", c, t) is None
                continue
            for exp in EXPERIMENTS:
                assert ix.get("rms", ps, exp, c, t) is not None
                for k in NOISE_SEEDS[1:]:
                    assert ix.get("rms", ps, exp, c, t, f"noise {k}") is not None
        for row in table:
            laws = compared_laws(row["claim"]) or ()
            if row["claim"] in ("C1", "C7", "C9"):
                laws = ("asmc",)
            if laws and set(laws) & missing:
                assert row[f"{ps}: verdict"] == "not judged", (ps, row["claim"])


def _leak_row(case: str, tuning: str, pm: float, fc: float, stable: bool, phase: float,
              poles: list) -> dict:
    return {"plant_set": "paper", "case": case, "C_vl": 0.0 if case == "none" else 1e-11,
            "tuning": tuning, "phase_margin_deg": pm, "crossover_hz": fc, "stable": stable,
            "plant_phase_at_crossover_deg": phase,
            "integral_corner_rad_s": 579.0 if tuning == "s3" else 3.0, "plant_poles": poles}


def test_the_leakage_explanation_follows_the_linear_check() -> None:
    """A PID stable without leakage and unstable with it is explained by the numbers of
    its rows: the margins, the crossover, the poles and, when the integral corner lies
    above the crossover, the PI part's lag; a PID unstable either way is not."""
    from orchestration.apps.study.write.variations import leakage_why

    light = [[0.0, 0.0], [-10.0, -1120.0], [-10.0, 1120.0]]
    heavy = [[0.0, 0.0], [-511.0, 0.0], [-2085.0, 0.0]]
    rows = [_leak_row("none", "s3", 3.7, 9.1, True, -88.6, light),
            _leak_row("leakage 5 %", "s3", -5.2, 8.8, False, -97.7, heavy),
            _leak_row("none", "default", 63.1, 2.7, True, -85.9, light),
            _leak_row("leakage 5 %", "default", 55.3, 2.6, True, -92.0, heavy)]
    (line,) = leakage_why(rows)
    assert "PID s3 with leakage 5 %" in line and "3.7 deg without leakage" in line
    assert "-5.2 deg with it" in line and "-511, -2085" in line and "lags 9.1 deg" in line
    assert "Ki / Kp = 579 rad/s lies above the crossover (57 rad/s)" in line
    assert "The default gains keep 55.3 deg at 2.60 Hz" in line
    rows[0]["stable"] = False  # unstable without leakage too: not the leakage's doing
    assert leakage_why(rows) == []


def test_committed_study_checks_every_leakage_case_on_the_linear_loop() -> None:
    from orchestration.files import read_json

    results = read_json(DOCS / "study" / "results.json")
    ix = Index(results)
    rows = results["leakage_check"]
    for ps in ix.plant_sets:
        leaks = ["none"] + [c["name"] for c in ix.manifest["load_cases"][ps]
                            if "C_vl" in c["plant"]]
        got = {(r["case"], r["tuning"]) for r in rows if r["plant_set"] == ps}
        assert got == {(c, t) for c in leaks for t in (ix.representative(ps, "pid"),
                                                       "default")}
    text = render_report(results, "study/")
    assert "### Why the tuned PID loses stability with valve leakage" in text
