"""``ehss fit``: plant parameters identified from measured experiments (docs/fit.md).

Modules:
- :mod:`.data`: the measured CSV of one experiment, checked against its scenario;
- :mod:`.experiment`: an experiment (scenario + data) and its closed-loop re-run on one
  set of FMU instances;
- :mod:`.parameters`: the fitted parameters, their bounds from the plant's variable table
  and their scaling;
- :mod:`.solve`: weighted least squares (scipy), standard errors from noise draws,
  correlations, which parameters the data determine;
- :mod:`.report`: ``fit.json``, the plant preset, the plots, the one-screen summary;
- :mod:`.pipeline`: the whole fit, the entry the CLI calls;
- :mod:`.synthetic`: rig-like measured data made by the project (tests, the example).
"""

from orchestration.apps.fit.pipeline import FitRun, run_fit

__all__ = ["FitRun", "run_fit"]
