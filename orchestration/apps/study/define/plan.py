"""Every run of the study, as data: which question each one answers.

A :class:`PlannedRun` is a :class:`~orchestration.apps.study.define.runs.RunSpec` with a *label*
that says where it belongs: ``group`` (what kind of run), ``plant_set``, ``experiment``,
``controller``, ``tuning`` (``s<seed>`` for a tuned preset, ``default`` for the controller
FMU's documented gains mapped to the plant set) and ``variant`` (what is changed). The
groups:

- ``main``: each law, tuned (every seed) and default, both experiments, default chain;
- ``ideal_state``: the same with the ideal-state chain (:data:`.chain.IDEAL_STATE`);
- ``ablation``: one cause removed at a time (:data:`ABLATIONS`), every seed, both
  experiments: the runs behind the report's explanations;
- ``chain``: the measurement chain changed one link at a time (:data:`CHAIN_VARIANTS`),
  representative seed, both experiments;
- ``robust``: every preset on the robust tuning set's perturbed plants and with its gains
  x1.3 and x0.7 (the nominal and spring cases are the ``main`` runs);
- ``rms``: the presets of the second objective (pure RMS), as the main runs, with every
  sensor-noise seed;
- ``conditions``: the paper-conditions grid (:data:`CONDITION_FACTORS`, two sensors);
- ``noise``, ``load`` and ``sensitivity``: the noise seeds, the load cases and the
  sensitivities (:mod:`.variations`);
- ``margin``, ``diagnosis``, ``integration`` and ``pair``: planned while the study runs
  (bisection, causes of a limit cycle, h_max / 2, the other FMU pair), in the pipeline.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from orchestration.apps.study.define.chain import NOISE_SEEDS
from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.plants import GAIN_CHECKS, ROBUST_CASES, gain_check_case
from orchestration.apps.study.define.runs import RunLabel, RunSpec
from orchestration.apps.study.define.spaces import (
    coordinates_from_gains,
    default_start,
    gains_from_coordinates,
    scale_gains,
)


@dataclass(frozen=True)
class PlannedRun:
    """A run and where its result belongs (see the module docstring)."""

    label: RunLabel
    spec: RunSpec


@dataclass(frozen=True)
class Ablation:
    """One cause removed: the law it applies to, its controller parameter changes, the law
    the run uses instead (None: the same), plant changes, and the plant sets it applies to
    (empty: all)."""

    name: str
    title: str
    controller: str
    parameters: Mapping[str, float] = field(default_factory=dict)
    run_as: str | None = None
    plant: Mapping[str, float] = field(default_factory=dict)
    plant_sets: tuple[str, ...] = ()


#: The runs that isolate a cause (each removes one thing from the tuned preset).
ABLATIONS: tuple[Ablation, ...] = (
    Ablation("pid_pd", "PID with Ki = 0 (P+D)", "pid", {"Ki": 0.0}),
    Ablation("pid_p", "PID with Ki = Kd = 0 (P alone)", "pid", {"Ki": 0.0, "Kd": 0.0}),
    Ablation("asmc_fixed", "ASMC without adaptation (the SMC law with the ASMC's gains)",
             "asmc", {}, run_as="smc"),
    Ablation("smc_sign", "SMC without the boundary layer (sigma = 0, the sign function)",
             "smc", {"sigma": 0.0}),
    Ablation("asmc_sign", "ASMC without the boundary layer (sigma = 0)", "asmc",
             {"sigma": 0.0}),
    *(Ablation(f"{c}_no_friction", f"{c.upper()} on the plant without friction", c, {},
               plant={"F_c": 0.0, "F_st": 0.0, "B": 0.0}, plant_sets=("realistic",))
      for c in CONTROLLERS),
)

#: The measurement chain's variants (name, title, chain, controller changes).
CHAIN_VARIANTS: tuple[tuple[str, str, str, Mapping[str, float]], ...] = (
    ("ideal_dac", "ideal D/A (dac_bits = 0)", "default", {"dac_bits": 0}),
    ("fine_sensor", "10 um sensor without noise", "fine_sensor", {}),
    ("1mm_sensor", "the paper's 1 mm resolution", "1mm_sensor", {}),
    ("pressures", "acceleration from the pressures (estimator 2)", "pressures", {}),
)

#: Factors of the paper-conditions grid: PID gains x f; SMC's reaching and switching
#: gains x f (:func:`slower`). Fine between 0.3 and 0.03, where the PID's errors cross
#: the paper's sizes.
CONDITION_FACTORS: tuple[float, ...] = (1.0, 0.5, 0.3, 0.2, 0.15, 0.12, 0.1, 0.07, 0.05,
                                         0.04, 0.03)
#: The SMC's sliding-surface lambda x f of the grid's first form (default sensor): the
#: runs that show why the SMC arm slows the reaching law instead (:func:`slower_surface`).
SURFACE_FACTORS: tuple[float, ...] = (0.7, 0.5, 0.3)
#: The sensors of the grid: the default chain and the paper's stated 1 mm resolution.
CONDITION_CHAINS: tuple[str, ...] = ("default", "1mm_sensor")


@dataclass(frozen=True)
class Presets:
    """The study's gains: ``tuned[set][law][seed]`` = controller parameters of each tuned
    preset, ``records`` the same layout of their tuning records, ``names`` the preset
    names, ``default[set][law]`` the default gains, ``representative[set][law]`` the seed
    with the lowest robust cost."""

    tuned: Mapping[str, Mapping[str, Mapping[int, Mapping[str, float]]]]
    records: Mapping[str, Mapping[str, Mapping[int, Mapping[str, Any]]]]
    names: Mapping[str, Mapping[str, Mapping[int, str]]]
    default: Mapping[str, Mapping[str, Mapping[str, float]]]
    representative: Mapping[str, Mapping[str, int]]

    def seeds(self, plant_set: str, controller: str) -> list[int]:
        """The seeds tuned for ``controller`` on ``plant_set``."""
        return sorted(self.tuned[plant_set][controller])

    def tunings(self, plant_set: str) -> list[str]:
        """``s<seed>`` for every seed index tuned for all laws of the set, then
        ``default``."""
        common = set.intersection(*(set(self.tuned[plant_set][c]) for c in CONTROLLERS))
        return [f"s{k}" for k in sorted(common)] + ["default"]

    def gains(self, plant_set: str, controller: str, tuning: str) -> dict[str, float]:
        """The controller parameters of ``tuning`` (``s<seed>`` or ``default``)."""
        if tuning == "default":
            return dict(self.default[plant_set][controller])
        return dict(self.tuned[plant_set][controller][int(tuning[1:])])


def default_gains(controller: str, scales) -> dict[str, float]:
    """The controller FMU's documented default gains in the plant set's coordinates."""
    return gains_from_coordinates(controller, default_start(controller), scales)


def base_spec(ps: str, exp: str, c: str, gains: Mapping[str, float], *, h_max: float,
              horizon: float | None, chain: str = "default") -> RunSpec:
    """The default-chain run of law ``c`` with ``gains`` on ``ps``/``exp``."""
    return RunSpec(experiment=exp, plant_set=ps, controller=c,
                   parameters=tuple(sorted(gains.items())), chain=chain, h_max=h_max,
                   horizon=horizon)


def main_runs(presets: Presets, sets: tuple[str, ...], *, h_max: float,
              horizon: float | None) -> list[PlannedRun]:
    """``main`` and ``ideal_state``: every law, every tuning, both experiments."""
    out = []
    for ps in sets:
        for tuning in presets.tunings(ps):
            for exp in EXPERIMENTS:
                for c in CONTROLLERS:
                    g = presets.gains(ps, c, tuning)
                    for group, chain in (("main", "default"), ("ideal_state", "ideal_state")):
                        spec = base_spec(ps, exp, c, g, h_max=h_max, horizon=horizon,
                                         chain=chain)
                        out.append(PlannedRun(RunLabel(group, ps, exp, c, tuning), spec))
    return out


def ablation_runs(presets: Presets, sets: tuple[str, ...], *, h_max: float,
                  horizon: float | None) -> list[PlannedRun]:
    """``ablation``: each of :data:`ABLATIONS` on every tuned seed, both experiments."""
    out = []
    for ps in sets:
        for tuning in presets.tunings(ps)[:-1]:
            for ab in ABLATIONS:
                if ab.plant_sets and ps not in ab.plant_sets:
                    continue
                g = {**presets.gains(ps, ab.controller, tuning), **ab.parameters}
                for exp in EXPERIMENTS:
                    spec = base_spec(ps, exp, ab.run_as or ab.controller, g, h_max=h_max,
                                     horizon=horizon).with_(plant=dict(ab.plant))
                    out.append(PlannedRun(RunLabel("ablation", ps, exp, ab.controller, tuning,
                                                 ab.name), spec))
    return out


def chain_runs(presets: Presets, sets: tuple[str, ...], *, h_max: float,
               horizon: float | None) -> list[PlannedRun]:
    """``chain``: :data:`CHAIN_VARIANTS` on the representative preset, both experiments."""
    out = []
    for ps in sets:
        for c in CONTROLLERS:
            tuning = f"s{presets.representative[ps][c]}"
            g = presets.gains(ps, c, tuning)
            for name, _title, chain, changes in CHAIN_VARIANTS:
                for exp in EXPERIMENTS:
                    spec = base_spec(ps, exp, c, {**g, **changes}, h_max=h_max,
                                     horizon=horizon, chain=chain)
                    out.append(PlannedRun(RunLabel("chain", ps, exp, c, tuning, name), spec))
    return out


def robust_runs(presets: Presets, sets: tuple[str, ...], nominal_plant: Mapping[str, Mapping],
                *, h_max: float, horizon: float | None) -> list[PlannedRun]:
    """``robust``: every preset (tuned and default) on each perturbed plant of the robust
    set and with its gains x each of :data:`~.plants.GAIN_CHECKS` (no load, nominal
    plant)."""
    out = []
    for ps in sets:
        for tuning in presets.tunings(ps):
            for c in CONTROLLERS:
                g = presets.gains(ps, c, tuning)
                for case in ROBUST_CASES:
                    if case.parameter is None:
                        continue  # the nominal and spring cases are main runs
                    spec = base_spec(ps, case.experiment, c, g, h_max=h_max,
                                     horizon=horizon).with_(
                        plant=case.plant_overrides(nominal_plant[ps]))
                    out.append(PlannedRun(RunLabel("robust", ps, case.experiment, c, tuning,
                                                 case.name), spec))
                for factor in GAIN_CHECKS:
                    spec = base_spec(ps, "no_load", c, scale_gains(c, g, factor),
                                     h_max=h_max, horizon=horizon)
                    out.append(PlannedRun(RunLabel("robust", ps, "no_load", c, tuning,
                                                 gain_check_case(factor)), spec))
    return out


def second_objective_runs(gains: Mapping[str, Mapping[str, Mapping[int, Mapping[str, float]]]],
                          sets: tuple[str, ...], *, h_max: float, horizon: float | None
                          ) -> list[PlannedRun]:
    """``rms``: the presets of the second objective (``gains[set][law][seed]``, those whose
    search found a stable candidate), both experiments, default chain, with every
    sensor-noise seed of :data:`~.chain.NOISE_SEEDS` (the first: variant empty; the others:
    variant ``noise <seed>``), as the main runs and their ``noise`` runs are."""
    out = []
    for ps in sets:
        for c in CONTROLLERS:
            for seed, g in sorted(gains.get(ps, {}).get(c, {}).items()):
                for exp in EXPERIMENTS:
                    spec = base_spec(ps, exp, c, g, h_max=h_max, horizon=horizon)
                    label = RunLabel("rms", ps, exp, c, f"s{seed}")
                    out.append(PlannedRun(label, spec))
                    out += [PlannedRun(label.with_(variant=f"noise {k}"),
                                       spec.with_(plant={"seed": k}))
                            for k in NOISE_SEEDS[1:]]
    return out


def slower(controller: str, gains: Mapping[str, float], factor: float, scales
           ) -> dict[str, float]:
    """PID: every gain x ``factor``; SMC/ASMC: the reaching rate r and the switching gain
    eta_v x ``factor`` (k_s and eta x factor; the sliding surface unchanged)."""
    if controller == "pid":
        return scale_gains("pid", gains, factor)
    coords = coordinates_from_gains(controller, gains, scales)
    coords["r"] *= factor
    coords["eta_v"] *= factor
    new = gains_from_coordinates(controller, coords, scales)
    return {**gains, "k_s": new["k_s"], "eta": new["eta"]}


def slower_surface(controller: str, gains: Mapping[str, float], factor: float, scales
                   ) -> dict[str, float]:
    """SMC/ASMC: the sliding surface's lambda x ``factor`` (c1 x factor^2, c2 x factor;
    the other gains unchanged)."""
    coords = coordinates_from_gains(controller, gains, scales)
    coords["lambda"] *= factor
    new = gains_from_coordinates(controller, coords, scales)
    return {**gains, "c1": new["c1"], "c2": new["c2"]}


def condition_runs(presets: Presets, sets: tuple[str, ...], scales: Mapping[str, Any], *,
                   h_max: float, horizon: float | None) -> list[PlannedRun]:
    """``conditions``: PID and SMC slowed by each of :data:`CONDITION_FACTORS`, ASMC as
    tuned, with each sensor of :data:`CONDITION_CHAINS`, both experiments; and the SMC
    with its surface slowed by each of :data:`SURFACE_FACTORS` (default sensor, variant
    ``default lambda x<f>``)."""
    out = []
    for ps in sets:
        for c in CONTROLLERS:
            tuning = f"s{presets.representative[ps][c]}"
            g = presets.gains(ps, c, tuning)
            factors = (1.0,) if c == "asmc" else CONDITION_FACTORS
            for f in factors:
                gf = g if f == 1.0 else slower(c, g, f, scales[ps])
                for chain in CONDITION_CHAINS:
                    for exp in EXPERIMENTS:
                        spec = base_spec(ps, exp, c, gf, h_max=h_max, horizon=horizon,
                                         chain=chain)
                        out.append(PlannedRun(RunLabel("conditions", ps, exp, c, tuning,
                                                     f"{chain} x{f:g}", factor=f,
                                                     chain=chain), spec))
            if c == "smc":
                for f in SURFACE_FACTORS:
                    gf = slower_surface(c, g, f, scales[ps])
                    for exp in EXPERIMENTS:
                        spec = base_spec(ps, exp, c, gf, h_max=h_max, horizon=horizon)
                        out.append(PlannedRun(RunLabel(
                            "conditions", ps, exp, c, tuning, f"default lambda x{f:g}",
                            factor=f, chain="default"), spec))
    return out


def loop_gain_spec(spec: RunSpec, nominal_kv: float, factor: float) -> RunSpec:
    """``spec`` with the loop gain x ``factor``: the valve gain Kv of the plant scaled (the
    controller and its nominal model unchanged)."""
    return spec.with_(plant={"Kv": nominal_kv * factor})


def gains_spec(spec: RunSpec, controller: str, factor: float) -> RunSpec:
    """``spec`` with every gain of the law x ``factor`` (the ``gain_names`` of its search
    space, :mod:`.spaces`)."""
    return spec.with_(parameters=scale_gains(controller, dict(spec.parameters), factor))

