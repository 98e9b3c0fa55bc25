"""A trained PPO policy behind the baselines' interface.

``PPOPolicy.predict(obs, state=None, episode_start=None, deterministic=True)``
returns ``(action, state)`` like SB3 and ``tracked_env.baselines.make_policy``; the
VecNormalize observation normalisation of training is applied inside, so it takes
the raw observation of a plain (unvectorised) env.
"""

from __future__ import annotations

import pickle
from pathlib import Path

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
"""The shipped policy: ``model.zip`` and ``vecnormalize.pkl``."""

MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"


class PPOPolicy:
    """A PPO model plus the observation statistics it was trained with.

    Args:
        model_path: an SB3 PPO ``.zip``.
        vecnormalize_path: the VecNormalize pickle saved with it, or None when the
            run did not normalise observations.
    """

    def __init__(self, model_path, vecnormalize_path=None):
        from stable_baselines3 import PPO

        model_path = Path(model_path)
        if not model_path.is_file():
            raise ValueError(f"model file {model_path} not found")
        self.model = PPO.load(model_path, device="cpu")
        self.vec_normalize = None
        if vecnormalize_path is not None and Path(vecnormalize_path).is_file():
            with open(vecnormalize_path, "rb") as fh:
                self.vec_normalize = pickle.load(fh)  # a VecNormalize without its venv
        self.name = "ppo"

    @classmethod
    def from_dir(cls, folder) -> "PPOPolicy":
        """Load ``model.zip`` (+ ``vecnormalize.pkl`` if present) from a run folder."""
        folder = Path(folder)
        return cls(folder / MODEL_FILE, folder / VECNORMALIZE_FILE)

    @classmethod
    def pretrained(cls) -> "PPOPolicy":
        """The policy shipped in ``agents/pretrained/``."""
        if not (PRETRAINED_DIR / MODEL_FILE).is_file():
            raise ValueError(f"no pretrained policy in {PRETRAINED_DIR} (expected {MODEL_FILE})")
        return cls.from_dir(PRETRAINED_DIR)

    def normalize(self, obs):
        """The observation as the network saw it in training (VecNormalize's obs statistics)."""
        return obs if self.vec_normalize is None else self.vec_normalize.normalize_obs(obs)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        """SB3-style ``(action, state)`` for a raw observation (or a batch of them)."""
        return self.model.predict(self.normalize(obs), state=state, episode_start=episode_start,
                                  deterministic=deterministic)
