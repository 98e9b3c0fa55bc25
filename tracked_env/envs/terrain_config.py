"""The terrain env's configuration: the validated ``TerrainEnvConfig``, its schema
``TERRAIN_ENV_SCHEMA``.

Built on v0's pattern (``tracked_env.envs.config``): ``TerrainEnvConfig`` extends
``SharedConfig``, so the keys shared with ``TrackedSoftSoil-v0`` are declared there (same
units, ranges and defaults, but for the defaults it redeclares: ``soil_perturbation``,
``goal_distance_m``, ``max_steps``), and declares its own keys once, each on its field; the
soils format is ``tracked_env.envs.soils``'s, the terrain generator's keys are
``tracked_env.terrain.TerrainConfig``'s. Every error is a
``tracked_env.config.ConfigError`` naming the key, its unit and the valid range; an unknown
key is named with the list of the valid ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracked_env.config import ConfigError, declare, redeclare, schema_of
from tracked_env.envs.config import SharedConfig
from tracked_env.envs.soils import SoilDistribution, check_pair
from tracked_env.envs.task_bank import SPLITS, TaskBank
from tracked_env.terrain import Feature, Terrain, TerrainConfig, default_palette, load_terrain
from tracked_env.terrain.drive import MAX_STEP_M, MAX_TURN_RAD, substep_count

WHERE = "TrackedTerrainEnv"
"""Prefix of the terrain env's configuration errors: the class, which every TrackedTerrain id
(v0 and the v1 levels) makes."""

DEFAULT_MAX_STEPS = 200
"""Default time limit [segments]; also the registration's ``max_episode_steps``."""

MAX_SUBSTEPS = 10_000
"""Most sub-steps a segment may need (at V_max and the tightest turn); a configuration
that needs more (a long ``dt_s`` with small sub-step caps) is refused, not run for hours."""

PERCEPTIONS = ("none", "class", "noisy")
"""Soil perception modes of the egocentric grid (docs/environment.md)."""

DETOUR_CHECKS = ("full", "planner", "none")
"""``detour_check`` values: a generated episode is kept only if the planner finds a safe
route from the start through every target: its full search ("full", the v1 default and
the task banks' check: ``tracked_env.baselines.planner.detour_exists(env, full=True)``),
or the greedier, smaller search ("planner", ``detour_exists(env)``); or unchecked ("none",
v0's default).
A check costs about 0.3 s per drawn episode and the first builds the go/no-go tables in
tens of seconds (docs/environment.md, "The detour check"); a task bank (``task_bank``)
holds episodes verified beforehand."""

MAP_FRAMES = ("vehicle", "arena")
"""``map_frame``: the map views' grids turn and move with the vehicle (rows forward, columns
to its left, centred on it, sampled each step), or lie along the arena's axes (rows along
+x, columns along +y): each view its prior map's nodes, the map view's about the arena's
middle (the same every step of an episode), the near map view's about the node nearest the
vehicle; then the vehicle's pose is in the vector (``terrain_step.POSE_OBS_NAMES``)."""

ROUTE_MAPS = ("truth", "prior")
"""``route_map``: the map the route hint's field is searched on: the episode's true terrain
(privileged: it holds more than any observation, v0's hint), or the prior map at
``map_resolution_m`` (``tracked_env.terrain.prior_map``, resampled on the terrain's grid by
``prior_on_grid``), what the map view shows: then the hint adds nothing to what a v1
observation with the map view holds, and the information-matched planner knows it too."""

ARENA_EXITS = ("truncate", "fail")
"""``arena_exit``: a step whose sub-step leaves the map truncates the episode (v0: no
penalty, so a learner's value is bootstrapped there and leaving costs nothing against a
failure's penalty), or ends it as a failure does (v1: terminated, with the failure penalty
and a cost of 1, as Gymnasium's LunarLander ends a lander that leaves the viewport as a
crash, and as a geofence breach is a safety violation: without the cost a constrained
learner leaves the map rather than spend its budget). The outcome is "left_arena" either
way."""

OBSERVATION_FORMATS = ("flat", "dict")
"""``observation_format``: one float32 ``Box`` vector, or a ``Dict`` of the "vector" entries
and the "map" view as a uint8 image (docs/environment.md, "TrackedTerrain-v1")."""

DEFAULT_FEATURES = (
    {"kind": "ridge", "offset_m": 10.0},
    {"kind": "hollow"},
    {"kind": "climb", "offset_m": 8.0},
    {"kind": "hollow", "soil": "clayey-soil-55"},
)
"""The features a generated episode draws from (``features_per_episode`` of them, without
replacement): ``tracked_env.terrain.Feature`` keys, the per-kind defaults otherwise. The
last is a mud hollow: its 24 deg walls of wet clay (clayey-soil-55) skid a vehicle driving
in (the downhill limit is 12 deg) and cannot be climbed (12 deg)."""

DEFAULT_TERRAIN_CONFIG = {"max_slope_deg": 40.0}
"""The env's generator settings where they differ from ``tracked_env.terrain.CONFIG_SCHEMA``'s
defaults (``terrain_config`` keys override them): hills whose steepest node is at 40 deg,
near the side slope at which the cohesive clay rolls over (42.7 deg straight, less in a
turn)."""

CLAY_SOILS = (("lean-clay-22", 6), ("clayey-soil-55", 4))
"""Catalogue soils the env's default palette adds to ``tracked_env.terrain.default_palette()``
(name, patch weight): a cohesive clay, laterally strong enough to roll over before it
slides, and a wet clay that skids downhill beyond 12 deg or braking beyond 2.1 m/s^2."""


def default_soils() -> list:
    """The env's default patch palette as soils entries: ``tracked_env.terrain.default_palette()``
    (Kar's dry sand 4, Ehlert's sandy loam 2 and their soft states 1 each), then
    ``CLAY_SOILS`` (lean clay 6, wet clay 4)."""
    return [{"soil": soil, "weight": int(weight)} for soil, weight in default_palette()] + [
        {"soil": name, "weight": weight} for name, weight in CLAY_SOILS
    ]


@dataclass(frozen=True)
class TerrainEnvConfig(SharedConfig):
    """A validated terrain-env configuration: ``SharedConfig``'s keys (``soils`` the parsed
    ``SoilDistribution`` of the patch palette) and its own (the fields are the
    ``TERRAIN_ENV_SCHEMA`` keys; docs/environment.md, "TrackedTerrain-v0")."""

    soil_perturbation: float = redeclare(SharedConfig, "soil_perturbation", default=0.0)
    """Drawn per episode for each palette entry; by default none (the palette's soils)."""
    goal_distance_m: tuple = redeclare(SharedConfig, "goal_distance_m", default=[50.0, 90.0])
    """At most the map's size less twice ``edge_margin_m``."""
    max_steps: int = redeclare(SharedConfig, "max_steps", default=DEFAULT_MAX_STEPS)
    start_speed_m_s: tuple = declare(list, "m/s", default=None)
    """(low, high) [m/s] of the uniform start speed, within [``speed_min_m_s``,
    ``speed_max_m_s``]; None: that whole range. Validated, a tuple."""
    detour_check: str = declare(str, default="none", choices=DETOUR_CHECKS)
    """Which check a generated episode must pass to be kept (``DETOUR_CHECKS``)."""
    arena_exit: str = declare(str, default="truncate", choices=ARENA_EXITS)
    """How leaving the map ends an episode (``ARENA_EXITS``)."""
    task_bank: TaskBank | None = declare(str, default=None)
    """A task bank: a shipped bank's name or the path of an ``.npz`` file
    (``tracked_env.envs.task_bank``); None: episodes drawn on the fly. Validated, the loaded
    ``TaskBank`` (its ``BANK_KEYS`` must match this configuration's)."""
    split: str = declare(str, default="train", choices=SPLITS)
    """The bank split the resets draw tasks from."""
    num_maps: int = declare(int, "maps", "[0, 1e9]", default=0)
    """The resets use the split's first this many maps [maps] (0: all; needs a bank)."""
    map_radius_m: float = declare(float, "m", "[0, 1e3]", default=0.0)
    """Reach [m] of the map view of the prior map about its centre (``map_frame``), along
    both of its axes (0: no map view)."""
    map_frame: str = declare(str, default="vehicle", choices=MAP_FRAMES)
    """The map views' frame (``MAP_FRAMES``)."""
    map_resolution_m: float = declare(float, "m", "(0, 100]", default=6.0)
    """Cell [m] of the prior map and of the map view (<= ``map_radius_m``)."""
    near_map_radius_m: float = declare(float, "m", "[0, 1e3]", default=0.0)
    """Reach [m] of the near map view about the vehicle (forward and sideways, or along the
    arena's axes: ``map_frame``): the prior map at the finer ``near_map_resolution_m`` (0: no
    near map view)."""
    near_map_resolution_m: float = declare(float, "m", "(0, 100]", default=2.0)
    """Cell [m] of the near prior map and of the near map view (<= ``near_map_radius_m``)."""
    observation_format: str = declare(str, default="flat", choices=OBSERVATION_FORMATS)
    """The observation's format (``OBSERVATION_FORMATS``)."""
    terrain: Terrain | None = declare(str, default=None)
    """A fixed terrain: a ``Terrain`` or a map file's path (.npz, .yaml); None: generated
    per episode. Validated, the ``Terrain`` or None."""
    terrain_config: TerrainConfig = declare(dict, default=None)
    """The generator's settings over ``DEFAULT_TERRAIN_CONFIG``: a mapping of
    ``tracked_env.terrain.CONFIG_SCHEMA`` keys (not palette, weights, features). Validated,
    the ``TerrainConfig``."""
    features: tuple = declare(list, default=None)
    """The obstacle features an episode draws from: ``Feature`` objects or mappings of
    ``tracked_env.terrain.FEATURE_SCHEMA`` keys; None: ``DEFAULT_FEATURES``. Validated, a
    tuple of ``Feature``."""
    features_per_episode: int = declare(int, "-", "[0, 100]", default=1)
    """Features laid across the start-goal line per episode [-], drawn without replacement
    (at most the number of features)."""
    edge_margin_m: float = declare(float, "m", "[0, 1e5)", default=10.0)
    """Distance [m] of the drawn start and goal from the map's edges."""
    max_step_m: float = declare(float, "m", "(0, 1e4)", default=MAX_STEP_M)
    """Most path [m] a sub-step of a segment runs."""
    max_turn_deg: float = declare(float, "deg", "(0, 180]", default=math.degrees(MAX_TURN_RAD))
    """Most heading change [deg] of a sub-step."""
    perception: str = declare(str, default="class", choices=PERCEPTIONS)
    """The egocentric grid's soil channel (``PERCEPTIONS``)."""
    perception_radius_m: float = declare(float, "m", "(0, 100]", default=10.0)
    """Reach [m] of the egocentric grid, forward and sideways of the vehicle."""
    perception_resolution_m: float = declare(float, "m", "(0, 100]", default=2.0)
    """Cell [m] of the egocentric grid (<= ``perception_radius_m``)."""
    perception_noise_std: float = declare(float, "-", "[0, 10]", default=0.2)
    """Standard deviation [-] of the "noisy" perception's noise per cell and step."""
    height_scale_m: float = declare(float, "m", "(0, 1e4)", default=5.0)
    """The relative heights of the grid and the map view are observed / this [m]."""
    route_hint: bool = declare(bool, default=False)
    """Append the coarse route hint (``terrain_env.ROUTE_NAMES``) to the observation."""
    route_lookahead_m: float = declare(float, "m", "(0, 100]", default=10.0)
    """Route path [m] from the vehicle's node to the route hint's look-ahead point."""
    route_map: str = declare(str, default="truth", choices=ROUTE_MAPS)
    """The map the route hint is searched on (``ROUTE_MAPS``; TrackedTerrain-v1: "prior")."""

    @property
    def max_turn_rad(self) -> float:
        """The sub-step's heading cap [rad]."""
        return math.radians(self.max_turn_deg)

    @classmethod
    def from_kwargs(cls, **kwargs) -> "TerrainEnvConfig":
        """Validate the env's constructor keywords (see ``TERRAIN_ENV_SCHEMA``)."""
        terrain = kwargs.get("terrain")
        if isinstance(terrain, Terrain):
            kwargs = {**kwargs, "terrain": None}
        elif terrain is not None and not isinstance(terrain, str):
            kwargs = {**kwargs, "terrain": str(terrain)} if hasattr(terrain, "__fspath__") else kwargs
        cfg, vehicle, goal = cls._validated(kwargs, WHERE)
        v_min, v_max = cfg["speed_min_m_s"], cfg["speed_max_m_s"]
        start_speed = (
            (v_min, v_max)
            if cfg["start_speed_m_s"] is None
            else check_pair(
                "start_speed_m_s", cfg["start_speed_m_s"], "m/s", f"[{v_min:g}, {v_max:g}]", WHERE
            )
        )
        if cfg["perception_resolution_m"] > cfg["perception_radius_m"]:
            raise ConfigError(
                f"{WHERE}: perception_resolution_m [m] must be <= "
                f"perception_radius_m ({cfg['perception_radius_m']:g}), "
                f"got {cfg['perception_resolution_m']:g}"
            )
        worst = substep_count(
            cfg["speed_max_m_s"],
            cfg["speed_max_m_s"],
            1.0 / cfg["radius_min_m"],
            cfg["dt_s"],
            cfg["max_step_m"],
            math.radians(cfg["max_turn_deg"]),
        )
        if worst > MAX_SUBSTEPS:
            raise ConfigError(
                f"{WHERE}: a segment of dt_s {cfg['dt_s']:g} s at speed_max_m_s "
                f"{cfg['speed_max_m_s']:g} m/s on radius_min_m {cfg['radius_min_m']:g} m "
                f"needs {worst} sub-steps of max_step_m {cfg['max_step_m']:g} m and "
                f"max_turn_deg {cfg['max_turn_deg']:g} deg; at most {MAX_SUBSTEPS} "
                f"[sub-steps] are allowed"
            )
        soils = SoilDistribution.from_entries(
            default_soils() if cfg["soils"] is None else cfg["soils"], WHERE
        )
        gen = {**DEFAULT_TERRAIN_CONFIG, **(cfg["terrain_config"] or {})}
        for key in ("palette", "weights", "features"):
            if key in gen:
                raise ConfigError(
                    f"{WHERE}: terrain_config: {key} is set by the env's "
                    f"{'features' if key == 'features' else 'soils'} key, not here"
                )
        terrain_config = TerrainConfig.from_dict(gen, f"{WHERE}: terrain_config")
        entries = DEFAULT_FEATURES if cfg["features"] is None else cfg["features"]
        if not all(isinstance(f, (dict, Feature)) for f in entries):
            raise ConfigError(
                f"{WHERE}: features must be a list of Feature or feature mappings "
                f"(keys of tracked_env.terrain.FEATURE_SCHEMA), got {entries!r}"
            )
        mappings = [dict(f) for f in entries if isinstance(f, dict)]
        built = iter(TerrainConfig.from_dict({"features": mappings}, f"{WHERE}: features").features)
        features = tuple(f if isinstance(f, Feature) else next(built) for f in entries)
        if cfg["features_per_episode"] > len(features):
            raise ConfigError(
                f"{WHERE}: features_per_episode [-] must be in [0, "
                f"{len(features)}] (the number of features), "
                f"got {cfg['features_per_episode']}"
            )
        if isinstance(terrain, Terrain):
            fixed = terrain
        elif cfg["terrain"] is not None:
            fixed = load_terrain(cfg["terrain"])
        else:
            fixed = None
        if fixed is None:
            span = terrain_config.size_m - 2 * cfg["edge_margin_m"]
            if span <= 0:
                raise ConfigError(
                    f"{WHERE}: edge_margin_m [m] must be below half the arena's "
                    f"size_m ({terrain_config.size_m:g} m), got {cfg['edge_margin_m']:g}"
                )
            if goal[1] > span:
                raise ConfigError(
                    f"{WHERE}: goal_distance_m [m] must not exceed the arena's "
                    f"size_m ({terrain_config.size_m:g} m) less twice edge_margin_m "
                    f"= {span:g} m, got {list(goal)}"
                )
        bank = None
        if cfg["task_bank"] is not None:
            if fixed is not None:
                raise ConfigError(
                    f"{WHERE}: task_bank and terrain exclude each other (a bank's "
                    f"tasks have their own maps), got both"
                )
            bank = TaskBank.load(cfg["task_bank"], WHERE)
            bank.check_config(cfg, WHERE)
            if cfg["num_maps"] > bank.size(cfg["split"]):
                raise ConfigError(
                    f"{WHERE}: num_maps [maps] must be in [0, "
                    f"{bank.size(cfg['split'])}] (the {cfg['split']} split's maps "
                    f"in {bank.path}; 0: all), got {cfg['num_maps']}"
                )
        elif cfg["num_maps"]:
            raise ConfigError(
                f"{WHERE}: num_maps [maps] needs a task_bank (0 without one), got {cfg['num_maps']}"
            )
        for view in ("map", "near_map"):
            radius, cell = cfg[f"{view}_radius_m"], cfg[f"{view}_resolution_m"]
            if 0.0 < radius < cell:
                raise ConfigError(
                    f"{WHERE}: {view}_resolution_m [m] must be <= {view}_radius_m ({radius:g}), got {cell:g}"
                )
        return cls(
            **{
                **cfg,
                "vehicle": vehicle,
                "soils": soils,
                "goal_distance_m": goal,
                "task_bank": bank,
                "start_speed_m_s": start_speed,
                "terminal_failures": tuple(cfg["terminal_failures"]),
                "terrain": fixed,
                "terrain_config": terrain_config,
                "features": features,
            }
        )


TERRAIN_ENV_SCHEMA = schema_of(TerrainEnvConfig)
"""The terrain env's constructor keywords (besides ``render_mode``): type, unit, valid
range, default, derived from ``TerrainEnvConfig``'s fields (see each field's docstring)."""
