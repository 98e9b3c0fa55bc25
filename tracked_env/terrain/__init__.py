"""The terrain world model: heightfield, soil map, procedural generation and map files.

Layer 1, next to ``tracked_env.physics`` (numpy and scipy only; never Gymnasium,
matplotlib or torch). docs/terrain.md describes the model, the conventions and the file
format.

    from tracked_env.terrain import Feature, TerrainConfig, generate_terrain
    cfg = TerrainConfig(features=(Feature("ridge"),))
    terrain = generate_terrain(np.random.default_rng(0), cfg, start_m=(10, 60), goal_m=(110, 60))
    theta, beta = terrain.inclination(30.0, 60.0, 0.0)       # grade, side slope [rad]
    contact = terrain.under(30.0, 60.0, 0.0)                 # + height and soil
    view = terrain.egocentric_grid(30.0, 60.0, 0.0, radius_m=10.0, resolution_m=1.0)
"""

from tracked_env.terrain.generate import (
    CONFIG_SCHEMA,
    EDGE_ROUNDING_M,
    FEATURE_DEFAULTS,
    FEATURE_KINDS,
    FEATURE_SCHEMA,
    Feature,
    TerrainConfig,
    default_palette,
    generate_terrain,
    soft_kar_sand,
)
from tracked_env.terrain.mapfile import MAP_SCHEMA, load_terrain, save_terrain, soil_from_spec
from tracked_env.terrain.prior import perceived_terrain, prior_map, prior_on_grid
from tracked_env.terrain.surface import Contact, EgocentricGrid, Terrain, inclination_from_gradient

__all__ = [
    "Terrain",
    "Contact",
    "EgocentricGrid",
    "inclination_from_gradient",
    "TerrainConfig",
    "Feature",
    "generate_terrain",
    "default_palette",
    "soft_kar_sand",
    "EDGE_ROUNDING_M",
    "CONFIG_SCHEMA",
    "FEATURE_SCHEMA",
    "FEATURE_KINDS",
    "FEATURE_DEFAULTS",
    "load_terrain",
    "save_terrain",
    "soil_from_spec",
    "MAP_SCHEMA",
    "prior_map",
    "prior_on_grid",
    "perceived_terrain",
]
