"""Reference policies for both envs, by name: ``make_policy(name, env, seed=None)``.

Every policy has Stable-Baselines3's ``predict(observation, state=None, episode_start=None,
deterministic=True) -> (action, state)``.

- ``TrackedSoftSoil-v0`` (:mod:`tracked_env.baselines.soft_soil`): ``POLICIES`` =
  random, naive, oracle.
- ``TrackedTerrain-v0`` (:mod:`tracked_env.baselines.terrain`, any env whose unwrapped
  object has a ``terrain``): ``TERRAIN_POLICIES`` = random, naive, oracle (one step, the
  soil and slope under the vehicle now) and planner (:mod:`tracked_env.baselines.planner`:
  a lattice search over the whole map with cached go/no-go tables,
  :mod:`tracked_env.baselines.gonogo_cache`).
"""

from tracked_env.baselines import soft_soil, terrain
from tracked_env.baselines.soft_soil import POLICIES
from tracked_env.baselines.terrain import POLICIES as TERRAIN_POLICIES

__all__ = ["make_policy", "POLICIES", "TERRAIN_POLICIES", "policies_for"]


def _is_terrain(env) -> bool:
    return hasattr(env.unwrapped, "terrain")


def policies_for(env) -> tuple:
    """The policy names available for ``env``."""
    return TERRAIN_POLICIES if _is_terrain(env) else POLICIES


def make_policy(name: str, env, seed=None):
    """A policy by name for ``env``: one of ``POLICIES`` for ``TrackedSoftSoil-v0``, of
    ``TERRAIN_POLICIES`` for ``TrackedTerrain-v0`` (see the module doc)."""
    if _is_terrain(env):
        return terrain.make_policy(name, env, seed=seed)
    return soft_soil.make_policy(name, env, seed=seed)
