"""The envs' configuration: ``SharedConfig``, the keys every env has, and TrackedSoftSoil's
validated, frozen ``EnvConfig`` with its schema ``ENV_SCHEMA``.

Each key is declared once, as a field with its ``Key`` (type, unit, valid range, default;
``tracked_env.config.declare``) and its docstring; a schema is derived from the fields
(``tracked_env.config.schema_of``). ``SharedConfig`` holds the keys both envs have and
their shared checks, ``EnvConfig`` and the terrain env's ``TerrainEnvConfig``
(``tracked_env.envs.terrain_config``) extend it, and a subclass that needs another default
redeclares only that (``tracked_env.config.redeclare``).

``EnvConfig.from_kwargs(**kwargs)`` checks the constructor keywords against ``ENV_SCHEMA``
(with ``tracked_env.config.validate``), then the pairs and the fields that depend on each
other, loads the vehicle and parses the soil distribution. Every error is a
``tracked_env.config.ConfigError`` (a ``ValueError``) naming the key, its unit and the
valid range; an unknown key is named with the list of the valid ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracked_env.config import ConfigError, declare, schema_of, validate
from tracked_env.envs.soils import WHERE, SoilDistribution, check_pair
from tracked_env.physics.catalogue import load_vehicle
from tracked_env.physics.params import Vehicle
from tracked_env.physics.solver import REASONS

DEFAULT_MAX_STEPS = 100
"""Default time limit [segments]; also the registration's ``max_episode_steps``."""

STRAIGHT_FRACTION = 1e-4
"""A commanded |curvature| at or below this fraction of the maximum curvature 1 / R_min
is driven as straight running (R = inf)."""


@dataclass(frozen=True)
class SharedConfig:
    """The keys every env has (constructor keywords besides ``render_mode``), their
    cross-key checks and the curvature limits derived from them (SI units). Tuples are
    accepted where a list is expected."""

    vehicle: Vehicle = declare(str, default="kar")
    """The vehicle: a catalogue name or a YAML path (``tracked_env.load_vehicle``), or a
    ``Vehicle``; validated, the loaded ``Vehicle``."""
    soils: SoilDistribution = declare(list, default=None)
    """The soils an episode draws from: a list of entries (a catalogue name, a ``Soil`` or
    a mapping with ``soil``, ``name``, ``ranges``, ``weight``: ``tracked_env.envs.soils``);
    None: the env's default (``soils.DEFAULT_SOILS``; the terrain env's patch palette
    ``terrain_config.default_soils()``). Validated, the parsed ``SoilDistribution``."""
    soil_perturbation: float = declare(float, "-", "[0, 0.9]", default=0.2)
    """p [-]: a drawn soil's ``soils.PERTURBED_FIELDS`` are each scaled by U(1 - p, 1 + p)
    (0: the soils as listed)."""
    dt_s: float = declare(float, "s", "(0, 3600]", default=1.0)
    """Duration of a segment [s]: each action's manoeuvre is held this long."""
    speed_min_m_s: float = declare(float, "m/s", "(0, 1000)", default=0.5)
    """Speed of action a0 = -1 [m/s] (V_min; also the roll-in's)."""
    speed_max_m_s: float = declare(float, "m/s", "(0, 1000)", default=4.5)
    """Speed of action a0 = +1 [m/s] (V_max, >= V_min)."""
    radius_min_m: float = declare(float, "m", "(0, 1e6)", default=3.0)
    """Tightest turn radius R_min [m]: action a1 = +-1 commands curvature +-1 / R_min."""
    goal_distance_m: tuple = declare(list, "m", default=[20.0, 50.0])
    """(low, high) [m] of the uniform distance from the start to the goal; validated, a tuple."""
    goal_radius_m: float = declare(float, "m", "(0, 1e6)", default=3.0)
    """Success radius [m]: the CG passing within it of the goal (below the smallest goal
    distance)."""
    max_steps: int = declare(int, "segments", "[1, 1e7]", default=DEFAULT_MAX_STEPS)
    """Time limit [segments]: the episode is truncated after this many steps."""
    observe_headroom: bool = declare(bool, default=False)
    """Append the last segment's thrust headroom for speeding up
    (``observation.accel_headroom``, / g) to the observation."""
    noise_std: float = declare(float, "scaled observation units", "[0, 10]", default=0.0)
    """Standard deviation of the measurement noise added to the measured entries
    (``observation.NOISY``) before clipping [scaled observation units]."""
    progress_weight_per_m: float = declare(float, "1/m", "[0, 1e6)", default=0.1)
    """Reward per metre of progress towards the target [1/m]."""
    time_penalty_per_s: float = declare(float, "1/s", "[0, 1e6)", default=0.01)
    """Reward penalty per second of driving [1/s]."""
    success_bonus: float = declare(float, "-", "[0, 1e6)", default=10.0)
    """Reward on reaching the goal [-]."""
    failure_penalty: float = declare(float, "-", "[0, 1e6)", default=10.0)
    """Reward penalty on a failing segment [-]."""
    terminal_failures: tuple = declare(list, default=list(REASONS))
    """The verdict reasons (``REASONS``) that end the episode; validated, a tuple."""
    cost_threshold: float = declare(float, "-", "(0, 1]", default=0.8)
    """Track utilisation [-] above which a step costs 1 (a failing step always does)."""
    accel_max_m_s2: float = declare(float, "m/s^2", "(0, inf]", default=math.inf)
    """Rate limit [m/s^2] of the speed ramp (``vector_step.speed_ramp``): |a_x| <= it
    (inf: no limit, the ramp ends at the command)."""

    @property
    def curvature_max_1_m(self) -> float:
        """Largest commandable |curvature| 1 / R_min [1/m]."""
        return 1.0 / self.radius_min_m

    @property
    def straight_curvature_1_m(self) -> float:
        """|curvature| [1/m] at or below which the env drives straight: 1e-4 / R_min."""
        return STRAIGHT_FRACTION * self.curvature_max_1_m

    @classmethod
    def _validated(cls, kwargs: dict, where: str) -> tuple:
        """The keywords ``kwargs`` validated against the class's schema (a ``Vehicle`` taken
        by its name, a tuple as a list), then the shared cross-key checks (speed limits,
        goal distance and radius, the ramp's limit, terminal failures): (the values, the
        loaded ``Vehicle``, the goal distance pair (low, high) [m])."""
        schema = schema_of(cls)
        vehicle = kwargs.get("vehicle")
        if isinstance(vehicle, Vehicle):
            kwargs = {**kwargs, "vehicle": vehicle.name}
        kwargs = {
            k: list(v) if isinstance(v, tuple) and k in schema and schema[k].type is list else v
            for k, v in kwargs.items()
        }
        cfg = validate(kwargs, schema, where)
        if not isinstance(vehicle, Vehicle):
            vehicle = load_vehicle(cfg["vehicle"])
        if cfg["speed_max_m_s"] < cfg["speed_min_m_s"]:
            raise ConfigError(
                f"{where}: speed_max_m_s [m/s] must be >= speed_min_m_s "
                f"({cfg['speed_min_m_s']:g}), got {cfg['speed_max_m_s']:g}"
            )
        goal = check_pair("goal_distance_m", cfg["goal_distance_m"], "m", "(0, 1e6)", where)
        if cfg["goal_radius_m"] >= goal[0]:
            raise ConfigError(
                f"{where}: goal_radius_m [m] must be below the smallest goal "
                f"distance {goal[0]:g} m, got {cfg['goal_radius_m']:g}"
            )
        if not cfg.get("speed_ramp", True) and cfg["accel_max_m_s2"] != math.inf:
            raise ConfigError(
                f"{where}: accel_max_m_s2 [m/s^2] limits the speed ramp: it needs "
                f"speed_ramp=True (without it a speed change is free), got "
                f"{cfg['accel_max_m_s2']:g} with speed_ramp=False"
            )
        bad = [r for r in cfg["terminal_failures"] if r not in REASONS]
        if bad:
            raise ConfigError(
                f"{where}: terminal_failures: unknown reason(s) {bad}; valid: {', '.join(REASONS)}"
            )
        return cfg, vehicle, goal


@dataclass(frozen=True)
class EnvConfig(SharedConfig):
    """A validated TrackedSoftSoil configuration: ``SharedConfig``'s keys and its own (the
    fields are the ``ENV_SCHEMA`` keys; ``soils`` may hold ``Soil`` objects)."""

    arena_half_size_m: float = declare(float, "m", "(0, 1e7)", default=100.0)
    """Half side [m] of the square arena |x|, |y| <= it around the start; leaving it
    truncates the episode (above the largest goal distance)."""
    observe_soil: bool = declare(bool, default=False)
    """Append the episode soil's 4 features (``observation.SOIL_OBS_NAMES``) to the
    observation."""
    speed_ramp: bool = declare(bool, default=False)
    """A speed change costs thrust (v1's default; off: v0's numbers unchanged): the speed
    ramps linearly from the vehicle's towards the commanded one over the segment, which is
    judged at a_x = dV / dt_s (limited by ``accel_max_m_s2``, which needs this) and moved at
    the ramp's mean speed (docs/model.md §9)."""

    @classmethod
    def from_kwargs(cls, **kwargs) -> "EnvConfig":
        """Validate the env's constructor keywords (see ``ENV_SCHEMA``)."""
        cfg, vehicle, (goal_lo, goal_hi) = cls._validated(kwargs, WHERE)
        if cfg["arena_half_size_m"] <= goal_hi:
            raise ConfigError(
                f"{WHERE}: arena_half_size_m [m] must exceed the largest goal "
                f"distance {goal_hi:g} m, got {cfg['arena_half_size_m']:g}"
            )
        soils = SoilDistribution.from_entries(cfg["soils"])
        return cls(
            **{
                **cfg,
                "vehicle": vehicle,
                "soils": soils,
                "goal_distance_m": (goal_lo, goal_hi),
                "terminal_failures": tuple(cfg["terminal_failures"]),
            }
        )


ENV_SCHEMA = schema_of(EnvConfig)
"""TrackedSoftSoil's constructor keywords (besides ``render_mode``): type, unit, valid
range, default, derived from ``EnvConfig``'s fields (see each field's docstring)."""
