"""The Python reference of the plant FMUs: physics.py's plant and sensors.py's sensors,
started from one parameter set, that the FMU tests hold the binaries against bit for bit."""

from __future__ import annotations

from plant_fmu.parameters import PlantParameters
from plant_fmu.physics import HydraulicPlant
from plant_fmu.sensors import SensorModel

__all__ = ["reference_plant"]


def reference_plant(params: PlantParameters) -> tuple[HydraulicPlant, SensorModel]:
    """(plant, sensors) of ``params``, the sensors seeded (``params.seed``) and sampled
    once at the initial state, as the FMUs are after initialisation."""
    plant = HydraulicPlant(params)
    sensors = SensorModel(params.x_res, params.x_noise, params.p_res, params.p_noise,
                          params.seed)
    sensors.sample(plant.x, plant.p1, plant.p2)
    return plant, sensors
