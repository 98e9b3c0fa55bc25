"""The PPO YAML config: every key validated, errors before any training starts."""

from pathlib import Path

import pytest

from tracked_env.agents.config import MAX_TRAIN_SEED, SCHEMA, load_ppo_config, validate_ppo_config
from tracked_env.agents.evaluation import EVAL_SEED_BASE, TRAINING_ONLY_KWARGS, evaluation_env_kwargs
from tracked_env.agents.train import EVAL_SEED_OFFSET, train
from tracked_env.config import ConfigError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize("name", ["ppo.yaml", "ppo_quick.yaml"])
def test_shipped_configs_are_valid_and_complete(name):
    raw_keys = set(__import__("yaml").safe_load((CONFIGS / name).read_text()))
    cfg = load_ppo_config(CONFIGS / name)
    assert set(cfg) == set(SCHEMA)
    # the shipped configs spell out every hyperparameter (nothing left to a default)
    assert set(SCHEMA) - raw_keys <= {"target_kl"}
    assert cfg["env_id"] == "TrackedSoftSoil-v0"
    assert cfg["vec_env"] == "subproc"
    # --pretrained evaluates with the default env: training may only change the soil draw
    # and the reward weights, never the spaces (observe_soil) or the task
    assert set(cfg["env_kwargs"]) <= set(TRAINING_ONLY_KWARGS)
    assert evaluation_env_kwargs(cfg["env_kwargs"]) == {}


def test_defaults_filled_and_normalize_bool():
    cfg = validate_ppo_config({"n_timesteps": 10, "normalize": False}, "x.yaml")
    assert cfg["normalize"] == {"norm_obs": False, "norm_reward": False, "clip_obs": 10.0,
                                "clip_reward": 10.0}
    assert cfg["policy_kwargs"]["net_arch"] == [64, 64]
    # resolved defaults are fresh objects, not the schema's
    cfg["env_kwargs"]["x"] = 1
    assert validate_ppo_config({"n_timesteps": 10}, "x.yaml")["env_kwargs"] == {}


@pytest.mark.parametrize("data, message", [
    ({"n_timesteps": 10, "learning_rat": 1e-3, "gama": 0.9},
     "x.yaml: unknown key(s) learning_rat, gama; allowed keys: env_id"),
    ({}, "x.yaml: missing required key(s) n_timesteps [steps]"),
    ({"n_timesteps": 10, "gamma": 1.5}, "x.yaml: gamma [-] must be in (0, 1], got 1.5"),
    ({"n_timesteps": 10, "learning_rate": "fast"}, "learning_rate [1/step] must be a number"),
    ({"n_timesteps": 2.5}, "n_timesteps [steps] must be an integer"),
    ({"n_timesteps": 10, "seed": MAX_TRAIN_SEED + 1}, "seed [-] must be in [0, 999999]"),
    ({"n_timesteps": 10, "vec_env": "threads"}, "vec_env [-] must be one of 'subproc', 'dummy'"),
    ({"n_timesteps": 10, "policy_kwargs": {"net_arch": [64, 0]}}, "net_arch [units] must be"),
    ({"n_timesteps": 10, "policy_kwargs": {"activation": "tanh"}},
     "x.yaml: policy_kwargs: unknown key(s) activation"),
    ({"n_timesteps": 10, "normalize": {"norm_obs": "yes"}},
     "x.yaml: normalize: norm_obs [-] must be true or false"),
    ({"n_timesteps": 10, "n_envs": 2, "n_steps": 100, "batch_size": 64},
     "batch_size [steps] must divide n_steps * n_envs = 200"),
])
def test_errors_name_file_and_key(data, message):
    with pytest.raises(ConfigError) as err:
        validate_ppo_config(data, "x.yaml")
    assert message in str(err.value)


def test_eval_seeds_are_disjoint_from_training_seeds():
    assert MAX_TRAIN_SEED + EVAL_SEED_OFFSET + 64 < EVAL_SEED_BASE


def test_bad_yaml_and_bad_env_kwargs_fail_before_training(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("n_timesteps: 100\nn_envs: [2\n")
    with pytest.raises(ConfigError, match="bad.yaml: cannot read YAML"):
        train(bad, runs_dir=tmp_path / "runs")
    env_bad = tmp_path / "env_bad.yaml"
    env_bad.write_text("n_timesteps: 100\nn_envs: 1\nn_steps: 64\nbatch_size: 64\n"
                       "env_kwargs: {speed_max_m_s: -1.0}\n")
    with pytest.raises(ConfigError, match=r"env_bad.yaml: env_id/env_kwargs rejected.*speed_max_m_s"):
        train(env_bad, runs_dir=tmp_path / "runs")
    assert not (tmp_path / "runs").exists()  # nothing written, nothing trained


def test_existing_run_folder_is_not_replaced_silently(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("n_timesteps: 100\n")
    (tmp_path / "runs" / "c").mkdir(parents=True)
    (tmp_path / "runs" / "c" / "keep.txt").write_text("precious")
    with pytest.raises(FileExistsError, match="--overwrite"):
        train(cfg, runs_dir=tmp_path / "runs")
    assert (tmp_path / "runs" / "c" / "keep.txt").read_text() == "precious"


def test_cost_penalty_wrapper_terms_sum_to_the_reward():
    import gymnasium
    import numpy as np

    import tracked_env  # noqa: F401
    from tracked_env.agents.wrappers import CostPenalty

    plain, shaped = gymnasium.make("TrackedSoftSoil-v0"), CostPenalty(gymnasium.make("TrackedSoftSoil-v0"), 0.5)
    rng = np.random.default_rng(1)
    for env in (plain, shaped):
        env.reset(seed=11, options={"soil": "kar-dry-sand"})
    costs = 0
    for _ in range(30):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        _, r0, t0, u0, i0 = plain.step(action)
        _, r1, t1, u1, i1 = shaped.step(action)
        assert (t0, u0) == (t1, u1)
        assert r1 == pytest.approx(r0 - 0.5 * i0["cost"])
        assert r1 == pytest.approx(sum(i1["reward_terms"].values()))
        assert i1["reward_terms"]["cost_penalty"] == -0.5 * i0["cost"]
        costs += i0["cost"]
        if t0 or u0:
            for env in (plain, shaped):
                env.reset(seed=12)
    assert costs > 0  # the penalty was exercised
    with pytest.raises(ValueError, match="penalty"):
        CostPenalty(plain, -1.0)
