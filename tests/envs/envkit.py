"""Shared helpers of the env tests (importable from tests/envs/test_*.py)."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

from tracked_env import load_soil
from tracked_env.envs.observation import OBS_NAMES
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.registration import ENVS

ENV_ID = "TrackedSoftSoil-v0"
SOFT_SOIL_IDS = tuple(e.id for e in ENVS if e.family == "soft_soil")
"""The registered ids of the soft-soil family (tracked_env.registration.ENVS)."""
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


# ------------------------------------------------------------------ checks both envs share


def assert_gymnasium_checker_passes(env_id, kwargs):
    """gymnasium's env checker (render check included) passes on ``gym.make(env_id, **kwargs)``
    without a warning."""
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


def assert_sb3_checker_passes(env):
    """SB3's check_env passes on ``env`` without a warning (skipped without SB3)."""
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(env, warn=True)


def obs_arrays(obs) -> list:
    """The arrays of an observation: a ``Dict`` observation's entries in key order, or the
    array itself."""
    return [obs[k] for k in sorted(obs)] if isinstance(obs, dict) else [obs]


def same_obs(a, b) -> bool:
    """Two observations (arrays, or dicts of arrays) are identical, bit for bit."""
    if isinstance(a, dict) != isinstance(b, dict) or (isinstance(a, dict) and a.keys() != b.keys()):
        return False
    return all(np.array_equal(x, y) for x, y in zip(obs_arrays(a), obs_arrays(b)))


def rollout(env, seed, actions):
    """Reset with ``seed`` and step ``actions`` (resetting after each episode end): the
    observations of the resets and, per step, (obs, reward, terminated, truncated, cost,
    failure, energy_j, pose)."""
    out = [env.reset(seed=seed)[0]]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info["cost"], info["failure"], info["energy_j"], env.pose))
        if term or trunc:
            out.append(env.reset()[0])
    return out


def assert_same_rollout(a, b):
    """Two ``rollout`` records are identical, bit for bit."""
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, tuple):
            assert same_obs(x[0], y[0]) and x[1:] == y[1:]
        else:
            assert same_obs(x, y)


def assert_pickled_clone_continues(env, actions):
    """A pickled copy of ``env`` (mid-episode, rendered) steps ``actions`` exactly as the
    original does and renders frames of the same shape; closes ``env``."""
    clone = pickle.loads(pickle.dumps(env))
    for a in actions:
        r1, r2 = env.step(a), clone.step(a)
        assert same_obs(r1[0], r2[0]) and r1[1:4] == r2[1:4]
    assert clone.render().shape == env.render().shape
    env.close()
