"""A trained PPO policy behind the baselines' interface.

``PPOPolicy.predict(obs, state=None, episode_start=None, deterministic=True)``
returns ``(action, state)`` like SB3 and ``tracked_env.baselines.make_policy``; the
VecNormalize observation normalisation of training is applied inside, so it takes
the raw observation of a plain (unvectorised) env. ``cost_limit`` is the budget
[cost per episode] it was trained for (algo ppo_lagrangian), else None.

The shipped policies live in named folders ``agents/pretrained/<name>/`` laid out like a
run folder: ``model.zip``, ``vecnormalize.pkl`` and ``config.yaml``, either the run's
own config.yaml or a short one with just the evaluation's keys (``POLICY_KEYS``: the env
it drives, ``env_id`` and ``env_kwargs``, and ``algo`` with its ``cost_limit``).
"""

from __future__ import annotations

import pickle
from pathlib import Path

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
"""The shipped policies: one folder per name, each with ``model.zip``, ``vecnormalize.pkl``
and ``config.yaml``."""

DEFAULT_PRETRAINED = "soft_soil"
"""The shipped policy of ``TrackedSoftSoil-v0`` (``tracked-env evaluate --pretrained``)."""

MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
CONFIG_FILE = "config.yaml"

POLICY_KEYS = ("env_id", "env_kwargs", "algo", "cost_limit")
"""The keys of a training config (agents/config.py's ``SCHEMA``) that a policy's own
config.yaml must tell: the env it drives and the cost budget it was trained for."""


def pretrained_names() -> list[str]:
    """The names of the shipped policies (folders of ``PRETRAINED_DIR`` holding a model)."""
    if not PRETRAINED_DIR.is_dir():
        return []
    return sorted(d.name for d in PRETRAINED_DIR.iterdir() if (d / MODEL_FILE).is_file())


def pretrained_dir(name: str = DEFAULT_PRETRAINED) -> Path:
    """The folder of the shipped policy ``name`` (ValueError listing the shipped names)."""
    names = pretrained_names()
    if name not in names:
        raise ValueError(f"--pretrained: no shipped policy {name!r} in {PRETRAINED_DIR}; "
                         f"available: {', '.join(names) or 'none'}")
    return PRETRAINED_DIR / name


def policy_config(folder) -> dict:
    """A policy folder's ``config.yaml``, validated: a run's full training config
    (``load_ppo_config``: it has ``n_timesteps``), or a shipped policy's short one with only
    ``POLICY_KEYS`` (defaults filled in; ``cost_limit`` set exactly when algo is
    ppo_lagrangian). ConfigError naming the file and key."""
    from tracked_env.agents.config import SCHEMA, load_ppo_config
    from tracked_env.config import ConfigError, load_yaml, validate

    path = Path(folder) / CONFIG_FILE
    data = load_yaml(path)
    if "n_timesteps" in data:
        return load_ppo_config(path)
    cfg = validate(data, {k: SCHEMA[k] for k in POLICY_KEYS}, str(path))
    if (cfg["algo"] == "ppo_lagrangian") != (cfg["cost_limit"] is not None):
        raise ConfigError(f"{path}: cost_limit [cost per episode] is set exactly when algo is "
                          f"ppo_lagrangian (algo {cfg['algo']!r}, cost_limit {cfg['cost_limit']!r})")
    return cfg


class PPOPolicy:
    """A PPO model plus the observation statistics it was trained with.

    Args:
        model_path: an SB3 PPO ``.zip`` (PPO-Lagrangian's loads as PPO: the same policy).
        vecnormalize_path: the VecNormalize pickle saved with it, or None when the
            run did not normalise observations.
        cost_limit: the cost budget it was trained for [cost per episode], or None.
    """

    def __init__(self, model_path, vecnormalize_path=None, cost_limit: float | None = None):
        from stable_baselines3 import PPO

        model_path = Path(model_path)
        if not model_path.is_file():
            raise ValueError(f"model file {model_path} not found")
        self.model = PPO.load(model_path, device="cpu")
        self.vec_normalize = None
        if vecnormalize_path is not None and Path(vecnormalize_path).is_file():
            with open(vecnormalize_path, "rb") as fh:
                self.vec_normalize = pickle.load(fh)  # a VecNormalize without its venv
        self.cost_limit = cost_limit
        self.name = "ppo"

    @classmethod
    def from_dir(cls, folder) -> "PPOPolicy":
        """Load ``model.zip`` (+ ``vecnormalize.pkl`` if present) from a run folder, with the
        ``cost_limit`` of its ``config.yaml`` (:func:`policy_config`; none without the file)."""
        folder = Path(folder)
        limit = policy_config(folder)["cost_limit"] if (folder / CONFIG_FILE).is_file() else None
        return cls(folder / MODEL_FILE, folder / VECNORMALIZE_FILE, cost_limit=limit)

    @classmethod
    def pretrained(cls, name: str = DEFAULT_PRETRAINED) -> "PPOPolicy":
        """The policy shipped in ``agents/pretrained/<name>/`` (:func:`pretrained_dir`)."""
        return cls.from_dir(pretrained_dir(name))

    def normalize(self, obs):
        """The observation as the network saw it in training (VecNormalize's obs statistics)."""
        return obs if self.vec_normalize is None else self.vec_normalize.normalize_obs(obs)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        """SB3-style ``(action, state)`` for a raw observation (or a batch of them)."""
        return self.model.predict(self.normalize(obs), state=state, episode_start=episode_start,
                                  deterministic=deterministic)
