"""The runs that vary one condition around the representative or tuned presets: the
sensor-noise seeds, the load (friction, spring stiffness, valve leakage) and the
sensitivities (sample time, noise level, plant parameters beyond the tuning set).

- ``noise``: every tuned main run again with each sensor-noise seed of
  :data:`~.chain.NOISE_SEEDS` after the first (variant ``noise <seed>``): the laws' seed
  distributions hold tuned seeds x noise seeds, and each preset's spread over its noise
  seeds is the smallest difference a comparison counts (:mod:`..judge.claims`);
- ``load``: the representative preset of every law with each case of :data:`LOAD_CASES`
  (friction scaled over a range, the spring stiffer or softer, a valve that leaks at
  null), both experiments where the case changes the no-load run too; claims C5 and C6
  are judged again on each case;
- the ``ablation``, ``chain`` and ``robust`` runs of tuned presets again with each noise
  seed after the first (:func:`noise_repeats`, variant ``<variant> noise <seed>``);
- ``sensitivity``: the representative preset of every law, without load, with each case
  of :data:`SENSITIVITY_CASES` (the sample time, the sensor noise level, and each
  parameter of the robust tuning set at +/- :data:`WIDE_SPREAD`, twice the tuning set's
  spread).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from orchestration.apps.study.define.chain import CHAINS, NOISE_SEEDS, POSITION_NOISE
from orchestration.apps.study.define.experiments import CONTROLLERS, EXPERIMENTS
from orchestration.apps.study.define.plants import REALISTIC_FRICTION, ROBUST_PARAMETERS
from orchestration.apps.study.define.runs import RunLabel, RunSpec

#: The spread of the wide robustness check: each robust-set parameter x (1 -/+ this).
WIDE_SPREAD = 0.4
#: The friction levels of the load cases: :data:`~.plants.REALISTIC_FRICTION`'s forces
#: (F_c, F_st, B) times each factor, on both plant sets (v_st kept).
FRICTION_FACTORS: tuple[float, ...] = (0.0, 0.5, 1.0, 2.0)
#: The spring stiffness factors of the load cases (the spring scenario's k_spring x f).
SPRING_FACTORS: tuple[float, ...] = (0.5, 2.0)
#: The valve leakage of the load cases: the null leakage flow C_vl (ps - p0) as a share of
#: the valve's flow at full command across half the supply drop (:func:`leakage`); 1 %
#: and 5 % bracket the null leakage of small servo valves (a few tenths of a L/min on a
#: 10 L/min valve).
LEAKAGE_SHARES: tuple[float, ...] = (0.01, 0.05)
#: The plant parameter of the valve's leakage conductance at null (Kc0), m^3/(s Pa).
LEAKAGE_PARAMETER = "C_vl"


@dataclass(frozen=True)
class Case:
    """One varied condition: its name (a run's variant), the plant parameters it sets
    (absolute, SI), the controller parameters it sets, the communication step (s; None:
    the scenario's) and the experiments it is run in."""

    name: str
    title: str
    plant: Mapping[str, float] = field(default_factory=dict)
    controller: Mapping[str, float] = field(default_factory=dict)
    step: float | None = None
    experiments: tuple[str, ...] = EXPERIMENTS


def friction(factor: float) -> dict[str, float]:
    """The load cases' friction: F_c, F_st, B of the realistic seals x ``factor``."""
    return {k: (v if k == "v_st" else factor * v) for k, v in REALISTIC_FRICTION.items()}


def leakage(nominal: Mapping[str, float], share: float) -> float:
    """The leakage conductance C_vl (m^3/(s Pa)) whose null flow C_vl (ps - p0) is
    ``share`` of the full-command flow Cd w Kv u_max sqrt((ps - p0) / rho) (Eq. 2 with
    half the supply drop across each metering edge)."""
    dp = float(nominal["ps"]) - float(nominal.get("p0", 0.0))
    q_full = (float(nominal["Cd"]) * float(nominal["w"]) * float(nominal["Kv"])
              * float(nominal["u_max"]) * (dp / float(nominal["rho"])) ** 0.5)
    return share * q_full / dp


def load_cases(plant_set: str, nominal: Mapping[str, float], k_spring: float
               ) -> tuple[Case, ...]:
    """The load cases of a plant set whose nominal plant parameters are ``nominal`` and
    whose spring scenario has stiffness ``k_spring`` (N/m): each friction level of
    :data:`FRICTION_FACTORS` that is not the set's own (both experiments), and each spring
    stiffness of :data:`SPRING_FACTORS` (the spring experiment; its no-load run is the
    main run), and, where the plant has the valve-leakage parameter
    (:data:`LEAKAGE_PARAMETER`), each leakage of :data:`LEAKAGE_SHARES` (both
    experiments)."""
    own = float(nominal.get("F_c", 0.0)) / REALISTIC_FRICTION["F_c"]
    out = [Case(f"friction x{f:g}", f"seal friction x{f:g} of the realistic seals "
                f"(F_c = {f * REALISTIC_FRICTION['F_c']:g} N, B = "
                f"{f * REALISTIC_FRICTION['B']:g} N s/m)", friction(f))
           for f in FRICTION_FACTORS if abs(f - own) > 1e-9]
    out += [Case(f"k_spring x{f:g}", f"spring stiffness x{f:g} ({f * k_spring / 1e3:g} N/mm)",
                 {"k_spring": f * k_spring}, experiments=("spring",))
            for f in SPRING_FACTORS]
    if LEAKAGE_PARAMETER in nominal:
        dp = float(nominal["ps"]) - float(nominal.get("p0", 0.0))
        for share in LEAKAGE_SHARES:
            c_vl = leakage(nominal, share)
            out.append(Case(f"leakage {100 * share:g} %",
                            f"valve leakage at null {100 * share:g} % of full flow "
                            f"(Kc0 = C_vl = {c_vl:.3g} m3/(s Pa), "
                            f"{6e4 * c_vl * dp:.3g} L/min at null)",
                            {LEAKAGE_PARAMETER: c_vl}))
    return tuple(out)


def sensitivity_cases(nominal: Mapping[str, float], step: float) -> tuple[Case, ...]:
    """The sensitivity cases for a nominal plant and communication step ``step`` (s):
    the sample time halved and doubled (communication step and Ts together), the sensor
    noise off and tripled (the estimator told the new level), and every parameter of the
    robust tuning set x (1 -/+ :data:`WIDE_SPREAD`). Without load."""
    out = [Case(f"Ts x{f:g}", f"sample time Ts = h = {1e3 * f * step:g} ms", step=f * step,
                experiments=("no_load",)) for f in (0.5, 2.0)]
    out += [Case(f"noise x{f:g}", f"sensor noise {1e6 * f * POSITION_NOISE:g} um rms",
                 {"x_noise": f * POSITION_NOISE}, {"est_x_noise": f * POSITION_NOISE},
                 experiments=("no_load",)) for f in (0.0, 3.0)]
    out += [Case(f"{p} x{1 + s:g}", f"{p} x{1 + s:g}", {p: (1 + s) * float(nominal[p])},
                 experiments=("no_load",))
            for p in ROBUST_PARAMETERS for s in (-WIDE_SPREAD, WIDE_SPREAD)]
    return tuple(out)


def noise_runs(presets: Any, sets: tuple[str, ...], base_spec: Any, **common: Any
               ) -> list[tuple[RunLabel, RunSpec]]:
    """``noise``: every tuned main run (default chain) with each noise seed after the
    first."""
    out = []
    for ps in sets:
        for tuning in presets.tunings(ps)[:-1]:
            for exp in EXPERIMENTS:
                for c in CONTROLLERS:
                    spec = base_spec(ps, exp, c, presets.gains(ps, c, tuning), **common)
                    for k in NOISE_SEEDS[1:]:
                        out.append((RunLabel("noise", ps, exp, c, tuning, f"noise {k}"),
                                    spec.with_(plant={"seed": k})))
    return out


#: The groups whose runs of tuned presets are repeated with every noise seed after the
#: first, as the main runs are (:func:`noise_repeats`).
NOISE_REPEATED_GROUPS: tuple[str, ...] = ("ablation", "chain", "robust")


def noise_variant(variant: str, seed: int) -> str:
    """The variant of a run repeated with sensor-noise seed ``seed``: ``<variant> noise
    <seed>`` (``noise <seed>`` for a run without a variant)."""
    return f"{variant} noise {seed}".strip()


def is_noise_repeat(label: RunLabel) -> bool:
    """Whether a run is the repeat of another with a later noise seed."""
    return any(label.variant == f"noise {k}" or label.variant.endswith(f" noise {k}")
               for k in NOISE_SEEDS[1:])


def noise_repeats(runs: Any) -> list[tuple[RunLabel, RunSpec]]:
    """``runs`` (label, spec pairs) of :data:`NOISE_REPEATED_GROUPS` on a tuned preset
    (tuning ``s<seed>``) whose position sensor adds noise, each with every noise seed of
    :data:`~.chain.NOISE_SEEDS` after the first: the same group, variant
    :func:`noise_variant`."""
    out = []
    for label, spec in runs:
        if label.group not in NOISE_REPEATED_GROUPS or label.tuning == "default":
            continue
        if not {**CHAINS[spec.chain].plant, **dict(spec.plant)}.get("x_noise"):
            continue
        for k in NOISE_SEEDS[1:]:
            out.append((label.with_(variant=noise_variant(label.variant, k)),
                        spec.with_(plant={"seed": k})))
    return out


def case_runs(group: str, presets: Any, cases: Mapping[str, tuple[Case, ...]],
              base_spec: Any, **common: Any) -> list[tuple[RunLabel, RunSpec]]:
    """``group`` runs: each law's representative preset with every case of its plant set
    (``cases[plant_set]``), in the case's experiments."""
    out = []
    for ps, set_cases in cases.items():
        for c in CONTROLLERS:
            tuning = f"s{presets.representative[ps][c]}"
            g = presets.gains(ps, c, tuning)
            for case in set_cases:
                for exp in case.experiments:
                    spec = base_spec(ps, exp, c, {**g, **case.controller}, **common)
                    spec = spec.with_(plant=dict(case.plant), step=case.step)
                    out.append((RunLabel(group, ps, exp, c, tuning, case.name), spec))
    return out


def describe(cases: Mapping[str, tuple[Case, ...]]) -> dict[str, list[dict[str, Any]]]:
    """The cases as the results manifest keeps them."""
    return {ps: [{"name": c.name, "title": c.title, "plant": dict(c.plant),
                  "controller": dict(c.controller), "step": c.step,
                  "experiments": list(c.experiments)} for c in set_cases]
            for ps, set_cases in cases.items()}
