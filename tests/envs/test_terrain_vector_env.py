"""The native vector env of TrackedTerrain-v0 (tracked_env.envs.vector.TrackedTerrainVectorEnv):
API and spaces, the trajectory identity with gymnasium's SyncVectorEnv over single envs
(SAME_STEP autoresets, every info key and mask, final_obs and final_info) for each
perception mode, the route hint, waypoints and a fixed terrain, TimeLimit truncation,
kwargs validation, NaN actions, pickling, fuzzing."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from terrainkit import TERRAIN_ID, flat_terrain
from test_vector_env import (
    assert_fuzz_is_finite,
    assert_pickle_continues,
    assert_time_limit_truncates,
    assert_validated_alike,
    reset_alike,
    step_alike,
)

from tracked_env.envs.terrain_env import TrackedTerrainEnv
from tracked_env.envs.vector import TrackedTerrainVectorEnv

EASY = {"goal_distance_m": [15.0, 30.0], "features_per_episode": 0, "goal_radius_m": 3.0}
"""Short episodes on generated terrain without obstacles: some reach the goal."""


def make_vec(n, **kwargs):
    return gym.make_vec(TERRAIN_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def make_sync(n, **kwargs):
    return SyncVectorEnv(
        [lambda: gym.make(TERRAIN_ID, **kwargs) for _ in range(n)], autoreset_mode=AutoresetMode.SAME_STEP
    )


def pursuit(obs, rng, spread=0.6):
    """Actions that head for the target (the observation's goal bearing) at a random speed,
    with random steering on top, so that episodes both reach goals and fail."""
    n = len(obs)
    steer = np.clip(2.0 * obs[:, 1] + rng.uniform(-spread, spread, n), -1.0, 1.0)
    speed = rng.uniform(-1.0, 0.2, n)
    return np.stack((speed, steer), axis=1).astype(np.float32)


def compare(kwargs, n=3, steps=150, seed=5, options=None):
    """Step the native env and SyncVectorEnv over single envs with the same actions; returns
    the episode ends and successes seen."""
    native, sync = make_vec(n, **kwargs), make_sync(n, **kwargs)
    obs = reset_alike(native, sync, seed, options)
    rng = np.random.default_rng(seed)
    ends = successes = 0
    for _ in range(steps):
        got = step_alike(native, sync, pursuit(obs, rng))
        obs = got[0]
        done = got[2] | got[3]
        ends += int(done.sum())
        final = got[4].get("final_info", {})
        successes += int(np.sum(final.get("is_success", [])))
    native.close()
    sync.close()
    return ends, successes


def test_make_vec_gives_a_vector_env_with_the_single_env_s_spaces():
    envs = make_vec(2, perception="noisy")
    assert isinstance(envs, VectorEnv) and isinstance(envs.unwrapped, TrackedTerrainVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    single = gym.make(TERRAIN_ID, perception="noisy")
    assert envs.single_observation_space == single.observation_space
    assert envs.observation_space.shape == (2, *single.observation_space.shape)
    assert envs.action_space.shape == (2, 2)
    assert envs.observation_space.dtype == envs.action_space.dtype == np.float32
    assert envs.unwrapped.max_episode_steps == 200  # from the registration, as gym.make
    obs, infos = envs.reset(seed=0)
    assert obs in envs.observation_space
    assert infos["_soil"].all() and infos["_grade_rad"].all() and infos["_side_slope_rad"].all()


@pytest.mark.parametrize(
    "kwargs",
    [
        {**EASY, "max_steps": 12},  # class soil, time limits
        {**EASY, "perception": "noisy", "noise_std": 0.02},  # both noise draws
        {"perception": "none", "terminal_failures": ["rollover", "immobilised"], "max_steps": 30},
        {**EASY, "accel_max_m_s2": 1.0, "max_steps": 12},  # the rate-limited ramp
    ],
)
def test_env_k_is_the_single_env_reset_with_seed_plus_k_bit_for_bit(kwargs):
    """Observations, rewards, terminations, truncations and every info (but the verdict)
    identical to SyncVectorEnv's over 150 steps with many autoresets."""
    ends, successes = compare(kwargs)
    assert ends >= 10
    if kwargs.get("goal_distance_m"):
        assert successes >= 1


def test_the_route_hint_and_a_fixed_terrain_with_waypoints_match_single_envs():
    ends, _ = compare({**EASY, "route_hint": True}, n=2, steps=40)
    assert ends >= 2
    options = {
        "start": (0.0, 0.0, 0.0),
        "goal": (24.0, 0.0),
        "waypoints": [(8.0, 0.0), (16.0, 2.0)],
        "speed": 1.0,
    }
    native, sync = (
        make_vec(2, terrain=flat_terrain(), route_hint=True),
        make_sync(2, terrain=flat_terrain(), route_hint=True),
    )
    obs = reset_alike(native, sync, 1, options)
    targets = set()
    for _ in range(25):
        a = np.tile(np.array([-0.6, 0.0], np.float32), (2, 1))
        a[:, 1] = np.clip(2.0 * obs[:, 1], -1, 1)
        got = step_alike(native, sync, a)
        obs = got[0]
        if (got[2] | got[3]).any():
            assert got[4]["final_info"]["is_success"].all()
            break
        targets.add(int(got[4]["waypoints_left"][0]))
    assert targets >= {1, 2} and (got[2] | got[3]).all()  # both waypoints, then the goal


def test_max_episode_steps_truncates_as_gymnasium_s_time_limit():
    envs = make_vec(2, terrain=flat_terrain(), max_episode_steps=5)
    envs.reset(seed=0, options={"start": (-50.0, 0.0, 0.0), "goal": (50.0, 0.0), "speed": 0.5})
    assert_time_limit_truncates(envs, 5)


def test_every_single_env_keyword_is_validated_the_same_way():
    assert_validated_alike(
        TrackedTerrainEnv,
        TrackedTerrainVectorEnv,
        make_vec,
        ({"dt_s": -1.0}, {"perception": "sonar"}, {"features_per_episode": 9}, {"colour": "red"}),
    )


def test_a_nan_action_raises_and_steps_no_env():
    envs = make_vec(3, noise_std=0.01)
    envs.reset(seed=0)
    before = envs.unwrapped._batch.state.copy()
    draws = [env.np_random.bit_generator.state for env in envs.unwrapped.envs]
    bad = np.zeros((3, 2), np.float32)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        envs.step(bad)
    assert np.array_equal(envs.unwrapped._batch.state, before)
    assert [env.np_random.bit_generator.state for env in envs.unwrapped.envs] == draws


def test_a_pickled_vector_env_continues_identically():
    envs = make_vec(2, **EASY, noise_std=0.02, perception="noisy")
    envs.reset(seed=3)
    assert_pickle_continues(envs, np.random.default_rng(4).uniform(-1, 1, (40, 2, 2)).astype(np.float32), 10)


def test_fuzzed_actions_give_no_nan_and_stay_in_the_spaces():
    envs = make_vec(4, **EASY, noise_std=0.05, perception="noisy")
    envs.reset(seed=11)
    assert_fuzz_is_finite(envs, 60, 12)
