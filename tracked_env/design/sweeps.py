"""Parameter sweeps: one vehicle parameter varied at a time (paper Fig 12), SI units."""

from __future__ import annotations

from tracked_env.physics.params import Soil, Vehicle
from tracked_env.physics.solver import GeneralTheory, TurnBatch, solve_turns


def parameter_sweep(
    vehicle: Vehicle, soil: Soil, field: str, values, speed: float, radii, *, lateral=GeneralTheory()
) -> list[tuple[Vehicle, TurnBatch]]:
    """Vary one ``Vehicle`` field (e.g. ``"track_length_m"``) over ``values`` at CG speed
    ``speed`` [m/s]: a list of (modified vehicle, ``TurnBatch`` over ``radii`` [m])."""
    variants = [vehicle.replace(**{field: value}) for value in values]
    return [(v, solve_turns(v, soil, speed, radii, lateral=lateral)) for v in variants]
