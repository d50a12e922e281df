"""The report's section on the searches (orchestration.apps.study.write.searches): history
and convergence per preset, the cost's parts, and the second objective's comparison, from
records written by the tuning's own code (a synthetic evaluator, no FMU)."""

from __future__ import annotations

import math

import pytest

from orchestration.apps.study.define.experiments import CONTROLLERS
from orchestration.apps.study.define.spaces import PAPER_VEL_PER_VOLT, Scales
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.judge.oscillation import LIMIT_CYCLE, STABLE
from orchestration.apps.study.run.tuning import CandidateResult, CaseResult, tune
from orchestration.apps.study.write.markdown import parse_markdown_tables
from orchestration.apps.study.write.searches import searches_section, worst_rms

SCALES = Scales(vel_per_volt=PAPER_VEL_PER_VOLT, nominal=(0.0, 0.744, 8.2e-6, 5.2e-7))


def _record(law: str, scale: float, objective: str = "robust", generations: int = 4) -> dict:
    """A record from a real (synthetic-cost) search: the cost is a bowl around the
    geometric middle of every coordinate, times ``scale``; for the robust objective one run
    of the set holds a limit cycle for candidates far from the floor."""
    from orchestration.apps.study.define.spaces import search_space

    space = search_space(law).coordinates

    def evaluate(batch):
        out = []
        for coords in batch:
            d = sum(math.log(coords[c.name] / math.sqrt(c.low * c.high)) ** 2 for c in space)
            rms = scale * (0.1 + 0.01 * d)
            bad = 1 if d > 40 and objective == "robust" else 0
            cases = (CaseResult("nominal", rms + 0.02, STABLE,
                                {"rms": rms, "saturation": 0.0, "chattering": 0.02}),
                     CaseResult("gains x0.7", 9.0, LIMIT_CYCLE if bad else STABLE,
                                {"rms": 9.0, "saturation": 0.0, "chattering": 0.0}))
            if objective == "rms":
                cost = 100.0 + bad if bad else rms
            else:
                cost = rms + 0.02 + 5.0 * bad
            out.append(CandidateResult(cost, "nominal", cases, objective))
        return out

    res = tune(law, evaluate, SCALES, seed=2, population=2 * len(space),
               generations=generations, objective=objective)
    rec = res.as_dict()
    rec.update(population=2 * len(space), generations=generations, horizon_s=16.0,
               population_rule=f"2 per coordinate x {len(space)} coordinates",
               start={"rule": f"a rule for {law}", "cost": res.start_cost,
                      "is_best": res.start_cost == res.cost})
    return rec


def _results(second: dict | None) -> dict:
    scale = {"asmc": 1.0, "smc": 10.0, "pid": 100.0}
    presets = {"paper": {c: {f"s{k}": {"name": f"tuned_paper_{c}_s{k}",
                                        "record": _record(c, scale[c] * k)}
                             for k in (1, 2)} for c in CONTROLLERS}}
    man = {"plant_sets": {"paper": {}}, "presets": presets}
    if second is not None:
        man["second_objective"] = second
    return {"manifest": man, "runs": []}


def _tables(lines: list[str]) -> list[list[dict[str, str]]]:
    return parse_markdown_tables("\n".join(lines))


def test_every_preset_shows_its_history_and_convergence_verdict() -> None:
    results = _results(None)
    lines = searches_section(Index(results))
    searches, parts = _tables(lines)[:2]
    assert len(searches) == 2 * len(CONTROLLERS)
    for row in searches:
        rec = results["manifest"]["presets"]["paper"][row["controller"]][row["seed"]]["record"]
        assert row["best cost per generation"].count(">") == len(rec["history"]) - 1 == 4
        word = "converged" if rec["convergence"]["converged"] else "**not converged**"
        assert row["verdict"].startswith(word)
        assert row["candidates"] == str(rec["evaluations"])
    for row in parts:
        rec = results["manifest"]["presets"]["paper"][row["controller"]][row["seed"]]["record"]
        assert sum(rec["cost_parts"].values()) == pytest.approx(rec["cost"])
        assert row["worst case"] == "nominal"
    assert any("No presets tuned for the second objective" in line for line in lines)


@pytest.mark.parametrize("rms_scale", [{"asmc": 1.0, "smc": 10.0, "pid": 100.0},
                                       {"asmc": 100.0, "smc": 10.0, "pid": 1.0}])
def test_the_second_objective_says_whether_the_first_place_holds(rms_scale: dict) -> None:
    second = {"paper": {c: {"s1": {"name": f"rms_paper_{c}_s1",
                                   "record": _record(c, rms_scale[c], "rms")}}
                        for c in CONTROLLERS}}
    results = _results(second)
    lines = searches_section(Index(results))
    comparison = _tables(lines)[2]
    for row in comparison:
        recs = [p["record"] for p in results["manifest"]["presets"]["paper"][
            row["controller"]].values()]
        assert float(row["study objective: best"]) == pytest.approx(
            min(worst_rms(r) for r in recs), rel=1e-3)
    verdict = next(line for line in lines if line.startswith("- paper: lowest worst-case"))
    holds = rms_scale["asmc"] == 1.0
    assert ("holds" in verdict) == holds and ("**changes**" in verdict) == (not holds)


def test_the_convergence_figure_is_drawn_only_from_records_with_a_history(tmp_path) -> None:
    from orchestration.apps.study.write.searches import draw_convergence

    results = _results(None)
    name = draw_convergence(results["manifest"], tmp_path)
    assert name == "search_convergence.png"
    assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for law in results["manifest"]["presets"]["paper"].values():
        for p in law.values():
            del p["record"]["convergence"]
    assert draw_convergence(results["manifest"], tmp_path / "none") is None
    results["figures"] = {"search_convergence": "search_convergence.png"}
    assert any("](study/search_convergence.png)" in line
               for line in searches_section(Index(results), "study/"))


def test_a_search_with_no_stable_candidate_reads_so_in_the_report() -> None:
    """A second-objective search whose every candidate was disqualified (cost 101
    throughout), recorded as converged by a rule that knew no other verdict, reads "no
    stable candidate", and its law gets no ranking."""
    from orchestration.apps.study.define.spaces import search_space

    def disqualified(batch):
        case = CaseResult("gains x1.3", 2.0, LIMIT_CYCLE,
                          {"rms": 2.0, "saturation": 0.0, "chattering": 0.0})
        return [CandidateResult(101.0, "gains x1.3", (case,), "rms") for _ in batch]

    n = len(search_space("asmc").coordinates)
    res = tune("asmc", disqualified, SCALES, seed=1, population=n, generations=3,
               objective="rms")
    rec = {**res.as_dict(), "population": n, "generations": 3, "horizon_s": 16.0,
           "objective": "rms (robust)", "objective_name": "rms"}
    del rec["stable_candidates"]
    rec["convergence"] = {**rec["convergence"], "converged": True, "improvement": 0.0}
    del rec["convergence"]["verdict"]
    second = {"paper": {c: {"s1": {"name": f"rms_paper_{c}_s1",
                                   "record": rec if c == "asmc" else _record(c, 1.0, "rms")}}
                        for c in CONTROLLERS}}
    lines = searches_section(Index(_results(second)))
    rows = {r["controller"]: r for r in _tables(lines)[3]}
    assert rows["asmc"]["verdict"].startswith("**no stable candidate**")
    assert not rows["smc"]["verdict"].startswith("**no stable")
    assert any(line.startswith("- paper: no ranking under pure RMS: no stable preset of ASMC")
               for line in lines)


def test_the_searches_not_converged_are_listed_per_set_and_law() -> None:
    from orchestration.apps.study.judge.convergence import CONVERGED, record_convergence
    from orchestration.apps.study.write.searches import verdict_summary

    results = _results(None)
    presets = results["manifest"]["presets"]
    lines = verdict_summary(presets, ["paper"])
    assert len(lines) == len(CONTROLLERS)
    for c, line in zip(CONTROLLERS, lines, strict=True):
        recs = presets["paper"][c]
        bad = [t for t, p in recs.items()
               if record_convergence(p["record"])["verdict"] != CONVERGED]
        assert line.startswith(f"- `paper` {c.upper()}: {len(bad)} of {len(recs)} searches "
                               "not converged"), line
        for t in recs:
            assert t in line
