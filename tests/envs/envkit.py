"""Shared helpers of the env tests (importable from tests/envs/test_*.py)."""

from tracked_env import load_soil
from tracked_env.envs.observation import OBS_NAMES
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv

ENV_ID = "TrackedSoftSoil-v0"
I = {name: k for k, name in enumerate(OBS_NAMES)}
"""Observation index by entry name."""
# a soft state of Kar's sand: tight turns immobilise the vehicle (mu_r about 0.37)
SOFT = load_soil("kar-dry-sand").replace(name="soft-sand", cone_index_pa=80e3)


def make(**kw):
    return TrackedSoftSoilEnv(**kw)


def forced(env, soil="kar-dry-sand", goal=(45.0, 0.0), seed=0):
    return env.reset(seed=seed, options={"soil": soil, "goal": goal})


def act(env, speed, kappa):
    return env.manoeuvre_to_action(speed, kappa)
