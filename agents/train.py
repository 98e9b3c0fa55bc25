"""Train PPO (Stable-Baselines3) on TrackedSoftSoil-v0 from a YAML config.

    tracked-env train --config configs/ppo.yaml [--name NAME] [--runs-dir runs] [--overwrite]

A run writes ``<runs-dir>/<name>/`` (name defaults to the config file's stem):

- ``model.zip``: the trained PPO model (final, or at Ctrl-C);
- ``vecnormalize.pkl``: the VecNormalize statistics that go with it;
- ``config.yaml``: the fully resolved config (every default filled in);
- ``meta.json``: seed, package version, git commit, library versions, timesteps
  done, wall time [s], status (``completed`` or ``interrupted``);
- ``eval/evaluations.npz``: EvalCallback's log (timesteps, returns, successes);
- ``best/``: EvalCallback's best model and its VecNormalize statistics;
- ``checkpoints/``: CheckpointCallback's periodic model + VecNormalize snapshots;
- ``tb/``: TensorBoard logs (SB3's scalars plus ``safety/*`` and ``failures/*``).

:func:`train` runs the phases of RL Baselines3 Zoo's ExperimentManager in order:
:func:`read_hyperparameters`, :func:`prepare_run_dir`, :func:`create_envs`,
:func:`create_model`, :func:`create_callbacks`, :func:`learn`, :func:`save_trained_model`.
The same config and seed give the same parameters (CPU, same torch thread count).
The first Ctrl-C stops training after the current step, saves a checkpoint and
exits with status 130; a config error fails before any env or model is built.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

import yaml

from tracked_env.agents.config import load_ppo_config, validate_ppo_config
from tracked_env.agents.envs import build_vec_env, check_env
from tracked_env.agents.provenance import git_commit, versions

EXIT_INTERRUPTED = 130
EVAL_SEED_OFFSET = 1_000
"""The EvalCallback's env is seeded with ``seed + EVAL_SEED_OFFSET`` (a validation
stream of the training distribution; the held-out test set is
tracked_env.agents.evaluation's)."""

PPO_ARGUMENTS = ("learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
                 "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "target_kl")
"""Config keys passed to ``stable_baselines3.PPO`` under the same name."""


def train(config_path, name: str | None = None, runs_dir="runs", overwrite: bool = False,
          progress_bar: bool = True, verbose: int = 1, seed: int | None = None,
          callback_after_eval=None) -> tuple[Path, str]:
    """Train from ``config_path``; return ``(run_dir, status)``.

    ``status`` is ``"completed"`` or ``"interrupted"`` (Ctrl-C; a checkpoint is saved).
    ``progress_bar``: show SB3's progress bar when stdout and stderr are terminals (never
    in a log file). Raises ConfigError for a bad config or env_kwargs and FileExistsError
    if the run folder exists and ``overwrite`` is false; both before anything is trained.
    ``seed``: train with this seed instead of the config's (``tracked-env train --seeds``).
    ``callback_after_eval``: an SB3 callback the EvalCallback runs after each evaluation
    (its ``parent`` is the EvalCallback; returning False stops training; ``tracked-env tune``).
    """
    config_path = Path(config_path)
    cfg = read_hyperparameters(config_path)
    if seed is not None:
        cfg = validate_ppo_config({**cfg, "seed": seed}, f"{config_path} (seed)")
    run_dir = prepare_run_dir(cfg, config_path, Path(runs_dir) / (name or config_path.stem), overwrite)
    meta = {"config": str(config_path), "seed": cfg["seed"], "git_commit": git_commit(),
            "versions": versions(), "status": "running"}
    _write_meta(run_dir, meta)

    import torch as th

    th.set_num_threads(cfg["torch_threads"])
    venv, eval_env = create_envs(cfg)
    model = create_model(cfg, venv, run_dir, verbose)
    callbacks = create_callbacks(cfg, eval_env, run_dir, progress_bar and _on_terminal(), verbose,
                                 callback_after_eval)
    status, wall = learn(model, cfg, callbacks)
    save_trained_model(model, venv, run_dir, status)
    venv.close()
    eval_env.close()
    meta.update(status=status, timesteps=int(model.num_timesteps), wall_time_s=round(wall, 1),
                steps_per_s=round(model.num_timesteps / wall, 1) if wall > 0 else None)
    _write_meta(run_dir, meta)
    return run_dir, status


def read_hyperparameters(config_path: Path) -> dict:
    """The resolved, validated config (ConfigError naming the file and key)."""
    return load_ppo_config(config_path)


def prepare_run_dir(cfg: dict, config_path: Path, run_dir: Path, overwrite: bool) -> Path:
    """Check the env settings, then create ``run_dir`` with the resolved ``config.yaml``.

    FileExistsError if ``run_dir`` exists and ``overwrite`` is false (nothing touched);
    ConfigError if the env rejects the config's env_kwargs (nothing written).
    """
    if run_dir.exists() and not overwrite:
        raise FileExistsError(f"run folder {run_dir} exists; pass --overwrite to replace it "
                              f"or --name to choose another")
    check_env(cfg, str(config_path))
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(
        f"# resolved from {config_path}\n" + yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    return run_dir


def create_envs(cfg: dict):
    """``(training VecNormalize, evaluation VecNormalize)``: ``n_envs`` training envs seeded
    from ``seed``, one evaluation env seeded from ``seed + EVAL_SEED_OFFSET`` that
    normalises observations with the training statistics (EvalCallback syncs them) and
    leaves rewards raw."""
    from stable_baselines3.common.vec_env import VecNormalize

    seed, norm = cfg["seed"], cfg["normalize"]
    venv = VecNormalize(build_vec_env(cfg, cfg["n_envs"], seed, cfg["vec_env"]),
                        gamma=cfg["gamma"], **norm)
    eval_env = VecNormalize(build_vec_env(cfg, 1, seed + EVAL_SEED_OFFSET, "dummy"),
                            training=False, norm_obs=norm["norm_obs"], norm_reward=False,
                            clip_obs=norm["clip_obs"])
    return venv, eval_env


def create_model(cfg: dict, venv, run_dir: Path, verbose: int):
    """The PPO (or, with ``algo: ppo_lagrangian``, PPO-Lagrangian) model on ``venv`` (CPU,
    the config's seed, TensorBoard logs in ``run_dir/tb``)."""
    import torch as th
    from stable_baselines3 import PPO

    algo, extra = PPO, {}
    if cfg["algo"] == "ppo_lagrangian":
        from tracked_env.agents.algos.ppo_lagrangian import PPOLagrangian as algo
        extra = {"cost_limit": cfg["cost_limit"], "lagrangian": cfg["lagrangian"]}

    pk = cfg["policy_kwargs"]
    policy_kwargs = {"net_arch": list(pk["net_arch"]), "ortho_init": pk["ortho_init"],
                     "log_std_init": pk["log_std_init"],
                     "activation_fn": {"tanh": th.nn.Tanh, "relu": th.nn.ReLU, "elu": th.nn.ELU}[
                         pk["activation_fn"]]}
    return algo(cfg["policy"], venv, policy_kwargs=policy_kwargs, seed=cfg["seed"], device="cpu",
                tensorboard_log=str(run_dir / "tb"), verbose=verbose,
                **{k: cfg[k] for k in PPO_ARGUMENTS}, **extra)


def create_callbacks(cfg: dict, eval_env, run_dir: Path, progress_bar: bool, verbose: int,
                     callback_after_eval=None) -> list:
    """Ctrl-C handling (first), safety scalars, checkpoints, evaluation with the best model
    and its VecNormalize statistics, and (``progress_bar``) SB3's progress bar."""
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback, ProgressBarCallback

    from tracked_env.agents.callbacks import SafetyLogCallback, SaveVecNormalizeCallback, StopOnSignalCallback

    n_envs = cfg["n_envs"]
    callbacks = [
        StopOnSignalCallback(),
        SafetyLogCallback(),
        CheckpointCallback(save_freq=max(cfg["save_freq"] // n_envs, 1),
                           save_path=str(run_dir / "checkpoints"), name_prefix="ppo",
                           save_vecnormalize=True),
        EvalCallback(eval_env, n_eval_episodes=cfg["n_eval_episodes"],
                     eval_freq=max(cfg["eval_freq"] // n_envs, 1), log_path=str(run_dir / "eval"),
                     best_model_save_path=str(run_dir / "best"), deterministic=True,
                     callback_on_new_best=SaveVecNormalizeCallback(run_dir / "best" / "vecnormalize.pkl"),
                     callback_after_eval=callback_after_eval, verbose=verbose),
    ]
    if progress_bar:
        callbacks.append(ProgressBarCallback())
    return callbacks


def learn(model, cfg: dict, callbacks: list) -> tuple[str, float]:
    """``model.learn`` for the config's ``n_timesteps``; ``(status, wall time [s])``.

    ``callbacks[0]`` is the StopOnSignalCallback: after its Ctrl-C the status is
    ``"interrupted"``; a second Ctrl-C (KeyboardInterrupt) is caught the same way.
    """
    from stable_baselines3.common.callbacks import CallbackList

    stop = callbacks[0]
    start = time.perf_counter()
    status = "completed"
    try:
        model.learn(total_timesteps=cfg["n_timesteps"], callback=CallbackList(callbacks),
                    tb_log_name="ppo")
        if stop.interrupted:
            status = "interrupted"
    except KeyboardInterrupt:  # second Ctrl-C: save what there is anyway
        status = "interrupted"
    return status, time.perf_counter() - start


def save_trained_model(model, venv, run_dir: Path, status: str) -> None:
    """``model.zip`` and ``vecnormalize.pkl`` in ``run_dir``; after an interruption also a
    ``checkpoints/ppo_interrupted_<steps>_steps.zip`` with its statistics."""
    model.save(run_dir / "model.zip")
    venv.save(str(run_dir / "vecnormalize.pkl"))
    if status == "interrupted":
        ckpt = run_dir / "checkpoints"
        ckpt.mkdir(exist_ok=True)
        model.save(ckpt / f"ppo_interrupted_{model.num_timesteps}_steps.zip")
        venv.save(str(ckpt / f"ppo_vecnormalize_interrupted_{model.num_timesteps}_steps.pkl"))


def _on_terminal() -> bool:
    """Both output streams are terminals (the progress bar draws on stdout, warnings on
    stderr): a log file gets no carriage-return frames."""
    return sys.stdout.isatty() and sys.stderr.isatty()


def _write_meta(run_dir: Path, meta: dict) -> None:
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
