"""The measurement chain every law sees: sensors (plant side) and estimator (controller side).

By default (:data:`DEFAULT_CHAIN`) all three laws get the same quantised, noisy position
and the same state estimator; the ideal-state chain (:data:`IDEAL_STATE`: exact position,
the plant's true velocity and acceleration, estimator 0) is an explicit, labelled
experiment, not the default.

The default chain follows the paper's rig (Section 4.1): a KEYENCE IL-300 laser
displacement sensor (measuring range 160-450 mm, i.e. :data:`SENSOR_RANGE` = 0.29 m, read
through an assumed 0-10 V full-scale output) sampled by the 12-bit A/D card PCL-818HD, so
one A/D code is 0.29 m / 2^12 = 71 um (:data:`POSITION_RESOLUTION`). The sensor's noise
is taken as :data:`POSITION_NOISE` = 10 um rms (its stated 30 um repeatability read as a
3-sigma figure; an assumption). The two pressure sensors of the rig are modelled with
:data:`PRESSURE_RESOLUTION` and :data:`PRESSURE_NOISE` (assumed 0-10 MPa transducers on the
same 12-bit card); only estimator 2 reads them.

Estimator (controller FMU, docs/controller.md): 1, the steady-state Kalman differentiator
on the measured position, told the sensor's resolution and noise, with the FMU's default
jerk spectral density. SMC and ASMC take its velocity and acceleration; the PID acts on the
same measured position with its own filtered derivative (the law reads x_meas, not the
estimate; docs/controller.md), so all three see the same signal.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

SENSOR_RANGE = 0.29          # m, IL-300 measuring range (160-450 mm)
AD_BITS = 12                 # PCL-818HD
POSITION_RESOLUTION = SENSOR_RANGE / 2 ** AD_BITS   # m per A/D code
POSITION_NOISE = 1e-5        # m rms (assumed)
PRESSURE_RANGE = 1e7         # Pa, assumed transducer full scale
PRESSURE_RESOLUTION = PRESSURE_RANGE / 2 ** AD_BITS  # Pa per code
PRESSURE_NOISE = 5e3         # Pa rms (assumed, 0.05 % of full scale)
#: The Kalman differentiator's white-jerk spectral density, m^2/s^5 (the FMU's default).
JERK_PSD = 0.01
#: Seed of the plant's sensor-noise generator in every study run (fixed: reproducible).
NOISE_SEED = 1
#: The sensor-noise seeds of the noise-seed runs: every tuned main run is repeated with
#: each seed after the first (group ``noise``), so each law's seed distribution holds
#: tuned seeds x noise seeds and each preset has a noise-seed spread.
NOISE_SEEDS: tuple[int, ...] = (NOISE_SEED, 2, 3)


@dataclass(frozen=True)
class Chain:
    """A measurement chain: plant (sensor) and controller (estimator) parameters."""

    name: str
    title: str
    plant: Mapping[str, float] = field(default_factory=dict)
    controller: Mapping[str, float] = field(default_factory=dict)


def _sensor(res: float, noise: float, estimator: int = 1) -> tuple[dict, dict]:
    plant = {"x_res": res, "x_noise": noise, "p_res": PRESSURE_RESOLUTION,
             "p_noise": PRESSURE_NOISE, "seed": NOISE_SEED}
    ctrl = {"estimator": estimator, "est_x_res": res, "est_x_noise": noise,
            "est_jerk_psd": JERK_PSD}
    return plant, ctrl


DEFAULT_CHAIN = Chain(
    "default", "71 um / 10 um rms position sensor, Kalman differentiator (estimator 1)",
    *_sensor(POSITION_RESOLUTION, POSITION_NOISE))
IDEAL_STATE = Chain(
    "ideal_state", "ideal state: exact position, true velocity and acceleration "
    "(estimator 0)",
    {"x_res": 0.0, "x_noise": 0.0, "p_res": 0.0, "p_noise": 0.0},
    {"estimator": 0})
FINE_SENSOR = Chain(
    "fine_sensor", "10 um position sensor without noise, Kalman differentiator",
    *_sensor(1e-5, 0.0))
PAPER_RESOLUTION = Chain(
    "1mm_sensor", "the paper's stated 1 mm resolution, Kalman differentiator",
    *_sensor(1e-3, 0.0))
PRESSURE_ESTIMATOR = Chain(
    "pressures", "default sensors, acceleration from the pressures (estimator 2)",
    *_sensor(POSITION_RESOLUTION, POSITION_NOISE, estimator=2))

CHAINS: dict[str, Chain] = {c.name: c for c in (DEFAULT_CHAIN, IDEAL_STATE, FINE_SENSOR,
                                                 PAPER_RESOLUTION, PRESSURE_ESTIMATOR)}


def noise_seed(chain: Chain, plant: Mapping[str, float] | None = None) -> int | None:
    """The sensor-noise seed a run on ``chain`` (with plant overrides ``plant``) uses, or
    None when its sensors add no noise (the seed then decides nothing)."""
    params = {**chain.plant, **(plant or {})}
    if not (params.get("x_noise", 0.0) or params.get("p_noise", 0.0)):
        return None
    return int(params.get("seed", NOISE_SEED))


def pressure_estimator_nominals(plant: Mapping[str, float]) -> dict[str, float]:
    """Estimator 2's nominal m, A1, A2, B (Eq. 1) from a plant parameter set."""
    return {"m_nom": float(plant["m"]), "A1_nom": float(plant["A1"]),
            "A2_nom": float(plant["A2"]), "B_nom": float(plant.get("B", 0.0))}
