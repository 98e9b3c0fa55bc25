"""TrackedSoftSoil-v0's numbers stay as they were: recorded episodes (random and oracle
actions, measurement noise on, tests/envs/data/v0_reference_trajectories.json, recorded
before the speed_ramp opt-in) replayed with the default and with speed_ramp=False: every
outcome, termination, truncation and cost exactly, the float64 numbers (reward, pose,
energy) to 1e-12 relative and the float32 observation to 1e-6 relative, 1e-7 absolute.

Why not bit for bit: the file was recorded on another machine, and a compiled step is not
bit-identical across CPUs (numba compiles for the host CPU, and glibc's libm picks its
exp/log/pow variants by the CPU's features): on an AMD EPYC, 12 of the 263 steps differ in
the last bit of energy or pose (at most 6.6e-16 relative), the rest bit for bit. On one
machine, the env's own runs are bit for bit (tests/envs/envkit.py's same-seed checks). Any
change to the physics moves these far more than the tolerances: re-recorded once, at the
kernel's better cold guess of mu_t (within the fixed point's tolerance), with the same
seeds and actions, every outcome, termination and cost unchanged, observations moved by up
to 7.1e-5 and poses by up to 2.8e-6 m."""

import json
from pathlib import Path

import numpy as np
import pytest

from tracked_env.envs.soft_soil import TrackedSoftSoilEnv

DATA = json.loads((Path(__file__).parent / "data" / "v0_reference_trajectories.json").read_text())


def replay(env):
    for ep in DATA["episodes"]:
        obs, _ = env.reset(seed=ep["seed"])
        np.testing.assert_allclose(obs, ep["obs0"], rtol=1e-6, atol=1e-7)
        for step in ep["steps"]:
            obs, reward, term, trunc, info = env.step(np.array(step["action"], np.float32))
            np.testing.assert_allclose(obs, step["obs"], rtol=1e-6, atol=1e-7)
            np.testing.assert_allclose(
                [reward, *env.pose, info["energy_j"]],
                [step["reward"], *step["pose"], step["energy_j"]],
                rtol=1e-12,
            )
            assert (info["cost"], info["outcome"], term, trunc) == (
                step["cost"],
                step["outcome"],
                step["terminated"],
                step["truncated"],
            )


@pytest.mark.parametrize("kwargs", [{}, {"speed_ramp": False}])
def test_recorded_v0_episodes_replay(kwargs):
    replay(TrackedSoftSoilEnv(noise_std=0.02, **kwargs))
