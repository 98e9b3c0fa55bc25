"""PPO-Lagrangian: Stable-Baselines3's PPO with a cost critic and a Lagrange multiplier.

``PPOLagrangian(policy, env, cost_limit=d, lagrangian={...}, **ppo_kwargs)`` learns like
:class:`stable_baselines3.PPO` on any VecEnv whose step infos carry ``info["cost"]`` (the
raw per-step cost; VecNormalize leaves infos alone, so costs stay raw under it), with:

- a cost critic V_C (:class:`CostActorCriticPolicy`: a separate MLP on the critic's
  features, saved and loaded with the policy) trained with MSE on the cost returns,
  ``loss = policy_loss + ent_coef * entropy_loss + vf_coef * (value_loss + cost_value_loss)``;
  its gradient is norm-clipped to ``max_grad_norm`` on its own, so its raw-cost-scale loss
  does not shrink the actor's and reward critic's step (which are clipped together, as PPO);
- cost advantages A_C by GAE with the reward's ``gamma`` and ``gae_lambda``
  (:class:`CostRolloutBuffer`), time-limit truncations bootstrapped with gamma * V_C as SB3
  does for rewards. There is no separate cost discount: the budget is on the undiscounted
  episode cost, which the discounted cost-to-go tracks while episodes are short against
  1 / (1 - gamma) (at gamma 0.99, 100 steps: TrackedSoftSoil-v0's 100-step and
  TrackedTerrain-v0's 200-step limits are at that edge; a cost_gamma is the knob to add if
  the budget is missed late in episodes);
- the policy surrogate of OmniSafe's PPOLag: PPO's clipped surrogate of the combined
  advantage ``A = (A_R - lambda * A_C) / (1 + lambda)``; with ``normalize_advantage`` (the
  default) A_R is standardised per minibatch, as PPO does, and A_C only centred (OmniSafe's
  ``standardized_adv_c``), so lambda weighs raw cost units;
- the multiplier lambda >= 0 (:class:`~tracked_env.agents.algos.lagrange.LagrangeMultiplier`,
  plain or PID update) stepped once per rollout, at its end, before the policy update, from
  the mean undiscounted cost of the episodes that finished in that rollout; a rollout in
  which no episode finished leaves lambda (and the PID state) as it is.

SB3's ``collect_rollouts`` runs unchanged: a callback it calls after every ``env.step``
(before ``rollout_buffer.add``) records the step's costs and cost values, and at the
rollout's end (after the reward GAE) computes the cost GAE and steps lambda
(:class:`_CostRecorder`). The logger gets ``lagrangian/multiplier``,
``lagrangian/episode_cost`` (when an episode finished) and ``lagrangian/cost_limit`` with
the rollout's ``rollout/*`` values, and ``train/cost_value_loss`` and
``train/cost_explained_variance`` with the other ``train/*`` values.
``PPOLagrangian.load(path)`` restores both critics, lambda and the PID state; ``predict``
is PPO's.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from torch import nn
from torch.nn import functional as F

from tracked_env.agents.algos.lagrange import LagrangeMultiplier
from tracked_env.agents.buffers import StepMajorRolloutBuffer
from tracked_env.config import ConfigError

COST_KEY = "cost"
"""The step info key of the raw per-step cost [cost per step]."""


class CostActorCriticPolicy(ActorCriticPolicy):
    """SB3's ActorCriticPolicy plus a cost value network V_C.

    ``cost_net_arch`` [units]: the hidden layer widths of V_C (default: the reward critic's,
    ``net_arch`` or its ``vf`` entry). V_C is an MLP with the policy's activation on the
    critic's features (``vf_features_extractor``), orthogonally initialised like SB3's
    critic (hidden gain sqrt 2, output gain 1) when ``ortho_init``; its parameters are in
    the policy's optimizer and state dict.
    """

    def __init__(self, *args, cost_net_arch: list[int] | None = None, **kwargs):
        self.cost_net_arch = cost_net_arch
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule) -> None:
        if self.cost_net_arch is None:
            arch = self.net_arch["vf"] if isinstance(self.net_arch, dict) else self.net_arch
            self.cost_net_arch = list(arch)
        self.cost_value_net = nn.Sequential(
            *create_mlp(self.features_dim, 1, self.cost_net_arch, self.activation_fn)
        )
        if self.ortho_init:
            self.cost_value_net.apply(lambda m: self.init_weights(m, gain=np.sqrt(2)))
            self.init_weights(self.cost_value_net[-1], gain=1.0)
        super()._build(lr_schedule)  # builds the rest, then the optimizer over all parameters

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "cost_net_arch": self.cost_net_arch}

    def predict_cost_values(self, obs) -> th.Tensor:
        """V_C(obs) [discounted cost], shape (batch, 1), for a tensor observation batch."""
        # the critic's features, as ActorCriticPolicy.predict_values takes them
        features = BasePolicy.extract_features(self, obs, self.vf_features_extractor)
        return self.cost_value_net(features)


class CostRolloutBufferSamples(NamedTuple):
    """SB3's RolloutBufferSamples plus the cost critic's targets."""

    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    old_cost_values: th.Tensor
    cost_advantages: th.Tensor
    cost_returns: th.Tensor


class CostRolloutBuffer(StepMajorRolloutBuffer):
    """SB3's RolloutBuffer (its observations read in place: ``StepMajorRolloutBuffer``) plus
    per-step costs, cost values, cost advantages and returns.

    ``costs[t]`` is the step's raw cost, plus gamma * V_C(terminal observation) on a
    time-limit truncation; the cost GAE is SB3's own recursion on these arrays.
    """

    COST_ARRAYS = ("costs", "cost_values", "cost_advantages", "cost_returns")

    def reset(self) -> None:
        for name in self.COST_ARRAYS:
            setattr(self, name, np.zeros((self.buffer_size, self.n_envs), dtype=np.float32))
        super().reset()

    def add_costs(self, costs: np.ndarray, cost_values: th.Tensor) -> None:
        """Store the costs [cost] and V_C of the step that the next :meth:`add` stores."""
        self.costs[self.pos] = costs
        self.cost_values[self.pos] = cost_values.clone().cpu().numpy().flatten()

    def compute_cost_returns_and_advantage(self, last_cost_values: th.Tensor, dones: np.ndarray) -> None:
        """GAE(gamma, gae_lambda) of the costs: SB3's
        ``RolloutBuffer.compute_returns_and_advantage`` run on the cost arrays (the reward
        arrays are put back afterwards), so both advantages come from one implementation."""
        reward_arrays = self.rewards, self.values, self.advantages, self.returns
        self.rewards, self.values = self.costs, self.cost_values
        self.advantages = self.cost_advantages
        try:
            super().compute_returns_and_advantage(last_values=last_cost_values, dones=dones)
            self.cost_advantages, self.cost_returns = self.advantages, self.returns
        finally:
            self.rewards, self.values, self.advantages, self.returns = reward_arrays

    def get(self, batch_size: int | None = None):
        if not self.generator_ready:
            for name in self.COST_ARRAYS:
                setattr(self, name, self.swap_and_flatten(getattr(self, name)))
        yield from super().get(batch_size)

    def _get_samples(self, batch_inds: np.ndarray, env=None) -> CostRolloutBufferSamples:
        cost_data = (
            self.cost_values[batch_inds].flatten(),
            self.cost_advantages[batch_inds].flatten(),
            self.cost_returns[batch_inds].flatten(),
        )
        return CostRolloutBufferSamples(
            *super()._get_samples(batch_inds, env), *map(self.to_torch, cost_data)
        )


class _CostRecorder(BaseCallback):
    """Feeds the costs of SB3's unchanged rollout loop into the model (always the first
    callback of :meth:`PPOLagrangian.learn`): after each ``env.step`` the step's infos;
    at the rollout's end the cost GAE and the multiplier step."""

    def _on_rollout_start(self) -> None:
        self.model._rollout_episode_costs = []

    def _on_step(self) -> bool:
        self.model._record_step_costs(self.locals["infos"], self.locals["dones"])
        return True

    def _on_rollout_end(self) -> None:
        self.model._finish_rollout_costs()


class PPOLagrangian(PPO):
    """PPO-Lagrangian (see the module docstring); PPO's arguments plus, keyword-only:

    Args:
        cost_limit: d [cost per episode], the budget of expected undiscounted episode cost,
            in [0, 1e9].
        lagrangian: the multiplier's options, a mapping of
            :data:`~tracked_env.agents.algos.lagrange.LAGRANGIAN_SCHEMA` keys:
            ``update`` ("plain" | "pid"), ``lr``, ``kp``, ``ki``, ``kd`` [1/cost],
            ``init`` [-]; missing keys take their defaults.

    Bad values raise ConfigError (a ValueError) naming the parameter, unit and range.
    The policy must be a :class:`CostActorCriticPolicy` ("MlpPolicy" is one) and the
    rollout buffer a :class:`CostRolloutBuffer` (the default); Dict observations are not
    supported.
    """

    policy_aliases = {"MlpPolicy": CostActorCriticPolicy}

    def __init__(
        self, policy, env, *, cost_limit: float | None = None, lagrangian: dict | None = None, **kwargs
    ):
        kwargs.setdefault("rollout_buffer_class", CostRolloutBuffer)
        if kwargs.get("_init_setup_model", True):  # False in load(), which restores the saved one
            self.multiplier = LagrangeMultiplier(cost_limit, lagrangian)
        super().__init__(policy, env, **kwargs)

    @property
    def cost_limit(self) -> float:
        """d [cost per episode]."""
        return self.multiplier.cost_limit

    @property
    def lagrange_multiplier(self) -> float:
        """The current lambda [-]."""
        return self.multiplier.value

    def _setup_model(self) -> None:
        if isinstance(self.observation_space, spaces.Dict):
            raise ConfigError(
                "PPOLagrangian: Dict observation spaces are not supported "
                "(CostRolloutBuffer is a flat RolloutBuffer)"
            )
        buffer_class = self.rollout_buffer_class
        if not (isinstance(buffer_class, type) and issubclass(buffer_class, CostRolloutBuffer)):
            raise ConfigError(
                f"PPOLagrangian: rollout_buffer_class must be a CostRolloutBuffer "
                f"subclass, got {buffer_class!r}"
            )
        if not issubclass(self.policy_class, CostActorCriticPolicy):
            raise ConfigError(
                f"PPOLagrangian: policy must be 'MlpPolicy' or a CostActorCriticPolicy "
                f"subclass, got {self.policy_class.__name__}"
            )
        super()._setup_model()

    # -- rollout collection: costs via _CostRecorder --------------------------------------

    def _setup_learn(
        self, total_timesteps, callback=None, reset_num_timesteps=True, tb_log_name="run", progress_bar=False
    ):
        if reset_num_timesteps or self._last_obs is None:  # SB3 resets the env: episodes restart
            self._episode_cost_sums = np.zeros(self.n_envs)
        return super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)

    def _init_callback(self, callback, progress_bar=False):
        callbacks = [] if callback is None else list(callback) if isinstance(callback, list) else [callback]
        return super()._init_callback([_CostRecorder(), *callbacks], progress_bar)

    def _excluded_save_params(self) -> list[str]:
        # a rollout never spans a save; the running episode sums [cost] are saved, like
        # _last_obs, for a load(force_reset=False) that continues the same episodes
        return [*super()._excluded_save_params(), "_rollout_episode_costs"]

    def _record_step_costs(self, infos: list[dict], dones: np.ndarray) -> None:
        """Store the step's raw costs and V_C(obs) in the buffer (bootstrapping truncated
        episodes with gamma * V_C(terminal obs)), sum the episode costs, and keep the sums
        of the episodes that ended."""
        costs = np.empty(len(infos))
        for i, info in enumerate(infos):
            if COST_KEY not in info:
                raise KeyError(
                    f"PPOLagrangian needs info[{COST_KEY!r}] [cost per step] on every env "
                    f"step; env {i}'s step info has keys {sorted(info)}"
                )
            costs[i] = info[COST_KEY]
            if not math.isfinite(costs[i]):
                raise ValueError(
                    f"info[{COST_KEY!r}] [cost per step] must be finite, got {info[COST_KEY]!r} from env {i}"
                )
        self._episode_cost_sums += costs
        for i in np.flatnonzero(dones):
            self._rollout_episode_costs.append(float(self._episode_cost_sums[i]))
            self._episode_cost_sums[i] = 0.0
        with th.no_grad():
            cost_values = self.policy.predict_cost_values(obs_as_tensor(self._last_obs, self.device))
            stored = costs.copy()
            for i, info in enumerate(infos):  # as OnPolicyAlgorithm.collect_rollouts does for rewards
                if (
                    dones[i]
                    and info.get("terminal_observation") is not None
                    and info.get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(info["terminal_observation"])[0]
                    stored[i] += self.gamma * self.policy.predict_cost_values(terminal_obs)[0].item()
        self.rollout_buffer.add_costs(stored, cost_values)

    def _finish_rollout_costs(self) -> None:
        """The cost GAE (bootstrapped with V_C of the observation after the rollout), then
        lambda's step with the mean cost of the rollout's finished episodes (if any)."""
        with th.no_grad():
            last = self.policy.predict_cost_values(obs_as_tensor(self._last_obs, self.device))
        self.rollout_buffer.compute_cost_returns_and_advantage(last, self._last_episode_starts)
        if self._rollout_episode_costs:
            episode_cost = float(np.mean(self._rollout_episode_costs))
            self.multiplier.update(episode_cost)
            self.logger.record("lagrangian/episode_cost", episode_cost)
        self.logger.record("lagrangian/multiplier", self.multiplier.value)
        self.logger.record("lagrangian/cost_limit", self.multiplier.cost_limit)

    # -- update ---------------------------------------------------------------------------

    def train(self) -> None:
        """PPO's epochs over the rollout with the Lagrangian surrogate (the lambda of this
        rollout's step) and the cost critic: PPO.train with the changes of the module
        docstring."""
        lam = self.multiplier.value
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)
        if self.clip_range_vf is not None:
            clip_range_vf = self.clip_range_vf(self._current_progress_remaining)
        cost_params = list(self.policy.cost_value_net.parameters())
        cost_ids = {id(p) for p in cost_params}
        other_params = [p for p in self.policy.parameters() if id(p) not in cost_ids]

        entropy_losses, pg_losses, value_losses, cost_value_losses, clip_fractions = [], [], [], [], []
        continue_training = True
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            for data in self.rollout_buffer.get(self.batch_size):
                actions = data.actions
                if isinstance(self.action_space, spaces.Discrete):
                    actions = data.actions.long().flatten()
                values, log_prob, entropy = self.policy.evaluate_actions(data.observations, actions)
                values = values.flatten()
                cost_values = self.policy.predict_cost_values(data.observations).flatten()

                advantages, cost_advantages = data.advantages, data.cost_advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                    cost_advantages = cost_advantages - cost_advantages.mean()
                advantages = (advantages - lam * cost_advantages) / (1.0 + lam)

                ratio = th.exp(log_prob - data.old_log_prob)
                policy_loss = -th.min(
                    advantages * ratio, advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                ).mean()
                pg_losses.append(policy_loss.item())
                clip_fractions.append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())

                if self.clip_range_vf is None:
                    values_pred = values
                else:
                    values_pred = data.old_values + th.clamp(
                        values - data.old_values, -clip_range_vf, clip_range_vf
                    )
                value_loss = F.mse_loss(data.returns, values_pred)
                value_losses.append(value_loss.item())
                cost_value_loss = F.mse_loss(data.cost_returns, cost_values)
                cost_value_losses.append(cost_value_loss.item())

                entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
                entropy_losses.append(entropy_loss.item())

                loss = (
                    policy_loss + self.ent_coef * entropy_loss + self.vf_coef * (value_loss + cost_value_loss)
                )

                with th.no_grad():
                    log_ratio = log_prob - data.old_log_prob
                    approx_kl_div = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl_div)
                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(other_params, self.max_grad_norm)
                th.nn.utils.clip_grad_norm_(cost_params, self.max_grad_norm)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        buf = self.rollout_buffer
        self.logger.record("train/entropy_loss", np.mean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", np.mean(pg_losses))
        self.logger.record("train/value_loss", np.mean(value_losses))
        self.logger.record("train/cost_value_loss", np.mean(cost_value_losses))
        self.logger.record("train/approx_kl", np.mean(approx_kl_divs))
        self.logger.record("train/clip_fraction", np.mean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record(
            "train/explained_variance", explained_variance(buf.values.flatten(), buf.returns.flatten())
        )
        self.logger.record(
            "train/cost_explained_variance",
            explained_variance(buf.cost_values.flatten(), buf.cost_returns.flatten()),
        )
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if self.clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)
