"""The search space of every control law: one table the study and ``ehss tune`` read.

The laws themselves come from the controller's registry (``controller_fmu/variables.toml``,
``algorithm`` items; :data:`orchestration.scenario.CONTROLLER_ALGORITHMS`). For each of
them :data:`SEARCH_SPACES` holds a :class:`SearchSpace`: the coordinates searched (each
with its range, unit and what ending on either bound means), the gains "the law's gains x k"
scales (the tuning's gain check, the controller-gain margin), and the maps between the
coordinates and the FMU's parameters. A new law of the registry needs its entry here to be
tuned or studied (docs/controller.md, "Adding a control law"); :func:`search_space` names
the missing entry.

Each law is searched in a few *dimensionless or physical* coordinates that map to its FMU
gains through the valve's speed per volt K_x (m/s/V, the linearised figure of
:func:`orchestration.apps.study.define.plants.speed_per_volt`) and the nominal model coefficients
of Eq. (12), so that one set of bounds fits either plant set:

- PID: crossover omega_c (rad/s), integral corner omega_i (rad/s), derivative time tau_d
  (s): Kp = omega_c / K_x, Ki = Kp omega_i, Kd = Kp tau_d; velocity feed-forward share
  kappa_ff (-): Kff = kappa_ff / K_x (kappa_ff = 1 commands the valve the linearised
  speed dx_ref needs); derivative filter time tau_f (s): Tf = tau_f.
- SMC: sliding-surface natural frequency lambda (rad/s) and damping zeta:
  c1 = lambda^2, c2 = 2 zeta lambda (the poles of Eq. 13 on the sliding surface);
  reaching rate r (1/s): k_s = r beta_nom (Eq. 15 gives
  ds/dt = -(k_s / beta) s); switching gain as a piston speed eta_v (m/s): eta = eta_v / K_x;
  boundary layer sigma (m/s^2, Eq. 28).
- ASMC: the same five, plus one adaptation factor g (-) on the controller FMU's
  documented default gains of Eq. (22), each scaled by the ratio of this plant's nominal
  coefficient to the printed plant's: gamma_i = g gamma_i,default phi_i,nom /
  phi_i,nom(paper) (phi1,nom = 0 keeps gamma1 = 0, the paper's choice). Since
  d(phi_i)/dt = -gamma_i s x_i and s, x_i scale with the trajectory, this keeps the
  estimates' relative rate of change when the valve changes.

Feed-forward: each law searches its own reference feed-forward. The sliding laws have the
model-based equivalent control of Eq. (15), which feeds the reference's derivatives
forward through the nominal model; the PID searches its velocity feed-forward Kff and its
derivative filter Tf with its three gains, so that no law's feed-forward or filter is fixed
by hand while another's is designed with it.

Budget per dimension: every law is searched with :data:`POPULATION_PER_COORDINATE`
candidates per coordinate in each generation (:func:`population`; PID and SMC 5
coordinates: 20, ASMC 6: 24) and the same number of generations, so the search effort per
dimension is equal across laws.

The ranges are wide and physical: a frequency reaches the sampling's Nyquist limit
pi / Ts = 3142 rad/s, the other ends mean "this action is off" (tau_d -> no derivative,
omega_i -> no integral, eta_v -> no switching, g -> no adaptation, sigma -> a linear law
or the sign function), so a coordinate that ends on a bound is a finding, which the
tuning record and the report state (:func:`at_bound`, :attr:`Coordinate.low_means`,
:attr:`Coordinate.high_means`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from orchestration.errors import UserInputError
from orchestration.scenario import CONTROLLER_ALGORITHMS

#: Piston speed per volt of the printed valve, Cd w Kv sqrt(ps / rho) / A1 with the
#: Section 4.2 values and rho = 850 kg/m3 (m/s/V).
PAPER_VEL_PER_VOLT = 0.8 * 0.012 * 1e-3 * math.sqrt(4e6 / 850.0) / 4.9e-4

#: pi / Ts at the study's 1 kHz sampling: the top of every frequency range, rad/s.
NYQUIST = math.pi / 1e-3

#: A coordinate counts as on a bound within this share of its log range.
BOUND_TOLERANCE = 0.01

#: Differential evolution's population per searched coordinate (the equal budget per
#: dimension): population = this x the number of the law's coordinates.
POPULATION_PER_COORDINATE = 4


@dataclass(frozen=True)
class Coordinate:
    """One searched coordinate, searched on a log scale between ``low`` and ``high``
    (in ``unit``); ``low_means`` / ``high_means``: what a tuned value on that bound says."""

    name: str
    low: float
    high: float
    unit: str
    low_means: str = ""
    high_means: str = ""

    def finding(self, side: str) -> str:
        """What ending on bound ``side`` (``"low"``/``"high"``) means."""
        return self.low_means if side == "low" else self.high_means


@dataclass(frozen=True)
class Scales:
    """What maps search coordinates to gains (SI).

    ``vel_per_volt``: K_x, m/s/V; ``nominal``: phi1..phi4 nominal (Eq. 12).
    """

    vel_per_volt: float
    nominal: tuple[float, float, float, float]


Gains = dict[str, float]


@dataclass(frozen=True)
class SearchSpace:
    """A law's search: its coordinates, the gains the gain check scales, and the maps
    coordinates -> FMU parameters (``to_gains``) and back (``from_gains``; the inverse on
    the searched gains)."""

    law: str
    coordinates: tuple[Coordinate, ...]
    gain_names: tuple[str, ...]
    to_gains: Callable[[Mapping[str, float], Scales], Gains]
    from_gains: Callable[[Mapping[str, float], Scales], Gains]


#: The paper's adaptation gains gamma1 ... gamma4 (Section 4.2), in its own units; the
#: study's laws use the SI gains of :func:`reference_gammas` instead (docs/controller.md,
#: "How the default gains were chosen").
PAPER_GAMMAS: tuple[float, float, float, float] = (0.0, 2e-6, 5e-7, 1e-11)


def reference_gammas(nominal: tuple[float, float, float, float]) -> tuple[float, ...]:
    """gamma_i for g = 1: the FMU defaults scaled by phi_i,nom / phi_i,nom(paper)."""
    from controller_fmu.controller import ControllerConfig
    from controller_fmu.nominal import nominal_model_parameters

    cfg = ControllerConfig()
    paper = nominal_model_parameters().as_tuple()
    defaults = (cfg.gamma1, cfg.gamma2, cfg.gamma3, cfg.gamma4)
    return tuple(d * (n / p if p != 0 else 0.0)
                 for d, n, p in zip(defaults, nominal, paper, strict=True))


def _pid_gains(coords: Mapping[str, float], scales: Scales) -> Gains:
    kp = coords["omega_c"] / scales.vel_per_volt
    return {"Kp": kp, "Ki": kp * coords["omega_i"], "Kd": kp * coords["tau_d"],
            "Kff": coords["kappa_ff"] / scales.vel_per_volt, "Tf": coords["tau_f"]}


def _pid_coords(gains: Mapping[str, float], scales: Scales) -> Gains:
    kp = gains["Kp"]
    return {"omega_c": kp * scales.vel_per_volt, "omega_i": gains["Ki"] / kp,
            "tau_d": gains["Kd"] / kp, "kappa_ff": gains["Kff"] * scales.vel_per_volt,
            "tau_f": gains["Tf"]}


def _smc_gains(coords: Mapping[str, float], scales: Scales) -> Gains:
    lam = coords["lambda"]
    return {"c1": lam * lam, "c2": 2.0 * coords["zeta"] * lam,
            "k_s": coords["r"] * scales.nominal[3],
            "eta": coords["eta_v"] / scales.vel_per_volt, "sigma": coords["sigma"]}


def _smc_coords(gains: Mapping[str, float], scales: Scales) -> Gains:
    lam = math.sqrt(gains["c1"])
    return {"lambda": lam, "zeta": gains["c2"] / (2.0 * lam),
            "r": gains["k_s"] / scales.nominal[3],
            "eta_v": gains["eta"] * scales.vel_per_volt, "sigma": gains["sigma"]}


def _asmc_gains(coords: Mapping[str, float], scales: Scales) -> Gains:
    out = _smc_gains(coords, scales)
    for i, ref in enumerate(reference_gammas(scales.nominal)):
        out[f"gamma{i + 1}"] = coords["g"] * ref
    return out


def _asmc_coords(gains: Mapping[str, float], scales: Scales) -> Gains:
    """gamma1, gamma3, gamma4 are implied by g, so a hand-chosen point maps to the
    searched point with its gamma2."""
    return {**_smc_coords(gains, scales),
            "g": gains["gamma2"] / reference_gammas(scales.nominal)[1]}


_SLIDING = (
    Coordinate("lambda", 1.0, NYQUIST, "rad/s",
               "the slowest sliding surface of the range is best",
               "the sliding surface reaches the sampling's Nyquist limit"),
    Coordinate("zeta", 0.05, 5.0, "-",
               "the least damped sliding surface of the range is best",
               "the most damped sliding surface of the range is best"),
    Coordinate("r", 1e-2, 1e5, "1/s", "no proportional reaching term helps",
               "the fastest reaching rate of the range is best"),
    Coordinate("eta_v", 1e-8, 0.1, "m/s", "no switching term helps",
               "the largest switching gain of the range is best"),
    Coordinate("sigma", 1e-3, 1e6, "m/s^2",
               "the thinnest boundary layer (close to the sign function) is best",
               "the boundary layer covers every s reached: a linear law is best"),
)

#: Every law's search space, by the registry's law name.
SEARCH_SPACES: dict[str, SearchSpace] = {s.law: s for s in (
    SearchSpace("pid", (
        Coordinate("omega_c", 0.3, NYQUIST, "rad/s", "the slowest loop of the range is best",
                   "the crossover reaches the sampling's Nyquist limit"),
        Coordinate("omega_i", 3e-3, NYQUIST, "rad/s", "no integral action helps",
                   "the integral is as fast as the range allows"),
        Coordinate("tau_d", 1e-6, 0.1, "s", "no derivative action helps",
                   "the derivative time is as long as the range allows"),
        Coordinate("kappa_ff", 1e-3, 3.0, "-", "no velocity feed-forward helps",
                   "the strongest velocity feed-forward of the range is best"),
        Coordinate("tau_f", 1e-5, 0.1, "s",
                   "an unfiltered derivative (Tf far below Ts) is best",
                   "the heaviest derivative filter of the range is best"),
    ), ("Kp", "Ki", "Kd"), _pid_gains, _pid_coords),
    SearchSpace("smc", _SLIDING, ("c1", "c2", "k_s", "eta"), _smc_gains, _smc_coords),
    SearchSpace("asmc", _SLIDING + (
        Coordinate("g", 1e-5, 1e5, "-", "no adaptation helps (the ASMC acts as the SMC)",
                   "the fastest adaptation of the range is best"),
    ), ("c1", "c2", "k_s", "eta", "gamma1", "gamma2", "gamma3", "gamma4"),
        _asmc_gains, _asmc_coords),
)}

_unknown = sorted(set(SEARCH_SPACES) - set(CONTROLLER_ALGORITHMS))
if _unknown:  # a space for a law the registry does not have: a table out of step
    raise ImportError(f"search spaces for laws not in the controller registry: {_unknown}")


def search_space(law: str) -> SearchSpace:
    """The search space of the registry's law ``law``; a UserInputError for a name the
    registry does not know, or a registered law without an entry in :data:`SEARCH_SPACES`."""
    if law not in CONTROLLER_ALGORITHMS:
        raise UserInputError(f"controller {law!r}: expected a law of the controller registry "
                             f"({', '.join(CONTROLLER_ALGORITHMS)})")
    try:
        return SEARCH_SPACES[law]
    except KeyError:
        raise UserInputError(
            f"controller {law!r}: the law has no search space; add its entry to "
            "SEARCH_SPACES in orchestration/apps/study/define/spaces.py") from None


def at_bound(coordinate: Coordinate, value: float) -> str | None:
    """``"low"``/``"high"`` when ``value`` is within :data:`BOUND_TOLERANCE` of the log
    range from that bound, else None."""
    span = math.log(coordinate.high / coordinate.low)
    if math.log(value / coordinate.low) <= BOUND_TOLERANCE * span:
        return "low"
    if math.log(coordinate.high / value) <= BOUND_TOLERANCE * span:
        return "high"
    return None


def coordinate_record(law: str, coords: Mapping[str, float]) -> dict[str, dict]:
    """Every coordinate's value beside its search range, unit and bound contact."""
    out = {}
    for c in search_space(law).coordinates:
        v = float(coords[c.name])
        side = at_bound(c, v)
        out[c.name] = {"value": v, "low": c.low, "high": c.high, "unit": c.unit,
                       "at_bound": side, "finding": c.finding(side) if side else None}
    return out


def gains_from_coordinates(law: str, coords: Mapping[str, float], scales: Scales) -> Gains:
    """The FMU parameters (``Kp``, ``c1``, ``gamma2`` ...) for one point of the search."""
    return search_space(law).to_gains(coords, scales)


def coordinates_from_gains(law: str, gains: Mapping[str, float], scales: Scales) -> Gains:
    """Inverse of :func:`gains_from_coordinates` on the searched gains."""
    return search_space(law).from_gains(gains, scales)


def default_start(law: str) -> Gains:
    """Search coordinates of the controller FMU's documented default gains.

    The defaults were chosen for the printed (``paper``) valve, so they are mapped with the
    paper set's scales: the same coordinates then scale to any other valve.
    """
    from controller_fmu.controller import ControllerConfig
    from controller_fmu.nominal import nominal_model_parameters

    cfg = ControllerConfig()
    paper = Scales(vel_per_volt=PAPER_VEL_PER_VOLT, nominal=nominal_model_parameters().as_tuple())
    space = search_space(law)
    tuned = space.to_gains({c.name: 1.0 for c in space.coordinates}, paper)
    return space.from_gains({n: getattr(cfg, n) for n in tuned}, paper)


def population(law: str, per_coordinate: int = POPULATION_PER_COORDINATE) -> int:
    """Differential evolution's population for ``law``: ``per_coordinate`` x the number of
    its searched coordinates (the equal budget per dimension)."""
    return per_coordinate * len(search_space(law).coordinates)


def scale_gains(law: str, gains: Mapping[str, float], factor: float) -> Gains:
    """``gains`` with every gain the law's gain check scales (that it holds) x ``factor``."""
    names = search_space(law).gain_names
    return {k: (v * factor if k in names else v) for k, v in gains.items()}
