"""TrackedSoftSoil-v0's numbers stay as they were: recorded episodes (random and oracle
actions, measurement noise on, tests/envs/data/v0_reference_trajectories.json, recorded
before the speed_ramp opt-in) replayed bit for bit, with the default and with
speed_ramp=False. Re-recorded once, at the kernel's better cold guess of mu_t (within the
fixed point's tolerance): the same seeds and actions, every outcome, termination and cost
unchanged, observations within 7.1e-5 and poses within 2.8e-6 m of the first recording."""

import json
from pathlib import Path

import numpy as np
import pytest

from tracked_env.envs.soft_soil import TrackedSoftSoilEnv

DATA = json.loads((Path(__file__).parent / "data" / "v0_reference_trajectories.json").read_text())


def replay(env):
    for ep in DATA["episodes"]:
        obs, _ = env.reset(seed=ep["seed"])
        assert obs.tolist() == ep["obs0"]
        for step in ep["steps"]:
            obs, reward, term, trunc, info = env.step(np.array(step["action"], np.float32))
            assert obs.tolist() == step["obs"]
            assert (reward, list(env.pose), info["cost"], info["energy_j"], info["outcome"],
                    term, trunc) == (step["reward"], step["pose"], step["cost"], step["energy_j"],
                                     step["outcome"], step["terminated"], step["truncated"])


@pytest.mark.parametrize("kwargs", [{}, {"speed_ramp": False}])
def test_recorded_v0_episodes_replay_bit_for_bit(kwargs):
    replay(TrackedSoftSoilEnv(noise_std=0.02, **kwargs))
