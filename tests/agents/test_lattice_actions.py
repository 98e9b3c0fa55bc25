"""The lattice planner's moves as a discrete action space (agents/wrappers.py LatticeMoves,
LatticeActions), its config key and its cloning by cross-entropy (agents/imitation.py)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import tracked_env  # noqa: F401  (registers the envs)
from tracked_env.agents.config import validate_ppo_config
from tracked_env.agents.envs import make_env
from tracked_env.agents.imitation import EpisodeData, Recorder, fit
from tracked_env.agents.policy import PPOPolicy
from tracked_env.agents.train import train
from tracked_env.agents.wrappers import LatticeActions, LatticeMoves
from tracked_env.baselines import make_policy
from tracked_env.baselines.planner import LatticePlanner
from tracked_env.config import ConfigError


@pytest.fixture(scope="module")
def terrain():
    env = gymnasium.make("TrackedTerrain-v0", route_hint=True)
    yield env
    env.close()


def test_the_moves_are_the_planner_s_and_round_trip_at_every_lattice_speed(terrain):
    moves, planner = LatticeMoves(terrain), LatticePlanner.from_env(terrain)
    assert moves.n == 3 * 5 == 15
    assert moves.speeds == (0.5, 1.5, 2.5, 3.5, 4.5)  # V_min..V_max of the env, 5 speeds
    k_max = terrain.unwrapped.curvature_max_1_m
    assert sorted(moves.curvatures) == pytest.approx([-k_max, -k_max / 2, 0.0, k_max / 2, k_max])
    for v in moves.speeds:
        got = {moves.move(i, v) for i in range(moves.n)}
        assert got == set(planner.moves(v))  # exactly the planner's moves from a lattice speed
        for i in range(moves.n):
            action = moves.action(i, v)
            assert action.dtype == np.float32 and terrain.action_space.contains(action)
            assert np.array_equal(action, terrain.unwrapped.manoeuvre_to_action(*moves.move(i, v)))
            back = moves.to_index(action, v)
            assert moves.move(back, v) == moves.move(i, v)
            clipped = (v == moves.speeds[0] and i % 3 == 0) or (v == moves.speeds[-1] and i % 3 == 2)
            assert back == (i - i % 3 + 1 if clipped else i)  # a clipped change labels as "hold"


def test_speed_changes_are_clipped_at_the_ends_of_the_set(terrain):
    moves = LatticeMoves(terrain)
    k = moves.curvatures.index(0.0)
    down, hold, up = 3 * k, 3 * k + 1, 3 * k + 2
    assert [moves.move(i, 0.5)[0] for i in (down, hold, up)] == [0.5, 0.5, 1.5]
    assert [moves.move(i, 4.5)[0] for i in (down, hold, up)] == [3.5, 4.5, 4.5]
    # from speeds off the lattice: relative to the nearest lattice speed
    assert [moves.move(i, 2.9)[0] for i in (down, hold, up)] == [1.5, 2.5, 3.5]
    assert [moves.move(i, 3.1)[0] for i in (down, hold, up)] == [2.5, 3.5, 4.5]
    assert np.array_equal(moves.action(up, 4.5), [1.0, 0.0]) and np.array_equal(
        moves.action(down, 0.5), [-1.0, 0.0]
    )
    with pytest.raises(ValueError, match="index"):
        moves.move(15, 1.0)


def test_the_planner_s_actions_are_lattice_moves_exactly(terrain):
    """On a few planner steps (the start speed is off the lattice), the planner's action is
    the action of its label's index, bit for bit, at the speed the observation tells."""
    moves = LatticeMoves(terrain)
    obs, _ = terrain.reset(seed=11)
    planner = make_policy("planner", terrain)
    for _ in range(6):
        action, _ = planner.predict(obs)
        v = moves.speed(obs)
        assert v == pytest.approx(terrain.unwrapped.speed_m_s, rel=1e-6)
        assert np.array_equal(moves.action(moves.to_index(action, v), v), action)
        obs, _, terminated, truncated, _ = terrain.step(action)
        if terminated or truncated:
            break


def test_the_wrapper_drives_the_env_like_the_continuous_actions():
    from gymnasium.utils.env_checker import check_env

    wrapped = LatticeActions(gymnasium.make("TrackedTerrain-v0"))
    raw = gymnasium.make("TrackedTerrain-v0")
    assert wrapped.action_space == spaces.Discrete(15)
    obs_w, _ = wrapped.reset(seed=4)
    obs_r, _ = raw.reset(seed=4)
    for index in (7, 8, 2, 0):
        action = wrapped.moves.action(index, wrapped.moves.speed(obs_r))
        obs_w, r_w, *_ = wrapped.step(index)
        obs_r, r_r, *_ = raw.step(action)
        assert np.array_equal(obs_w, obs_r) and r_w == r_r
    check_env(wrapped.unwrapped)
    soft = LatticeActions(gymnasium.make("TrackedSoftSoil-v0"))  # the other env: same move set
    soft.reset(seed=0)
    assert soft.step(soft.action_space.sample())[0] in soft.observation_space


def test_cross_entropy_bc_recovers_a_known_classifier():
    """Labels argmax(W obs + b) of 3 classes: a linear softmax head (net_arch []) fitted by
    cross-entropy classifies held-out points as the rule does."""
    th.manual_seed(0)
    vn = VecNormalize(DummyVecEnv([lambda: gymnasium.make("CartPole-v1")]), norm_obs=False, norm_reward=False)
    policy = ActorCriticPolicy(
        spaces.Box(-1.0, 1.0, (2,), np.float32), spaces.Discrete(3), lambda _: 1e-3, net_arch=[]
    )
    w, b = np.array([[4.0, 0.0], [-2.0, 3.5], [-2.0, -3.5]]), np.array([0.0, 0.5, -0.5])
    rng = np.random.default_rng(1)

    def rule(x):
        return np.argmax(x @ w.T + b, axis=1)

    obs = rng.uniform(-1.0, 1.0, (600, 2)).astype(np.float32)
    eps = [
        EpisodeData(
            k,
            obs[k : k + 100],
            rule(obs[k : k + 100]).astype(np.int64),
            np.zeros(100),
            np.zeros(100),
            "success",
            0.0,
        )
        for k in range(0, 600, 100)
    ]
    test = rng.uniform(-1.0, 1.0, (2000, 2)).astype(np.float32)
    before = np.mean(policy.predict(test, deterministic=True)[0] == rule(test))
    history = fit(
        policy,
        vn,
        eps,
        epochs=200,
        batch_size=100,
        learning_rate=3e-2,
        gamma=0.99,
        rng=np.random.default_rng(0),
    )
    after = np.mean(policy.predict(test, deterministic=True)[0] == rule(test))
    assert history[-1]["bc_loss"] < 0.2 * history[0]["bc_loss"]
    assert after > 0.97 and before < 0.7


def test_recorder_labels_indices_and_returns_the_learner_s_continuous_action(terrain):
    moves = LatticeMoves(terrain)

    class Expert:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return moves.action(4, moves.speed(obs)), state

    class Learner:
        def predict(self, obs, deterministic=True):
            return np.array(11), None

    class Identity:
        def normalize_obs(self, obs):
            return obs

    obs, _ = terrain.reset(seed=2)
    rec = Recorder(Expert(), (Learner(), Identity()), beta=0.0, rng=np.random.default_rng(0), lattice=moves)
    action, _ = rec.predict(obs)
    assert rec.labels[0].dtype == np.int64 and int(rec.labels[0]) == 4
    assert np.array_equal(action, moves.action(11, moves.speed(obs))) and terrain.action_space.contains(
        action
    )


BASE = {"n_timesteps": 32, "n_steps": 16, "batch_size": 32}


def test_action_space_config_errors_name_the_key():
    assert validate_ppo_config(dict(BASE), "c.yaml")["action_space"] == "continuous"
    with pytest.raises(ConfigError, match="action_space"):
        validate_ppo_config({**BASE, "action_space": "grid"}, "c.yaml")
    with pytest.raises(ConfigError, match="action_space: lattice.*native"):
        validate_ppo_config({**BASE, "action_space": "lattice", "vec_env": "native"}, "c.yaml")
    assert make_env("TrackedSoftSoil-v0", 0.0, "lattice").action_space == spaces.Discrete(15)


LATTICE = """\
env_id: TrackedTerrain-v0
env_kwargs: {failure_penalty: 30.0, max_steps: 15, route_hint: true}
cost_penalty: 0.3
n_envs: 2
n_timesteps: 32
n_steps: 16
batch_size: 32
n_epochs: 1
eval_freq: 1000000
n_eval_episodes: 1
save_freq: 1000000
vec_env: dummy
action_space: lattice
seed: 5
policy_kwargs: {net_arch: [16, 16]}
pretrain: {expert: naive, episodes: 3, dagger_rounds: 1, dagger_episodes: 2, epochs: 5, jobs: 1}
"""


def test_a_lattice_run_trains_and_its_policy_drives_the_raw_env(tmp_path, terrain):
    path = tmp_path / "lattice.yaml"
    path.write_text(LATTICE)
    run_dir, status = train(path, runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)
    assert status == "completed"
    policy = PPOPolicy.from_dir(run_dir)
    assert policy.model.action_space == spaces.Discrete(15) and policy.lattice is not None
    obs, _ = terrain.reset(seed=3)
    action, _ = policy.predict(obs)
    assert action.shape == (2,) and terrain.action_space.contains(action)
    index = int(policy.model.predict(policy.normalize(obs), deterministic=True)[0])
    assert np.array_equal(action, policy.lattice.action(index, policy.lattice.speed(obs)))
    batch, _ = policy.predict(np.stack([obs, obs]))
    assert batch.shape == (2, 2) and np.array_equal(batch[0], action)
    terrain.step(action)
