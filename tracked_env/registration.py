"""The registered environments: one table, one loop (as Gymnasium and Safety-Gymnasium
register their ids).

Each :class:`EnvEntry` holds an id, its family (which env class, vector env and
baselines it uses), the time limit the registration's ``TimeLimit`` applies and the
constructor keywords that make this version what it is. A new version or level is a row:
config over the same class, never a copy of it. ``import tracked_env`` registers every
row with Gymnasium (when Gymnasium is installed; this module itself never imports it).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field

FAMILIES = {
    "soft_soil": (
        "tracked_env.envs.soft_soil:TrackedSoftSoilEnv",
        "tracked_env.envs.vector:TrackedSoftSoilVectorEnv",
    ),
    "terrain": (
        "tracked_env.envs.terrain_env:TrackedTerrainEnv",
        "tracked_env.envs.vector:TrackedTerrainVectorEnv",
    ),
}
"""Family -> (entry point, vector entry point)."""

V1_ACCEL_MAX_M_S2 = 2.0
"""[m/s^2] The v1 drive's rate limit on |a_x| (``accel_max_m_s2``; docs/environment.md,
"Speed command"): about half of what Kar's vehicle can carry on Kar's dry sand at 1 m/s
(4.6 m/s^2, ``tracked-env limits``), and more than the default distribution's soft soils
carry, so that a full-speed command digs the vehicle in there."""


TERRAIN_V1 = {
    "accel_max_m_s2": V1_ACCEL_MAX_M_S2,
    "observe_headroom": True,
    "map_radius_m": 60.0,
    "map_resolution_m": 120.0 / 36,
    "map_frame": "arena",
    "near_map_radius_m": 40.0,
    "near_map_resolution_m": 2.0,
    "observation_format": "dict",
    "detour_check": "full",
    "arena_exit": "fail",
    "route_map": "prior",
}
"""What TrackedTerrain-v1 sets over v0's keywords at every level (docs/environment.md,
"TrackedTerrain-v1"): v1's rate-limited speed command and headroom entry, a map view of the
prior map at 3 1/3 m per cell over the whole 120 m arena in the arena's frame (37 x 37 cells,
the same all episode; the vehicle's pose in the vector), a near map view of the prior map at
2 m per cell reaching 40 m (where a
coarser map misplaces the soil edges and slopes that decide the route), the Dict
observation, the planner's full search for episodes drawn on the fly (``task_bank=None``),
leaving the map ending the episode as a failure, with its penalty and cost
(``arena_exit``: v0's truncation let a learner leave the map rather than risk a failure),
and the opt-in route hint searched on the prior map (``route_map``), not on the truth."""

LEVELS = {
    "easy": {
        "terrain_config": {"max_slope_deg": 25.0},
        "features_per_episode": 0,
        "goal_distance_m": [20.0, 40.0],
    },
    "medium": {"terrain_config": {"max_slope_deg": 30.0}, "goal_distance_m": [35.0, 65.0]},
    "hard": {},
}
"""TrackedTerrain-v1's levels over ``TERRAIN_V1`` (each with its own task bank, of the same
name): Easy, gentler hills (the steepest node at 25 deg) without obstacle features and goals
20-40 m away; Medium, 30 deg hills, one feature, goals 35-65 m away; Hard, v0's defaults
(40 deg hills, one feature, goals 50-90 m away), all on v0's clay palette."""


def terrain_v1(level: str) -> dict:
    """The keywords of TrackedTerrain-v1 at ``level`` (a key of ``LEVELS``)."""
    return {**TERRAIN_V1, **LEVELS[level], "task_bank": level}


@dataclass(frozen=True)
class EnvEntry:
    """One registered env id (see the module doc)."""

    id: str
    family: str
    """A key of ``FAMILIES``."""
    max_episode_steps: int
    """[segments] The registration's time limit (the env's own ``max_steps`` default)."""
    kwargs: dict = field(default_factory=dict)
    """Constructor keywords over the class's defaults."""

    @property
    def entry_point(self) -> str:
        return FAMILIES[self.family][0]

    @property
    def vector_entry_point(self) -> str:
        return FAMILIES[self.family][1]


ENVS = (
    EnvEntry("TrackedSoftSoil-v0", "soft_soil", 100),
    EnvEntry(
        "TrackedSoftSoil-v1",
        "soft_soil",
        100,
        {"speed_ramp": True, "accel_max_m_s2": V1_ACCEL_MAX_M_S2, "observe_headroom": True},
    ),
    EnvEntry("TrackedTerrain-v0", "terrain", 200),
    *(EnvEntry(f"TrackedTerrain{level.title()}-v1", "terrain", 200, terrain_v1(level)) for level in LEVELS),
)
"""Every registered id, in order."""

ENV_IDS = tuple(e.id for e in ENVS)


def env_entry(env_id: str) -> EnvEntry:
    """The table's row of ``env_id`` (ValueError naming the registered ids)."""
    for entry in ENVS:
        if entry.id == env_id:
            return entry
    raise ValueError(f"env_id must be one of {', '.join(ENV_IDS)}, got {env_id!r}")


def env_family(env_id: str) -> str:
    """The family ("soft_soil" or "terrain") of a registered ``env_id``."""
    return env_entry(env_id).family


def register(gym) -> None:
    """Register every row of ``ENVS`` with the ``gym`` module (an id already there is left).

    An older version stays a supported benchmark (its published results keep their
    meaning), so Gymnasium's "is out of date" nudge on ``make`` of it, a DeprecationWarning
    with colour codes in every log, is silenced for these ids only."""
    for entry in ENVS:
        if entry.id not in gym.registry:
            gym.register(
                id=entry.id,
                entry_point=entry.entry_point,
                vector_entry_point=entry.vector_entry_point,
                max_episode_steps=entry.max_episode_steps,
                kwargs=dict(entry.kwargs),
            )
        warnings.filterwarnings(
            "ignore",
            category=DeprecationWarning,
            message=rf".*The environment {re.escape(entry.id)} is out of date",
        )
