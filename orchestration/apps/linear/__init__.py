"""Linear models of the plant and of the loop, and the loop's measured frequency response.

    from orchestration.apps.linear import linearize, linear_loop

    model = linearize("scenarios/paper_no_load.toml", operating_point={"x": 0.035})
    plant = model.state_space()            # python-control StateSpace, inputs (u, F_ext)
    loop = linear_loop("scenarios/paper_no_load.toml", at=2.0, controller="paper_pid")
    print(loop.margins())                  # gain and phase margins, Ms, bandwidth

The plant is linearised exactly (complex-step derivatives of ``plant_fmu/physics.py``,
:mod:`.plant`), the laws by their linear equivalents (:mod:`.laws`), the loop as the
sampled-data system the master runs (:mod:`.loop`); :mod:`.freqresp` measures the same
loop on the co-simulation, and :mod:`.describing` gives the linear loop's response to its
sines with the valve's kink at the spool's null by its describing function. docs/linear.md
explains each and compares the plant with the textbook model (:mod:`.textbook`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .laws import LinearLaw, linear_law
from .loop import LinearLoop, close_loop
from .operating_point import OperatingPoint, point_at, steady_point
from .plant import LinearModel, linearize_plant

__all__ = ["LinearLaw", "LinearLoop", "LinearModel", "OperatingPoint", "controller_overrides",
           "law_point", "linear_loop", "linearize", "load", "plant_parameters",
           "point_of"]


def controller_overrides(name: str | None, base_dir: Path) -> list[str]:
    """``--set`` items that make a scenario in ``base_dir`` run the controller ``name``: a
    law of the registry (``pid``, with the scenario's own gains for it) or a preset
    (``paper_pid``, ``tuned_paper_smc_s1``: its law with its gains); none for None."""
    from orchestration.errors import UserInputError
    from orchestration.scenario import CONTROLLER_ALGORITHMS
    from orchestration.scenario.presets import find_preset, preset_folders, read_preset

    if name is None:
        return []
    if name in CONTROLLER_ALGORITHMS:
        return [f"controller.algorithm={name}"]
    path = find_preset(name, preset_folders(base_dir))
    if path is None:
        laws = ", ".join(CONTROLLER_ALGORITHMS)
        raise UserInputError(f"--controller {name}: neither a law ({laws}) nor a preset in "
                             f"{base_dir / 'presets'} or the shipped ones")
    algorithm = read_preset(path).algorithm
    return [f"controller.algorithm={algorithm}", f"controller.{algorithm}.preset={name}"]


def load(scenario: str | Path | Any, overrides: Sequence[str] = (),
         controller: str | None = None):
    """The scenario (a path or a loaded Scenario, returned as it is) with ``overrides``
    and the ``controller`` (see :func:`controller_overrides`) applied."""
    from orchestration.scenario import Scenario, load_scenario

    if isinstance(scenario, Scenario):
        return scenario
    path = Path(scenario)
    items = [*controller_overrides(controller, path.resolve().parent), *overrides]
    return load_scenario(path, items)


def plant_parameters(scenario: Any):
    """The scenario's plant parameters as a validated ``PlantParameters``."""
    from plant_fmu.parameters import PlantParameters

    values = {k: v for k, v in scenario.plant_parameters.items() if k != "rk4_core"}
    return PlantParameters().with_changes(**values)


def point_of(scenario: Any, *, at: float | None = None,
                    point: Mapping[str, float] | None = None) -> OperatingPoint:
    """The scenario's run at time ``at`` [s], or the steady point ``point`` ({"x": ...,
    "v" or "u", "F_ext", "t", "p1", "p2"}, :func:`.operating_point.steady_point`); with
    neither, the plant at rest at its initial position x0."""
    if at is not None:
        return point_at(scenario, at)
    values = dict(point or {})
    params = plant_parameters(scenario)
    x = values.pop("x", params.x0)
    return steady_point(params, x, **values)


def linearize(scenario: str | Path | Any, *, at: float | None = None,
              operating_point: Mapping[str, float] | None = None,
              overrides: Sequence[str] = ()) -> LinearModel:
    """The plant of ``scenario`` linearised at its run's time ``at`` [s] or at the steady
    ``operating_point`` (see :func:`point_of`): A, B, C, D in SI units."""
    sc = load(scenario, overrides)
    point = point_of(sc, at=at, point=operating_point)
    return linearize_plant(plant_parameters(sc), point)


def law_point(point: OperatingPoint) -> dict[str, float]:
    """The controller's signals at ``point`` that a linearised ASMC needs
    (:func:`.laws.linear_law`): x1..x3 and e1..e3 [m, m/s, m/s^2], dddx_ref, the
    estimates."""
    c = point.controller
    a = c.get("a", 0.0)
    out = {"x1": point.x, "x2": point.v, "x3": a,
           "e1": point.x - c.get("x_ref", point.x), "e2": point.v - c.get("dx_ref", 0.0),
           "e3": a - c.get("ddx_ref", 0.0), "dddx_ref": c.get("dddx_ref", 0.0)}
    out.update({k: v for k, v in c.items() if k.startswith("phi")})
    return out


def linear_loop(scenario: str | Path | Any, *, at: float | None = None,
                operating_point: Mapping[str, float] | None = None,
                controller: str | None = None, overrides: Sequence[str] = (),
                other_branch: float = 0.0) -> LinearLoop:
    """The scenario's closed loop (its controller, or ``controller``: a law or a preset)
    linearised at ``at`` [s] or ``operating_point``, as a sampled-data system on the
    scenario's communication step; ``other_branch``: the weight of the valve's other
    branch at the spool's null (:func:`.plant.linearize_plant`)."""
    sc = load(scenario, overrides, controller)
    point = point_of(sc, at=at, point=operating_point)
    model = linearize_plant(plant_parameters(sc), point, other_branch)
    law = linear_law(sc.controller_parameters, law_point(point))
    return close_loop(model, law, sc.step)
