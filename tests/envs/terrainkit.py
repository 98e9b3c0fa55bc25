"""Shared helpers of the terrain-env tests (importable from tests/envs/test_terrain_*.py)."""

import numpy as np

from tracked_env import load_soil
from tracked_env.envs.terrain_env import TrackedTerrainEnv
from tracked_env.registration import ENVS
from tracked_env.terrain import Terrain

TERRAIN_ID = "TrackedTerrain-v0"
TERRAIN_IDS = tuple(e.id for e in ENVS if e.family == "terrain")
"""The registered ids of the terrain family (tracked_env.registration.ENVS): v0 and the v1
levels, whose shipped task banks (tracked_env/envs/data/banks) their tests need."""
SAND = load_soil("kar-dry-sand")
# a soft state of Kar's sand (mu_r about 0.37): a sharp fast turn immobilises on it
SOFT = SAND.replace(name="soft-sand", cone_index_pa=80e3)


def flat_terrain(soil_grid=None, palette=(SAND,), heights=None, size=201, origin=(-100.0, -100.0)):
    """A 1 m grid of ``size`` x ``size`` nodes from ``origin``, level unless ``heights``."""
    shape = (size, size)
    soil_grid = np.zeros(shape, dtype=int) if soil_grid is None else soil_grid
    heights = np.zeros(shape) if heights is None else heights
    return Terrain(heights, soil_grid, palette, 1.0, origin)


def make_terrain_env(**kw):
    return TrackedTerrainEnv(**kw)
