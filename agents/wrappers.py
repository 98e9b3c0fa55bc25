"""Training-time wrappers (reward shaping; the evaluation never uses them)."""

from __future__ import annotations

import gymnasium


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
