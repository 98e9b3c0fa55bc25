"""tracked-env: skid-steered tracked vehicles on soft soil (SI units).

Public API: the parameter records, the vehicle/soil catalogue, the
steady-state turn solver (docs/model.md §§2-5, slopes and acceleration §9), and two
design tools on it: the straight-running slope limits (``slope_limits``) and the go
probability under soil uncertainty (``go_probability``); and soils fitted to measured shear and
plate-sinkage tests (``fit_soil``, docs/soil_fitting.md). Importing the package registers the
Gymnasium environments of ``tracked_env.registration.ENVS`` (``TrackedSoftSoil-v0`` and
``-v1``, ``TrackedTerrain-v0``, and TrackedTerrain-v1's levels ``TrackedTerrainEasy-v1``,
``TrackedTerrainMedium-v1`` and ``TrackedTerrainHard-v1``) when Gymnasium is installed; the
physics itself never imports Gymnasium.
"""

from tracked_env.design.limits import SlopeLimits, slope_limits
from tracked_env.design.uncertainty import GoProbability, go_probability
from tracked_env.physics.catalogue import load_soil, load_vehicle, soil_names, vehicle_names
from tracked_env.physics.params import Soil, Vehicle
from tracked_env.physics.soil_fit import SoilFit, fit_soil
from tracked_env.physics.solver import (
    DEFAULT_QUADRATURE,
    FINE_QUADRATURE,
    OUTPUT_KEYS,
    REASONS,
    ConstantMuT,
    GeneralTheory,
    Quadrature,
    TurnBatch,
    TurnResult,
    WongEmpirical,
    solve_turn,
    solve_turns,
)

__version__ = "0.1.0"

__all__ = [
    "Vehicle",
    "Soil",
    "load_vehicle",
    "load_soil",
    "vehicle_names",
    "soil_names",
    "solve_turn",
    "solve_turns",
    "TurnResult",
    "TurnBatch",
    "OUTPUT_KEYS",
    "REASONS",
    "GeneralTheory",
    "ConstantMuT",
    "WongEmpirical",
    "Quadrature",
    "DEFAULT_QUADRATURE",
    "FINE_QUADRATURE",
    "slope_limits",
    "SlopeLimits",
    "go_probability",
    "GoProbability",
    "fit_soil",
    "SoilFit",
    "__version__",
]

# Gymnasium registration from the one table (idempotent; the env modules are imported only
# by gymnasium.make)
try:
    import gymnasium as _gym
except ImportError:  # the physics works without Gymnasium
    _gym = None
if _gym is not None:
    from tracked_env.registration import register as _register

    _register(_gym)
