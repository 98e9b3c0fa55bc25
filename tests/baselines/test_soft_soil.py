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
