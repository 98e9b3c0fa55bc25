"""The SB3 adapter over the native vector env (``vec_env: native``): the same steps, rewards
(with the cost penalty), Monitor episode statistics and infos as SB3's DummyVecEnv over the
single envs, and a tiny PPO training with VecNormalize and EvalCallback on it."""

import numpy as np
import pytest
import yaml

from tracked_env.agents.config import load_ppo_config, validate_ppo_config
from tracked_env.agents.envs import build_vec_env, check_env
from tracked_env.agents.native import NativeVecEnv
from tracked_env.agents.train import train
from tracked_env.agents.wrappers import CostPenalty, FailureCost
from tracked_env.config import ConfigError

KWARGS = {"failure_penalty": 30.0, "noise_std": 0.01}


KEYS = ("cost", "is_success", "failure", "outcome", "soil", "reward_terms", "TimeLimit.truncated")
"""Info keys both VecEnvs must give alike."""


def _step_alike(native, dummy, n, steps, rng, bounds, keys, check=lambda got: True) -> int:
    """Step both VecEnvs with the same random actions (each in ``bounds``): the same
    observations, dones, rewards (DummyVecEnv keeps float32 rewards; the native adapter
    float64, as SubprocVecEnv), info ``keys`` and Monitor episodes, ``check(info)`` on every
    native info; returns the episodes seen."""
    episodes = 0
    for _ in range(steps):
        actions = rng.uniform(*bounds, (n, 2)).astype(np.float32)
        obs, rewards, dones, infos = native.step(actions)
        obs_d, rewards_d, dones_d, infos_d = dummy.step(actions)
        assert np.array_equal(obs, obs_d) and np.array_equal(dones, dones_d)
        assert rewards.dtype == np.float64 and np.array_equal(rewards.astype(np.float32), rewards_d)
        for got, want in zip(infos, infos_d):
            for key in keys:
                assert got[key] == want[key], key
            assert check(got)
            assert ("episode" in got) == ("episode" in want)
            if "episode" in want:
                episodes += 1
                assert (got["episode"]["r"], got["episode"]["l"]) == (
                    want["episode"]["r"],
                    want["episode"]["l"],
                )
                assert np.array_equal(got["terminal_observation"], want["terminal_observation"])
    return episodes


def _cfg(vec_env, **extra):
    """A resolved training config (agents/config.py) with these keys."""
    return validate_ppo_config(
        {"n_timesteps": 1000, "env_kwargs": dict(KWARGS), "cost_penalty": 0.3, "vec_env": vec_env, **extra},
        "cfg.yaml",
    )


def _failure_costed(got: dict) -> bool:
    """A native info under ``failure_cost: to_time_limit``: on a step that ends its episode
    in a failure the env's cost plus the steps left to TrackedSoftSoil-v0's 100-step limit,
    else the env's cost."""
    failed = "episode" in got and not got["TimeLimit.truncated"] and not got["is_success"]
    left = 100 - got["episode"]["l"] if failed else 0
    return got["cost"] == got["env_cost"] + left


@pytest.mark.parametrize("cost_penalty, failure_cost", [(0.0, "step"), (0.3, "step"), (0.3, "to_time_limit")])
def test_native_steps_like_dummy_vec_env_over_monitored_single_envs(cost_penalty, failure_cost):
    n, seed = 4, 21
    shaping = {"cost_penalty": cost_penalty, "failure_cost": failure_cost}
    native = build_vec_env({**_cfg("native"), **shaping}, n, seed, "native")
    dummy = build_vec_env({**_cfg("dummy"), **shaping}, n, seed, "dummy")
    shaped = failure_cost == "to_time_limit"
    assert isinstance(native, NativeVecEnv)
    assert np.array_equal(native.reset(), dummy.reset())
    assert [i["soil"] for i in native.reset_infos] == [i["soil"] for i in dummy.reset_infos]
    episodes = _step_alike(
        native,
        dummy,
        n,
        250,
        np.random.default_rng(0),
        (-1.0, 1.0),
        KEYS + ("energy_j", "speed_m_s", "curvature_1_m") + (("env_cost",) if shaped else ()),
        lambda got: (
            ("cost_penalty" in got["reward_terms"]) == (cost_penalty > 0)
            and (_failure_costed(got) if shaped else "env_cost" not in got)
        ),
    )
    assert episodes >= 20
    assert native.env_is_wrapped(CostPenalty) == [cost_penalty > 0] * n
    assert native.env_is_wrapped(FailureCost) == [shaped] * n
    native.close()
    dummy.close()


def test_native_terrain_env_steps_like_dummy_vec_env():
    """The same on TrackedTerrain-v0 (short episodes on generated terrain, the cost penalty)."""
    n, seed = 3, 4
    kwargs = {"goal_distance_m": [15.0, 30.0], "features_per_episode": 0, "noise_std": 0.01}
    cfg = validate_ppo_config(
        {
            "n_timesteps": 1000,
            "env_id": "TrackedTerrain-v0",
            "env_kwargs": kwargs,
            "cost_penalty": 0.3,
            "vec_env": "native",
        },
        "cfg.yaml",
    )
    native = build_vec_env(cfg, n, seed, "native")
    dummy = build_vec_env({**cfg, "vec_env": "dummy"}, n, seed, "dummy")
    assert np.array_equal(native.reset(), dummy.reset())
    episodes = _step_alike(
        native, dummy, n, 80, np.random.default_rng(1), (-1.0, 0.3), KEYS + ("substeps", "waypoints_left")
    )
    assert episodes >= 10
    native.close()
    dummy.close()


def test_vec_env_native_needs_a_native_vector_env():
    check_env(_cfg("native"), "cfg.yaml")
    with pytest.raises(ConfigError, match="vec_env: native needs"):
        check_env({**_cfg("native"), "env_id": "Pendulum-v1", "env_kwargs": {}}, "cfg.yaml")
    check_env({**_cfg("native"), "env_id": "TrackedTerrain-v0", "env_kwargs": {}}, "cfg.yaml")


def test_tiny_ppo_run_on_the_native_vector_env(tmp_path):
    """PPO with VecNormalize, EvalCallback, checkpoints and the safety scalars on
    ``vec_env: native`` (the config key is validated and stored)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    path = tmp_path / "native.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "n_envs": 4,
                "n_timesteps": 1024,
                "seed": 1,
                "n_steps": 64,
                "batch_size": 64,
                "n_epochs": 1,
                "eval_freq": 512,
                "n_eval_episodes": 2,
                "save_freq": 512,
                "policy_kwargs": {"net_arch": [8]},
                "cost_penalty": 0.3,
                "vec_env": "native",
            }
        )
    )
    assert load_ppo_config(path)["vec_env"] == "native"
    run_dir, status = train(path, runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)
    assert status == "completed"
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "eval/evaluations.npz",
        "best/best_model.zip",
        "best/vecnormalize.pkl",
        "checkpoints/ppo_vecnormalize_1024_steps.pkl",
    ):
        assert (run_dir / name).is_file(), name
    evaluations = np.load(run_dir / "eval" / "evaluations.npz")
    assert evaluations["results"].shape == (2, 2) and evaluations["successes"].shape == (2, 2)
    events = next((run_dir / "tb").rglob("events.out.tfevents.*"))
    tags = EventAccumulator(str(events)).Reload().Tags()["scalars"]
    assert {
        "safety/episode_cost",
        "safety/success_rate",
        "failures/lateral_skid",
        "rollout/ep_rew_mean",
        "eval/mean_reward",
    } <= set(tags)


def test_ppo_on_native_learns_exactly_what_it_learns_on_subproc(tmp_path):
    """The same config and seed on ``vec_env: native`` and ``vec_env: subproc``: the same
    env streams (env k seeded seed + k), float64 rewards and episode statistics, so the same
    trained parameters."""
    import torch as th
    from stable_baselines3 import PPO

    params = {}
    for vec_env in ("native", "subproc"):
        path = tmp_path / f"{vec_env}.yaml"
        path.write_text(
            yaml.safe_dump(
                {
                    "n_envs": 2,
                    "n_timesteps": 512,
                    "seed": 5,
                    "n_steps": 128,
                    "batch_size": 64,
                    "n_epochs": 2,
                    "eval_freq": 10_000,
                    "n_eval_episodes": 1,
                    "save_freq": 10_000,
                    "policy_kwargs": {"net_arch": [8]},
                    "cost_penalty": 0.3,
                    "vec_env": vec_env,
                    "env_kwargs": {"noise_std": 0.01},
                }
            )
        )
        run_dir, _ = train(path, runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)
        params[vec_env] = PPO.load(run_dir / "model.zip", device="cpu").policy.state_dict()
    assert params["native"].keys() == params["subproc"].keys()
    for key, value in params["native"].items():
        assert th.equal(value, params["subproc"][key]), key
