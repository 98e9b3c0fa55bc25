"""The env's observation: entry names and bounds, per-track measurements, the vector itself.

Entries (scaled, each clipped to its bounds; see docs/environment.md for the table):
``OBS_NAMES`` in order, then ``SOIL_OBS_NAMES`` with ``observe_soil=True``. Measurement
noise (``noise_std`` > 0) is added to the entries ``NOISY`` before clipping.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from tracked_env.physics.solver import solve_turn

OBS_NAMES = (
    "goal_distance", "goal_bearing_sin", "goal_bearing_cos", "speed", "curvature",
    "thrust_fraction_left", "thrust_fraction_right", "slip_left", "slip_right",
    "mu_t", "margin", "time_left",
)
"""Observation entries in order; ``observe_soil=True`` appends ``SOIL_OBS_NAMES``."""

SOIL_OBS_NAMES = ("soil_cohesion", "soil_friction_angle", "soil_shear_modulus", "soil_mu_r")

OBS_LOW = (0.0, -1.0, -1.0, 0.0, -1.0, -2.0, -2.0, -1.0, -1.0, 0.0, -1.0, 0.0)
OBS_HIGH = (3.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 1.0, 1.0, 2.0, 1.0, 1.0)
SOIL_OBS_LOW = (0.0, 0.0, 0.0, 0.0)
SOIL_OBS_HIGH = (1.0, 1.0, 2.0, 1.0)
"""Bounds of the ``OBS_NAMES`` and ``SOIL_OBS_NAMES`` entries (scaled units)."""

NOISY = (0, 1, 2, 5, 6, 7, 8, 9, 10)
"""Indices of the measured entries that get measurement noise (goal, tracks, margin)."""


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


def bounds(observe_soil: bool) -> tuple:
    """(low, high) tuples of the observation vector [scaled units]."""
    if observe_soil:
        return OBS_LOW + SOIL_OBS_LOW, OBS_HIGH + SOIL_OBS_HIGH
    return OBS_LOW, OBS_HIGH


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
    each step); ``left``: a left turn, whose outer track is the right one."""
    f_o, f_i = res.thrust_outer_n, res.thrust_inner_n
    frac_o = f_o / res.fmax_outer_n if f_o is not None else 0.0
    frac_i = f_i / res.fmax_inner_n if f_i is not None else 0.0
    i_o, i_i = res.slip_outer, res.slip_inner
    slip_o = i_o if i_o is not None else (1.0 if frac_o > 0 else -1.0 if frac_o < 0 else 0.0)
    slip_i = i_i if i_i is not None else (1.0 if frac_i > 0 else -1.0 if frac_i < 0 else 0.0)
    mu_t = res.mu_t if res.mu_t is not None else 0.0
    margin = res.margin if res.traversable else -1.0
    if left:
        return frac_i, frac_o, slip_i, slip_o, mu_t, margin
    return frac_o, frac_i, slip_o, slip_i, mu_t, margin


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


def observe(pose, goal, manoeuvre, track, time_left, soil_obs, cfg, rng, low, high) -> np.ndarray:
    """The float32 observation vector.

    Args:
        pose: (x [m], y [m], heading [rad]); goal: (x, y) [m].
        manoeuvre: (speed [m/s], curvature [1/m]) of the last segment.
        track: its ``measure`` tuple; time_left: 1 - steps / max_steps [-].
        soil_obs: ``soil_features`` of the soil, or () without ``observe_soil``.
        cfg: the ``EnvConfig`` (scales and noise); rng: the env's ``np_random`` (used
            only with ``noise_std`` > 0).
        low, high: the ``bounds``.
    """
    x, y, psi = pose
    dx, dy = goal[0] - x, goal[1] - y
    d = math.hypot(dx, dy)
    c, s = math.cos(psi), math.sin(psi)
    if d > 0.0:
        b_cos, b_sin = (c * dx + s * dy) / d, (c * dy - s * dx) / d
    else:
        b_cos, b_sin = 1.0, 0.0
    speed, kappa = manoeuvre
    obs = [d / cfg.goal_distance_m[1], b_sin, b_cos, speed / cfg.speed_max_m_s,
           kappa * cfg.radius_min_m, *track, time_left, *soil_obs]
    if cfg.noise_std > 0.0:
        noise = rng.normal(0.0, cfg.noise_std, len(NOISY))
        for k, j in enumerate(NOISY):
            obs[j] += float(noise[k])
    return np.fromiter([lo if v < lo else hi if v > hi else v for v, lo, hi in zip(obs, low, high)],
                       np.float32, len(obs))
