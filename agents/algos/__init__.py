"""Constrained learners on Stable-Baselines3.

- :mod:`tracked_env.agents.algos.lagrange`: the Lagrange multiplier and its update rules
  (plain gradient ascent, PID); plain Python, no torch, so configs can validate against it.
- :mod:`tracked_env.agents.algos.ppo_lagrangian`: ``PPOLagrangian``, SB3's PPO with a
  cost critic and the multiplier (imports torch and SB3).
"""
