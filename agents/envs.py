"""Training envs: one env per worker (with the training-only cost penalty), the vectorised
env (SB3's SubprocVecEnv or DummyVecEnv over those, or :class:`NativeVecEnv` over the env's
native vector env), and a one-env check of a config's env settings before anything is
trained."""

from __future__ import annotations

import functools
import signal

from tracked_env.config import ConfigError


def make_env(
    env_id: str,
    cost_penalty: float = 0.0,
    action_space: str = "continuous",
    failure_cost: str = "step",
    **env_kwargs,
):
    """Build one training env; make_vec_env's factory, so it runs in each worker.

    ``failure_cost`` "to_time_limit" wraps it in
    :class:`tracked_env.agents.wrappers.FailureCost` (innermost, so the penalty sees its
    cost); ``cost_penalty`` [reward per unit cost] > 0 then in
    :class:`tracked_env.agents.wrappers.CostPenalty`; ``action_space`` "lattice" then in
    :class:`tracked_env.agents.wrappers.LatticeActions` (outermost). Workers ignore SIGINT: Ctrl-C reaches
    the whole process group, and only the main process should react (see
    :class:`tracked_env.agents.callbacks.StopOnSignalCallback`).
    """
    import gymnasium

    from tracked_env.agents.config import FAILURE_COSTS
    from tracked_env.agents.wrappers import CostPenalty, FailureCost, LatticeActions

    if action_space not in ("continuous", "lattice"):
        raise ValueError(f"action_space must be 'continuous' or 'lattice', got {action_space!r}")
    if failure_cost not in FAILURE_COSTS:
        raise ValueError(f"failure_cost must be one of {FAILURE_COSTS}, got {failure_cost!r}")
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    env = gymnasium.make(env_id, **env_kwargs)
    env = FailureCost(env) if failure_cost == "to_time_limit" else env
    env = CostPenalty(env, cost_penalty) if cost_penalty > 0 else env
    return LatticeActions(env) if action_space == "lattice" else env


def build_vec_env(cfg: dict, n_envs: int, seed: int, vec_env: str):
    """The training VecEnv of ``n_envs`` envs with the config's env id, kwargs, cost
    penalty, failure cost and action space (``cfg``: validated by ``validate_ppo_config``, which refuses
    a lattice action space on the native env), env k seeded with ``seed + k`` at its first
    reset; ``vec_env``: "native" (:class:`tracked_env.agents.native.NativeVecEnv`), or
    make_vec_env over :func:`make_env` with "subproc" (SubprocVecEnv when ``n_envs`` > 1)
    or "dummy"."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if vec_env == "native":
        from tracked_env.agents.native import NativeVecEnv

        venv = NativeVecEnv(
            cfg["env_id"], n_envs, cfg["cost_penalty"], cfg["failure_cost"], **cfg["env_kwargs"]
        )
        venv.seed(seed)
        venv.action_space.seed(seed)
        return venv
    factory = functools.partial(
        make_env, cfg["env_id"], cfg["cost_penalty"], cfg["action_space"], cfg["failure_cost"]
    )
    cls = SubprocVecEnv if vec_env == "subproc" and n_envs > 1 else DummyVecEnv
    return make_vec_env(factory, n_envs=n_envs, seed=seed, env_kwargs=cfg["env_kwargs"], vec_env_cls=cls)


def check_env(cfg: dict, where: str) -> None:
    """Build one env in this process so bad env_kwargs fail (ConfigError naming ``where``)
    before training, and check that ``vec_env: native`` has a native vector env; with a
    ``curriculum``, one env per stage too, whose observation and action spaces must be the
    config env's (the policy's inputs and outputs). The process's SIGINT handler is left
    as it was."""
    import gymnasium

    from tracked_env.agents.config import curriculum_stages

    if cfg["vec_env"] == "native":
        try:
            spec = gymnasium.spec(cfg["env_id"])
        except Exception as exc:  # gymnasium's unknown-id error
            raise ConfigError(f"{where}: env_id rejected by gymnasium: {exc}") from None
        if spec.vector_entry_point is None:
            raise ConfigError(
                f"{where}: vec_env: native needs an env with a native vector env "
                f"(a vector_entry_point); {cfg['env_id']} has none: use subproc"
            )
    stages = curriculum_stages(cfg)
    target = _spaces(cfg, stages[-1][1], f"{where}: env_id/env_kwargs")
    for k, (_, env_kwargs) in enumerate(stages[:-1]):
        spaces = _spaces(cfg, env_kwargs, f"{where}: curriculum[{k}]: env_kwargs")
        for name, space, want in zip(("observation", "action"), spaces, target):
            if space != want:
                shapes = (getattr(space, "shape", None), getattr(want, "shape", None))
                how = (
                    f"shape {shapes[0]} against the config env's {shapes[1]}"
                    if shapes[0] != shapes[1]
                    else f"{type(space).__name__} of shape {shapes[0]} with other bounds or dtype "
                    f"than the config env's"
                )
                raise ConfigError(
                    f"{where}: curriculum[{k}]: env_kwargs change the {name} space "
                    f"({how}); a stage must keep the policy's inputs and outputs"
                )


def _spaces(cfg: dict, env_kwargs: dict, where: str) -> tuple:
    """(observation space, action space) of one training env with ``env_kwargs``
    (ConfigError naming ``where`` if the env rejects them)."""
    previous = signal.getsignal(signal.SIGINT)
    try:
        env = make_env(
            cfg["env_id"], cfg["cost_penalty"], cfg["action_space"], cfg["failure_cost"], **env_kwargs
        )
    except Exception as exc:  # the env's own ValueError, gymnasium's unknown-id error, ...
        raise ConfigError(f"{where} rejected by the environment: {exc}") from None
    finally:
        signal.signal(signal.SIGINT, previous)
    env.close()
    return env.observation_space, env.action_space
