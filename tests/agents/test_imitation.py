"""Expert-guided pretraining (agents/imitation.py): the pretrain config block, the
recorder, the fit on a synthetic linear expert, the normalisation statistics, and short
end-to-end trainings on TrackedTerrain-v0 (pretrained closer to the expert, reproducible)."""

import json

import gymnasium
import numpy as np
import pytest
import torch as th
import yaml
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from tracked_env.agents.algos.ppo_lagrangian import CostActorCriticPolicy
from tracked_env.agents.config import MAX_TRAIN_SEED, PRETRAIN_SCHEMA, validate_ppo_config
from tracked_env.agents.imitation import (
    EpisodeData,
    Recorder,
    collect,
    demo_seeds,
    discounted_to_go,
    fit,
    set_normalization,
)
from tracked_env.agents.policy import PPOPolicy
from tracked_env.agents.train import EVAL_SEED_OFFSET, create_envs, create_model, train
from tracked_env.config import ConfigError

BASE = {"n_timesteps": 1000}


# -- config -------------------------------------------------------------------------------


def test_no_pretrain_block_resolves_to_empty():
    assert validate_ppo_config(dict(BASE), "c.yaml")["pretrain"] == {}
    assert validate_ppo_config({**BASE, "pretrain": None}, "c.yaml")["pretrain"] == {}
    assert validate_ppo_config({**BASE, "pretrain": {}}, "c.yaml")["pretrain"] == {}


def test_pretrain_block_fills_defaults():
    pre = validate_ppo_config({**BASE, "pretrain": {"episodes": 50}}, "c.yaml")["pretrain"]
    assert pre == {**{k: key.default for k, key in PRETRAIN_SCHEMA.items()}, "episodes": 50}
    assert pre["expert"] == "planner" and pre["dagger_beta"] == 0.5


@pytest.mark.parametrize(
    "block, words",
    [
        ({"episodes": 0}, ["pretrain", "episodes [episodes]", "[1, 100000]", "got 0"]),
        ({"dagger_beta": 1.5}, ["dagger_beta [-]", "[0, 1]"]),
        ({"learning_rate": 0.0}, ["learning_rate [1/step]"]),
        ({"jobs": 0}, ["jobs [processes]"]),
        ({"batch_size": 2.5}, ["batch_size [samples]"]),
        ({"epoch": 3}, ["unknown key(s) epoch", "epochs"]),
        ({"expert": "sage"}, ["expert", "planner", "'sage'"]),
        ({"episodes": 100_000, "dagger_rounds": 1}, ["episodes + dagger_rounds * dagger_episodes", "100000"]),
    ],
)
def test_bad_pretrain_keys_are_named(block, words):
    with pytest.raises(ConfigError) as err:
        validate_ppo_config({**BASE, "pretrain": block}, "c.yaml")
    for word in words:
        assert word in str(err.value)
    assert str(err.value).startswith("c.yaml: pretrain")


def test_demo_seeds_are_distinct_training_seeds():
    seeds = demo_seeds(7, 5000)
    assert len(seeds) == len(set(seeds.tolist())) == 5000
    assert seeds.min() >= 0 and seeds.max() <= MAX_TRAIN_SEED  # below validation and held-out sets
    assert 7 + EVAL_SEED_OFFSET not in seeds
    assert np.array_equal(seeds, demo_seeds(7, 5000))
    assert np.array_equal(seeds[:100], demo_seeds(7, 100)) and not np.array_equal(
        seeds[:100], demo_seeds(8, 100)
    )


# -- recorder, targets, normalisation, fit ------------------------------------------------


class _Const:
    def __init__(self, value):
        self.value, self.calls = np.asarray(value, dtype=np.float32), 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        return self.value, state


class _Identity:
    def normalize_obs(self, obs):
        return obs


def test_recorder_labels_with_the_expert_and_acts_by_beta():
    expert, learner = _Const([0.5, -0.5]), _Const([-1.0, 1.0])
    for beta, want in ((1.0, expert.value), (0.0, learner.value)):
        rec = Recorder(expert, (learner, _Identity()), beta, np.random.default_rng(0))
        actions = [rec.predict(np.full(3, k, np.float32))[0] for k in range(4)]
        assert all(np.array_equal(a, want) for a in actions)
        assert all(np.array_equal(label, expert.value) for label in rec.labels)
        assert np.array_equal(np.stack(rec.obs)[:, 0], [0, 1, 2, 3])
        assert rec.learner_steps == (4 if beta == 0.0 else 0)
    rec = Recorder(expert, (learner, _Identity()), 0.5, np.random.default_rng(1))
    for _ in range(2000):
        rec.predict(np.zeros(3, np.float32))
    assert abs(rec.learner_steps / 2000 - 0.5) < 0.05


def test_discounted_to_go_closed_form():
    gamma, t = 0.9, np.arange(10)
    assert np.allclose(discounted_to_go(np.ones(10), gamma), (1 - gamma ** (10 - t)) / (1 - gamma))
    assert np.allclose(discounted_to_go(np.array([0.0, 0.0, 2.0]), 0.5), [0.5, 1.0, 2.0])


def _vec_normalize(n_obs=3, **kwargs):
    # Pendulum-v1: a 3-dimensional Box observation, a 1-dimensional action
    assert n_obs == 3
    return VecNormalize(DummyVecEnv([lambda: gymnasium.make("Pendulum-v1")]), **kwargs)


def _episode(obs, labels, rewards, costs, seed=0):
    return EpisodeData(
        seed,
        np.asarray(obs, np.float32),
        np.asarray(labels, np.float32),
        np.asarray(rewards, float),
        np.asarray(costs, float),
        "success",
        0.0,
    )


def test_set_normalization_matches_the_running_statistics():
    rng = np.random.default_rng(2)
    eps = [
        _episode(rng.normal(3.0, 2.0, (n, 3)), np.zeros((n, 1)), rng.normal(size=n), np.zeros(n))
        for n in (5, 8)
    ]
    vn = _vec_normalize(gamma=0.9)
    set_normalization(vn, eps, 0.9)
    obs = np.concatenate([ep.obs for ep in eps])
    # SB3's RunningMeanStd starts from a prior of count 1e-4 (mean 0, var 1)
    assert np.allclose(vn.obs_rms.mean, obs.mean(axis=0), rtol=1e-4)
    assert np.allclose(vn.obs_rms.var, obs.var(axis=0), rtol=1e-4)
    running = []
    for ep in eps:  # VecNormalize: returns = returns * gamma + reward, restarted at each episode
        r = 0.0
        for x in ep.rewards:
            r = r * 0.9 + x
            running.append(r)
    assert np.isclose(vn.ret_rms.var, np.var(running), rtol=1e-4)
    assert np.isclose(vn.ret_rms.mean, np.mean(running), rtol=1e-4)


def test_fit_recovers_a_linear_expert_and_critics():
    """One-step episodes: the expert's action A obs + c, the reward u . obs and the cost
    v . obs are linear, so linear heads (net_arch []) fit them exactly."""
    th.manual_seed(0)
    vn = _vec_normalize(norm_obs=False, norm_reward=False)
    policy = CostActorCriticPolicy(
        vn.observation_space, vn.action_space, lambda _: 1e-3, net_arch=[], log_std_init=-1.0
    )
    rng = np.random.default_rng(3)
    obs = rng.uniform(-1.0, 1.0, (500, 3)).astype(np.float32)
    a, c, u, v = np.array([0.3, -0.5, 0.2]), 0.1, np.array([1.0, 2.0, -1.0]), np.array([0.5, 0.0, 0.5])
    eps = [_episode(o[None], [[o @ a + c]], [o @ u], [o @ v], seed=k) for k, o in enumerate(obs)]
    history = fit(
        policy,
        vn,
        eps,
        epochs=100,
        batch_size=50,
        learning_rate=1e-2,
        gamma=0.99,
        rng=np.random.default_rng(0),
    )
    assert history[-1]["bc_loss"] < 1e-5 and history[-1]["bc_loss"] < history[0]["bc_loss"] / 100
    assert history[-1]["value_loss"] < 1e-4 and history[-1]["cost_value_loss"] < 1e-4
    assert np.allclose(policy.action_net.weight.detach().numpy(), a, atol=5e-3)
    assert np.isclose(policy.action_net.bias.item(), c, atol=5e-3)
    assert np.allclose(policy.value_net.weight.detach().numpy(), u, atol=5e-3)
    assert np.allclose(policy.cost_value_net[0].weight.detach().numpy(), v, atol=5e-3)
    assert np.allclose(policy.log_std.detach().numpy(), -1.0)  # exploration left as configured
    assert not policy.training


# -- end to end on TrackedTerrain-v0 --------------------------------------------------------

TERRAIN = """\
env_id: TrackedTerrain-v0
env_kwargs: {{failure_penalty: 30.0, max_steps: 15}}
cost_penalty: 0.3
n_envs: 2
n_timesteps: 32
n_steps: 16
batch_size: 32
n_epochs: 1
learning_rate: 1.0e-9
eval_freq: 1000000
n_eval_episodes: 1
save_freq: 1000000
vec_env: dummy
seed: 5
policy_kwargs: {{net_arch: [32, 32]}}
pretrain: {{expert: {expert}, episodes: {episodes}, dagger_rounds: 1, dagger_episodes: 3, epochs: 300,
           batch_size: 64, learning_rate: 3.0e-3, jobs: {jobs}}}
"""


def _terrain_config(tmp_path, expert="naive", episodes=8, jobs=1):
    path = tmp_path / f"{expert}_{jobs}.yaml"
    path.write_text(TERRAIN.format(expert=expert, episodes=episodes, jobs=jobs))
    return path


def _weights(run_dir):
    return PPOPolicy.from_dir(run_dir).model.policy.state_dict()


def _closer_to_expert(run_dir, config_path):
    """Mean squared gap to the expert's labels on fresh demonstrations of the run's seeds:
    (pretrained policy as it acts, the same config's untrained policy)."""
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    demos = collect(cfg, demo_seeds(cfg["seed"], cfg["pretrain"]["episodes"]))
    obs, labels = np.concatenate([ep.obs for ep in demos]), np.concatenate([ep.labels for ep in demos])
    trained = PPOPolicy.from_dir(run_dir).predict(obs)[0]
    venv, eval_env = create_envs(cfg)
    untrained = create_model(cfg, venv, run_dir / "untrained", verbose=0)
    fresh = untrained.predict(venv.normalize_obs(obs), deterministic=True)[0]
    venv.close(), eval_env.close()
    return float(np.mean((trained - labels) ** 2)), float(np.mean((fresh - labels) ** 2))


def test_pretrained_terrain_policy_imitates_the_expert_and_is_reproducible(tmp_path):
    config = _terrain_config(tmp_path)
    runs = [
        train(config, name=f"r{k}", runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)[0]
        for k in range(2)
    ]
    meta = json.loads((runs[0] / "meta.json").read_text())
    rounds = meta["pretrain"]["rounds"]
    assert [r["episodes"] for r in rounds] == [8, 3] and [r["beta"] for r in rounds] == [1.0, 0.5]
    assert rounds[0]["learner_share"] == 0.0 and 0.0 < rounds[1]["learner_share"] < 1.0
    assert meta["pretrain"]["samples"] == sum(r["samples"] for r in rounds) > 0
    assert (runs[0] / "tb" / "pretrain").is_dir()
    trained, fresh = _closer_to_expert(runs[0], config)
    assert trained < 0.2 * fresh
    a, b = _weights(runs[0]), _weights(runs[1])
    assert all(th.equal(a[k], b[k]) for k in a)


def test_a_wrong_expert_for_the_env_is_a_config_error(tmp_path):
    # "planner" exists only for TrackedTerrain-v0
    path = tmp_path / "soft.yaml"
    path.write_text(
        "n_timesteps: 64\nn_steps: 32\nbatch_size: 64\nvec_env: dummy\npretrain: {expert: planner}\n"
    )
    with pytest.raises(
        ConfigError,
        match="expert must be a policy of tracked_env.baselines for "
        "TrackedSoftSoil-v0, one of random, naive, oracle",
    ):
        train(path, runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)


@pytest.mark.slow
def test_planner_pretraining_in_two_processes_is_reproducible(tmp_path):
    config = _terrain_config(tmp_path, expert="planner", episodes=6, jobs=2)
    runs = [
        train(config, name=f"p{k}", runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)[0]
        for k in range(2)
    ]
    a, b = _weights(runs[0]), _weights(runs[1])
    assert all(th.equal(a[k], b[k]) for k in a)
    trained, fresh = _closer_to_expert(runs[0], config)
    assert trained < fresh


def test_demo_env_kwargs_go_over_the_training_env_s_and_keep_the_observation(tmp_path):
    from tracked_env.agents.imitation import demo_env_kwargs

    cfg = {
        "env_kwargs": {"max_steps": 6, "detour_check": "none"},
        "pretrain": {"env_kwargs": {"detour_check": "planner"}},
    }
    assert demo_env_kwargs(cfg) == {"max_steps": 6, "detour_check": "planner"}
    # a demonstration env with another observation (no soil channel) is refused
    path = tmp_path / "obs.yaml"
    path.write_text(
        "env_id: TrackedTerrain-v0\nn_timesteps: 64\nn_steps: 32\nbatch_size: 64\nvec_env: dummy\n"
        "pretrain: {expert: naive, env_kwargs: {perception: none}}\n"
    )
    with pytest.raises(ConfigError, match=r"pretrain: env_kwargs must leave the observation space"):
        train(path, runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)
    path.write_text(
        "env_id: TrackedTerrain-v0\nn_timesteps: 64\nn_steps: 32\nbatch_size: 64\nvec_env: dummy\n"
        "pretrain: {expert: naive, env_kwargs: {detour_check: sometimes}}\n"
    )
    with pytest.raises(ConfigError, match=r"pretrain: env_kwargs: .*detour_check"):
        train(path, runs_dir=tmp_path / "runs", overwrite=True, progress_bar=False, verbose=0)
