"""Parameters of the valve-controlled single-rod cylinder (Yang et al., Section 4.2).

Standard library only: this module is bundled into ``EhssPlant.fmu`` as
``ehss_plant_core.parameters``. All quantities are SI.

Two named sets are provided (:data:`PARAMETER_SETS`):

* ``paper`` (the default): the values printed in Section 4.2, plus documented assumptions
  where the paper gives none (``rho``, stroke and end stops, regularisation, h_max).
  The printed ``Kv`` = 1e-3 m/V with ``w`` = 0.012 m gives a valve of about 40 L/min per
  volt (about 1.3 m/s per volt on the 4.9 cm2 piston).
* ``realistic_valve``: the same cylinder with a small servo valve of 10 L/min rated flow
  at 10 V and 70 bar rated valve drop (35 bar per control edge), ``Kv`` derived by
  :func:`kv_for_rated_flow`, and a second-order spool (100 Hz, damping 0.7).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

__all__ = [
    "PARAMETER_INFO",
    "PARAMETER_SETS",
    "ParameterError",
    "PlantParameters",
    "kv_for_rated_flow",
    "null_pressures",
    "parameter_set",
]


class ParameterError(ValueError):
    """A non-physical or unknown plant parameter; ``name`` is the offending parameter."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(f"parameter '{name}': {message}")
        self.name = name


def null_pressures(ps: float, p0: float, A1: float, A2: float) -> tuple[float, float]:
    """Chamber pressures (p1, p2) in Pa of a piston at rest with a centred valve, no load.

    They satisfy the force balance A1 p1 = A2 p2 (Eq. 1 with F_L = 0) and the steady flow
    ratio q2/q1 = A2/A1 of Eq. (6) with the orifice law of Eq. (2) for a small positive
    spool opening: (ps - p1) = (A1/A2)^2 (p2 - p0). With p0 = 0 this gives
    p1 = ps eps^3/(1 + eps^3), p2 = ps eps^2/(1 + eps^3), eps = A2/A1 (Eq. 6).
    """
    eps = A2 / A1
    p2 = p0 + (ps - p0) * eps * eps / (1.0 + eps**3)
    p1 = eps * p2
    return p1, p2


def kv_for_rated_flow(q_rated: float, u_rated: float, dp_rated: float, Cd: float,
                      w: float, rho: float) -> float:
    """Valve gain Kv (m/V) of Eq. (3) for a valve of rated flow ``q_rated`` (m3/s).

    The rated flow is the flow at command ``u_rated`` (V) with total valve pressure drop
    ``dp_rated`` (Pa), split equally over the two control edges, through Eq. (2):
    q_rated = Cd w (Kv u_rated) sqrt(2 (dp_rated/2) / rho).
    """
    return q_rated / (u_rated * Cd * w * math.sqrt(dp_rated / rho))


_P1_0, _P2_0 = null_pressures(4.0e6, 0.0, 4.9e-4, 2.9e-4)


@dataclass(frozen=True)
class PlantParameters:
    """Every parameter of the ``EhssPlant`` FMU, with the ``paper`` set as defaults.

    Names, units and meanings are the contract in ``shared/INTERFACES.md``; parameters
    marked "addition" extend it (documented in docs/plant.md).
    """

    # --- cylinder and load, Eq. (1) -----------------------------------------------------
    m: float = 4.0            #: moving mass, kg
    A1: float = 4.9e-4        #: piston area, cap side (chamber 1), m2
    A2: float = 2.9e-4        #: annulus area, rod side (chamber 2), m2
    B: float = 0.0            #: viscous damping B_t, N s/m (paper neglects it)
    k: float = 0.0            #: elastic coefficient k, N/m (paper: k = 0)
    F_c: float = 0.0          #: Coulomb friction level, N (not in the paper)
    v_c: float = 1.0e-3       #: addition: Coulomb smoothing velocity, m/s (tanh(v/v_c))
    # --- supply and fluid, Eqs. (2) and (5) ---------------------------------------------
    ps: float = 4.0e6         #: supply pressure, Pa
    p0: float = 0.0           #: tank pressure, Pa; also the cavitation floor
    beta_e: float = 8.0e8     #: effective bulk modulus, Pa
    rho: float = 850.0        #: oil density, kg/m3 (assumed: not given by the paper)
    Ci: float = 5.0e-13       #: internal leakage coefficient (the paper's C_l), m3/(s Pa)
    Ce: float = 0.0           #: external leakage coefficient, m3/(s Pa)
    V10: float = 4.5e-5       #: chamber 1 volume at x = 0, m3 (V1 = V10 + A1 x)
    V20: float = 4.5e-5       #: chamber 2 volume at x = 0, m3 (V2 = V20 - A2 x)
    dp_lam: float = 1.0e4     #: laminar transition pressure drop of the orifices, Pa
    # --- valve, Eqs. (2)-(3) --------------------------------------------------------------
    Cd: float = 0.8           #: discharge coefficient, -
    w: float = 0.012          #: area gradient of the spool, m
    Kv: float = 1.0e-3        #: spool gain x_v = Kv u, m/V (Eq. 3)
    u_max: float = 10.0       #: valve command saturation, V
    xv_max: float = 0.0       #: addition: spool stroke limit, m (0 means Kv * u_max)
    omega_v: float = 0.0      #: spool natural frequency, rad/s (0: static valve, Eq. 3)
    zeta_v: float = 0.7       #: spool damping ratio, -
    # --- stroke and end stops ------------------------------------------------------------
    x_min: float = 0.0        #: retracted end stop, m (the paper's origin)
    x_max: float = 0.1        #: extended end stop, m (assumed 100 mm stroke)
    k_stop: float = 1.0e7     #: addition: end-stop contact stiffness, N/m
    c_stop: float = 1.0e4     #: addition: end-stop contact damping, N s/m
    # --- tension-spring disturbance of Section 4.2 ---------------------------------------
    k_spring: float = 0.0     #: spring stiffness, N/m (0: no spring)
    x_spring0: float = 0.0    #: piston position at which the spring is unstretched, m
    F_spring0: float = 0.0    #: spring preload, N
    t_spring_on: float = 0.0  #: time the spring starts to act, s
    t_spring_off: float = 1.0e9  #: time the spring stops acting, s
    # --- sensors --------------------------------------------------------------------------
    x_res: float = 0.0        #: position sensor resolution, m (0: ideal)
    x_noise: float = 0.0      #: position noise standard deviation, m (0: none)
    p_res: float = 0.0        #: pressure sensor resolution, Pa (0: ideal)
    p_noise: float = 0.0      #: pressure noise standard deviation, Pa (0: none)
    seed: int = 1             #: seed of the sensor noise generator
    # --- initial state and integration ---------------------------------------------------
    x0: float = 0.035         #: initial position, m (the sinusoid's mean, 35 mm)
    v0: float = 0.0           #: initial velocity, m/s
    p1_0: float = _P1_0       #: initial chamber 1 pressure, Pa (null_pressures)
    p2_0: float = _P2_0       #: initial chamber 2 pressure, Pa (null_pressures)
    h_max: float = 5.0e-4     #: largest RK4 substep, s (two substeps per 1 ms step)

    # -------------------------------------------------------------------------------------
    def spool_limit(self) -> float:
        """Effective spool stroke limit, m: ``xv_max`` or, when it is 0, ``Kv * u_max``."""
        return self.xv_max if self.xv_max > 0.0 else self.Kv * self.u_max

    def validate(self) -> PlantParameters:
        """Check that the set is physical; raise :class:`ParameterError` naming the cause.

        Returns ``self`` so that ``PlantParameters(...).validate()`` can be chained.
        """
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "seed":
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ParameterError("seed", f"expected an integer, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f.name, f"expected a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f.name, f"must be finite, got {value!r}")
        for name in ("m", "A1", "A2", "beta_e", "rho", "V10", "V20", "Cd", "w", "Kv",
                     "u_max", "v_c", "k_stop", "h_max"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, f"must be > 0, got {getattr(self, name)!r}")
        for name in ("B", "k", "F_c", "Ci", "Ce", "dp_lam", "xv_max", "omega_v", "c_stop",
                     "k_spring", "x_res", "x_noise", "p_res", "p_noise"):
            if getattr(self, name) < 0.0:
                raise ParameterError(name, f"must be >= 0, got {getattr(self, name)!r}")
        if self.omega_v > 0.0 and self.zeta_v <= 0.0:
            raise ParameterError("zeta_v", f"must be > 0 when omega_v > 0, got {self.zeta_v!r}")
        if self.ps <= self.p0:
            raise ParameterError("ps", f"must exceed p0 = {self.p0!r}, got {self.ps!r}")
        if self.x_max <= self.x_min:
            raise ParameterError("x_max", f"must exceed x_min = {self.x_min!r}, "
                                          f"got {self.x_max!r}")
        if not self.x_min <= self.x0 <= self.x_max:
            raise ParameterError("x0", f"must lie in the stroke [{self.x_min!r}, "
                                       f"{self.x_max!r}], got {self.x0!r}")
        if self.V10 + self.A1 * self.x_min <= 0.0:
            raise ParameterError("V10", "chamber 1 volume V10 + A1 x_min must be > 0, got "
                                        f"{self.V10 + self.A1 * self.x_min!r} m3")
        if self.V20 - self.A2 * self.x_max <= 0.0:
            raise ParameterError("V20", "chamber 2 volume V20 - A2 x_max must be > 0 inside "
                                        f"the stroke, got {self.V20 - self.A2 * self.x_max!r} m3")
        for name in ("p1_0", "p2_0"):
            if getattr(self, name) < self.p0:
                raise ParameterError(name, f"must be >= p0 = {self.p0!r} (cavitation floor), "
                                           f"got {getattr(self, name)!r}")
        if self.t_spring_off < self.t_spring_on:
            raise ParameterError("t_spring_off", f"must be >= t_spring_on = "
                                                 f"{self.t_spring_on!r}, got {self.t_spring_off!r}")
        return self

    def with_changes(self, **changes: Any) -> PlantParameters:
        """A validated copy with ``changes`` applied; unknown names raise ParameterError."""
        known = {f.name for f in fields(self)}
        for name in changes:
            if name not in known:
                raise ParameterError(name, "unknown plant parameter")
        return replace(self, **changes).validate()

    def as_dict(self) -> dict[str, float | int]:
        """All parameters as a plain ``{name: value}`` dict (field order)."""
        return asdict(self)


_REALISTIC_KV = kv_for_rated_flow(q_rated=10.0 / 60000.0, u_rated=10.0, dp_rated=7.0e6,
                                  Cd=0.8, w=0.012, rho=850.0)

#: The named parameter sets scenarios choose from (``paper`` is the default).
PARAMETER_SETS: dict[str, PlantParameters] = {
    "paper": PlantParameters(),
    "realistic_valve": PlantParameters(Kv=_REALISTIC_KV, omega_v=2.0 * math.pi * 100.0,
                                       zeta_v=0.7),
}


def parameter_set(name: str) -> PlantParameters:
    """The named parameter set ``name`` (see :data:`PARAMETER_SETS`)."""
    try:
        return PARAMETER_SETS[name]
    except KeyError:
        raise ParameterError("parameter_set", f"unknown set {name!r}, expected one of "
                                              f"{sorted(PARAMETER_SETS)}") from None


#: Unit and one-line description of every parameter (modelDescription.xml uses these).
PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "m": ("kg", "moving mass (Eq. 1)"),
    "A1": ("m2", "cap-side piston area, chamber 1"),
    "A2": ("m2", "rod-side annulus area, chamber 2"),
    "B": ("N.s/m", "viscous damping coefficient B_t (Eq. 1)"),
    "k": ("N/m", "elastic coefficient k (Eq. 1)"),
    "F_c": ("N", "Coulomb friction level, smoothed as F_c tanh(v/v_c)"),
    "v_c": ("m/s", "velocity scale of the smoothed Coulomb friction"),
    "ps": ("Pa", "supply pressure"),
    "p0": ("Pa", "tank pressure and cavitation floor"),
    "beta_e": ("Pa", "effective bulk modulus (Eq. 5)"),
    "rho": ("kg/m3", "oil density (Eq. 2), assumed"),
    "Ci": ("m3/(s.Pa)", "internal leakage coefficient, the paper's C_l (Eq. 5)"),
    "Ce": ("m3/(s.Pa)", "external leakage coefficient (Eq. 5)"),
    "V10": ("m3", "chamber 1 volume at x = 0: V1 = V10 + A1 x"),
    "V20": ("m3", "chamber 2 volume at x = 0: V2 = V20 - A2 x"),
    "dp_lam": ("Pa", "orifice laminar transition pressure drop (0: pure square-root law)"),
    "Cd": ("1", "discharge coefficient (Eq. 2)"),
    "w": ("m", "spool area gradient (Eq. 2)"),
    "Kv": ("m/V", "spool gain x_v = Kv u (Eq. 3)"),
    "u_max": ("V", "valve command saturation"),
    "xv_max": ("m", "spool stroke limit (0: Kv u_max)"),
    "omega_v": ("rad/s", "spool natural frequency (0: static valve of Eq. 3)"),
    "zeta_v": ("1", "spool damping ratio"),
    "x_min": ("m", "retracted end stop"),
    "x_max": ("m", "extended end stop"),
    "k_stop": ("N/m", "end-stop contact stiffness"),
    "c_stop": ("N.s/m", "end-stop contact damping"),
    "k_spring": ("N/m", "stiffness of the tension-spring disturbance"),
    "x_spring0": ("m", "piston position at which the spring is unstretched"),
    "F_spring0": ("N", "spring preload"),
    "t_spring_on": ("s", "time the spring starts to act"),
    "t_spring_off": ("s", "time the spring stops acting"),
    "x_res": ("m", "position sensor resolution (0: ideal)"),
    "x_noise": ("m", "position sensor noise standard deviation (0: none)"),
    "p_res": ("Pa", "pressure sensor resolution (0: ideal)"),
    "p_noise": ("Pa", "pressure sensor noise standard deviation (0: none)"),
    "seed": ("1", "seed of the sensor noise generator"),
    "x0": ("m", "initial piston position"),
    "v0": ("m/s", "initial piston velocity"),
    "p1_0": ("Pa", "initial chamber 1 pressure"),
    "p2_0": ("Pa", "initial chamber 2 pressure"),
    "h_max": ("s", "largest internal RK4 substep"),
}
