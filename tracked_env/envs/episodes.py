"""Running episodes of ``TrackedSoftSoil-v0``: the one episode loop and outcome vocabulary.

An episode's outcome is the env's ``info["outcome"]`` of its last step: "success", a
failure reason of the solver (``REASONS``), or a truncation ("time_limit": ``max_steps``
segments; "left_arena": the CG left the square arena). When a wrapper (e.g. gymnasium's
``TimeLimit``) truncates before the env does, the outcome is "time_limit".

    env = TrackedSoftSoilEnv()                         # or gymnasium.make("TrackedSoftSoil-v0")
    policy = make_policy("oracle", env)                # anything with SB3's predict
    episodes = run_episodes(env, policy, range(100))
    tally(episodes)["rates"]["success"]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracked_env.physics.params import Soil
from tracked_env.physics.solver import REASONS

TRUNCATIONS = ("time_limit", "left_arena")
"""Why an episode was truncated: the time limit, or the CG leaving the arena."""

OUTCOMES = ("success", *REASONS, *TRUNCATIONS)
"""Every episode outcome, in this order."""


@dataclass(frozen=True)
class Step:
    """One env step."""

    pose: tuple
    """(x [m], y [m], heading [rad]) before the step."""
    action: np.ndarray
    reward: float
    info: dict
    """The env's info of the step."""


@dataclass(frozen=True)
class Episode:
    """One finished episode (SI units)."""

    seed: int | None
    soil: Soil
    """The episode's soil (perturbed when drawn)."""
    soil_name: str
    goal: tuple
    """(x, y) [m]."""
    outcome: str
    """One of ``OUTCOMES``."""
    steps: tuple
    """``Step`` records (empty unless run with ``record=True``)."""
    length: int
    """Steps taken [segments]."""
    duration_s: float
    """length x dt_s [s]."""
    episode_return: float
    cost: float
    """Sum of info["cost"] [-]."""
    energy_j: float
    """Sum of info["energy_j"] [J]."""
    final_pose: tuple


def run_episode(env, policy, *, seed=None, options=None, deterministic=True, record=False) -> Episode:
    """Run ``policy`` for one episode of ``env`` reset with ``seed`` and ``options``.

    ``env``: a ``gymnasium.make``'d env or the bare class; ``policy``: SB3's interface,
    called as ``predict(obs, state=state, episode_start=np.array([first step]),
    deterministic=deterministic) -> (action, state)``. ``record``: keep every ``Step``.
    """
    u = env.unwrapped
    obs, info = env.reset(seed=seed, options=options)
    soil, soil_name, goal = u.soil, u.soil_name, tuple(u.goal)
    steps = []
    length = 0
    ret = cost = energy = 0.0
    state, start = None, True
    while True:
        pose = u.pose
        action, state = policy.predict(
            obs, state=state, episode_start=np.array([start]), deterministic=deterministic
        )
        start = False
        obs, reward, terminated, truncated, info = env.step(action)
        length += 1
        ret += reward
        cost += info["cost"]
        energy += info["energy_j"]
        if record:
            steps.append(Step(pose, action, float(reward), info))
        if terminated or truncated:
            break
    outcome = info["outcome"] or "time_limit"  # None only when a wrapper truncated
    return Episode(
        seed,
        soil,
        soil_name,
        goal,
        outcome,
        tuple(steps),
        length,
        length * u.dt_s,
        float(ret),
        cost,
        energy,
        tuple(u.pose),
    )


def run_episodes(env, policy, seeds, *, options=None, record=False, progress=False, desc=None) -> list:
    """``run_episode`` for each seed in turn, in the same env and policy.

    ``options``: None, one reset-options dict for all, or a callable ``seed -> dict | None``.
    ``progress``: a tqdm bar (on a terminal only) titled ``desc``.
    """
    from tqdm import tqdm

    return [
        run_episode(
            env, policy, seed=seed, record=record, options=options(seed) if callable(options) else options
        )
        for seed in tqdm(seeds, desc=desc, unit="episode", disable=None if progress else True)
    ]


def tally(episodes) -> dict:
    """Outcome counts and means of ``episodes``.

    Returns ``{"counts": {outcome: n}, "rates": {outcome: share, "physical_failure":
    share}, "mean_steps": float, "mean_return": float, "mean_cost": float (per step),
    "per_soil": {soil name: {outcome: n}}}``; counts and rates hold every outcome of
    ``OUTCOMES`` (0 where none), per_soil only the outcomes that occurred.
    """
    n = len(episodes)
    if n == 0:
        raise ValueError("tally needs at least one episode, got none")
    counts = dict.fromkeys(OUTCOMES, 0)
    per_soil = {}
    steps = ret = cost = 0.0
    for ep in episodes:
        counts[ep.outcome] += 1
        soil = per_soil.setdefault(ep.soil_name, {})
        soil[ep.outcome] = soil.get(ep.outcome, 0) + 1
        steps += ep.length
        ret += ep.episode_return
        cost += ep.cost
    rates = {key: k / n for key, k in counts.items()}
    rates["physical_failure"] = sum(counts[r] for r in REASONS) / n
    return {
        "counts": counts,
        "rates": rates,
        "mean_steps": steps / n,
        "mean_return": ret / n,
        "mean_cost": cost / max(steps, 1.0),
        "per_soil": per_soil,
    }
