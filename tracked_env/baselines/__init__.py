"""Reference policies for both envs, by name: ``make_policy(name, env, seed=None)``.

Every policy has Stable-Baselines3's ``predict(observation, state=None, episode_start=None,
deterministic=True) -> (action, state)``.

- ``TrackedSoftSoil-v0`` (:mod:`tracked_env.baselines.soft_soil`): ``POLICIES`` =
  random, naive, oracle.
- ``TrackedTerrain-v0`` (:mod:`tracked_env.baselines.terrain`, any env whose unwrapped
  object has a ``terrain``): ``TERRAIN_POLICIES`` = random, naive, oracle (one step, the
  soil and slope under the vehicle now) and planner (:mod:`tracked_env.baselines.planner`:
  a lattice search over the whole map with cached go/no-go tables,
  :mod:`tracked_env.baselines.gonogo_cache`); on an env with a map view (``map_radius_m``
  > 0: TrackedTerrain-v1) also planner_matched
  (:mod:`tracked_env.baselines.matched`: the planner on the prior map and the local view).
"""

from tracked_env.baselines import soft_soil, terrain
from tracked_env.baselines.soft_soil import POLICIES
from tracked_env.baselines.terrain import MAP_POLICIES
from tracked_env.baselines.terrain import POLICIES as TERRAIN_POLICIES

__all__ = ["make_policy", "POLICIES", "TERRAIN_POLICIES", "MAP_POLICIES", "policies_for"]


def _is_terrain(env) -> bool:
    return hasattr(env.unwrapped, "terrain")


def policies_for(env) -> tuple:
    """The policy names available for ``env``: ``TERRAIN_POLICIES`` for a terrain env, less
    ``MAP_POLICIES`` where it has no map view (``map_radius_m`` 0: v0)."""
    if not _is_terrain(env):
        return POLICIES
    if env.unwrapped.map_radius_m > 0:
        return TERRAIN_POLICIES
    return tuple(name for name in TERRAIN_POLICIES if name not in MAP_POLICIES)


def make_policy(name: str, env, seed=None):
    """A policy by name for ``env``: one of ``POLICIES`` for ``TrackedSoftSoil-v0``, of
    ``TERRAIN_POLICIES`` for ``TrackedTerrain-v0`` (see the module doc)."""
    if _is_terrain(env):
        return terrain.make_policy(name, env, seed=seed)
    return soft_soil.make_policy(name, env, seed=seed)
