"""Training-time wrappers: reward and cost shaping, and the lattice planner's moves as a discrete
action space (the evaluation drives raw envs: PPOPolicy maps a lattice index back itself)."""

from __future__ import annotations

import gymnasium
import numpy as np


class CostPenalty(gymnasium.Wrapper):
    """Reward shaping: ``reward - penalty * info["cost"]``.

    The env's safety cost (1.0 on a step whose track utilisation exceeds the env's
    ``cost_threshold``, or which fails) becomes a fixed, Lagrangian-style penalty
    [reward per unit cost]. It is added to ``info["reward_terms"]`` as
    ``cost_penalty``, so the terms still sum to the reward.
    """

    def __init__(self, env, penalty: float):
        super().__init__(env)
        if not penalty >= 0.0:
            raise ValueError(f"penalty [reward per unit cost] must be >= 0, got {penalty!r}")
        self.penalty = float(penalty)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        extra = -self.penalty * float(info["cost"])
        info["reward_terms"] = {**info["reward_terms"], "cost_penalty": extra}
        return obs, float(reward) + extra, terminated, truncated, info


def horizon_steps(max_steps: int, max_episode_steps: int | None) -> int:
    """[segments] The step at which an episode is truncated: the env's ``max_steps``, or a
    shorter ``max_episode_steps`` (Gymnasium's TimeLimit)."""
    return int(max_steps if max_episode_steps is None else min(max_steps, max_episode_steps))


def cost_to_time_limit(failed, steps, horizon: int):
    """[cost] What :class:`FailureCost` adds to a step: for a step that ends the episode in a
    failure (``failed``) after ``steps`` [segments] of it, 1 for each of the ``horizon - steps``
    left to the time limit; 0 for any other step. Works on scalars and arrays."""
    return np.where(failed, np.maximum(horizon - np.asarray(steps), 0), 0).astype(float)


class FailureCost(gymnasium.Wrapper):
    """Cost shaping for a cost budget: a failure costs the steps it ends (``failure_cost:
    to_time_limit``).

    A step that ends the episode in a failure (terminated without success: a physical
    failure, or leaving the map on TrackedTerrain-v1) costs ``info["cost"]`` plus 1 for
    each step left to the time limit [segments] (:func:`cost_to_time_limit`): the most the
    steps it ends could have cost. The env's own cost is 1 for such a step, what one step
    in the hazard zone costs, so against a budget of cost per episode (PPO-Lagrangian's
    ``cost_limit``) ending the episode early is cheap; with this wrapper it never costs
    less than driving on at a cost to the time limit would. The env's own cost is kept in
    ``info["env_cost"]``. Training only: the evaluation drives raw envs and reports the
    env's cost.
    """

    def __init__(self, env):
        super().__init__(env)
        spec = env.spec
        self.horizon = horizon_steps(env.unwrapped.max_steps, spec.max_episode_steps if spec else None)
        self._steps = 0

    def reset(self, **kwargs):
        self._steps = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        failed = terminated and not info.get("is_success", False)
        extra = float(cost_to_time_limit(failed, self._steps, self.horizon))
        info = {**info, "env_cost": info["cost"], "cost": float(info["cost"]) + extra}
        return obs, reward, terminated, truncated, info


class LatticeMoves:
    """The lattice planner's moves as a discrete action set (index <-> the env's action).

    The move set has one owner, :class:`tracked_env.baselines.planner.LatticePlanner`
    (``from_env``): its speeds V_min..V_max [m/s] and curvatures [1/m]. Index
    ``3 * k + j`` is curvature ``planner.curvatures[k]`` with speed change ``(-1, 0, +1)[j]``
    lattice steps from the lattice speed nearest the current speed (clipped at V_min and
    V_max, so there "down" or "up" is the same move as "hold"); from a lattice speed these
    are exactly ``LatticePlanner.moves``. The current speed is the observation's ``speed``
    entry (the last commanded speed / V_max, ``tracked_env.envs.observation``), so a policy
    on a raw env maps its indices exactly as the training wrapper did. The env's own
    ``manoeuvre_to_action`` turns a move into the continuous action in [-1, 1]^2.
    """

    CHANGES = (-1, 0, 1)
    """Speed changes [lattice steps] of the indices ``3 * k + j``, j = 0, 1, 2."""

    def __init__(self, env):
        from tracked_env.baselines.planner import LatticePlanner
        from tracked_env.envs.observation import OBS_NAMES

        planner = LatticePlanner.from_env(env)
        self.speeds = tuple(float(v) for v in planner.speeds)
        """The lattice speeds [m/s], increasing."""
        self.curvatures = tuple(planner.curvatures)
        """The lattice curvatures [1/m]."""
        self.n = len(self.CHANGES) * len(self.curvatures)
        self._to_action = env.unwrapped.manoeuvre_to_action
        self._speed_index = OBS_NAMES.index("speed")
        self._speed_scale = float(env.unwrapped.speed_max_m_s)

    def speed(self, observation) -> float:
        """The current speed [m/s] an observation tells (its ``speed`` entry x V_max)."""
        return float(observation[self._speed_index]) * self._speed_scale

    def move(self, index: int, speed_m_s: float) -> tuple[float, float]:
        """(speed [m/s], curvature [1/m]) of move ``index`` at the current speed ``speed_m_s``."""
        index = int(index)
        if not 0 <= index < self.n:
            raise ValueError(f"lattice action index must be in [0, {self.n - 1}], got {index!r}")
        k, j = divmod(index, len(self.CHANGES))
        nearest = min(range(len(self.speeds)), key=lambda i: abs(self.speeds[i] - speed_m_s))
        i = min(max(nearest + self.CHANGES[j], 0), len(self.speeds) - 1)
        return self.speeds[i], self.curvatures[k]

    def action(self, index: int, speed_m_s: float) -> np.ndarray:
        """The env's continuous action (float32, [-1, 1]^2) of move ``index`` at ``speed_m_s``."""
        return self._to_action(*self.move(index, speed_m_s))

    def to_index(self, action, speed_m_s: float) -> int:
        """The index of the move nearest (Euclidean, in action units) to the continuous
        ``action`` at the current speed ``speed_m_s``; ties go to the lower |speed change|
        (so "hold", not a clipped "down", at V_min), then to the lower index."""
        a = np.asarray(action, dtype=np.float64)
        order = sorted(range(self.n), key=lambda m: abs(self.CHANGES[m % len(self.CHANGES)]))
        dist = [float(np.sum((self.action(m, speed_m_s) - a) ** 2)) for m in order]
        return order[int(np.argmin(dist))]


class LatticeActions(gymnasium.ActionWrapper, gymnasium.utils.RecordConstructorArgs):
    """``Discrete(LatticeMoves.n)`` actions for an env of this package (both envs): index ->
    the env's continuous action at the current speed (:class:`LatticeMoves`; the speed is
    the last observation's)."""

    def __init__(self, env):
        from gymnasium import spaces

        gymnasium.utils.RecordConstructorArgs.__init__(self)
        gymnasium.ActionWrapper.__init__(self, env)
        self.moves = LatticeMoves(env)
        self.action_space = spaces.Discrete(self.moves.n)
        self._speed_m_s = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._speed_m_s = self.moves.speed(obs)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        self._speed_m_s = self.moves.speed(obs)
        return obs, reward, terminated, truncated, info

    def action(self, action):
        if self._speed_m_s is None:
            raise RuntimeError("LatticeActions: call reset before step")
        return self.moves.action(action, self._speed_m_s)
