"""``ehss study paper``: every run of the comparison through the FMUs, then the report.

1. The presets: every ``tuned_<set>_<law>_s<seed>`` of the preset folder (its tuning record
   beside it) and the default gains of each law mapped to the plant set.
2. One batch of every planned run (:mod:`orchestration.apps.study.define.plan`: main,
   ideal state, ablations, chain, robust set, paper conditions, the variations of
   :mod:`orchestration.apps.study.define.variations` with the noise-seed repeats, and the
   second objective's presets whose search found a stable candidate) on the executor.
3. The stability margins (:mod:`.margins`, a batch per bisection round), the causes of
   every limit cycle or divergence of a tuned main run (``diagnosis``: the same run with
   one suspect removed), the integration check (the representative main runs at
   h_max / 2) and the FMU-pair check (the same runs on the other pair, when its FMUs
   exist).
4. ``results.json``, the figures (:mod:`orchestration.apps.study.write.figures`) and
   ``report.md`` (:mod:`orchestration.apps.study.write.report`), written from the results
   file; the verdict table printed.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.apps.study.define.chain import (
    CHAINS,
    DEFAULT_CHAIN,
    NOISE_SEEDS,
    POSITION_RESOLUTION,
    noise_seed,
)
from orchestration.apps.study.define.experiments import (
    CONTROLLERS,
    EXPERIMENTS,
    PARAM_SETS,
    scenario_path,
)
from orchestration.apps.study.define.plan import (
    ABLATIONS,
    CHAIN_VARIANTS,
    PlannedRun,
    Presets,
    ablation_runs,
    base_spec,
    chain_runs,
    condition_runs,
    default_gains,
    main_runs,
    robust_runs,
    second_objective_runs,
)
from orchestration.apps.study.define.plants import (
    GAIN_CHECK,
    GAIN_CHECKS,
    PLANT_SETS,
    ROBUST_CASES,
    estimate_bounds,
    nominal_estimates,
    speed_per_volt,
)
from orchestration.apps.study.define.runs import (
    DEFAULT_T_TRANSIENT,
    STUDY_H_MAX,
    RunLabel,
    RunSummary,
)
from orchestration.apps.study.define.spaces import search_space
from orchestration.apps.study.define.variations import (
    LEAKAGE_PARAMETER,
    case_runs,
    describe,
    is_noise_repeat,
    load_cases,
    noise_repeats,
    noise_runs,
    sensitivity_cases,
)
from orchestration.apps.study.judge.convergence import NO_STABLE, record_convergence
from orchestration.apps.study.judge.cost import COST_DESCRIPTION, tuning_cost
from orchestration.apps.study.judge.oscillation import DIVERGED_STATUS, LIMIT_CYCLE
from orchestration.apps.study.run.execute import controller_u_max, run_spec
from orchestration.apps.study.run.margins import (
    MARGIN_KINDS,
    RUNS_PER_SEARCH,
    MarginSearch,
    run_margins,
)
from orchestration.apps.study.run.presets import NAME_PREFIX, load_preset, scales_for
from orchestration.apps.study.run.session import FMU_PAIRS, StudySession, pair_files
from orchestration.apps.study.write import figures, summary_figures
from orchestration.apps.study.write.layout import (
    read_json,
    report_path,
    results_path,
    series_path,
    write_json,
)
from orchestration.apps.study.write.report import render_report
from orchestration.errors import UserInputError
from orchestration.progress import Progress
from orchestration.resources import PRESETS_DIR

#: Largest relative change of max |e| after t0 between h_max and h_max/2 that the
#: integration check passes.
INTEGRATION_TOLERANCE = 0.05
SERIES_KEYS = ("t", "x", "x_meas", "x_ref", "u", "phi1_hat", "phi2_hat", "phi3_hat",
               "phi4_hat")
#: The metrics a results row keeps (the report reads no others).
ROW_METRICS = ("max_abs_e", "rms_e", "max_abs_e_after_transient", "rms_e_after_transient",
               "min_e_after_transient", "max_e_after_transient",
               "frac_within_res_after_transient", "control_effort", "chattering",
               "chattering_ratio", "time_in_saturation", "saturation_share",
               "max_abs_e_meas_after_transient", "lc_freq", "lc_amp_e", "lc_amp_u",
               "lc_prominence", "lc_duty", "lc_flag")


@dataclass(frozen=True)
class StudyOptions:
    """What to run: horizon (s; None = the scenarios' stop_time), which plant sets,
    whether to run everything beyond the main runs (``extended``: ablations, chain,
    robust set, paper conditions, margins, diagnosis), the transient window (s), where
    the tuned presets are, the plant's h_max (s), the integration check (main runs at
    h_max/2), the FMU-pair check, where to publish the report (a docs folder: its
    ``study.md`` and ``study/``), and the linear check of the PID with each valve leakage
    (a function of the linear analysis, given by the caller; None leaves it out)."""

    horizon: float | None = None
    param_sets: tuple[str, ...] = PARAM_SETS
    extended: bool = True
    t_transient: float = DEFAULT_T_TRANSIENT
    preset_dir: Path = PRESETS_DIR
    h_max: float = STUDY_H_MAX
    integration_check: bool = True
    pair_check: bool = True
    publish: Path | None = None
    linear_check: Callable[..., list[dict]] | None = None


def find_presets(session: StudySession, options: StudyOptions) -> Presets:
    """Every tuned preset (``tuned_<set>_<law>_s<seed>.toml``) of ``options.preset_dir``
    for the plant sets, with its record; the default gains; the representative seeds.
    UserInputError when a law of a set has none."""
    tuned: dict = {}
    records: dict = {}
    names: dict = {}
    default: dict = {}
    rep: dict = {}
    for ps in options.param_sets:
        tuned[ps], records[ps], names[ps], default[ps], rep[ps] = {}, {}, {}, {}, {}
        for c in CONTROLLERS:
            found = sorted(options.preset_dir.glob(f"tuned_{ps}_{c}_s*.toml"))
            seeds = sorted(int(p.stem.rsplit("_s", 1)[1]) for p in found
                           if p.stem.rsplit("_s", 1)[1].isdigit())
            if not seeds:
                raise UserInputError(
                    f"{options.preset_dir}: no preset tuned_{ps}_{c}_s<seed>.toml; create "
                    f"them with 'ehss tune' (see docs/study.md)")
            tuned[ps][c], records[ps][c], names[ps][c] = {}, {}, {}
            for k in seeds:
                name = f"tuned_{ps}_{c}_s{k}"
                pre = load_preset(name, options.preset_dir)
                tuned[ps][c][k] = pre["parameters"]
                records[ps][c][k] = pre["tuning"]
                names[ps][c][k] = name
            rep[ps][c] = min(seeds, key=lambda k: (records[ps][c][k].get("cost", np.inf), k))
            sc = session.scenario("no_load", ps, c, options.horizon)
            default[ps][c] = default_gains(c, scales_for(sc))
    return Presets(tuned, records, names, default, rep)


def _row(run: PlannedRun, r: RunSummary) -> dict[str, Any]:
    m = None if r.metrics is None else {k: r.metrics[k] for k in r.metrics
                                         if k in ROW_METRICS or k.startswith("phi")}
    row = {**run.label.row(),
           "noise_seed": noise_seed(CHAINS[run.spec.chain], dict(run.spec.plant)),
           "status": r.status, "metrics": m}
    if r.message:
        row["message"] = r.message
    if m is not None:
        row["cost"] = tuning_cost(r.metrics)
    return row


def _save_series(root: Path, label: RunLabel, series: Mapping[str, np.ndarray]) -> Path:
    path = series_path(root, label)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **{k: np.asarray(series[k]) for k in SERIES_KEYS if k in series})
    return path


def run_study(root: Path, options: StudyOptions = StudyOptions(),
              session: StudySession | None = None, executor: Any = None,
              log: Callable[[str], None] = print, progress: Progress | None = None) -> Path:
    """Run the whole study into ``root`` and return the path of ``report.md``.

    ``session`` (default: a new one on ``fmus/``) resolves scenarios and runs the serial
    parts; ``executor`` (default: the session) runs the batches. A session made here is
    closed at the end. ``progress``, if given, counts every run of the study against the
    runs expected in all (its total, refined as each stage is known) and names the stage.
    """
    own = session is None
    session = session or StudySession()
    progress = progress if progress is not None else Progress(0, enabled=False)
    try:
        return _run_study(root, options, session,
                          _Counting(executor or session, progress), log, progress)
    finally:
        if own:
            session.close()


class _Counting:
    """``executor`` whose every finished item is one run more on ``progress``."""

    def __init__(self, executor: Any, progress: Progress) -> None:
        self.executor = executor
        self.progress = progress

    def map(self, fn: Callable, items: Sequence, on_done: Callable[[], None] | None = None
            ) -> list:
        def done() -> None:
            self.progress.update(1)
            if on_done is not None:
                on_done()

        return self.executor.map(fn, items, on_done=done)


def _other_pairs(session: StudySession) -> list[str]:
    """The FMU pairs other than the session's whose files exist (the pair check's)."""
    out = []
    for pair in FMU_PAIRS:
        if pair == session.pair:
            continue
        try:
            pair_files(session.fmu_dir, pair)
        except UserInputError:
            continue
        out.append(pair)
    return out


def _plant_summary(session: StudySession, ps: str, horizon: float | None) -> dict:
    sc = session.scenario("no_load", ps, "asmc", horizon)
    from controller_fmu.controller import ControllerConfig

    params = {k: v for k, v in sc.plant_parameters.items() if isinstance(v, (int, float))}
    params["u_max"] = controller_u_max(sc)
    params["dac_bits"] = int(sc.controller_parameters.get("dac_bits",
                                                          ControllerConfig().dac_bits))
    return {"parameters": params, "description": PLANT_SETS[ps].description,
            "base": PLANT_SETS[ps].base, "overrides": dict(PLANT_SETS[ps].overrides),
            "speed_per_volt": speed_per_volt(params),
            "bounds": estimate_bounds({**nominal_estimates(sc.plant_parameters),
                                       **sc.controller_parameters})}


def _run_study(root: Path, options: StudyOptions, session: StudySession, executor: Any,
               log: Callable[[str], None], progress: Progress) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    sets = options.param_sets
    presets = find_presets(session, options)
    common = {"h_max": options.h_max, "horizon": options.horizon}
    planned = main_runs(presets, sets, **common)
    if options.extended:
        nominal_plant = {ps: session.scenario("no_load", ps, "pid", options.horizon)
                         .plant_parameters for ps in sets}
        scales = {ps: scales_for(session.scenario("no_load", ps, "pid", options.horizon))
                  for ps in sets}
        planned += ablation_runs(presets, sets, **common)
        planned += chain_runs(presets, sets, **common)
        planned += robust_runs(presets, sets, nominal_plant, **common)
        planned += condition_runs(presets, sets, scales, **common)
        cases = _variation_cases(session, sets, options)
        planned += [PlannedRun(label, spec) for label, spec in
                    noise_runs(presets, sets, base_spec, **common)
                    + case_runs("load", presets, cases["load"], base_spec, **common)
                    + case_runs("sensitivity", presets, cases["sensitivity"], base_spec,
                                **common)]
        planned += [PlannedRun(label, spec) for label, spec in
                    noise_repeats([(p.label, p.spec) for p in planned])]
        planned += second_objective_runs(_stable_second_objective(options), sets, **common)
    keep = ("main", "ablation", "ideal_state", "chain")
    planned = [PlannedRun(p.label, replace(
        p.spec, keep_series=p.label.group in keep and not is_noise_repeat(p.label),
        t_transient=options.t_transient)) for p in planned]
    log(f"study: {len(planned)} runs")
    # the runs expected after the first batch: margins (at most), integration, pair check
    reps = [p for p in planned if p.label.group == "main" and p.label.tuning
            == f"s{presets.representative[p.label.plant_set][p.label.controller]}"]
    n_reps = len(reps)
    margin_runs = RUNS_PER_SEARCH * len(MARGIN_KINDS) * sum(
        len(presets.seeds(ps, c)) for ps in sets for c in CONTROLLERS) \
        if options.extended else 0
    later = {"margins": margin_runs,
             "integration": n_reps if options.integration_check else 0,
             "pairs": n_reps * len(_other_pairs(session)) if options.pair_check else 0}
    progress.set_total(len(planned) + sum(later.values()))
    progress.set_stage("main runs, ablations and condition runs" if options.extended
                       else "main runs")
    summaries = executor.map(run_spec, [p.spec for p in planned])
    rows = [_row(p, r) for p, r in zip(planned, summaries, strict=True)]
    series = {p.label: r.series for p, r in zip(planned, summaries, strict=True)
              if r.series is not None}
    for p, r in zip(planned, summaries, strict=True):
        if p.label.group == "main" and r.metrics is not None:
            log(f"{p.label.plant_set:10s} {p.label.experiment:8s} "
                f"{p.label.controller:5s} {p.label.tuning:8s} max|e| after t0 "
                f"{1e3 * r.metrics['max_abs_e_after_transient']:.3f} mm  RMS "
                f"{1e3 * r.metrics['rms_e_after_transient']:.3f} mm  {r.status}")
    main = {p.label: r for p, r in zip(planned, summaries, strict=True)
            if p.label.group == "main"}
    def expect(stage: str, runs: int) -> None:
        """The most runs left in ``stage`` is now ``runs``."""
        later[stage] = runs
        progress.set_total(progress.n + sum(later.values()))

    def margin_round(k: int, runs_left: int) -> None:
        expect("margins", runs_left)
        progress.set_stage(f"stability margins, bisection round {k}")

    margins = _margins(presets, sets, main, session, executor, options, log,
                       margin_round) if options.extended else []
    if options.extended:
        diag = _diagnosis_runs(planned, summaries, presets, options)
        expect("diagnosis", len(diag))
        progress.set_stage("diagnosis runs (one suspect removed)")
        log(f"diagnosis: {len(diag)} runs")
        rows += [_row(p, r) for p, r in zip(diag, executor.map(run_spec,
                                                               [p.spec for p in diag]),
                                            strict=True)]
    if options.extended:
        expect("diagnosis", 0)
    expect("integration", len(reps) if options.integration_check else 0)
    progress.set_stage("integration check at h_max / 2")
    integration = _integration(reps, main, executor, options, log) \
        if options.integration_check else None
    expect("integration", 0)
    expect("pairs", len(reps) * len(_other_pairs(session)) if options.pair_check else 0)
    progress.set_stage("the same runs on the other FMU pairs")
    pairs = _pair_check(reps, main, session, options, log, progress) \
        if options.pair_check else None
    expect("pairs", 0)
    progress.set_stage("figures and report")
    manifest = _manifest(session, presets, options)
    results = {"manifest": manifest, "runs": rows, "margins": margins,
               "integration": integration, "pairs": pairs}
    if options.extended and options.linear_check is not None:
        progress.set_stage("linear check of the PID with valve leakage")
        results["leakage_check"] = _leakage_check(session, presets, options)
    results["figures"] = figures.draw_all(root, results, series, presets)
    results["figures"].update(summary_figures.draw(root, results, series,
                                                   POSITION_RESOLUTION))
    for label, s in series.items():
        if label.group == "main":
            _save_series(root, label, s)
    write_json(results_path(root), results)
    report = write_report(root)
    if options.publish is not None:
        publish(root, options.publish)
    # the wall time is printed, not stored: the same command writes the same files
    log(f"study: {time.perf_counter() - t_start:.0f} s of wall time")
    return report


def _leakage_check(session: StudySession, presets: Presets, options: StudyOptions
                   ) -> list[dict]:
    """``options.linear_check`` (``ehss study`` passes
    :func:`orchestration.apps.linear.leakage_check.leakage_margins`) for the representative
    tuned PID and the default gains of every set, at the trajectory's offset."""
    sets = options.param_sets
    gains = {ps: {f"s{presets.representative[ps]['pid']}": presets.gains(
        ps, "pid", f"s{presets.representative[ps]['pid']}"),
        "default": presets.gains(ps, "pid", "default")} for ps in sets}
    x_op = {ps: float(session.scenario("no_load", ps, "pid", options.horizon)
                      .resolved["trajectory"].get("offset", 0.0)) for ps in sets}
    assert options.linear_check is not None
    return options.linear_check(session, sets, gains, _variation_cases(session, sets, options)[
        "load"], leakage_parameter=LEAKAGE_PARAMETER, x_op=x_op, h_max=options.h_max,
        horizon=options.horizon)


def _variation_cases(session: StudySession, sets: Sequence[str], options: StudyOptions
                     ) -> dict[str, dict]:
    """The load and sensitivity cases of every plant set (:mod:`..define.variations`)."""
    out: dict[str, dict] = {"load": {}, "sensitivity": {}}
    for ps in sets:
        sc = session.scenario("no_load", ps, "pid", options.horizon)
        spring = session.scenario("spring", ps, "pid", options.horizon)
        out["load"][ps] = load_cases(ps, sc.plant_parameters,
                                     float(spring.plant_parameters["k_spring"]))
        out["sensitivity"][ps] = sensitivity_cases(sc.plant_parameters, float(sc.step))
    return out


def _margins(presets: Presets, sets: Sequence[str], main: Mapping[RunLabel, RunSummary],
             session: StudySession, executor: Any, options: StudyOptions,
             log: Callable[[str], None],
             on_round: Callable[[int, int], None] | None = None) -> list[dict]:
    searches, nominal = [], {}
    for ps in sets:
        kv = float(session.scenario("no_load", ps, "pid", options.horizon)
                   .plant_parameters["Kv"])
        for c in CONTROLLERS:
            for k in presets.seeds(ps, c):
                tuning = f"s{k}"
                spec = base_spec(ps, "no_load", c, presets.gains(ps, c, tuning),
                                 h_max=options.h_max, horizon=options.horizon)
                spec = replace(spec, t_transient=options.t_transient)
                for kind in MARGIN_KINDS:
                    label = RunLabel("margin", ps, "no_load", c, tuning)
                    nominal[len(searches)] = main[label.with_(group="main")].status
                    searches.append(MarginSearch(label, spec, kind, c, kv))
    return run_margins(executor, searches, nominal, log, on_round)


#: What a diagnosis run removes: (variant, title, spec change), for a main run that
#: diverged or holds a limit cycle; ``plant_sets`` empty: every set.
DIAGNOSES: tuple[tuple[str, str, dict, dict, str, tuple[str, ...]], ...] = (
    ("static_valve", "static valve (no spool dynamics)", {}, {"omega_v": 0.0}, "default",
     ("realistic",)),
    ("ideal_state", "ideal state (estimator 0, exact sensor)", {}, {}, "ideal_state", ()),
    ("ideal_dac", "ideal D/A", {"dac_bits": 0}, {}, "default", ()),
    ("no_friction", "no friction", {}, {"F_c": 0.0, "F_st": 0.0, "B": 0.0}, "default",
     ("realistic",)),
)


def _diagnosis_runs(planned: Sequence[PlannedRun], summaries: Sequence[RunSummary],
                    presets: Presets, options: StudyOptions) -> list[PlannedRun]:
    out = []
    for p, r in zip(planned, summaries, strict=True):
        lab = p.label
        if lab.group != "main" or lab.tuning == "default":
            continue
        if r.status not in (LIMIT_CYCLE, DIVERGED_STATUS):
            continue
        for name, _title, ctrl, plant, chain, only in DIAGNOSES:
            if only and lab.plant_set not in only:
                continue
            spec = p.spec.with_(parameters=ctrl, plant=plant, chain=chain, keep_series=False)
            out.append(PlannedRun(lab.with_(group="diagnosis", variant=name), spec))
    return out


def _integration(reps: Sequence[PlannedRun], main: Mapping[RunLabel, RunSummary],
                 executor: Any,
                 options: StudyOptions, log: Callable[[str], None]) -> dict:
    specs = [p.spec.with_(h_max=0.5 * options.h_max, keep_series=False) for p in reps]
    halves = executor.map(run_spec, specs)
    rows = []
    for p, half in zip(reps, halves, strict=True):
        full = main[p.label]
        row = {k: getattr(p.label, k) for k in ("plant_set", "experiment", "controller",
                                                 "tuning")}
        if full.metrics is None or half.metrics is None:
            rows.append({**row, "status": "failed", "max_change": None})
            continue
        key = "max_abs_e_after_transient"
        a, b = full.metrics[key], half.metrics[key]
        rows.append({**row, "status": "ok", key: a, f"{key}_half": b,
                     "max_change": abs(a - b) / b if b > 0 else None})
    changes = [r["max_change"] for r in rows if r["max_change"] is not None]
    worst = max(changes, default=None)
    log(f"integration check: largest change of max|e| at h_max/2 "
        f"{'n/a' if worst is None else f'{100 * worst:.2f} %'}")
    return {"h_max_s": options.h_max, "h_max_check_s": 0.5 * options.h_max,
            "tolerance": INTEGRATION_TOLERANCE, "rows": rows, "worst_max_change": worst,
            "passed": worst is not None and worst <= INTEGRATION_TOLERANCE
            and all(r["status"] == "ok" for r in rows)}


def _pair_check(reps: Sequence[PlannedRun], main: Mapping[RunLabel, RunSummary],
                session: StudySession, options: StudyOptions,
                log: Callable[[str], None], progress: Progress) -> dict:
    """The representative main runs on every other FMU pair whose files exist: the
    largest difference of any kept metric (0 when the pairs agree bit for bit)."""
    out: dict[str, Any] = {"pair": session.pair, "others": {}}
    for pair in _other_pairs(session):
        with StudySession(session.fmu_dir, pair) as other:
            diffs = []
            for p in reps:
                r = run_spec(other, p.spec.with_(keep_series=False))
                progress.update(1)
                a = main[p.label].metrics
                if a is None or r.metrics is None:
                    diffs.append(None if (a is None) != (r.metrics is None) else 0.0)
                    continue
                diffs.append(max(abs(float(a[k]) - float(r.metrics[k])) for k in ROW_METRICS
                                 if k in a and k in r.metrics))
        worst = None if any(d is None for d in diffs) else max(diffs, default=0.0)
        out["others"][pair] = {"runs": len(diffs), "largest_difference": worst,
                               "identical": worst == 0.0}
        log(f"FMU pair check: {pair} against {session.pair}: largest metric difference "
            f"{worst}")
    return out


def _manifest(session: StudySession, presets: Presets, options: StudyOptions) -> dict:
    sc = session.scenario("no_load", options.param_sets[0], "asmc", options.horizon)
    spring = session.scenario("spring", options.param_sets[0], "asmc", options.horizon)
    return {
        "horizon_s": sc.stop_time, "step_s": sc.step, "stepping": sc.algorithm,
        "t_transient": options.t_transient, "h_max_s": options.h_max,
        "plant_sets": {ps: _plant_summary(session, ps, options.horizon)
                       for ps in options.param_sets},
        "spring": {k: spring.plant_parameters.get(k) for k in (
            "k_spring", "x_spring0", "F_spring0", "t_spring_on", "t_spring_off")},
        "scenarios": {e: scenario_path(e).name for e in EXPERIMENTS},
        "chains": {name: {"title": c.title, "plant": dict(c.plant),
                          "controller": dict(c.controller)} for name, c in CHAINS.items()},
        "default_chain": DEFAULT_CHAIN.name,
        "tuning_cost": COST_DESCRIPTION, "gain_check": GAIN_CHECK,
        "gain_checks": list(GAIN_CHECKS),
        "search_spaces": {c: {"gain_names": list(search_space(c).gain_names),
                              "coordinates": [{"name": x.name, "low": x.low, "high": x.high,
                                               "unit": x.unit}
                                              for x in search_space(c).coordinates]}
                          for c in CONTROLLERS},
        "robust_cases": [{"name": c.name, "experiment": c.experiment,
                          "parameter": c.parameter, "factor": c.factor} for c in ROBUST_CASES],
        "ablations": {a.name: {"title": a.title, "controller": a.controller,
                               "parameters": dict(a.parameters), "run_as": a.run_as,
                               "plant": dict(a.plant), "plant_sets": list(a.plant_sets)}
                      for a in ABLATIONS},
        "chain_variants": {n: t for n, t, _c, _p in CHAIN_VARIANTS},
        "noise_seeds": list(NOISE_SEEDS),
        **({f"{k}_cases": describe(v) for k, v in
            _variation_cases(session, options.param_sets, options).items()}
           if options.extended else {}),
        "diagnoses": {n: t for n, t, *_ in DIAGNOSES},
        "margin_kinds": MARGIN_KINDS,
        "presets": {ps: {c: {f"s{k}": {"name": presets.names[ps][c][k],
                                       "parameters": presets.tuned[ps][c][k],
                                       "record": _record_lite(presets.records[ps][c][k])}
                             for k in presets.seeds(ps, c)}
                         for c in CONTROLLERS} for ps in options.param_sets},
        "default_gains": presets.default,
        **_second_objective(options),
        "representative": presets.representative,
        "fmu_pair": session.pair, "fmus": session.provenance(),
    }


def _second_objective(options: StudyOptions) -> dict:
    """``{"second_objective": {set: {law: {"s<seed>": {"name", "record"}}}}}`` for the
    presets of the second objective (``rms_<set>_<law>_s<seed>``) in the preset folder,
    or nothing when there are none (the report then says so)."""
    found: dict = {}
    for ps in options.param_sets:
        for c in CONTROLLERS:
            pattern = f"{NAME_PREFIX['rms']}_{ps}_{c}_s*.tuning.json"
            for path in sorted(options.preset_dir.glob(pattern)):
                seed = path.name[:-len(".tuning.json")].rsplit("_s", 1)[1]
                if seed.isdigit():
                    name = path.name[:-len(".tuning.json")]
                    found.setdefault(ps, {}).setdefault(c, {})[f"s{seed}"] = {
                        "name": name,
                        "parameters": load_preset(name, options.preset_dir)["parameters"],
                        "record": _record_lite(json.loads(path.read_text()))}
    return {"second_objective": found} if found else {}


def _stable_second_objective(options: StudyOptions) -> dict:
    """``{set: {law: {seed: parameters}}}`` of the second objective's presets whose search
    found a stable candidate (the others are named in the report, not run)."""
    out: dict = {}
    for ps, laws in _second_objective(options).get("second_objective", {}).items():
        for c, seeds in laws.items():
            for t, p in seeds.items():
                if (record_convergence(p["record"]) or {}).get("verdict") != NO_STABLE:
                    out.setdefault(ps, {}).setdefault(c, {})[int(t[1:])] = p["parameters"]
    return out


def _record_lite(rec: Mapping[str, Any]) -> dict:
    """A tuning record without every candidate's cost (the report's tuning tables), with
    the cost of the search's first candidate (``start_cost``). A record with a
    convergence verdict keeps its ``history`` (best cost per generation); an older one,
    whose ``history`` held every candidate's cost, drops it. The verdict is the one
    :func:`~orchestration.apps.study.judge.convergence.record_convergence` gives the
    record (so a record written before the verdict "no stable candidate" existed reads
    right)."""
    if "convergence" in rec:
        return {**{k: v for k, v in rec.items() if k != "candidate_costs"},
                "convergence": record_convergence(rec)}
    out = {k: v for k, v in rec.items() if k != "history"}
    if rec.get("history"):
        out["start_cost"] = rec["history"][0]
    return out


def write_report(root: Path, figure_prefix: str = "") -> Path:
    """Write ``root/report.md`` from ``root/results.json`` and return its path."""
    path = report_path(root)
    path.write_text(render_report(read_json(results_path(root)), figure_prefix))
    return path


def publish(root: Path, docs: Path) -> Path:
    """The report as ``docs/study.md`` (figures under ``docs/study/``, with the results
    file it is written from). Returns the page's path."""
    target = docs / "study"
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    results = read_json(results_path(root))
    for name in _figure_names(results):
        shutil.copy2(root / name, target / name)
    write_json(target / "results.json", results)
    page = docs / "study.md"
    page.write_text(render_report(results, "study/"))
    return page


def _figure_names(results: Mapping[str, Any]) -> list[str]:
    names = []
    for value in results.get("figures", {}).values():
        names += value if isinstance(value, list) else [value]
    return sorted(set(names))
