"""The TrackedSoftSoil-v0 baselines after the move into tracked_env.baselines.soft_soil: the
same actions as before the move on the same episodes (recorded in data/v0_actions.json from
the single-module tracked_env/baselines.py), and make_policy's interface."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tracked_env.baselines import POLICIES, make_policy, policies_for
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv

RECORDED = json.loads((Path(__file__).parent / "data" / "v0_actions.json").read_text())


@pytest.mark.parametrize("name", POLICIES)
def test_v0_actions_unchanged(name):
    env = TrackedSoftSoilEnv()
    policy = make_policy(name, env, seed=RECORDED["policy_seed"])
    actions = []
    for seed in RECORDED["reset_seeds"]:
        obs, _ = env.reset(seed=seed)
        for _ in range(RECORDED["max_steps"]):
            action, state = policy.predict(obs)
            assert state is None and action.dtype == np.float32 and action.shape == (2,)
            assert env.action_space.contains(action)
            actions.append(action.tolist())
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    assert actions == RECORDED[name]


def test_v0_policy_names():
    env = TrackedSoftSoilEnv()
    assert POLICIES == ("random", "naive", "oracle") and policies_for(env) == POLICIES
    with pytest.raises(ValueError, match="policy must be one of"):
        make_policy("planner", env)


# ------------------------------------------------------------------ the ramp-aware oracle (v1)


def _v1(**kw):
    import gymnasium as gym

    return TrackedSoftSoilEnv(**{**gym.spec("TrackedSoftSoil-v1").kwargs, **kw})


def test_ramp_aware_oracle_judges_each_candidate_at_the_ramp_it_causes():
    from tracked_env import solve_turn
    from tracked_env.baselines.soft_soil import OraclePolicy
    from tracked_env.envs.vector_step import speed_ramp

    env = _v1()
    env.reset(seed=3, options={"soil": "kar-dry-sand", "goal": (40.0, 0.0)})
    oracle = OraclePolicy(env)
    oracle.predict(None)
    v_now = env.speed_m_s
    assert oracle.c_speed.size > 0
    for command, moved, kappa, margin in list(
        zip(oracle.c_speed, oracle.c_moved, oracle.c_kappa, oracle.c_margin)
    )[::7]:
        reached, accel = speed_ramp(v_now, float(command), env.dt_s, env.accel_max_m_s2)
        assert moved == pytest.approx(0.5 * (v_now + reached))
        radius = np.inf if kappa == 0 else 1.0 / abs(kappa)
        res = solve_turn(env.vehicle, env.soil, float(moved), radius, acceleration=accel)
        assert res.traversable and res.margin == pytest.approx(margin)


class _ConstantSpeedView:
    """The env as the v0 oracle sees it: every attribute but ``speed_ramp`` (False)."""

    speed_ramp = False

    def __init__(self, env):
        self._env = env

    def __getattr__(self, name):
        return getattr(self._env, name)


def test_ramp_aware_oracle_digs_in_nowhere_where_the_constant_speed_one_does():
    """On v1 the v0 oracle (its constant-speed tables) commands speed jumps the soft soils
    cannot carry; the ramp-aware one (the same class, reading env.speed_ramp) reaches
    every goal of the same episodes."""
    from tracked_env.envs.episodes import run_episodes, tally

    seeds = range(3_000_000, 3_000_030)
    env = _v1()
    aware = tally(run_episodes(env, make_policy("oracle", env), seeds))
    blind = make_policy("oracle", env)
    blind.env = _ConstantSpeedView(env)
    unaware = tally(run_episodes(env, blind, seeds))
    assert aware["rates"]["success"] == 1.0
    assert unaware["counts"]["immobilised"] >= 3
