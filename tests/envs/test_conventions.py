"""Gymnasium and SB3 conventions: registration, checkers, determinism, pickling, vector envs,
for every registered soft-soil id (``tracked_env.registration.ENVS``)."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from envkit import (
    SOFT_SOIL_IDS,
    act,
    assert_gymnasium_checker_passes,
    assert_pickled_clone_continues,
    assert_same_rollout,
    assert_sb3_checker_passes,
    make,
    rollout,
)

import tracked_env
from tracked_env.envs.config import DEFAULT_MAX_STEPS
from tracked_env.envs.observation import OBS_NAMES
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.registration import ENVS

by_id = pytest.mark.parametrize("env_id", SOFT_SOIL_IDS)


# ------------------------------------------------------------------ Gymnasium / SB3 conventions


@by_id
def test_registration_is_idempotent_and_matches_the_default_time_limit(env_id):
    import importlib

    importlib.reload(tracked_env)
    importlib.reload(tracked_env)
    spec = gym.spec(env_id)
    assert spec.entry_point == "tracked_env.envs.soft_soil:TrackedSoftSoilEnv"
    assert spec.vector_entry_point == "tracked_env.envs.vector:TrackedSoftSoilVectorEnv"
    assert spec.max_episode_steps == DEFAULT_MAX_STEPS
    assert sum(1 for k in gym.registry if k == env_id) == 1


def test_every_table_row_is_registered_with_its_kwargs():
    from tracked_env.envs.terrain_config import DEFAULT_MAX_STEPS as TERRAIN_MAX_STEPS

    limits = {"soft_soil": DEFAULT_MAX_STEPS, "terrain": TERRAIN_MAX_STEPS}
    for entry in ENVS:
        spec = gym.spec(entry.id)
        assert (spec.kwargs, spec.max_episode_steps) == (entry.kwargs, limits[entry.family])


def test_v1_ramps_speed_changes_with_the_rate_limit_and_observes_the_headroom_by_default():
    v0, v1 = gym.make("TrackedSoftSoil-v0").unwrapped, gym.make("TrackedSoftSoil-v1").unwrapped
    assert (v0.speed_ramp, v0.accel_max_m_s2, v0.observe_headroom) == (False, float("inf"), False)
    assert (v1.speed_ramp, v1.accel_max_m_s2, v1.observe_headroom) == (True, 2.0, True)
    # the same class: v1 is config over v0's, its observation v0's plus the headroom
    assert type(v0) is type(v1)
    assert v1.obs_names == (*v0.obs_names, "accel_headroom") == (*OBS_NAMES, "accel_headroom")
    assert v1.observation_space.shape == (len(OBS_NAMES) + 1,)


def test_make_with_module_prefix_in_a_fresh_interpreter():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'tracked_env' not in sys.modules\n"
        "env = gym.make('tracked_env:TrackedSoftSoil-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "print(type(env.unwrapped).__name__, obs.shape, env.spec.max_episode_steps)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["TrackedSoftSoilEnv", f"({len(OBS_NAMES)},)", str(DEFAULT_MAX_STEPS)]


@by_id
@pytest.mark.parametrize(
    "kwargs", [{}, {"observe_soil": True, "noise_std": 0.1}, {"render_mode": "rgb_array"}]
)
def test_gymnasium_env_checker_passes_without_warnings(env_id, kwargs):
    assert_gymnasium_checker_passes(env_id, kwargs)


@by_id
def test_sb3_env_checker_passes_without_warnings(env_id):
    assert_sb3_checker_passes(TrackedSoftSoilEnv(**gym.spec(env_id).kwargs))


@by_id
def test_same_seed_same_actions_same_trajectory(env_id):
    actions = np.random.default_rng(5).uniform(-0.6, 0.6, (150, 2)).astype(np.float32)
    kw = {**gym.spec(env_id).kwargs, "noise_std": 0.02}
    a = rollout(make(**kw), 11, actions)
    b = rollout(make(**kw), 11, actions)
    c = rollout(make(**kw), 12, actions)
    assert_same_rollout(a, b)
    assert not np.array_equal(a[0], c[0])


@by_id
def test_env_pickles_and_continues_identically(env_id):
    env = make(render_mode="rgb_array", **gym.spec(env_id).kwargs)
    env.reset(seed=4)
    env.step(act(env, 2.0, 0.05))
    env.render()  # a live figure must not stop pickling
    actions = np.random.default_rng(2).uniform(-0.5, 0.5, (10, 2)).astype(np.float32)
    assert_pickled_clone_continues(env, actions)


@by_id
@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(env_id, mode):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
    obs, info = envs.reset(seed=[1, 2])
    assert obs.shape == (2, *gym.spec(env_id).make().observation_space.shape)
    assert obs.dtype == np.float32
    keys = set()
    for _ in range(30):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        keys |= set(info)  # a step on which both sub-envs autoreset carries the reset's info
    assert {"cost", "is_success"} <= keys
    envs.close()


@by_id
def test_sb3_make_vec_env_with_subprocesses(env_id):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # the module prefix makes each (forkserver) worker import tracked_env, which registers it
    venv = make_vec_env("tracked_env:" + env_id, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    obs = venv.reset()
    assert obs.shape == (2, *gym.spec(env_id).make().observation_space.shape)
    for _ in range(30):
        obs, rew, done, infos = venv.step(np.stack([venv.action_space.sample() for _ in range(2)]))
        assert np.all(np.isfinite(obs)) and all("cost" in i for i in infos)
    venv.close()


def test_making_v0_gives_no_out_of_date_warning():
    """v0 stays a supported benchmark beside v1: no Gymnasium nudge in the user's logs."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        tracked_env.registration.register(gym)  # the package's filters over "default"
        gym.make("TrackedSoftSoil-v0").close()
    assert not [w for w in caught if "out of date" in str(w.message)]
