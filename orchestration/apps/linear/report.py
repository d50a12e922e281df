"""What ``ehss linearize`` and ``ehss freqresp`` write: JSON files and plots in one folder,
and the lines they print."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from orchestration.files import jsonable

from . import law_point, linear_loop, load, plant_parameters, point_of
from .describing import DescribedResponse, describing_response
from .freqresp import MeasuredResponse, measure
from .laws import linear_law
from .loop import LinearLoop, close_loop
from .plant import LinearModel, linearize_plant
from .textbook import exact_coefficients, textbook_coefficients

__all__ = ["compare", "default_frequencies", "linearization", "write_freqresp",
           "write_linearization"]


def _write_json(path: Path, data: Mapping[str, Any]) -> Path:
    path.write_text(json.dumps(jsonable(dict(data)), indent=1) + "\n")
    return path


def linearization(scenario: Any, *, at: float | None, point: Mapping[str, float] | None,
                  controller: str | None, overrides: Sequence[str] = ()
                  ) -> tuple[Any, LinearModel, LinearLoop | None]:
    """(scenario, plant model, loop or None): the plant at ``at`` [s] or ``point`` and, if
    ``controller`` is given (a law or a preset), the loop closed with it."""
    sc = load(scenario, overrides, controller)
    op = point_of(sc, at=at, point=point)
    model = linearize_plant(plant_parameters(sc), op)
    loop = None
    if controller is not None:
        loop = close_loop(model, linear_law(sc.controller_parameters, law_point(op)), sc.step)
    return sc, model, loop


def write_linearization(sc: Any, model: LinearModel, loop: LinearLoop | None, out: Path,
                        plots: bool = True) -> dict[str, Any]:
    """linear.json, textbook.json, bode_x_u.png, bode_x_F_ext.png and, with a loop,
    loop.json and sensitivity.png in ``out``; returns what was written and found."""
    from .plots import bode_plant, plot_sensitivities

    params = plant_parameters(sc)
    files = [model.write_json(out / "linear.json")]
    comparison = {"textbook": textbook_coefficients(params, model),
                  "exact": exact_coefficients(params, model)}
    files.append(_write_json(out / "textbook.json", comparison))
    summary: dict[str, Any] = {"comparison": comparison}
    if plots:
        files.append(bode_plant(model, "x", "u", out / "bode_x_u.png"))
        files.append(bode_plant(model, "x", "F_ext", out / "bode_x_F_ext.png"))
    if loop is not None:
        margins = loop.margins()
        summary["loop"] = {"law": loop.law.law, "estimator": loop.law.estimator,
                           "region": loop.law.region, "step_s": loop.h,
                           "controller_states": list(loop.law.states), **margins}
        files.append(_write_json(out / "loop.json", summary["loop"]))
        if plots:
            files.append(plot_sensitivities(loop, out / "sensitivity.png"))
    summary["files"] = files
    return summary


def default_frequencies(f_h: float, h: float) -> list[float]:
    """Stepped-sine frequencies [Hz] from 0.5 Hz to below the hydraulic mode ``f_h`` [Hz]
    (and the Nyquist frequency of the step ``h`` [s]): 1-2-5 steps up to f_h / 2."""
    top = min(0.5 * f_h, 0.25 / h)
    out = [m * 10.0 ** e for e in range(-1, 4) for m in (1.0, 2.0, 5.0)]
    return [f for f in out if 0.5 <= f <= top]


def compare(measured: MeasuredResponse, loop: LinearLoop,
            described: DescribedResponse | None = None) -> list[dict[str, float]]:
    """Per frequency: measured and linear magnitude [dB] and phase [deg] and their
    differences. ``described``: the linear loop with the valve's kink at the null by its
    describing function (:mod:`.describing`) is the linear one then, and the loop on the
    point's branch alone is reported beside it (``branch_db``, ``branch_deg``) with the
    other branch's weight and the spool's amplitude."""
    branch = loop.reference_response(measured.frequencies)
    H = branch if described is None else described.response
    rows = []
    for i, (f, m, lin, r) in enumerate(zip(measured.frequencies, measured.response, H,
                                           measured.residual, strict=True)):
        d = m / lin
        row = {"frequency_hz": float(f), "measured_db": 20 * math.log10(abs(m)),
               "measured_deg": math.degrees(np.angle(m)),
               "linear_db": 20 * math.log10(abs(lin)),
               "linear_deg": math.degrees(np.angle(lin)),
               "difference_db": 20 * math.log10(abs(d)),
               "difference_deg": math.degrees(np.angle(d)), "fit_residual": float(r)}
        if described is not None:
            row.update({"branch_db": 20 * math.log10(abs(branch[i])),
                        "branch_deg": math.degrees(np.angle(branch[i])),
                        "other_branch_weight": float(described.w[i]),
                        "spool_amplitude_m": float(described.spool_amplitude[i])})
        rows.append(row)
    return rows


def write_freqresp(scenario_path: Path, out: Path, *, frequencies: Sequence[float] | None,
                   amplitude: float, periods: int, settle: float,
                   overrides: Sequence[str] = (), fmus: tuple[str, str] | None = None,
                   plots: bool = True, progress: Callable[[int], None] | None = None,
                   on_total: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Measure the scenario's closed-loop response with stepped sines and compare it with
    the linear loop at rest at the sines' offset, the valve's kink at the spool's null by
    its describing function for the sines' amplitude (:mod:`.describing`); freqresp.json
    and freqresp.png in ``out``."""
    from .plots import plot_freqresp

    sc = load(scenario_path, overrides)
    offset = float(sc.trajectory.get("offset", sc.plant_parameters.get("x0")))
    loop = linear_loop(sc, operating_point={"x": offset})
    f_h = exact_coefficients(plant_parameters(sc), loop.model)["f_n"]
    freqs = list(frequencies) if frequencies else default_frequencies(f_h, sc.step)
    if on_total is not None:
        on_total(len(freqs))
    measured = measure(scenario_path, freqs, amplitude=amplitude, offset=offset,
                       periods=periods, settle=settle, overrides=overrides, fmus=fmus,
                       on_frequency=(lambda i, f: progress(1)) if progress else None)
    described = describing_response(plant_parameters(sc), loop.model.operating_point,
                                    loop.law, sc.step, freqs, amplitude)
    rows = compare(measured, loop, described)
    data = {"scenario": str(sc.source), "law": loop.law.law, "region": loop.law.region,
            "hydraulic_mode_hz": f_h, "measured": measured.as_dict(), "comparison": rows}
    files = [_write_json(out / "freqresp.json", data)]
    if plots:
        files.append(plot_freqresp([(f"measured, {amplitude * 1e3:g} mm", measured)], loop,
                                   out / "freqresp.png",
                                   f"{sc.name}: x/x_d, {loop.law.law}, measured and linear",
                                   described=described))
    return {"rows": rows, "files": files, "hydraulic_mode_hz": f_h, "law": loop.law.law}
