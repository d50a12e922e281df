"""The report's account of the searches behind the presets: budget, start design, history
and convergence per preset; the parts of each preset's cost; and the second objective.

Read from the tuning records the results file carries (``manifest.presets``, and
``manifest.second_objective`` for the ``rms_*`` presets when they exist), so every number
here is a record's. A record written before the records held ``convergence`` is shown as
such (no history).
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from orchestration.apps.study.define.experiments import CONTROLLERS
from orchestration.apps.study.define.plants import GAIN_CHECK_CASES
from orchestration.apps.study.judge.convergence import CONVERGED, NO_STABLE, record_convergence
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.write.captions import caption
from orchestration.apps.study.write.markdown import fmt_g, table

#: The parts of a robust cost, in the order the report shows them.
PARTS = ("rms", "saturation", "chattering", "violations")


def _records(presets: Mapping[str, Any], ps: str) -> list[tuple[str, str, Mapping[str, Any]]]:
    """(law, seed label, record) of every preset of set ``ps`` in ``presets``."""
    out = []
    for c in CONTROLLERS:
        for t, p in sorted(presets.get(ps, {}).get(c, {}).items(),
                           key=lambda kv: int(kv[0][1:])):
            out.append((c, t, p["record"]))
    return out


def _history_cell(history: Sequence[float]) -> str:
    return " > ".join(fmt_g(h) for h in history) if history else "-"


def _verdict_cell(rec: Mapping[str, Any]) -> str:
    """The verdict on a record's search
    (:func:`~orchestration.apps.study.judge.convergence.record_convergence`)."""
    conv = record_convergence(rec)
    if conv is None:
        return "not recorded"
    if conv.get("verdict") == NO_STABLE:
        return f"**{NO_STABLE}** ({conv.get('reason', '')})"
    if conv.get("improvement") is None:
        return f"not converged ({conv.get('reason', '')})"
    pct = 100.0 * conv["improvement"]
    word = "converged" if conv["converged"] else "**not converged**"
    return f"{word} (last 3 generations: -{pct:.2f} %)"


def verdict_summary(presets: Mapping[str, Any], plant_sets: Sequence[str]) -> list[str]:
    """One line per plant set and law: which seeds' searches converged under the 1 %
    rule, which did not, and which found no stable candidate
    (:func:`~orchestration.apps.study.judge.convergence.record_convergence`)."""
    out = []
    for ps in plant_sets:
        for c in CONTROLLERS:
            by: dict[str, list[str]] = {}
            for law, t, rec in _records(presets, ps):
                if law == c:
                    conv = record_convergence(rec)
                    by.setdefault(conv["verdict"] if conv and "verdict" in conv
                                  else "not recorded", []).append(t)
            if not by:
                continue
            n = sum(len(v) for v in by.values())
            parts = [f"{verdict} {', '.join(ts)}" for verdict, ts in sorted(by.items())]
            bad = n - len(by.get(CONVERGED, []))
            out.append(f"- `{ps}` {c.upper()}: {bad} of {n} searches not converged ("
                       + "; ".join(parts) + ").")
    return out


def _start_cell(rec: Mapping[str, Any]) -> str:
    start = rec.get("start")
    if not start:
        return fmt_g(rec.get("start_cost"))
    mark = " (the start is the best found)" if start.get("is_best") else ""
    return f"{fmt_g(start.get('cost'))}{mark}"


def search_rows(presets: Mapping[str, Any], plant_sets: Sequence[str]) -> list[list[str]]:
    """One row per preset: budget, start cost, best cost per generation, verdict."""
    rows = []
    for ps in plant_sets:
        for c, t, rec in _records(presets, ps):
            rows.append([ps, c, t, str(len(rec.get("coordinates", {}))),
                         str(rec.get("population", "-")), str(rec.get("generations", "-")),
                         str(rec.get("evaluations", "-")), _start_cell(rec),
                         fmt_g(rec.get("cost")), _history_cell(rec.get("history") or []),
                         _verdict_cell(rec)])
    return rows


def _rules(presets: Mapping[str, Any], plant_sets: Sequence[str]) -> list[str]:
    """The start design's rule of each law (one line per law and set, deduplicated)."""
    seen, out = set(), []
    for ps in plant_sets:
        for c, _t, rec in _records(presets, ps):
            rule = (rec.get("start") or {}).get("rule")
            if rule and (c, rule) not in seen:
                seen.add((c, rule))
                out.append(f"- {c.upper()} ({ps}): {rule}.")
    return out


def parts_rows(presets: Mapping[str, Any], plant_sets: Sequence[str]) -> list[list[str]]:
    """One row per preset: its cost split into the RMS, saturation, chattering and
    violation parts (the worst case's J parts, plus the penalty per unstable run)."""
    rows = []
    for ps in plant_sets:
        for c, t, rec in _records(presets, ps):
            parts = rec.get("cost_parts")
            if not parts:
                rows.append([ps, c, t, fmt_g(rec.get("cost")), "-", "-", "-", "-", "-", "-"])
                continue
            worst = (rec.get("robust_evaluation") or {}).get("worst_case", "-")
            cost = rec.get("cost") or 0.0
            share = (parts.get("chattering", 0.0) / cost) if cost else None
            rows.append([ps, c, t, fmt_g(cost), str(worst),
                         *(fmt_g(parts.get(k)) for k in PARTS),
                         f"{100 * share:.0f} %" if share is not None else "-"])
    return rows


def worst_rms(rec: Mapping[str, Any]) -> float | None:
    """The largest RMS error part (mm) over the robust set's runs of a record (the gain
    checks left out), None without per-run parts."""
    cases = (rec.get("robust_evaluation") or {}).get("cases", [])
    vals = [c["parts"]["rms"] for c in cases
            if c.get("parts") and c["case"] not in GAIN_CHECK_CASES]
    return max(vals) if vals else None


def _unstable(rec: Mapping[str, Any]) -> int:
    cases = (rec.get("robust_evaluation") or {}).get("cases", [])
    return sum(1 for c in cases if c.get("status") in ("diverged", "limit cycle", "failed"))


def objective_comparison(man: Mapping[str, Any], plant_sets: Sequence[str]
                         ) -> tuple[list[list[str]], list[str]]:
    """Per set and law, the worst-case RMS error (mm, best of seeds and median) of the
    presets tuned for each objective, and per set which law ranks first under each."""
    second = man.get("second_objective") or {}
    rows, verdicts = [], []
    for ps in plant_sets:
        best: dict[str, dict[str, float]] = {"robust": {}, "rms": {}}
        for c in CONTROLLERS:
            cells = [ps, c]
            for name, presets in (("robust", man["presets"]), ("rms", second)):
                recs = [rec for law, _t, rec in _records(presets, ps) if law == c]
                # a preset with an unstable run is disqualified under the second objective
                vals = [v for v in (worst_rms(r) for r in recs if not _unstable(r))
                        if v is not None]
                bad = sum(_unstable(r) for r in recs)
                if vals:
                    best[name][c] = min(vals)
                    cells += [fmt_g(min(vals)), fmt_g(statistics.median(vals)),
                              f"{len(vals)}", str(bad)]
                else:
                    cells += ["-", "-", "0", "-"]
            rows.append(cells)
        if best["robust"] and len(best["rms"]) == len(CONTROLLERS):
            first = {k: min(v, key=v.get) for k, v in best.items()}
            order = {k: " < ".join(sorted(v, key=v.get)) for k, v in best.items()}
            same = first["robust"] == first["rms"]
            verdicts.append(
                f"- {ps}: lowest worst-case RMS error (best of seeds) under the study's "
                f"objective: {order['robust']}; under pure RMS: {order['rms']}. The first "
                f"place {'holds' if same else '**changes**'} under the second objective.")
        elif best["robust"]:
            missing = ", ".join(c.upper() for c in CONTROLLERS if c not in best["rms"])
            verdicts.append(
                f"- {ps}: no ranking under pure RMS: no stable preset of {missing} at this "
                "budget (every candidate found was disqualified).")
    return rows, verdicts


def draw_convergence(manifest: Mapping[str, Any], root: Path) -> str | None:
    """The best cost per generation of every preset (one panel per plant set, one line per
    law and seed, log scale) into ``root/convergence.png``; None when no record holds a
    history per generation. Returns the file name."""
    from orchestration.apps.study.write.figures import COLOURS, _save, plt

    sets = [ps for ps in manifest["plant_sets"]
            if any(rec.get("convergence") for _c, _t, rec in _records(manifest["presets"], ps))]
    if not sets:
        return None
    fig, axes = plt.subplots(1, len(sets), figsize=(5.5 * len(sets), 3.8), squeeze=False)
    styles = ("-", "--", ":", "-.")
    for ax, ps in zip(axes[0], sets, strict=True):
        for c, t, rec in _records(manifest["presets"], ps):
            hist = rec.get("history") or []
            if rec.get("convergence") and hist:
                ax.plot(range(len(hist)), hist, styles[(int(t[1:]) - 1) % len(styles)],
                        color=COLOURS.get(c), marker="o", ms=3, label=f"{c.upper()} {t}")
        ax.set_yscale("log")
        ax.set_xlabel("generation (0: the initial population)")
        ax.set_ylabel("best robust cost (-)")
        ax.set_title(f"plant set '{ps}'")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    return _save(fig, root / "search_convergence.png")


def searches_section(ix: Index, prefix: str = "") -> list[str]:
    """The section: budget rule, start designs, history and convergence (with the figure
    ``convergence`` when drawn, linked as ``prefix + name``); the cost's parts; the second
    objective."""
    man = ix.manifest
    sets = ix.plant_sets
    recs = [rec for ps in sets for _c, _t, rec in _records(man["presets"], ps)]
    rules = {r.get("population_rule") for r in recs if r.get("population_rule")}
    full = bool(recs) and all("convergence" in r and r.get("start") for r in recs)
    out = ["## The searches: budget, start, convergence", ""]
    if full:
        out += ["Every law is searched with the population rule below (candidates per "
                "searched coordinate in each generation, the same generations for every "
                "law), from a documented rule-based design (the first candidate of its "
                "initial population). The best cost per generation is the record's "
                "`history` (the initial population, then each generation); a search is "
                "called converged only when its last 3 generations together improved the "
                "best cost by less than 1 %, and \"no stable candidate\" when none of its "
                "candidates had every run stable (its best cost is then a penalty, however "
                "flat its history).", ""]
    else:
        out += ["These presets' records hold no history per generation, start design or "
                "cost parts: their searches used the same population for every law "
                "whatever its number of coordinates (the table gives both) and started "
                "from the controller FMU's documented defaults. Records of `make tune` "
                "hold all three.", ""]
    if rules:
        out += ["Population rules: " + "; ".join(sorted(rules)) + ".", ""]
    if full:
        out += ["Start designs:", "", *_rules(man["presets"], sets), ""]
    out += table(("plant set", "controller", "seed", "coordinates", "population",
                  "generations", "candidates", "start cost", "best cost",
                  "best cost per generation", "verdict"),
                 search_rows(man["presets"], sets))
    out += ["", "The searches that did not converge under the 1 % rule, per plant set and "
            "law (seeds by verdict):", "", *verdict_summary(man["presets"], sets)]
    name = ix.results.get("figures", {}).get("search_convergence")
    if name:
        out += ["", f"![The best robust cost per generation of every preset]({prefix}{name})",
                "", f"*{caption('search_convergence', ix)}*"]
    out += ["", "### The objective's parts", "",
            "Each preset's robust cost split into its parts: the worst case's RMS part "
            "(rms_e_after_transient / 1 mm), saturation part and chattering part, and the "
            "penalty for unstable runs (violations); the last column is the chattering "
            "part's share of the cost.", ""]
    out += table(("plant set", "controller", "seed", "robust cost", "worst case", "rms",
                  "saturation", "chattering", "violations", "chattering share"),
                 parts_rows(man["presets"], sets))
    second = man.get("second_objective") or {}
    out += ["", "### A second objective: pure RMS with a stability constraint", ""]
    if not any(second.get(ps) for ps in sets):
        out += ["No presets tuned for the second objective (`rms_<set>_<law>_s<seed>`, "
                "`make tune-rms`) were found beside the study's presets.", ""]
        return out
    srecs = [rec for ps in sets for _c, _t, rec in _records(second, ps)]
    budgets = sorted({(r.get("population_rule") or f"population {r.get('population')}",
                       r.get("horizon_s")) for r in srecs}, key=str)
    desc = next((r.get("cost_definition") for r in srecs if r.get("cost_definition")), "")
    rows, verdicts = objective_comparison(man, sets)
    out += [desc, "",
            "Budget of these searches: " + "; ".join(f"{b}, horizon {h:g} s"
                                                    for b, h in budgets) + ".", "",
            "The worst-case RMS error over the robust set (mm; the gain checks left out) of "
            "the presets tuned for each objective, best of seeds and median over the seeds "
            "whose records hold no unstable run, with the number of those seeds and of "
            "unstable runs (robust set and gain checks) in all the law's records:", ""]
    out += table(("plant set", "controller", "study objective: best", "median", "seeds",
                  "unstable runs", "pure RMS: best", "median", "seeds", "unstable runs"),
                 rows)
    out += ["", *verdicts, ""]
    out += table(("plant set", "controller", "seed", "coordinates", "population",
                  "generations", "candidates", "start cost", "best cost",
                  "best cost per generation", "verdict"), search_rows(second, sets))
    out += ["", "The second objective's searches by verdict:", "",
            *verdict_summary(second, sets)]
    return out + [""]
