"""SB3's rollout buffer without its largest copy: :class:`StepMajorRolloutBuffer`."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.buffers import RolloutBuffer


class StepMajorRolloutBuffer(RolloutBuffer):
    """SB3's ``RolloutBuffer`` that leaves the observations where ``add`` put them.

    SB3's ``get`` copies every array from its (step, env) layout into env-major order
    (``swap_and_flatten``) before it samples minibatches. For the observations that copy
    is the buffer's largest cost: TrackedTerrainHard-v1's flat observation held 4364
    float32 entries (6361 now), so a 64 x 128 rollout moved 143 MB through a strided copy,
    about a quarter of configs/ppo_terrain_v1.yaml's update time. Here the observations stay
    (step, env) and a minibatch reads row ``i`` of the env-major order at (step ``i %
    buffer_size``, env ``i // buffer_size``): the same samples in the same order, so
    training is bit-identical to SB3's buffer (tests/agents/test_buffers.py).
    """

    def swap_and_flatten(self, arr: np.ndarray):
        if arr is self.observations:
            return _EnvMajor(arr)
        return super().swap_and_flatten(arr)


class _EnvMajor:
    """A (steps, envs, ...) array read as its env-major flattening (steps * envs, ...)."""

    def __init__(self, arr: np.ndarray):
        self.arr = arr

    def __getitem__(self, index: np.ndarray) -> np.ndarray:
        steps = self.arr.shape[0]
        return self.arr[index % steps, index // steps]
