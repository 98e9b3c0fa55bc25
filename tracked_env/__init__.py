"""tracked-env: skid-steered tracked vehicles on soft soil (SI units).

Public API: the parameter records and the vehicle/soil catalogue.
"""

from tracked_env.catalogue import load_soil, load_vehicle, soil_names, vehicle_names
from tracked_env.params import Soil, Vehicle

__all__ = ["Vehicle", "Soil", "load_vehicle", "load_soil", "vehicle_names", "soil_names"]
