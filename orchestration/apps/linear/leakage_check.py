"""The linear check behind a study's valve-leakage load cases: the PID's sampled linear
loop (:func:`orchestration.apps.linear.loop.close_loop`) on each plant set's plant with the
leakage of every load case (and none), at rest at the trajectory's offset, for given gains
(the study passes its representative tuned preset and the controller FMU's default gains).
The study receives this function from its caller (``ehss study``), since the study and the
linear analysis are sibling apps.

Leakage at null (Kc0 = C_vl > 0) damps the hydraulic mode; at a few per cent of full flow
the mode is overdamped, and the slower of its two real poles adds phase lag below the
mode's frequency. A loop whose phase margin is smaller than that lag at its crossover
loses stability. The PID acts on the measured position alone, so the linear loop uses
the exact state (estimator 0): the estimator does not enter the PID's command.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: The law whose linear loop is checked.
LAW = "pid"


def leakage_margins(session: Any, sets: Sequence[str],
                    gains: Mapping[str, Mapping[str, Mapping[str, float]]],
                    cases: Mapping[str, Sequence[Any]], *, leakage_parameter: str,
                    x_op: Mapping[str, float], h_max: float, horizon: float | None
                    ) -> list[dict[str, Any]]:
    """Per plant set, leakage (``none``, then every load case of ``cases[set]`` whose
    plant values set ``leakage_parameter``, the plant's C_vl [m^3/(s Pa)]) and gains
    (``gains[set]``: ``{tuning: controller parameters}``): the loop's phase margin [deg],
    gain crossover [Hz] and closed-loop stability at rest at ``x_op[set]`` [m], the
    plant's phase from u to x at that crossover [deg], the PID's integral corner Ki / Kp
    [rad/s] and the plant's poles [rad/s]."""
    import control

    from controller_fmu.laws import LAW_CODES
    from orchestration.apps.linear import plant_parameters
    from orchestration.apps.linear.laws import linear_law
    from orchestration.apps.linear.loop import close_loop
    from orchestration.apps.linear.operating_point import steady_point
    from orchestration.apps.linear.plant import linearize_plant

    out = []
    for ps in sets:
        sc = session.scenario("no_load", ps, LAW, horizon)
        base = plant_parameters(sc)
        leaks = [("none", 0.0)] + [(c.name, float(c.plant[leakage_parameter]))
                                   for c in cases.get(ps, ()) if leakage_parameter in c.plant]
        for case, c_vl in leaks:
            params = base.with_changes(**{leakage_parameter: c_vl, "h_max": h_max})
            model = linearize_plant(params, steady_point(params, x_op[ps]))
            ss = model.state_space()
            poles = sorted(np.linalg.eigvals(ss.A), key=lambda p: (abs(p), p.imag))
            for tuning, g in gains[ps].items():
                cfg = {**sc.controller_parameters, **g, "estimator": 0,
                       "algorithm": LAW_CODES[LAW]}
                m = close_loop(model, linear_law(cfg), sc.step).margins()
                fc = float(m["gain_crossover_hz"])
                phase = (float(np.degrees(np.angle(control.evalfr(ss[0, 0], 2j * np.pi * fc))))
                         if np.isfinite(fc) else None)
                kp = float(g.get("Kp", 0.0))
                out.append({"plant_set": ps, "case": case, "C_vl": c_vl, "tuning": tuning,
                            "phase_margin_deg": float(m["phase_margin_deg"]),
                            "crossover_hz": fc, "stable": bool(m["stable"]),
                            "plant_phase_at_crossover_deg": phase,
                            "integral_corner_rad_s": float(g["Ki"]) / kp if kp > 0 else None,
                            "plant_poles": [[float(p.real), float(p.imag)] for p in poles]})
    return out
