"""The paper study: tuned presets, the ASMC/SMC/PID comparison and its report.

Four stages, one subpackage each, in the order a reader follows a study:

define/ (what is run)
- :mod:`.define.experiments`: the laws compared, the plant sets, the two experiments and
  their scenario files;
- :mod:`.define.plants`: the plant sets, the robust tuning set's perturbed plants and gain
  check, the valve's speed per volt, the controller's nominal estimates of a plant (Eq. 12);
- :mod:`.define.chain`: the measurement chain (sensors, D/A, estimator) every law sees;
- :mod:`.define.spaces`: each law's search space (coordinates, bounds, gains);
- :mod:`.define.runs`: one run as data (``RunSpec``), its name (``RunLabel``, the one key
  of a run everywhere) and its outcome (``RunSummary``);
- :mod:`.define.plan`: every run of the study as a labelled spec (main, ablation, chain,
  robust, conditions, the second objective's presets);
- :mod:`.define.variations`: the runs that vary one condition: the sensor-noise seeds, the
  load cases (friction, spring stiffness, valve leakage), the sensitivities (sample time,
  noise level, the plant beyond the tuning set).

run/ (through the FMUs)
- :mod:`.run.session`: ``StudySession``, the FMU pair every run reuses, and the
  executor the sweep engine's workers share;
- :mod:`.run.execute`: ``run_spec``: one spec on a session, judged into its summary;
- :mod:`.run.tuning`: a candidate's robust cost over the robust set, the seeded search;
- :mod:`.run.presets`: ``ehss tune``: a tuned law saved as a named preset, and reading it
  back;
- :mod:`.run.tune_plan`: ``ehss tune``'s request checked before any run, one job per
  preset;
- :mod:`.run.margins`: stability margins by bisection over closed-loop runs;
- :mod:`.run.pipeline`: ``ehss study paper``: every planned run, the checks, then the
  report.

judge/ (what the runs show)
- :mod:`.judge.metrics`: a run's figures of merit from its recorded series;
- :mod:`.judge.cost`: the tuning cost J of a run and the robust cost's weights;
- :mod:`.judge.convergence`: the verdict on a search (converged, not converged, no
  stable candidate);
- :mod:`.judge.oscillation`: limit cycles and instability after settling;
- :mod:`.judge.claims`: the paper's claims as checkable statements and their verdicts;
- :mod:`.judge.conditions`: the paper-conditions grid: which conditions give the paper's
  ranking, and how far the closest PID is from it;
- :mod:`.judge.variations`: claims C5/C6 on every load case, the sensitivities against
  the nominal runs, each preset's spread over its noise seeds;
- :mod:`.judge.index`: read access to ``results.json``, every row by its label.

write/ (the report, from ``results.json`` alone)
- :mod:`.write.report`: ``report.md`` and the verdict table;
- :mod:`.write.sections`: the report's method, tuning and check sections;
- :mod:`.write.explain`: each explanation, chosen by the numbers of the run behind it;
- :mod:`.write.figures`: the equivalents of the paper's Figs. 3-6 and the other figures;
- :mod:`.write.summary_figures`: the seed summary and the ASMC's adaptation over time;
- :mod:`.write.captions`: a caption for every figure;
- :mod:`.write.variations`: the sections on the noise seeds, sensitivities and load cases;
- :mod:`.write.second_objective`: the claims judged again on the runs of the presets of
  the second objective (pure RMS);
- :mod:`.write.adaptation`: the section on the adaptation and persistency of excitation;
- :mod:`.write.markdown`: number formats and tables;
- :mod:`.write.layout`: where a study directory keeps each file.

Imports follow define < judge < run < write: a stage imports only from itself and earlier
stages (the run stage prices and judges its runs, the report reads the method's
constants), and :mod:`.run.pipeline`, which drives all four, is the one module that calls
a later stage (tests/test_master_layering.py checks both rules).

The names below are the study's public entry points: code outside this package imports
only these, from ``orchestration.apps.study`` (tests/test_master_layering.py checks it).
Each is loaded on first use, so importing the package is cheap (``ehss tune`` does not
load the report's plotting).
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module of this package that defines it.
_EXPORTS: dict[str, str] = {
    "CONTROLLERS": ".define.experiments",
    "EXPERIMENTS": ".define.experiments",
    "PARAM_SETS": ".define.experiments",
    "PLANT_SETS": ".define.plants",
    "STUDY_H_MAX": ".define.runs",
    "RunLabel": ".define.runs",
    "RunSpec": ".define.runs",
    "RunSummary": ".define.runs",
    "run_spec": ".run.execute",
    "FMU_PAIRS": ".run.session",
    "Executor": ".run.session",
    "StudySession": ".run.session",
    "call_with_worker_session": ".run.session",
    "pair_files": ".run.session",
    "evaluate_candidate": ".run.tuning",
    "TuningOptions": ".run.presets",
    "load_preset": ".run.presets",
    "preset_name": ".run.presets",
    "start_inputs": ".run.presets",
    "time_candidate": ".run.presets",
    "tune_to_preset": ".run.presets",
    "tuning_problem": ".run.presets",
    "TuneJob": ".run.tune_plan",
    "TunePlan": ".run.tune_plan",
    "plan_tuning": ".run.tune_plan",
    "StudyOptions": ".run.pipeline",
    "publish": ".run.pipeline",
    "run_study": ".run.pipeline",
    "write_report": ".run.pipeline",
    "render_report": ".write.report",
    "verdict_lines": ".write.report",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """A public entry point, imported from its module on first use (PEP 562)."""
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
