"""The env's observation: entry names and bounds, per-track measurements, the vector itself.

Entries (scaled, each clipped to its bounds; see docs/environment.md for the table):
``OBS_NAMES`` in order, then ``SOIL_OBS_NAMES`` with ``observe_soil=True``, then
``HEADROOM_OBS_NAMES`` with ``observe_headroom=True`` (v1's default). Measurement noise
(``noise_std`` > 0) is added to the entries ``NOISY`` before clipping.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from tracked_env.physics.kinematics import hypot
from tracked_env.physics.params import G
from tracked_env.physics.solver import solve_turn

OBS_NAMES = (
    "goal_distance",
    "goal_bearing_sin",
    "goal_bearing_cos",
    "speed",
    "curvature",
    "thrust_fraction_left",
    "thrust_fraction_right",
    "slip_left",
    "slip_right",
    "mu_t",
    "margin",
    "time_left",
)
"""Observation entries in order; ``observe_soil=True`` appends ``SOIL_OBS_NAMES``."""

SOIL_OBS_NAMES = ("soil_cohesion", "soil_friction_angle", "soil_shear_modulus", "soil_mu_r")

OBS_LOW = (0.0, -1.0, -1.0, 0.0, -1.0, -2.0, -2.0, -1.0, -1.0, 0.0, -1.0, 0.0)
OBS_HIGH = (3.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 1.0, 1.0, 2.0, 1.0, 1.0)
SOIL_OBS_LOW = (0.0, 0.0, 0.0, 0.0)
SOIL_OBS_HIGH = (1.0, 1.0, 2.0, 1.0)
"""Bounds of the ``OBS_NAMES`` and ``SOIL_OBS_NAMES`` entries (scaled units)."""

HEADROOM_OBS_NAMES = ("accel_headroom",)
"""The ``observe_headroom`` entry: ``accel_headroom`` of the last segment / g, in [-1, 1]."""
HEADROOM_OBS_LOW, HEADROOM_OBS_HIGH = (-1.0,), (1.0,)

NOISY = (0, 1, 2, 5, 6, 7, 8, 9, 10)
"""Indices of the measured entries that get measurement noise (goal, tracks, margin)."""


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


def bounds(observe_soil: bool, observe_headroom: bool = False) -> tuple:
    """(low, high) tuples of the observation vector [scaled units]."""
    low, high = OBS_LOW, OBS_HIGH
    if observe_soil:
        low, high = low + SOIL_OBS_LOW, high + SOIL_OBS_HIGH
    if observe_headroom:
        low, high = low + HEADROOM_OBS_LOW, high + HEADROOM_OBS_HIGH
    return low, high


def obs_names(observe_soil: bool, observe_headroom: bool = False) -> tuple:
    """The names of the observation's entries in order (``bounds``' entries)."""
    return (
        OBS_NAMES
        + (SOIL_OBS_NAMES if observe_soil else ())
        + (HEADROOM_OBS_NAMES if observe_headroom else ())
    )


@nb.njit(cache=True)
def accel_headroom(f_o, f_i, fmax_o, fmax_i, accel, mass_kg, traversable):
    """The thrust headroom for speeding up [m/s^2]: the longitudinal acceleration at which
    the segment's manoeuvre (thrusts F [N] against strengths F_max [N], outer and inner,
    driven at ``accel`` a_x [m/s^2]) would bring its tighter track to F_max, with the
    extra inertial force m da shared equally by the tracks (docs/model.md §9):
    a_x + 2 min(F_max,o - F_o, F_max,i - F_i) / m. -g (nothing left) on a failed verdict."""
    if not traversable or math.isnan(f_o) or math.isnan(f_i):
        return -G
    reserve = min(fmax_o - f_o, fmax_i - f_i)
    return accel + 2.0 * reserve / mass_kg


class TrackMeasurements(NamedTuple):
    """Per-track measurements of a segment (observation entries 5-10)."""

    thrust_fraction_left: float
    """Left track thrust demand / its F_max, signed [-] (0 where the solver has none)."""
    thrust_fraction_right: float
    slip_left: float
    """Left track slip i [-] (+1 driving / -1 braking beyond capacity, 0 unknown)."""
    slip_right: float
    mu_t: float
    """Lateral resistance coefficient [-] (0 where the solver has none)."""
    margin: float
    """Verdict margin 1 - max utilisation [-], -1 on a failed verdict."""


def measure(res, left: bool) -> tuple:
    """The ``TrackMeasurements`` values of a ``TurnResult`` as a plain tuple (fast to build
    each step); ``left``: a left turn, whose outer track is the right one. The arithmetic is
    ``track_values``'s (the compiled step's)."""
    nan = math.nan
    f_o, f_i, i_o, i_i, mu_t, margin = (
        nan if v is None else v
        for v in (
            res.thrust_outer_n,
            res.thrust_inner_n,
            res.slip_outer,
            res.slip_inner,
            res.mu_t,
            res.margin,
        )
    )
    return track_values(
        f_o, f_i, res.fmax_outer_n, res.fmax_inner_n, i_o, i_i, mu_t, margin, res.traversable, left
    )


def headroom(res, mass_kg: float) -> float:
    """``accel_headroom`` [m/s^2] of a ``TurnResult`` (its a_x, thrusts and strengths) for a
    vehicle of ``mass_kg`` [kg]."""
    if not res.traversable:
        return -G
    return accel_headroom(
        res.thrust_outer_n,
        res.thrust_inner_n,
        res.fmax_outer_n,
        res.fmax_inner_n,
        res.acceleration_m_s2,
        mass_kg,
        True,
    )


@nb.njit(cache=True)
def track_values(f_o, f_i, fmax_o, fmax_i, i_o, i_i, mu_t, margin, traversable, left):
    """The ``TrackMeasurements`` of a verdict from its outer/inner thrusts F [N], strengths
    F_max [N], slips i [-], mu_t [-] and margin [-] (NaN: no value), as a tuple."""
    frac_o = f_o / fmax_o if not math.isnan(f_o) else 0.0
    frac_i = f_i / fmax_i if not math.isnan(f_i) else 0.0
    slip_o = i_o if not math.isnan(i_o) else (1.0 if frac_o > 0 else -1.0 if frac_o < 0 else 0.0)
    slip_i = i_i if not math.isnan(i_i) else (1.0 if frac_i > 0 else -1.0 if frac_i < 0 else 0.0)
    mu = mu_t if not math.isnan(mu_t) else 0.0
    m = margin if traversable else -1.0
    if left:
        return frac_i, frac_o, slip_i, slip_o, mu, m
    return frac_o, frac_i, slip_o, slip_i, mu, m


def soil_features(vehicle, soil, speed_m_s: float) -> tuple:
    """Observation entries 12-15 of a soil: cohesion, friction angle, shear modulus (scaled)
    and the motion resistance coefficient mu_r of straight running at ``speed_m_s`` [m/s]."""
    mu_r = solve_turn(vehicle, soil, speed_m_s, math.inf).mu_r
    return (
        _clip(math.log10(1.0 + soil.cohesion_pa / 1000.0) / 3.1, 0.0, 1.0),
        soil.friction_angle_deg / 90.0,
        _clip(soil.shear_deformation_modulus_m / 0.05, 0.0, 2.0),
        _clip(mu_r, 0.0, 1.0),
    )


_NO_NOISE = np.empty(0)


def draw_noise(rng, noise_std: float) -> np.ndarray:
    """The measurement noise of one observation: ``rng.normal(0, noise_std, len(NOISY))``,
    or an empty array (no draw) when ``noise_std`` is 0."""
    return rng.normal(0.0, noise_std, len(NOISY)) if noise_std > 0.0 else _NO_NOISE


_NOISY = np.array(NOISY)


@nb.njit(cache=True)
def observe_into(
    x,
    y,
    psi,
    gx,
    gy,
    speed,
    kappa,
    track,
    time_left,
    soil_obs,
    goal_max_m,
    speed_max_m_s,
    radius_min_m,
    noise,
    low,
    high,
    out,
):
    """Write the observation into ``out`` (float32): pose (x, y [m], heading psi [rad]),
    goal (gx, gy) [m], the last segment's speed [m/s] and curvature [1/m], its ``track``
    measurements (6), ``time_left`` [-], the scaled entries after them (``soil_obs``: the
    soil's 4 and the headroom, as configured) scaled by the largest goal distance [m],
    V_max [m/s] and R_min [m]; ``noise`` (empty, or one value per ``NOISY`` entry) added
    before clipping to [low, high]."""
    dx, dy = gx - x, gy - y
    d = hypot(dx, dy)
    c, s = math.cos(psi), math.sin(psi)
    if d > 0.0:
        b_cos, b_sin = (c * dx + s * dy) / d, (c * dy - s * dx) / d
    else:
        b_cos, b_sin = 1.0, 0.0
    values = np.empty(out.size)
    values[0], values[1], values[2] = d / goal_max_m, b_sin, b_cos
    values[3], values[4] = speed / speed_max_m_s, kappa * radius_min_m
    values[5:11] = track
    values[11] = time_left
    values[12:] = soil_obs
    for k in range(noise.size):
        values[_NOISY[k]] += noise[k]
    for j in range(out.size):
        v, lo, hi = values[j], low[j], high[j]
        out[j] = lo if v < lo else hi if v > hi else v
