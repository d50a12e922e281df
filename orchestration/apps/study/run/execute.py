"""One study run through the FMUs: a :class:`~orchestration.apps.study.define.runs.RunSpec`
on a :class:`~orchestration.apps.study.run.session.StudySession`, judged into a
:class:`~orchestration.apps.study.define.runs.RunSummary`: its metrics after the transient
(:mod:`orchestration.apps.study.judge.metrics`), its stability
(:mod:`orchestration.apps.study.judge.oscillation`), and the series when the spec's
``keep_series`` is set.
"""

from __future__ import annotations

from typing import Any

from orchestration.apps.study.define.chain import CHAINS, pressure_estimator_nominals
from orchestration.apps.study.define.plants import estimate_bounds, nominal_estimates
from orchestration.apps.study.define.runs import RunSpec, RunSummary
from orchestration.apps.study.judge.metrics import compute_run_metrics
from orchestration.apps.study.judge.oscillation import FAILED, stability
from orchestration.apps.study.run.session import StudySession
from orchestration.scenario import Scenario


def controller_parameters(session: StudySession, spec: RunSpec) -> tuple[Any, dict, dict]:
    """(scenario, controller parameters, plant overrides) of ``spec``: the chain, then the
    spec's own values (estimator 2 also gets the nominal m, A1, A2, B of the plant set; a
    spec with its own ``step`` sets the controller's Ts to it)."""
    sc = session.scenario(spec.experiment, spec.plant_set, spec.controller, spec.horizon,
                          spec.step)
    chain = CHAINS[spec.chain]
    ctrl = dict(chain.controller)
    if spec.step is not None:
        ctrl["Ts"] = spec.step  # the controller samples once per communication step
    if ctrl.get("estimator") == 2:
        ctrl.update(pressure_estimator_nominals(sc.plant_parameters))
    ctrl.update(dict(spec.parameters))
    plant = {**chain.plant, "h_max": spec.h_max, **dict(spec.plant)}
    return sc, ctrl, plant


def run_spec(session: StudySession, spec: RunSpec) -> RunSummary:
    """Run ``spec`` on ``session``: metrics after the transient, stability, series."""
    sc, ctrl, plant = controller_parameters(session, spec)
    out = session.run(sc, ctrl, plant)
    if out.series is None:
        return RunSummary(spec, FAILED, None, out.message, out.wall_time)
    bounds = estimate_bounds({**nominal_estimates(sc.plant_parameters),
                              **sc.controller_parameters, **ctrl})
    m = compute_run_metrics(out.series, u_max=controller_u_max(sc),
                            t_transient=spec.t_transient,
                            bounds={k: tuple(v) for k, v in bounds.items()})
    return RunSummary(spec, stability(m), m, "", out.wall_time,
                      out.series if spec.keep_series else None)


def controller_u_max(scenario: Scenario) -> float:
    """The command limit the controller uses, V (the scenario's, else the FMU default)."""
    from controller_fmu.controller import ControllerConfig

    return float(scenario.controller_parameters.get("u_max", ControllerConfig().u_max))
