"""The terrain family's Gymnasium and SB3 conventions: registration, both checkers,
determinism, pickling, vector envs and fuzzing for every registered terrain id
(``tracked_env.registration.ENVS``: TrackedTerrain-v0 and the v1 levels, whose Dict
observations the helpers compare), and the validation of every keyword (one class)."""

import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from envkit import (
    assert_gymnasium_checker_passes,
    assert_pickled_clone_continues,
    assert_same_rollout,
    assert_sb3_checker_passes,
    obs_arrays,
    rollout,
    same_obs,
)
from terrainkit import SAND, TERRAIN_IDS, flat_terrain, make_terrain_env

from tracked_env.config import ConfigError
from tracked_env.envs.episodes import OUTCOMES
from tracked_env.envs.terrain_config import DEFAULT_MAX_STEPS, TERRAIN_ENV_SCHEMA

by_id = pytest.mark.parametrize("env_id", TERRAIN_IDS)


def row_env(env_id, **kwargs):
    """The single env of ``env_id``'s row (its keywords, then ``kwargs``)."""
    return make_terrain_env(**{**gym.spec(env_id).kwargs, **kwargs})


def finite(obs) -> bool:
    return all(np.all(np.isfinite(x)) for x in obs_arrays(obs))


@by_id
def test_registration_matches_the_default_time_limit(env_id):
    spec = gym.spec(env_id)
    assert spec.entry_point == "tracked_env.envs.terrain_env:TrackedTerrainEnv"
    assert spec.vector_entry_point == "tracked_env.envs.vector:TrackedTerrainVectorEnv"
    assert spec.max_episode_steps == DEFAULT_MAX_STEPS == row_env(env_id).max_steps


def test_make_with_module_prefix_in_a_fresh_interpreter():
    code = (
        "import sys, gymnasium as gym\n"
        "assert 'tracked_env' not in sys.modules\n"
        "env = gym.make('tracked_env:TrackedTerrain-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "print(type(env.unwrapped).__name__, obs.shape[0] == env.observation_space.shape[0])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["TrackedTerrainEnv", "True"]


@by_id
@pytest.mark.parametrize(
    "kwargs",
    [{}, {"perception": "noisy", "noise_std": 0.1}, {"perception": "none"}, {"render_mode": "rgb_array"}],
)
def test_gymnasium_env_checker_passes_without_warnings(env_id, kwargs):
    assert_gymnasium_checker_passes(env_id, kwargs)


@by_id
def test_sb3_env_checker_passes_without_warnings(env_id):
    assert_sb3_checker_passes(row_env(env_id, perception="noisy"))


@by_id
def test_same_seed_same_actions_same_trajectory(env_id):
    # gentle actions, so that episodes last a few steps
    actions = np.random.default_rng(5).uniform(-0.8, -0.3, (40, 2)).astype(np.float32) * [1, 0.2]
    kw = dict(perception="noisy", noise_std=0.02)
    if gym.spec(env_id).kwargs.get("task_bank") is None:  # a bank's soils are its own
        kw["soil_perturbation"] = 0.1
    a = rollout(row_env(env_id, **kw), 11, actions)
    b = rollout(row_env(env_id, **kw), 11, actions)
    c = rollout(row_env(env_id, **kw), 12, actions)
    assert_same_rollout(a, b)
    assert not same_obs(a[0], c[0])
    assert len(a) > len(actions)  # episodes ended and were reset within the run


@by_id
def test_env_pickles_and_continues_identically(env_id):
    env = row_env(env_id, render_mode="rgb_array", perception="noisy")
    env.reset(seed=4)
    env.step(env.manoeuvre_to_action(0.8, 0.0))
    env.render()  # a live figure must not stop pickling
    assert_pickled_clone_continues(env, [env.manoeuvre_to_action(v, 0.0) for v in (1.0, 1.2, 1.0)])


@by_id
@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(env_id, mode):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode)
    obs, info = envs.reset(seed=[1, 2])
    assert obs in envs.observation_space
    assert all(x.shape[0] == 2 for x in obs_arrays(obs))
    keys = set()
    for _ in range(15):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
        assert obs in envs.observation_space and finite(obs) and np.all(np.isfinite(rew))
        keys |= set(info)  # a step on which both sub-envs autoreset carries the reset's info
    assert {"cost", "grade_rad", "substeps"} <= keys
    envs.close()


@by_id
def test_sb3_subprocvecenv(env_id):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("tracked_env:" + env_id, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    obs = venv.reset()
    space = venv.observation_space
    shapes = [s.shape for s in obs_arrays(space.spaces)] if isinstance(obs, dict) else [space.shape]
    assert [x.shape for x in obs_arrays(obs)] == [(2, *shape) for shape in shapes]
    for _ in range(15):
        obs, rew, done, infos = venv.step(np.stack([venv.action_space.sample() for _ in range(2)]))
        assert finite(obs) and all("side_slope_rad" in i for i in infos)
    venv.close()


# ------------------------------------------------------------------ fuzzing


def _finite_numbers(value, where="info"):
    if isinstance(value, dict):
        for k, v in value.items():
            _finite_numbers(v, f"{where}[{k!r}]")
    elif isinstance(value, (float, int)) and not isinstance(value, bool):
        assert math.isfinite(value), where


# extreme settings, most of which leave no safe route the detour check could find (it
# would refuse every draw): the step itself is fuzzed, without the check, and for a row
# with a task bank on episodes drawn on the fly (they are not the bank's); its own
# keywords alone on its bank
@by_id
@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"perception": "noisy", "perception_noise_std": 10.0, "noise_std": 10.0},
        {"dt_s": 60.0, "speed_max_m_s": 20.0, "radius_min_m": 50.0, "max_turn_deg": 180.0},
        {"radius_min_m": 1e-3, "speed_max_m_s": 0.6, "max_turn_deg": 180.0},
        {"dt_s": 1e-3, "speed_min_m_s": 1e-3, "speed_max_m_s": 1e-3, "max_steps": 3},
        {
            "terrain_config": {"max_slope_deg": 79.0, "roughness": 5.0, "size_m": 60.0},
            "goal_distance_m": [5.0, 30.0],
            "features_per_episode": 3,
            "soil_perturbation": 0.9,
        },
        {
            "perception_radius_m": 100.0,
            "perception_resolution_m": 25.0,
            "height_scale_m": 1e-3,
            "max_step_m": 1e-2,
            "max_turn_deg": 180.0,
        },
    ],
)
def test_fuzzing_never_yields_nan(env_id, kwargs):
    env = row_env(env_id, detour_check="none", **({"task_bank": None, **kwargs} if kwargs else {}))
    rng = np.random.default_rng(0)
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        for _ in range(25):
            assert env.observation_space.contains(obs)
            action = rng.uniform(-1.5, 1.5, 2)
            if seed % 2:  # gentle (slow, mild turns): longer episodes
                action = action * [0.3, 0.2] - [0.7, 0.0]
            obs, reward, term, trunc, info = env.step(action.astype(np.float32))
            assert math.isfinite(reward)
            _finite_numbers(info)
            assert info["outcome"] in (None, *OUTCOMES)
            if term or trunc:
                break
        assert env.observation_space.contains(obs)


# ------------------------------------------------------------------ keyword validation


def test_unknown_key_is_named():
    with pytest.raises(ConfigError, match="unknown key.*max_speed.*allowed keys"):
        make_terrain_env(max_speed=3.0)
    with pytest.raises(ConfigError, match="terrain_config.*unknown key.*hills"):
        make_terrain_env(terrain_config={"hills": 3})
    with pytest.raises(ValueError, match="reset options.*colour"):
        make_terrain_env().reset(options={"colour": "red"})


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dt_s": 0.0}, r"dt_s \[s\]"),
        ({"speed_min_m_s": 3.0, "speed_max_m_s": 2.0}, r"speed_max_m_s \[m/s\]"),
        ({"goal_distance_m": [50.0, 200.0]}, r"goal_distance_m \[m\]"),
        ({"goal_distance_m": [2.0, 20.0], "goal_radius_m": 3.0}, r"goal_radius_m \[m\]"),
        ({"edge_margin_m": 70.0}, r"edge_margin_m \[m\]"),
        ({"perception": "sonar"}, "perception"),
        ({"detour_check": "astar"}, "detour_check.*planner.*none"),
        ({"start_speed_m_s": [0.2, 3.0]}, r"start_speed_m_s \[m/s\]"),
        ({"start_speed_m_s": [3.0, 2.0]}, r"start_speed_m_s \[m/s\] must have low <= high"),
        ({"start_speed_m_s": 2.0}, r"start_speed_m_s"),
        ({"perception_radius_m": 2.0, "perception_resolution_m": 3.0}, r"perception_resolution_m \[m\]"),
        ({"perception_noise_std": -1.0}, r"perception_noise_std \[-\]"),
        ({"height_scale_m": 0.0}, r"height_scale_m \[m\]"),
        ({"max_step_m": 0.0}, r"max_step_m \[m\]"),
        ({"max_turn_deg": 200.0}, r"max_turn_deg \[deg\]"),
        ({"dt_s": 3600.0, "speed_max_m_s": 999.0}, r"needs \d+ sub-steps.*at most 10000 \[sub-steps\]"),
        ({"features_per_episode": 5}, r"features_per_episode \[-\]"),
        ({"features": [{"kind": "volcano"}]}, "features.*kind"),
        ({"features": [{"kind": "ridge", "slope_deg": 90.0}]}, r"slope_deg \[deg\]"),
        ({"features": ["ridge"]}, "features must be a list of Feature or feature mappings"),
        ({"terrain_config": {"palette": ["kar-dry-sand"]}}, "palette is set by the env's soils"),
        ({"terrain_config": {"max_slope_deg": 85.0}}, r"max_slope_deg \[deg\]"),
        ({"soils": ["no-such-soil"]}, "no-such-soil"),
        ({"soils": [{"soil": "kar-dry-sand", "weight": 0}]}, r"weight.*\[-\]"),
        ({"terminal_failures": ["sunk"]}, "terminal_failures"),
        ({"terrain": "/nonexistent/map.npz"}, "map file not found"),
        ({"map_frame": "north"}, r"map_frame \[-\] must be one of 'vehicle', 'arena', got 'north'"),
        ({"vehicle": "tank"}, "tank"),
        ({"render_mode": "ascii"}, "render_mode"),
    ],
)
def test_bad_keywords_are_named(kwargs, match):
    with pytest.raises((ConfigError, ValueError), match=match):
        make_terrain_env(**kwargs)


def test_every_schema_key_is_a_public_attribute():
    env = make_terrain_env(terrain=flat_terrain())
    for key in TERRAIN_ENV_SCHEMA:
        assert hasattr(env, key), key
    assert env.terrain is env.config.terrain


def test_bad_reset_options_are_named():
    env = make_terrain_env(terrain=flat_terrain(palette=(SAND,)))
    with pytest.raises(ValueError, match="goal"):
        env.reset(options={"start": (0.0, 0.0, 0.0), "goal": (500.0, 0.0)})
