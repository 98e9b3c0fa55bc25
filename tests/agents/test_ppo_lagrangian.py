"""PPO-Lagrangian: the multiplier's update rules (exact numbers), the cost bookkeeping of a
rollout (raw costs under VecNormalize, truncation bootstrap, episode sums, SB3's GAE), the
learner on a toy env whose constrained optimum is known, save/load, and bad parameters."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecNormalize

from tracked_env.agents.algos.lagrange import LagrangeMultiplier
from tracked_env.agents.algos.ppo_lagrangian import CostRolloutBuffer, PPOLagrangian
from tracked_env.config import ConfigError

HORIZON = 5
OBS = 0.5
"""The toy env's constant observation (not 0, so that the networks' weights matter)."""


class CostlyShortcut(gym.Env):
    """One constant observation OBS, HORIZON steps (then truncated): action 1 earns reward 1
    and costs 1, action 0 earns and costs nothing. With cost_limit d the constrained
    optimum takes action 1 with probability d / HORIZON (expected episode cost d)."""

    observation_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = spaces.Discrete(2)

    def __init__(self, cost: bool = True, with_cost_key: bool = True):
        self.cost, self.with_cost_key = cost, with_cost_key

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.full(1, OBS, np.float32), {}

    def step(self, action):
        self.t += 1
        a = float(action)
        info = {"cost": a if self.cost else 0.0} if self.with_cost_key else {}
        return np.full(1, OBS, np.float32), a, False, self.t >= HORIZON, info


def _vec(n_envs=2, seed=0, **env_kwargs):
    return make_vec_env(CostlyShortcut, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)


def _model(env, cost_limit=1.0, lagrangian=None, **kwargs):
    th.set_num_threads(1)
    args = dict(
        n_steps=50,
        batch_size=50,
        n_epochs=4,
        learning_rate=3e-3,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [16]},
    )
    return PPOLagrangian("MlpPolicy", env, cost_limit=cost_limit, lagrangian=lagrangian, **{**args, **kwargs})


def _p_costly(model) -> float:
    """The policy's probability of the costly action (at the env's one observation)."""
    with th.no_grad():
        return model.policy.get_distribution(th.full((1, 1), OBS)).distribution.probs[0, 1].item()


# -- the multiplier's update rules ----------------------------------------------------------


def test_plain_update_rises_while_cost_exceeds_the_limit_and_falls_back_to_zero():
    lag = LagrangeMultiplier(1.0, {"lr": 0.5})
    assert lag.value == 0.0
    # lambda_k = max(0, lambda_{k-1} + 0.5 (J_k - 1)): up while J > 1, down and clipped at 0
    # while J < 1, unchanged at J = 1
    assert [lag.update(j) for j in (3, 3, 0, 0, 0, 0, 0, 1)] == [1.0, 2.0, 1.5, 1.0, 0.5, 0.0, 0.0, 0.0]
    assert LagrangeMultiplier(1.0, {"lr": 0.5, "init": 2.0}).update(0.0) == 1.5


def test_pid_update_exact_sequence():
    lag = LagrangeMultiplier(1.0, {"update": "pid", "kp": 0.5, "ki": 0.25, "kd": 1.0})
    values, integrals = [], []
    for j in (3, 2, 0, 0, 0, 0, 1.5):
        values.append(lag.update(j))
        integrals.append(lag.integral)
    # I_k = max(0, I + 0.25 D_k); lambda_k = max(0, 0.5 D_k + I_k + 1.0 max(0, J_k - J_k-1)), J_0 = 0
    assert integrals == [0.5, 0.75, 0.5, 0.25, 0.0, 0.0, 0.125]  # clipped at 0, not -0.25
    assert values == [4.5, 1.25, 0.0, 0.0, 0.0, 0.0, 1.875]  # k1: 1 + 0.5 + 3; k7: 0.25 + 0.125 + 1.5
    assert lag.previous_cost == 1.5 and lag.n_updates == 7


def test_pid_with_only_the_integral_gain_is_the_plain_update():
    costs = [4.0, 2.5, 0.0, 7.0, 0.25, 0.0, 0.0, 3.0]
    plain = LagrangeMultiplier(2.0, {"lr": 0.125, "init": 0.5})
    pid = LagrangeMultiplier(2.0, {"update": "pid", "kp": 0.0, "ki": 0.125, "kd": 0.0, "init": 0.5})
    assert [plain.update(j) for j in costs] == [pid.update(j) for j in costs]


@pytest.mark.parametrize(
    "cost_limit, lagrangian, words",
    [
        (-1.0, None, "cost_limit [cost per episode]"),
        (math.nan, None, "cost_limit [cost per episode]"),
        (None, None, "cost_limit [cost per episode]"),
        (1.0, {"lr": -0.1}, "lr [1/cost]"),
        (1.0, {"kp": math.inf}, "kp [1/cost]"),
        (1.0, {"ki": -1}, "ki [1/cost]"),
        (1.0, {"kd": "big"}, "kd [1/cost]"),
        (1.0, {"init": -0.5}, "init [-]"),
        (1.0, {"update": "adam"}, "update"),
        (1.0, {"kq": 0.1}, "kq"),
    ],
)
def test_bad_multiplier_parameters_name_the_parameter(cost_limit, lagrangian, words):
    with pytest.raises(ConfigError) as err:
        LagrangeMultiplier(cost_limit, lagrangian)
    assert words in str(err.value)


def test_update_rejects_a_nan_episode_cost():
    with pytest.raises(ValueError, match=r"episode_cost \[cost per episode\]"):
        LagrangeMultiplier(1.0).update(math.nan)


# -- cost bookkeeping of a rollout ----------------------------------------------------------


def test_cost_gae_is_sb3s_gae_on_the_costs_and_leaves_the_reward_arrays_alone():
    rng = np.random.default_rng(3)
    buf = CostRolloutBuffer(
        7, spaces.Box(-1, 1, (1,)), spaces.Discrete(2), device="cpu", gamma=0.9, gae_lambda=0.8, n_envs=3
    )
    buf.rewards[:] = rng.normal(size=(7, 3))
    buf.values[:] = rng.normal(size=(7, 3))
    buf.episode_starts[:] = rng.random((7, 3)) < 0.3
    dones = np.array([True, False, False])
    last_values, last_cost_values = th.tensor(rng.normal(size=3)), th.tensor(rng.normal(size=3))
    buf.compute_returns_and_advantage(last_values, dones)
    rewards_gae = buf.advantages.copy(), buf.returns.copy()
    buf.costs[:] = rng.random((7, 3))
    buf.cost_values[:] = rng.normal(size=(7, 3))
    buf.compute_cost_returns_and_advantage(last_cost_values, dones)
    np.testing.assert_array_equal(buf.advantages, rewards_gae[0])
    np.testing.assert_array_equal(buf.returns, rewards_gae[1])
    # the same recursion, run by SB3 on the costs as if they were rewards
    buf.rewards[:], buf.values[:] = buf.costs, buf.cost_values
    buf.compute_returns_and_advantage(last_cost_values, dones)
    np.testing.assert_array_equal(buf.cost_advantages, buf.advantages)
    np.testing.assert_array_equal(buf.cost_returns, buf.returns)
    assert np.abs(buf.cost_advantages).max() > 0


def test_a_rollout_stores_raw_costs_under_vecnormalize_and_sums_the_episodes():
    env = VecNormalize(_vec(), norm_obs=False, norm_reward=True, gamma=0.99)
    model = _model(env, n_steps=20, batch_size=40)
    _, callback = model._setup_learn(40, callback=None)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    buf = model.rollout_buffer
    actions = buf.actions[..., 0]
    assert not np.allclose(buf.rewards, actions)  # the rewards are normalised ...
    truncated = (np.arange(20) % HORIZON == HORIZON - 1)[:, None]
    with th.no_grad():
        v_c_terminal = model.policy.predict_cost_values(th.full((1, 1), OBS)).item()
    assert abs(v_c_terminal) > 1e-3
    # ... the costs are raw, plus gamma V_C(terminal obs) on the time-limit steps
    np.testing.assert_allclose(
        buf.costs, actions + truncated * np.float32(0.99 * v_c_terminal), rtol=0, atol=1e-6
    )
    # the episode costs are the undiscounted sums over each episode (4 per env here)
    per_episode = actions.reshape(4, HORIZON, 2).sum(axis=1)
    assert sorted(model._rollout_episode_costs) == sorted(per_episode.ravel().tolist())
    assert np.abs(buf.cost_advantages).max() > 0


def test_a_missing_cost_key_is_named():
    model = _model(_vec(with_cost_key=False))
    with pytest.raises(KeyError, match=r"info\['cost'\] \[cost per step\]"):
        model.learn(100)


# -- learning on the toy env ----------------------------------------------------------------


def test_the_lagrangian_drives_the_costly_action_down_where_lambda_fixed_at_zero_does_not():
    fixed = _model(_vec(), cost_limit=1.0, lagrangian={"lr": 0.0}).learn(2000)
    constrained = _model(_vec(), cost_limit=1.0, lagrangian={"lr": 0.5}).learn(2000)
    assert fixed.lagrange_multiplier == 0.0
    assert _p_costly(fixed) > 0.9  # unconstrained: the shortcut almost always
    assert constrained.lagrange_multiplier > 0.0
    assert _p_costly(constrained) < 0.5  # near the optimum 1 / HORIZON = 0.2


class _Rows(KVWriter):
    """An in-memory logger output: one dict per dump."""

    def __init__(self):
        self.rows = []

    def write(self, key_values, key_excluded, step=0):
        self.rows.append(dict(key_values))


def test_the_multiplier_falls_back_to_zero_when_the_cost_stays_under_the_limit():
    model = _model(_vec(), cost_limit=HORIZON, lagrangian={"lr": 0.5, "init": 2.0})
    out = _Rows()
    model.set_logger(Logger(None, [out]))
    model.learn(400)  # 4 rollouts of 100 steps, 20 episodes each
    rows = out.rows
    assert len(rows) == 4 and all(row["lagrangian/cost_limit"] == HORIZON for row in rows)
    # the logged multiplier follows the plain rule from init 2 on the logged episode costs,
    # which stay under the limit (HORIZON is the most an episode can cost): down to 0
    lam = 2.0
    for row in rows:
        assert row["lagrangian/episode_cost"] < HORIZON
        lam = max(0.0, lam + 0.5 * (row["lagrangian/episode_cost"] - HORIZON))
        assert row["lagrangian/multiplier"] == lam
    assert lam == 0.0 == model.lagrange_multiplier
    # each dump carries the train/ values of the rollout before
    assert all(math.isfinite(row["train/cost_value_loss"]) for row in rows[1:])


def test_with_lambda_fixed_at_zero_the_costs_never_reach_the_actor_or_the_reward_critic():
    def trained(cost):
        model = _model(_vec(cost=cost), lagrangian={"lr": 0.0}).learn(300)
        return {k: v for k, v in model.policy.state_dict().items() if not k.startswith("cost_value_net")}

    with_cost, without_cost = trained(True), trained(False)
    assert with_cost.keys() == without_cost.keys()
    for key in with_cost:
        assert th.equal(with_cost[key], without_cost[key]), key


# -- save / load ------------------------------------------------------------------------------


def test_save_and_load_restore_both_critics_the_multiplier_and_the_pid_state(tmp_path):
    env = _vec()
    model = _model(
        env,
        cost_limit=0.5,
        lagrangian={"update": "pid", "kp": 0.2, "ki": 0.1, "kd": 0.05},
        n_steps=49,
        batch_size=49,
    )
    model.learn(500)  # 6 rollouts: 294 steps per env, so each env is 4 steps into an episode
    assert model.lagrange_multiplier > 0.0 and model.multiplier.integral > 0.0
    assert model._episode_cost_sums.any()
    model.save(tmp_path / "model.zip")
    loaded = PPOLagrangian.load(tmp_path / "model.zip", env=env, device="cpu")
    for name in ("value", "integral", "previous_cost", "n_updates", "options", "cost_limit"):
        assert getattr(loaded.multiplier, name) == getattr(model.multiplier, name), name
    obs = np.linspace(-1, 1, 9, dtype=np.float32)[:, None]
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    with th.no_grad():
        t = th.as_tensor(obs)
        assert th.equal(loaded.policy.predict_cost_values(t), model.policy.predict_cost_values(t))
        assert th.equal(loaded.policy.predict_values(t), model.policy.predict_values(t))
        assert th.equal(
            loaded.policy.get_distribution(t).distribution.probs,
            model.policy.get_distribution(t).distribution.probs,
        )
    assert loaded._episode_cost_sums.tolist() == model._episode_cost_sums.tolist()  # the running episodes
    loaded.learn(98)  # one more rollout, with the restored controller
    assert loaded.multiplier.n_updates == model.multiplier.n_updates + 1
    # a plain PPO.load (as the evaluation's PPOPolicy does) gets the same policy
    as_ppo = PPO.load(tmp_path / "model.zip", device="cpu")
    with th.no_grad():
        assert th.equal(
            as_ppo.policy.get_distribution(t).distribution.probs,
            model.policy.get_distribution(t).distribution.probs,
        )


# -- bad parameters ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"cost_limit": -1.0}, "cost_limit [cost per episode]"),
        ({"cost_limit": None}, "cost_limit [cost per episode]"),
        ({"lagrangian": {"lr": -1.0}}, "lagrangian: lr [1/cost]"),
        ({"lagrangian": {"update": "pi"}}, "lagrangian: update"),
    ],
)
def test_bad_learner_parameters_name_the_parameter(kwargs, words):
    with pytest.raises(ConfigError) as err:
        PPOLagrangian("MlpPolicy", _vec(), **{"cost_limit": 1.0, **kwargs})
    assert words in str(err.value)


def test_a_policy_without_a_cost_critic_is_refused():
    with pytest.raises(ConfigError, match="policy must be 'MlpPolicy' or a CostActorCriticPolicy"):
        PPOLagrangian(ActorCriticPolicy, _vec(), cost_limit=1.0)


# --------------------------------------------------------------------------- configs
TINY_CONSTRAINED = """\
env_kwargs: {max_steps: 30}
algo: ppo_lagrangian
cost_limit: 2.0
lagrangian: {update: pid, kp: 0.2}
n_envs: 2
vec_env: native
n_timesteps: 256
n_steps: 64
batch_size: 64
n_epochs: 1
eval_freq: 128
n_eval_episodes: 2
save_freq: 100000
"""


def test_config_selects_ppo_lagrangian_and_trains(tmp_path):
    """algo: ppo_lagrangian trains a PPOLagrangian with the config's budget and multiplier
    options (validated, defaults filled in), saved like PPO."""
    from tracked_env.agents.algos.ppo_lagrangian import PPOLagrangian
    from tracked_env.agents.config import load_ppo_config
    from tracked_env.agents.train import train

    path = tmp_path / "constrained.yaml"
    path.write_text(TINY_CONSTRAINED)
    cfg = load_ppo_config(path)
    assert cfg["lagrangian"]["update"] == "pid" and cfg["lagrangian"]["kp"] == 0.2
    assert cfg["lagrangian"]["ki"] == 0.01  # a default filled in
    run_dir, status = train(path, runs_dir=tmp_path, progress_bar=False, verbose=0)
    assert status == "completed"
    model = PPOLagrangian.load(run_dir / "model.zip")
    assert model.cost_limit == 2.0 and model.multiplier.options["update"] == "pid"
    assert model.multiplier.value >= 0.0


@pytest.mark.parametrize(
    "edit, message",
    [
        ({"cost_limit": None}, r"ppo_lagrangian needs cost_limit \[cost per episode\]"),
        ({"algo": "ppo"}, "cost_limit and lagrangian apply to algo: ppo_lagrangian only"),
        ({"lagrangian": {"lr": -1.0}}, r"lagrangian: lr \[1/cost\] must be in \[0, 1000\]"),
        ({"algo": "trpo"}, "algo"),
    ],
)
def test_config_rejects_bad_constrained_keys(tmp_path, edit, message):
    import yaml

    from tracked_env.agents.config import load_ppo_config
    from tracked_env.config import ConfigError

    data = {**yaml.safe_load(TINY_CONSTRAINED), "n_timesteps": 256, **edit}
    data = {k: v for k, v in data.items() if v is not None}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message):
        load_ppo_config(path)
