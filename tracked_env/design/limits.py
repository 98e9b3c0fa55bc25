"""Slope and acceleration limits of a vehicle on a soil (docs/model.md §9).

:func:`slope_limits` finds, running straight at one speed, the steepest grade it climbs
and descends, the steepest side slope it holds and the hardest acceleration and braking
it manages, each with the failure reason just past the limit. Every other input stays
at level ground and constant speed; each limit is a bisection on the solver's verdict
over multiples of a step (0.1 deg for angles, 0.01 m/s^2 for accelerations), so the
limit reported is traversable and one step more is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracked_env.physics.params import Soil, Vehicle
from tracked_env.physics.solver import solve_turn

ANGLE_STEP_DEG = 0.1
"""Resolution [deg] of the grade and side-slope limits."""
ACCEL_STEP_M_S2 = 0.01
"""Resolution [m/s^2] of the acceleration and braking limits."""
MAX_ANGLE_DEG = 89.9
"""Largest grade or side slope [deg] searched (the loads of §9 need |angle| < 90 deg)."""
MAX_ACCEL_M_S2 = 1000.0
"""Largest acceleration or braking deceleration [m/s^2] searched (about 100 g)."""

LIMIT_KEYS = (
    "max_grade_up_deg",
    "up_reason",
    "max_grade_down_deg",
    "down_reason",
    "max_side_slope_deg",
    "side_reason",
    "max_acceleration_m_s2",
    "accel_reason",
    "max_braking_m_s2",
    "braking_reason",
)
"""Keys of :meth:`SlopeLimits.to_dict` and of ``tracked-env limits --json``."""


@dataclass(frozen=True)
class SlopeLimits:
    """Straight-running limits at ``speed_m_s`` (docs/model.md §9).

    Attributes:
        vehicle, soil: names of the records.
        speed_m_s: CG speed [m/s] of the straight run.
        max_grade_up_deg: steepest grade climbed (nose up) [deg].
        max_grade_down_deg: steepest grade descended (nose down), as a positive angle [deg].
        max_side_slope_deg: steepest side slope held [deg], the worse of the two sides
            (equal when the vehicle is symmetric); ``side_slope_sign`` says which:
            +1 left side up (right track lower), -1 right side up.
        max_acceleration_m_s2: hardest acceleration [m/s^2].
        max_braking_m_s2: hardest braking, as a positive deceleration [m/s^2].
        up_reason, down_reason, side_reason, accel_reason, braking_reason: the verdict
            one step past each limit (a ``REASONS`` entry), or None when the search bound
            (``MAX_ANGLE_DEG``, ``MAX_ACCEL_M_S2``) is still traversable (the limit then
            is that bound).

    When the vehicle cannot run straight on level ground at that speed, every limit is
    None and every reason is the level-ground verdict.
    """

    vehicle: str
    soil: str
    speed_m_s: float
    max_grade_up_deg: float | None
    up_reason: str | None
    max_grade_down_deg: float | None
    down_reason: str | None
    max_side_slope_deg: float | None
    side_reason: str | None
    side_slope_sign: int
    max_acceleration_m_s2: float | None
    accel_reason: str | None
    max_braking_m_s2: float | None
    braking_reason: str | None

    def to_dict(self) -> dict:
        """The JSON form: exactly the keys of ``LIMIT_KEYS`` (SI units, degrees in *_deg)."""
        return {key: getattr(self, key) for key in LIMIT_KEYS}


def _largest_traversable(verdict, step: float, top: float) -> tuple[float, str | None]:
    """Largest k step <= top with ``verdict(k step)`` None (traversable), by bisection on k.

    ``verdict(0)`` must be None. Returns (k step, verdict one step beyond, or None when
    ``top`` itself is traversable). Assumes a single crossing, as the §9 rules give on
    straight running.
    """
    lo, hi = 0, int(math.floor(top / step + 1e-9))
    if verdict(hi * step) is None:
        return round(hi * step, 10), None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if verdict(mid * step) is None:
            lo = mid
        else:
            hi = mid
    return round(lo * step, 10), verdict(hi * step)


def slope_limits(vehicle: Vehicle, soil: Soil, speed: float = 1.0) -> SlopeLimits:
    """The straight-running limits of ``vehicle`` on ``soil`` at CG speed ``speed`` [m/s].

    Each quantity is varied alone (grade, side slope, acceleration; the others 0) and
    bisected on the verdict of :func:`tracked_env.solve_turn` (radius inf) to
    ``ANGLE_STEP_DEG`` or ``ACCEL_STEP_M_S2``. Raises ``ValueError`` naming a bad argument.
    """

    def verdict(**inputs) -> str | None:
        return solve_turn(vehicle, soil, speed, math.inf, **inputs).reason

    level = verdict()  # solve_turn's own checks name a bad vehicle, soil or speed
    speed = float(speed)
    if level is not None:
        return SlopeLimits(
            vehicle.name, soil.name, speed, None, level, None, level, None, level, 1, None, level, None, level
        )

    def angle(key: str, sign: float):
        return _largest_traversable(
            lambda deg: verdict(**{key: sign * math.radians(deg)}), ANGLE_STEP_DEG, MAX_ANGLE_DEG
        )

    def accel(sign: float):
        return _largest_traversable(lambda a: verdict(acceleration=sign * a), ACCEL_STEP_M_S2, MAX_ACCEL_M_S2)

    up, up_reason = angle("grade", +1.0)
    down, down_reason = angle("grade", -1.0)
    sides = {sign: angle("side_slope", float(sign)) for sign in (+1, -1)}
    side_sign = min(sides, key=lambda sign: sides[sign][0])  # the worse side; +1 on a tie
    side, side_reason = sides[side_sign]
    forward, accel_reason = accel(+1.0)
    braking, braking_reason = accel(-1.0)
    return SlopeLimits(
        vehicle.name,
        soil.name,
        speed,
        up,
        up_reason,
        down,
        down_reason,
        side,
        side_reason,
        side_sign,
        forward,
        accel_reason,
        braking,
        braking_reason,
    )
