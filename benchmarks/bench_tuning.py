"""Cost of the robust tuning: one candidate's evaluation on each FMU pair, and what the
committed tunings took in closed-loop runs.

For every tuned preset of ``--preset-dir`` (``tuned_<set>_<law>_s<seed>``) with the lowest
robust cost per law and plant set, the candidate is evaluated again
(``tuning.evaluate_candidate``: the robust set's runs and the gain check) on each FMU pair
whose files are in ``--fmu-dir``; printed: the robust cost (it must equal the record's: a
determinism check) and the wall time per candidate. The last lines multiply the median
time per candidate with the candidates the committed records hold: the serial time a
re-tuning of all presets takes on this machine (divide by the workers' count and the
scaling efficiency of benchmarks/bench_sweep.py for ``--workers N``).

    .venv/bin/python benchmarks/bench_tuning.py --fmu-dir out/bench-fmus
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from orchestration.apps.study import (
    CONTROLLERS,
    FMU_PAIRS,
    PARAM_SETS,
    StudySession,
    TuningOptions,
    evaluate_candidate,
    load_preset,
    pair_files,
    tuning_problem,
)
from orchestration.errors import UserInputError
from orchestration.resources import PRESETS_DIR


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset-dir", type=Path, default=PRESETS_DIR)
    parser.add_argument("--fmu-dir", type=Path, default=None)
    parser.add_argument("--horizon", type=float, default=None,
                        help="s per run (default: the records' horizon)")
    args = parser.parse_args()
    best = {}
    candidates = 0
    for ps in PARAM_SETS:
        for c in CONTROLLERS:
            recs = [load_preset(p.stem, args.preset_dir)
                    for p in sorted(args.preset_dir.glob(f"tuned_{ps}_{c}_s*.toml"))]
            candidates += sum(r["tuning"].get("evaluations", 0) for r in recs)
            if recs:
                best[(ps, c)] = min(recs, key=lambda r: r["tuning"]["cost"])
    per_candidate = []
    for pair in FMU_PAIRS:
        try:
            pair_files(args.fmu_dir, pair)
        except UserInputError:
            print(f"pair {pair}: not built, skipped")
            continue
        times = []
        with StudySession(args.fmu_dir, pair) as session:
            for (ps, c), pre in best.items():
                rec = pre["tuning"]
                options = TuningOptions(horizon=args.horizon or rec["horizon_s"],
                                        h_max=rec["plant_h_max_s"], chain=rec["chain"],
                                        robust=rec["objective"] == "robust")
                problem = tuning_problem(session, "no_load", c, ps, options)
                coords = {k: v["value"] for k, v in rec["coordinates"].items()}
                evaluate_candidate(session, (problem, coords))  # warm up the instances
                t0 = time.perf_counter()
                r = evaluate_candidate(session, (problem, coords))
                dt = time.perf_counter() - t0
                times.append(dt)
                same = "same as its record" if r.cost == rec["cost"] else \
                    f"record {rec['cost']:.6g}"
                print(f"pair {pair:12s} {ps:10s} {c:5s} {pre['name']}: robust cost "
                      f"{r.cost:.6g} ({same}), {len(r.cases)} runs, {dt:.2f} s per candidate")
        per_candidate.append((pair, statistics.median(times)))
    print(f"committed tunings: {candidates} candidates")
    for pair, t in per_candidate:
        print(f"pair {pair}: median {t:.2f} s per candidate -> {candidates * t / 3600:.2f} h "
              "serial for all committed tunings")


if __name__ == "__main__":
    main()
