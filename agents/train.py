"""Train PPO (Stable-Baselines3) on TrackedSoftSoil-v0 from a YAML config.

    tracked-env train --config configs/ppo.yaml [--name NAME] [--runs-dir runs] [--overwrite]
    python -m agents.train --config configs/ppo.yaml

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

The same config and seed give the same parameters (CPU, same torch thread count).
The first Ctrl-C stops training after the current step, saves a checkpoint and
exits with status 130; a config error fails before any env or model is built.
"""

from __future__ import annotations

import argparse
import functools
import json
import platform
import shutil
import signal
import subprocess
import sys
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import yaml

from tracked_env.agents.config import load_ppo_config
from tracked_env.config import ConfigError

EXIT_INTERRUPTED = 130
EVAL_SEED_OFFSET = 1_000
"""The EvalCallback's env is seeded with ``seed + EVAL_SEED_OFFSET`` (a validation
stream of the training distribution; the held-out test set is agents.evaluate's)."""


def make_env(env_id: str, cost_penalty: float = 0.0, **env_kwargs):
    """Build one training env; make_vec_env's factory, so it runs in each worker.

    ``cost_penalty`` > 0 wraps it in :class:`agents.wrappers.CostPenalty`. Workers ignore SIGINT:
    Ctrl-C reaches the whole process group, and only the main process should react
    (see StopOnSignalCallback).
    """
    import gymnasium

    import tracked_env  # noqa: F401  (registers TrackedSoftSoil-v0)

    from tracked_env.agents.wrappers import CostPenalty

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    env = gymnasium.make(env_id, **env_kwargs)
    return CostPenalty(env, cost_penalty) if cost_penalty > 0 else env


def git_commit() -> str | None:
    """The source checkout's commit (with ``-dirty`` if it has local changes), or None."""
    src = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=src, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=src,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("-dirty" if dirty else "")


def versions() -> dict:
    """Python and library versions (package name -> version, None if not installed)."""
    out = {"python": platform.python_version()}
    for pkg in ("tracked-env", "stable-baselines3", "torch", "gymnasium", "numpy"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def build_vec_env(cfg: dict, n_envs: int, seed: int, vec_env: str):
    """make_vec_env over :func:`make_env` with the config's env id and kwargs."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    factory = functools.partial(make_env, cfg["env_id"], cfg["cost_penalty"])
    cls = SubprocVecEnv if vec_env == "subproc" and n_envs > 1 else DummyVecEnv
    return make_vec_env(factory, n_envs=n_envs, seed=seed, env_kwargs=cfg["env_kwargs"],
                        vec_env_cls=cls)


def _check_env(cfg: dict, where: str) -> None:
    """Build one env in this process so bad env_kwargs fail before training."""
    previous = signal.getsignal(signal.SIGINT)
    try:
        env = make_env(cfg["env_id"], cfg["cost_penalty"], **cfg["env_kwargs"])
    except Exception as exc:  # the env's own ValueError, gymnasium's unknown-id error, ...
        raise ConfigError(f"{where}: env_id/env_kwargs rejected by the environment: {exc}") from None
    finally:
        signal.signal(signal.SIGINT, previous)
    env.close()


def train(config_path, name: str | None = None, runs_dir="runs", overwrite: bool = False,
          progress_bar: bool = True, verbose: int = 1) -> tuple[Path, str]:
    """Train from ``config_path``; return ``(run_dir, status)``.

    ``status`` is ``"completed"`` or ``"interrupted"`` (Ctrl-C; a checkpoint is saved).
    Raises ConfigError for a bad config or env_kwargs and FileExistsError if the run
    folder exists and ``overwrite`` is false; both before anything is trained.
    """
    config_path = Path(config_path)
    cfg = load_ppo_config(config_path)
    run_dir = Path(runs_dir) / (name or config_path.stem)
    if run_dir.exists() and not overwrite:
        raise FileExistsError(f"run folder {run_dir} exists; pass --overwrite to replace it "
                              f"or --name to choose another")
    _check_env(cfg, str(config_path))
    if run_dir.exists():
        shutil.rmtree(run_dir)

    import torch as th
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import (CallbackList, CheckpointCallback,
                                                    EvalCallback, ProgressBarCallback)
    from stable_baselines3.common.vec_env import VecNormalize

    from tracked_env.agents.callbacks import SafetyLogCallback, SaveVecNormalizeCallback, StopOnSignalCallback

    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(
        f"# resolved from {config_path}\n" + yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8")
    meta = {"config": str(config_path), "seed": cfg["seed"], "git_commit": git_commit(),
            "versions": versions(), "status": "running"}
    _write_meta(run_dir, meta)

    th.set_num_threads(cfg["torch_threads"])
    seed = cfg["seed"]
    norm = cfg["normalize"]
    venv = VecNormalize(build_vec_env(cfg, cfg["n_envs"], seed, cfg["vec_env"]),
                        gamma=cfg["gamma"], **norm)
    eval_env = VecNormalize(build_vec_env(cfg, 1, seed + EVAL_SEED_OFFSET, "dummy"),
                            training=False, norm_obs=norm["norm_obs"], norm_reward=False,
                            clip_obs=norm["clip_obs"])
    pk = cfg["policy_kwargs"]
    policy_kwargs = {"net_arch": list(pk["net_arch"]), "ortho_init": pk["ortho_init"],
                     "log_std_init": pk["log_std_init"],
                     "activation_fn": {"tanh": th.nn.Tanh, "relu": th.nn.ReLU, "elu": th.nn.ELU}[
                         pk["activation_fn"]]}
    hyper = {k: cfg[k] for k in ("learning_rate", "n_steps", "batch_size", "n_epochs", "gamma",
                                 "gae_lambda", "clip_range", "ent_coef", "vf_coef",
                                 "max_grad_norm", "target_kl")}
    model = PPO(cfg["policy"], venv, policy_kwargs=policy_kwargs, seed=seed, device="cpu",
                tensorboard_log=str(run_dir / "tb"), verbose=verbose, **hyper)

    n_envs = cfg["n_envs"]
    stop = StopOnSignalCallback()
    callbacks = [
        stop,
        SafetyLogCallback(),
        CheckpointCallback(save_freq=max(cfg["save_freq"] // n_envs, 1),
                           save_path=str(run_dir / "checkpoints"), name_prefix="ppo",
                           save_vecnormalize=True),
        EvalCallback(eval_env, n_eval_episodes=cfg["n_eval_episodes"],
                     eval_freq=max(cfg["eval_freq"] // n_envs, 1), log_path=str(run_dir / "eval"),
                     best_model_save_path=str(run_dir / "best"), deterministic=True,
                     callback_on_new_best=SaveVecNormalizeCallback(run_dir / "best" / "vecnormalize.pkl"),
                     verbose=verbose),
    ]
    if progress_bar:
        callbacks.append(ProgressBarCallback())

    start = time.perf_counter()
    status = "completed"
    try:
        model.learn(total_timesteps=cfg["n_timesteps"], callback=CallbackList(callbacks),
                    tb_log_name="ppo")
        if stop.interrupted:
            status = "interrupted"
    except KeyboardInterrupt:  # second Ctrl-C: save what there is anyway
        status = "interrupted"
    wall = time.perf_counter() - start
    model.save(run_dir / "model.zip")
    venv.save(str(run_dir / "vecnormalize.pkl"))
    if status == "interrupted":
        ckpt = run_dir / "checkpoints"
        ckpt.mkdir(exist_ok=True)
        model.save(ckpt / f"ppo_interrupted_{model.num_timesteps}_steps.zip")
        venv.save(str(ckpt / f"ppo_vecnormalize_interrupted_{model.num_timesteps}_steps.pkl"))
    venv.close()
    eval_env.close()
    meta.update(status=status, timesteps=int(model.num_timesteps), wall_time_s=round(wall, 1),
                steps_per_s=round(model.num_timesteps / wall, 1) if wall > 0 else None)
    _write_meta(run_dir, meta)
    return run_dir, status


def _write_meta(run_dir: Path, meta: dict) -> None:
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", required=True, help="PPO YAML config, e.g. configs/ppo.yaml")
    parser.add_argument("--name", help="run name (default: the config file's stem)")
    parser.add_argument("--runs-dir", default="runs", help="parent folder of runs (default: runs)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """CLI entry: train, print where the run is; 0 done, 130 interrupted, 2 bad input."""
    try:
        run_dir, status = train(args.config, name=args.name, runs_dir=args.runs_dir,
                                overwrite=args.overwrite, progress_bar=not args.no_progress)
    except FileExistsError as exc:
        raise ValueError(str(exc)) from None
    meta = json.loads((run_dir / "meta.json").read_text())
    print(f"{status}: {meta['timesteps']} steps in {meta['wall_time_s']} s "
          f"({meta['steps_per_s']} steps/s) -> {run_dir}")
    if status == "interrupted":
        return EXIT_INTERRUPTED
    print(f"next: tracked-env evaluate --run {run_dir}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except ValueError as exc:  # ConfigError is a ValueError
        print(f"agents.train: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
