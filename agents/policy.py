"""A trained PPO policy behind the baselines' interface.

``PPOPolicy.predict(obs, state=None, episode_start=None, deterministic=True)``
returns ``(action, state)`` like SB3 and ``tracked_env.baselines.make_policy``; the
VecNormalize observation normalisation of training is applied inside, so it takes
the raw observation of a plain (unvectorised) env. ``cost_limit`` is the budget
[cost per episode] it was trained for (algo ppo_lagrangian), else None. A policy trained
with ``action_space: lattice`` (a discrete move index, agents/wrappers.py LatticeActions)
still returns the env's continuous action: the index is mapped back at the speed the
observation tells (``LatticeMoves``), so it drives the raw env.

The shipped policies live in named folders ``agents/pretrained/<name>/`` laid out like a
run folder: ``model.zip``, ``vecnormalize.pkl`` and ``config.yaml``, either the run's
own config.yaml or a short one with just the evaluation's keys (``POLICY_KEYS``: the env
it drives, ``env_id`` and ``env_kwargs``, ``algo`` with its ``cost_limit``, and
``action_space``).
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

POLICY_KEYS = ("env_id", "env_kwargs", "algo", "cost_limit", "action_space")
"""The keys of a training config (agents/config.py's ``SCHEMA``) that a policy's own
config.yaml must tell: the env it drives, the cost budget it was trained for and its
action space (default continuous)."""


def pretrained_names() -> list[str]:
    """The names of the shipped policies (folders of ``PRETRAINED_DIR`` holding a model)."""
    if not PRETRAINED_DIR.is_dir():
        return []
    return sorted(d.name for d in PRETRAINED_DIR.iterdir() if (d / MODEL_FILE).is_file())


def pretrained_dir(name: str = DEFAULT_PRETRAINED) -> Path:
    """The folder of the shipped policy ``name`` (ValueError listing the shipped names)."""
    names = pretrained_names()
    if name not in names:
        raise ValueError(
            f"--pretrained: no shipped policy {name!r} in {PRETRAINED_DIR}; "
            f"available: {', '.join(names) or 'none'}"
        )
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
        raise ConfigError(
            f"{path}: cost_limit [cost per episode] is set exactly when algo is "
            f"ppo_lagrangian (algo {cfg['algo']!r}, cost_limit {cfg['cost_limit']!r})"
        )
    return cfg


class PPOPolicy:
    """A PPO model plus the observation statistics it was trained with.

    Args:
        model_path: an SB3 PPO ``.zip`` (PPO-Lagrangian's loads as PPO: the same policy).
        vecnormalize_path: the VecNormalize pickle saved with it, or None when the
            run did not normalise observations.
        cost_limit: the cost budget it was trained for [cost per episode], or None.
        lattice: the :class:`tracked_env.agents.wrappers.LatticeMoves` of a model trained
            with ``action_space: lattice`` (its indices are mapped back to the env's
            continuous action), or None (the model's actions are the env's).
    """

    def __init__(self, model_path, vecnormalize_path=None, cost_limit: float | None = None, lattice=None):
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
        self.lattice = lattice
        self.name = "ppo"

    @classmethod
    def from_dir(cls, folder) -> "PPOPolicy":
        """Load ``model.zip`` (+ ``vecnormalize.pkl`` if present) from a run folder, with the
        ``cost_limit`` and ``action_space`` of its ``config.yaml`` (:func:`policy_config`; none
        and continuous without the file; lattice: the moves of an env built from its
        ``env_id`` and ``env_kwargs``)."""
        folder = Path(folder)
        cfg = policy_config(folder) if (folder / CONFIG_FILE).is_file() else None
        lattice = None
        if cfg is not None and cfg["action_space"] == "lattice":
            import gymnasium

            from tracked_env.agents.wrappers import LatticeMoves

            env = gymnasium.make(cfg["env_id"], **cfg["env_kwargs"])
            lattice = LatticeMoves(env)
            env.close()
        return cls(
            folder / MODEL_FILE,
            folder / VECNORMALIZE_FILE,
            cost_limit=None if cfg is None else cfg["cost_limit"],
            lattice=lattice,
        )

    @classmethod
    def pretrained(cls, name: str = DEFAULT_PRETRAINED) -> "PPOPolicy":
        """The policy shipped in ``agents/pretrained/<name>/`` (:func:`pretrained_dir`)."""
        return cls.from_dir(pretrained_dir(name))

    def normalize(self, obs):
        """The observation as the network saw it in training (VecNormalize's obs statistics)."""
        return obs if self.vec_normalize is None else self.vec_normalize.normalize_obs(obs)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        """SB3-style ``(action, state)`` for a raw observation (or a batch of them); the env's
        continuous action also for a lattice policy."""
        action, state = self.model.predict(
            self.normalize(obs), state=state, episode_start=episode_start, deterministic=deterministic
        )
        if self.lattice is None:
            return action, state
        import numpy as np

        obs = np.asarray(obs)
        if obs.ndim == 1:
            return self.lattice.action(int(action), self.lattice.speed(obs)), state
        return np.stack(
            [self.lattice.action(int(a), self.lattice.speed(o)) for a, o in zip(action, obs)]
        ), state
