"""The report's sections on the varied runs: the sensor-noise seeds, the sensitivities and
the load cases with claims C5 and C6 judged again (runs of :mod:`..define.variations`,
figures from :mod:`..judge.variations`)."""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from orchestration.apps.study.judge import variations as var
from orchestration.apps.study.judge.index import Index
from orchestration.apps.study.judge.oscillation import STABLE, shown_status
from orchestration.apps.study.write.markdown import fmt_mm, table

MM = 1e-3


def noise_section(ix: Index) -> list[str]:
    """Each tuned preset's RMS e over its sensor-noise seeds, and the largest spread."""
    rows, worst = [], {}
    for ps in ix.plant_sets:
        for r in var.noise_spread_rows(ix, ps):
            spread = r["max"] - r["min"]
            rows.append([ps, r["experiment"], r["controller"], r["tuning"], str(r["n"]),
                         fmt_mm(r["min"]), fmt_mm(r["max"]), fmt_mm(spread)])
            key = (ps, r["controller"])
            if spread > worst.get(key, (-1.0,))[0]:
                worst[key] = (spread, r["experiment"], r["tuning"], r["min"])
    if not rows:
        return []
    seeds = ", ".join(str(k) for k in ix.noise_seeds())
    lines = [f"- `{ps}` {c.upper()}: at most {fmt_mm(s)} mm ({exp}, {t}; "
             f"{100 * s / lo:.0f} % of its smallest RMS)" if lo > 0 else
             f"- `{ps}` {c.upper()}: at most {fmt_mm(s)} mm ({exp}, {t})"
             for (ps, c), (s, exp, t, lo) in worst.items()]
    return ["## Sensor-noise seeds", "",
            f"Every tuned main run repeated with each sensor-noise seed ({seeds}; runs "
            "`main` for the first, `noise` with variant `noise <seed>` for the others): "
            "RMS e after t0 of each preset over its noise seeds. The spread of a preset "
            "over its noise seeds is what the noise alone changes; a comparison between "
            "laws counts a difference only above it (and above one sensor code).", "",
            *table(("plant set", "experiment", "controller", "seed", "noise seeds",
                    "lowest RMS e (mm)", "highest RMS e (mm)", "spread (mm)"), rows), "",
            "Largest noise-seed spread of RMS e per law:", "", *lines, "",
            *repeats_part(ix)]


def _run_name(label: Any) -> str:
    return (f"{label.experiment} {label.controller.upper()} {label.tuning}"
            + (f" {label.variant}" if label.variant else ""))


def repeats_part(ix: Index) -> list[str]:
    """The ablation, chain and robust runs of the tuned presets over the noise seeds:
    the largest spread of max |e| after t0 and every run whose stability changes."""
    rows = []
    for ps in ix.plant_sets:
        for r in var.repeat_spread_rows(ix, ps):
            w = r["worst"]
            worst = "-" if w is None else f"{fmt_mm(w[0])} ({_run_name(w[1])})"
            changed = "; ".join(f"{_run_name(lab)}: {' / '.join(st)}"
                                for lab, st in r["changed"]) or "none"
            rows.append([ps, r["group"], str(r["runs"]), worst, changed])
    if not rows:
        return []
    seeds = ", ".join(str(k) for k in ix.noise_seeds())
    return ["The ablation, chain and robust runs of every tuned preset, each repeated with "
            f"the same noise seeds ({seeds}; variant `<variant> noise <seed>`; a chain "
            "without position noise is not repeated, and the default gains keep seed 1): "
            "the largest range of max |e| after t0 over one run's noise seeds, and the "
            "runs whose stability class differs between noise seeds (statuses in seed "
            "order).", "",
            *table(("plant set", "group", f"runs x {len(ix.noise_seeds())} seeds",
                    "largest spread of max |e| "
                    "(mm), run", "stability changes with the noise seed"), rows), ""]


def sensitivity_section(ix: Index) -> list[str]:
    """The representative presets with the sample time, noise level and plant parameters
    changed (beyond the tuning set's +/-20 %)."""
    rows, summary = [], []
    for ps in ix.plant_sets:
        per_law: dict[str, list[tuple[float, str]]] = {}
        bad: list[str] = []
        for r in var.sensitivity_rows(ix, ps):
            row, nom, c = r["row"], r["nominal"], r["controller"]
            if row is None:
                continue
            m, m0 = row["metrics"], (nom or {}).get("metrics")
            shown = shown_status(row["status"], m)
            if m is None:
                rows.append([ps, f"{c} {r['tuning']}", r["case"]["title"], "failed", "failed",
                             "-", shown])
                bad.append(f"{c.upper()} {r['case']['name']}: {shown}")
                continue
            ratio = (m["rms_e_after_transient"] / m0["rms_e_after_transient"]
                     if m0 and m0["rms_e_after_transient"] > 0 else None)
            rows.append([ps, f"{c} {r['tuning']}", r["case"]["title"],
                         fmt_mm(m["max_abs_e_after_transient"]),
                         fmt_mm(m["rms_e_after_transient"]),
                         "-" if ratio is None else f"{ratio:.2f}", shown])
            if ratio is not None:
                per_law.setdefault(c, []).append((ratio, r["case"]["name"]))
            if row["status"] != STABLE:
                bad.append(f"{c.upper()} {r['case']['name']}: {shown}")
        if not per_law and not bad:
            continue
        worst = "; ".join(f"{c.upper()} x{max(v)[0]:.2f} ({max(v)[1]})"
                          for c, v in per_law.items())
        summary.append(f"- `{ps}`: largest RMS e against the nominal run per law: {worst}. "
                       + ("Runs not stable: " + "; ".join(bad) + "." if bad else
                          "Every case is stable, without a limit cycle."))
    if not rows:
        return []
    return ["## Sensitivity: sample time, noise level, plant beyond the tuning set", "",
            "The representative preset of each law without load (runs `sensitivity`), "
            "with one thing changed: the sample time (communication step and the "
            "controller's Ts together; the gains as tuned at 1 ms), the sensor noise (off, "
            "and tripled; the estimator told the new level), and each parameter of the "
            "robust tuning set at x0.6 and x1.4, twice the +/-20 % the presets were tuned "
            "on. \"x nominal\": RMS e after t0 over the same preset's main run. The "
            "sensor-noise seed's effect is under \"Sensor-noise seeds\".", "",
            *table(("plant set", "preset", "case", "max abs e after t0 (mm)",
                    "RMS e after t0 (mm)", "x nominal", "status"), rows), "", *summary, ""]


def _change(t: dict, c: str) -> str:
    try:
        key = "max_abs_e_after_transient"
        return fmt_mm(t[("spring", c)][key] - t[("no_load", c)][key])
    except KeyError:
        return "-"


def load_section(ix: Index, code: float, bounds_of: Any) -> list[str]:
    """Claims C5 and C6 on every load case (friction, spring stiffness, valve leakage)."""
    rows, summary = [], []
    for ps in ix.plant_sets:
        found = var.load_verdicts(ix, ps, code, bounds_of(ps))
        if len(found) < 2:
            continue
        counts: dict[str, Counter] = {cid: Counter() for cid in var.LOAD_CLAIMS}
        for f in found:
            t, v = f["table"], f["status"]
            pid = t.get(("spring", "pid"), {}).get("max_abs_e_after_transient")
            unstable = "; ".join(
                f"{c.upper()} {'no load' if exp == 'no_load' else 'spring'}: "
                f"{shown_status(st, t.get((exp, c)))}"
                for (exp, c), st in sorted(f["unstable"].items())) or "none"
            rows.append([ps, f["case"]["title"], "-" if pid is None else fmt_mm(pid),
                         v.get("C5", "-"), _change(t, "smc"), _change(t, "pid"),
                         v.get("C6", "-"), unstable])
            for cid in var.LOAD_CLAIMS:
                if cid in v:
                    counts[cid][v[cid]] += 1
        summary.append(f"- `{ps}`: " + "; ".join(
            f"{cid} " + ", ".join(f"{s} in {n} of {len(found)}" for s, n in
                                  sorted(counts[cid].items())) for cid in var.LOAD_CLAIMS)
            + " cases.")
    if not rows:
        return []
    leak = any(c["name"].startswith("leakage") for ps in ix.plant_sets
               for c in var.cases(ix, "load", ps))
    leak_text = (", and a valve that leaks at null (a flow-pressure coefficient Kc0 = C_vl "
                 "> 0 at null, which a critically centred valve without leakage lacks: "
                 "what makes a position loop's error depend on its load)" if leak else
                 "; no valve leakage (the plant has no leakage parameter)")
    return ["## Load: friction, spring stiffness and valve leakage", "",
            "Claims C5 (PID over 3 mm with the spring) and C6 (SMC changes less than PID) "
            "judged again with the load changed, on each law's representative preset (runs "
            "`load`, variant the case's name; the no-load run of a spring case is the main "
            "run): the seal friction over a range (the realistic seals' F_c, F_st and B "
            "x0, x0.5, x1, x2 on both plant sets), the spring softer and stiffer"
            + leak_text + ". \"change\": max |e| after t0 with the spring minus without "
            f"(mm). A claim whose runs are not all stable (last column) is **{var.UNSTABLE}**: "
            "an error over 3 mm from a loop that lost stability is not the load effect the "
            "paper describes.", "",
            *table(("plant set", "case", "PID max abs e spring (mm)", "C5",
                    "SMC change (mm)", "PID change (mm)", "C6", "runs not stable"), rows),
            "", *summary, "", *leakage_part(ix)]


def _poles_text(poles: list) -> str:
    shown = []
    for re_, im in poles:
        if im < 0:
            continue
        shown.append(f"{re_:.0f} +/- {im:.0f}j" if im > 0 else f"{re_:.0f}")
    return ", ".join(shown)


def leakage_why(rows: list[dict[str, Any]]) -> list[str]:
    """Per plant set and gains that are stable without leakage and not with some: the
    phase margin lost, the plant's phase at crossover and the integral corner."""
    out = []
    by = {(r["plant_set"], r["tuning"], r["case"]): r for r in rows}
    for r in rows:
        if r["case"] == "none" or r["stable"]:
            continue
        r0 = by.get((r["plant_set"], r["tuning"], "none"))
        if r0 is None or not r0["stable"]:
            continue
        wc = 2 * math.pi * r0["crossover_hz"]
        corner = r0.get("integral_corner_rad_s")
        lag = (r0["plant_phase_at_crossover_deg"] or 0.0) - (
            r["plant_phase_at_crossover_deg"] or 0.0)
        others = [x for x in rows if x["plant_set"] == r["plant_set"]
                  and x["case"] == r["case"] and x["tuning"] != r["tuning"] and x["stable"]]
        text = (f"- `{r['plant_set']}` PID {r['tuning']} with {r['case']}: the sampled "
                f"linear loop is unstable (phase margin {r0['phase_margin_deg']:.1f} deg "
                f"without leakage, {r['phase_margin_deg']:.1f} deg with it, crossover "
                f"{r['crossover_hz']:.2f} Hz). The leakage damps the hydraulic mode (plant "
                f"poles {_poles_text(r0['plant_poles'])} rad/s without it, "
                f"{_poles_text(r['plant_poles'])} with it), and the plant lags "
                f"{lag:.1f} deg more at the crossover.")
        if corner is not None and corner > wc:
            text += (f" The margin was small to begin with because the integral corner "
                     f"Ki / Kp = {corner:.0f} rad/s lies above the crossover ({wc:.0f} "
                     "rad/s): the PI part lags almost 90 deg there, on top of the plant's "
                     "integrator.")
        for x in others:
            text += (f" The {x['tuning']} gains keep {x['phase_margin_deg']:.1f} deg at "
                     f"{x['crossover_hz']:.2f} Hz with the same leakage, and stay stable.")
        out.append(text)
    return out


def leakage_part(ix: Index) -> list[str]:
    """The linear check of the PID with valve leakage (results ``leakage_check``)."""
    rows = ix.results.get("leakage_check") or []
    if not rows:
        return []
    table_rows = [[r["plant_set"], r["case"], r["tuning"], f"{r['crossover_hz']:.2f}",
                   f"{r['phase_margin_deg']:.1f}",
                   "-" if r["plant_phase_at_crossover_deg"] is None
                   else f"{r['plant_phase_at_crossover_deg']:.1f}",
                   "-" if r["integral_corner_rad_s"] is None
                   else f"{r['integral_corner_rad_s']:.0f}",
                   "yes" if r["stable"] else "**no**", _poles_text(r["plant_poles"])]
                  for r in rows]
    why = leakage_why(rows)
    return ["### Why the tuned PID loses stability with valve leakage", "",
            "The PID's sampled linear loop (docs/linear.md; at rest at the trajectory's "
            "offset, the exact state, as the PID reads the measured position alone) on each "
            "set's plant without leakage and with each leakage case, for the "
            "representative tuned preset and the default gains (results "
            "`leakage_check`):", "",
            *table(("plant set", "leakage", "gains", "crossover (Hz)", "phase margin (deg)",
                    "plant phase at crossover (deg)", "Ki / Kp (rad/s)",
                    "closed loop stable", "plant poles (rad/s)"), table_rows), "",
            *(why or ["- Every PID's linear loop stays stable with every leakage case."]),
            ""]
