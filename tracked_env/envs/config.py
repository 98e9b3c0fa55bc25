"""The env's configuration: ``ENV_SCHEMA`` and the validated, frozen ``EnvConfig``.

``EnvConfig.from_kwargs(**kwargs)`` checks the constructor keywords against ``ENV_SCHEMA``
(with ``tracked_env.config.validate``), then the pairs and the fields that depend on each
other, loads the vehicle and parses the soil distribution. Every error is a
``tracked_env.config.ConfigError`` (a ``ValueError``) naming the key, its unit and the
valid range; an unknown key is named with the list of the valid ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracked_env.config import ConfigError, Key, validate
from tracked_env.envs.soils import WHERE, SoilDistribution, check_pair
from tracked_env.physics.catalogue import load_vehicle
from tracked_env.physics.params import Vehicle
from tracked_env.physics.solver import REASONS

DEFAULT_MAX_STEPS = 100
"""Default time limit [segments]; also the registration's ``max_episode_steps``."""

STRAIGHT_FRACTION = 1e-4
"""A commanded |curvature| at or below this fraction of the maximum curvature 1 / R_min
is driven as straight running (R = inf)."""

ENV_SCHEMA = {
    "vehicle": Key(str, default="kar"),
    "soils": Key(list, default=None),
    "soil_perturbation": Key(float, "-", "[0, 0.9]", default=0.2),
    "dt_s": Key(float, "s", "(0, 3600]", default=1.0),
    "speed_min_m_s": Key(float, "m/s", "(0, 1000)", default=0.5),
    "speed_max_m_s": Key(float, "m/s", "(0, 1000)", default=4.5),
    "radius_min_m": Key(float, "m", "(0, 1e6)", default=3.0),
    "goal_distance_m": Key(list, "m", default=[20.0, 50.0]),
    "goal_radius_m": Key(float, "m", "(0, 1e6)", default=3.0),
    "arena_half_size_m": Key(float, "m", "(0, 1e7)", default=100.0),
    "max_steps": Key(int, "segments", "[1, 1e7]", default=DEFAULT_MAX_STEPS),
    "observe_soil": Key(bool, default=False),
    "observe_headroom": Key(bool, default=False),
    "noise_std": Key(float, "scaled observation units", "[0, 10]", default=0.0),
    "progress_weight_per_m": Key(float, "1/m", "[0, 1e6)", default=0.1),
    "time_penalty_per_s": Key(float, "1/s", "[0, 1e6)", default=0.01),
    "success_bonus": Key(float, "-", "[0, 1e6)", default=10.0),
    "failure_penalty": Key(float, "-", "[0, 1e6)", default=10.0),
    "terminal_failures": Key(list, default=list(REASONS)),
    "cost_threshold": Key(float, "-", "(0, 1]", default=0.8),
    "speed_ramp": Key(bool, default=False),
    "accel_max_m_s2": Key(float, "m/s^2", "(0, inf]", default=math.inf),
}
"""Constructor keywords (besides ``render_mode``): type, unit, valid range, default.
``vehicle`` may also be a ``Vehicle``; ``soils`` may hold ``Soil`` objects (see
``tracked_env.envs.soils``); tuples are accepted where a list is expected. ``speed_ramp``
(opt-in, default off: v0's numbers unchanged) makes a speed change cost thrust: the speed
ramps linearly from the vehicle's to the commanded one over the segment, which is judged
and moved at the mean speed with a_x = dV / dt_s (docs/model.md §9), the rate-limited
set-point ``vector_step.speed_ramp``: |a_x| <= ``accel_max_m_s2`` (inf: no limit; a finite
limit needs ``speed_ramp``). ``observe_headroom`` appends the last segment's thrust headroom
for speeding up (``observation.accel_headroom``) to the observation."""


def check_shared_keys(cfg: dict, where: str) -> tuple:
    """The cross-key checks of the keys every env schema shares (speed limits, goal
    distance and radius, terminal failures); returns the goal distance pair (low, high) [m]."""
    if cfg["speed_max_m_s"] < cfg["speed_min_m_s"]:
        raise ConfigError(f"{where}: speed_max_m_s [m/s] must be >= speed_min_m_s "
                          f"({cfg['speed_min_m_s']:g}), got {cfg['speed_max_m_s']:g}")
    goal = check_pair("goal_distance_m", cfg["goal_distance_m"], "m", "(0, 1e6)", where)
    if cfg["goal_radius_m"] >= goal[0]:
        raise ConfigError(f"{where}: goal_radius_m [m] must be below the smallest goal "
                          f"distance {goal[0]:g} m, got {cfg['goal_radius_m']:g}")
    if not cfg.get("speed_ramp", True) and cfg.get("accel_max_m_s2", math.inf) != math.inf:
        raise ConfigError(f"{where}: accel_max_m_s2 [m/s^2] limits the speed ramp: it needs "
                          f"speed_ramp=True (without it a speed change is free), got "
                          f"{cfg['accel_max_m_s2']:g} with speed_ramp=False")
    bad = [r for r in cfg["terminal_failures"] if r not in REASONS]
    if bad:
        raise ConfigError(f"{where}: terminal_failures: unknown reason(s) {bad}; "
                          f"valid: {', '.join(REASONS)}")
    return goal


class ManoeuvreLimits:
    """The curvature limits every env config derives from its ``radius_min_m`` [m]."""

    radius_min_m: float

    @property
    def curvature_max_1_m(self) -> float:
        """Largest commandable |curvature| 1 / R_min [1/m]."""
        return 1.0 / self.radius_min_m

    @property
    def straight_curvature_1_m(self) -> float:
        """|curvature| [1/m] at or below which the env drives straight: 1e-4 / R_min."""
        return STRAIGHT_FRACTION * self.curvature_max_1_m


@dataclass(frozen=True)
class EnvConfig(ManoeuvreLimits):
    """A validated env configuration (SI units; the fields are the ``ENV_SCHEMA`` keys).

    ``vehicle`` is the loaded ``Vehicle``, ``soils`` the parsed ``SoilDistribution``,
    ``goal_distance_m`` a (low, high) tuple and ``terminal_failures`` a tuple of reasons.
    """

    vehicle: Vehicle
    soils: SoilDistribution
    soil_perturbation: float
    dt_s: float
    speed_min_m_s: float
    speed_max_m_s: float
    radius_min_m: float
    goal_distance_m: tuple
    goal_radius_m: float
    arena_half_size_m: float
    max_steps: int
    observe_soil: bool
    observe_headroom: bool
    noise_std: float
    progress_weight_per_m: float
    time_penalty_per_s: float
    success_bonus: float
    failure_penalty: float
    terminal_failures: tuple
    cost_threshold: float
    speed_ramp: bool
    accel_max_m_s2: float

    @classmethod
    def from_kwargs(cls, **kwargs) -> "EnvConfig":
        """Validate the env's constructor keywords (see ``ENV_SCHEMA``)."""
        vehicle = kwargs.get("vehicle")
        if isinstance(vehicle, Vehicle):
            kwargs = {**kwargs, "vehicle": vehicle.name}
        for key in ("soils", "goal_distance_m", "terminal_failures"):
            if isinstance(kwargs.get(key), tuple):
                kwargs = {**kwargs, key: list(kwargs[key])}
        cfg = validate(kwargs, ENV_SCHEMA, WHERE)
        if not isinstance(vehicle, Vehicle):
            vehicle = load_vehicle(cfg["vehicle"])
        goal_lo, goal_hi = check_shared_keys(cfg, WHERE)
        if cfg["arena_half_size_m"] <= goal_hi:
            raise ConfigError(f"{WHERE}: arena_half_size_m [m] must exceed the largest goal "
                              f"distance {goal_hi:g} m, got {cfg['arena_half_size_m']:g}")
        soils = SoilDistribution.from_entries(cfg["soils"])
        return cls(**{**cfg, "vehicle": vehicle, "soils": soils,
                      "goal_distance_m": (goal_lo, goal_hi),
                      "terminal_failures": tuple(cfg["terminal_failures"])})
