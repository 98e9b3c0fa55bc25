"""StepMajorRolloutBuffer gives SB3's RolloutBuffer's samples, in its order, and so the same
training."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.env_util import make_vec_env

from tracked_env.agents.algos.ppo_lagrangian import CostRolloutBuffer
from tracked_env.agents.buffers import StepMajorRolloutBuffer


def _filled(cls, steps=7, envs=3, seed=0):
    obs_space = spaces.Box(-1.0, 1.0, (4, 5), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
    buf = cls(steps, obs_space, act_space, device="cpu", n_envs=envs)
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        buf.add(
            rng.normal(size=(envs, 4, 5)).astype(np.float32),
            rng.normal(size=(envs, 2)),
            rng.normal(size=envs),
            rng.random(envs) < 0.2,
            th.tensor(rng.normal(size=envs)),
            th.tensor(rng.normal(size=envs)),
        )
    buf.compute_returns_and_advantage(th.tensor(rng.normal(size=envs)), np.zeros(envs, bool))
    return buf


@pytest.mark.parametrize("batch_size", [4, 21, None])
def test_same_samples_in_the_same_order(batch_size):
    np.random.seed(1)
    ours = [s for s in _filled(StepMajorRolloutBuffer).get(batch_size)]
    np.random.seed(1)
    sb3 = [s for s in _filled(RolloutBuffer).get(batch_size)]
    assert len(ours) == len(sb3) == (1 if batch_size is None else -(-21 // batch_size))
    for a, b in zip(ours, sb3):
        for x, y in zip(a, b):
            assert th.equal(x, y)
    # the observations really moved between minibatches (not one sample repeated)
    assert not th.equal(ours[0].observations[0], ours[0].observations[1])


def test_second_pass_reads_the_same_rows():
    buf = _filled(StepMajorRolloutBuffer)
    np.random.seed(2)
    first = next(buf.get(None))
    np.random.seed(2)
    again = next(buf.get(None))  # generator_ready: no second flattening
    assert th.equal(first.observations, again.observations)
    assert th.equal(first.returns, again.returns)


def test_ppo_trains_bit_identically():
    """Two rollouts of PPO on Pendulum-v1 (2 envs x 32 steps, 2 epochs of 16-step batches):
    the same weights with either buffer."""
    weights = []
    for cls in (RolloutBuffer, StepMajorRolloutBuffer):
        env = make_vec_env("Pendulum-v1", n_envs=2, seed=0)
        model = PPO(
            "MlpPolicy",
            env,
            n_steps=32,
            batch_size=16,
            n_epochs=2,
            seed=0,
            device="cpu",
            rollout_buffer_class=cls,
            policy_kwargs={"net_arch": [8]},
        )
        model.learn(128)
        weights.append([p.detach().clone() for p in model.policy.parameters()])
        env.close()
    init = PPO(
        "MlpPolicy",
        make_vec_env("Pendulum-v1", n_envs=2, seed=0),
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [8]},
    )
    assert any(not th.equal(p, q) for p, q in zip(weights[0], init.policy.parameters()))  # it learned
    assert all(th.equal(p, q) for p, q in zip(*weights))


def test_cost_buffer_reads_observations_in_place():
    assert issubclass(CostRolloutBuffer, StepMajorRolloutBuffer)
