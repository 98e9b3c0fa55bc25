"""Train PPO (Stable-Baselines3) on TrackedSoftSoil-v0 from a YAML config.

    tracked-env train --config configs/ppo.yaml [--name NAME] [--runs-dir runs] [--overwrite]
    tracked-env train --resume runs/NAME      # continue from the last checkpoint

A run writes ``<runs-dir>/<name>/`` (name defaults to the config file's stem):

- ``model.zip``: the trained PPO model (final, or at Ctrl-C);
- ``vecnormalize.pkl``: the VecNormalize statistics that go with it;
- ``config.yaml``: the fully resolved config (every default filled in);
- ``meta.json``: seed, package version, git commit, library versions, timesteps
  done, wall time [s] (of the last start or resume), status (``completed`` or ``interrupted``;
  ``running`` while training or after a kill), ``resumed_from`` (the checkpoint steps of
  each resume, if any);
- ``eval/evaluations.npz``: EvalCallback's log (timesteps, returns, successes);
- ``best/``: EvalCallback's best model and its VecNormalize statistics;
- ``checkpoints/``: resumable checkpoints (model, VecNormalize statistics and the rest of
  the training state) every ``save_freq`` steps at a rollout boundary, and at the rollout
  boundary where a Ctrl-C stops
  (:class:`~tracked_env.agents.callbacks.RolloutCheckpointCallback`);
- ``tb/``: TensorBoard logs (SB3's scalars plus ``safety/*`` and ``failures/*``).

:func:`train` runs the phases of RL Baselines3 Zoo's ExperimentManager in order:
:func:`read_hyperparameters`, :func:`prepare_run_dir`, :func:`create_envs`,
:func:`create_model`, :func:`create_callbacks`, :func:`learn`, :func:`save_trained_model`.
The same config and seed give the same parameters (CPU, same torch thread count).
The first Ctrl-C stops training at the end of the current rollout (after its policy
update), saves a checkpoint and exits with status 130; a second one aborts at once (the
model is saved, no checkpoint). A config error fails before any env or model is built.

:func:`resume` continues a run folder from its latest checkpoint (periodic, after a kill,
or interrupted) to the config's ``n_timesteps``; the final parameters, evaluations and
checkpoints are bit-identical to those of the run trained without a break.
"""

from __future__ import annotations

import json
import pickle
import shutil
import sys
import time
import warnings
from pathlib import Path

import yaml

from tracked_env.agents.config import curriculum_stages, load_ppo_config, validate_ppo_config
from tracked_env.agents.envs import build_vec_env, check_env
from tracked_env.agents.provenance import git_commit, versions

EXIT_INTERRUPTED = 130
ALREADY_COMPLETED = "already completed"
""":func:`resume`'s status for a run that has finished (nothing is done)."""
EVAL_SEED_OFFSET = 1_000
"""The EvalCallback's env is seeded with ``seed + EVAL_SEED_OFFSET`` (a validation
stream of the training distribution, on an env with a task bank its validation split's
maps: :func:`validation_env_kwargs`; the held-out test set is
tracked_env.agents.evaluation's)."""

PPO_ARGUMENTS = (
    "learning_rate",
    "n_steps",
    "batch_size",
    "n_epochs",
    "gamma",
    "gae_lambda",
    "clip_range",
    "ent_coef",
    "vf_coef",
    "max_grad_norm",
    "target_kl",
)
"""Config keys passed to ``stable_baselines3.PPO`` under the same name."""


def train(
    config_path,
    name: str | None = None,
    runs_dir="runs",
    overwrite: bool = False,
    progress_bar: bool = True,
    verbose: int = 1,
    seed: int | None = None,
    callback_after_eval=None,
    env_kwargs: dict | None = None,
) -> tuple[Path, str]:
    """Train from ``config_path``; return ``(run_dir, status)``.

    ``status`` is ``"completed"`` or ``"interrupted"`` (Ctrl-C; a checkpoint is saved).
    ``progress_bar``: show SB3's progress bar when stdout and stderr are terminals (never
    in a log file). Raises ConfigError for a bad config or env_kwargs and FileExistsError
    if the run folder exists and ``overwrite`` is false; both before anything is trained.
    ``seed``: train with this seed instead of the config's (``tracked-env train --seeds``).
    ``env_kwargs``: env keywords that replace the config's (``tracked-env train --env-kwargs``;
    a value None is passed on as None, e.g. ``task_bank`` None: episodes drawn on the fly).
    ``callback_after_eval``: an SB3 callback the EvalCallback runs after each evaluation
    (its ``parent`` is the EvalCallback; returning False stops training; ``tracked-env tune``).
    """
    config_path = Path(config_path)
    cfg = read_hyperparameters(config_path, env_kwargs)
    if seed is not None:
        cfg = validate_ppo_config({**cfg, "seed": seed}, f"{config_path} (seed)")
    run_dir = prepare_run_dir(cfg, config_path, Path(runs_dir) / (name or config_path.stem), overwrite)
    meta = {
        "config": str(config_path),
        "seed": cfg["seed"],
        "git_commit": git_commit(),
        "versions": versions(),
        "status": "running",
    }
    _write_meta(run_dir, meta)

    import torch as th

    th.set_num_threads(cfg["torch_threads"])
    venv, eval_env = create_envs(cfg)
    model = create_model(cfg, venv, run_dir, verbose)
    if cfg["pretrain"]:  # behaviour cloning and DAgger from an expert (not on --resume)
        from tracked_env.agents.imitation import check_expert, pretrain

        check_expert(cfg, str(config_path))
        meta["pretrain"] = pretrain(model, cfg, run_dir, verbose, progress_bar and _on_terminal())
        _write_meta(run_dir, meta)
    callbacks = create_callbacks(
        cfg, eval_env, run_dir, progress_bar and _on_terminal(), verbose, callback_after_eval
    )
    return _train_and_save(model, eval_env, cfg, callbacks, run_dir, meta, resumed=False)


def resume(
    run_dir, progress_bar: bool = True, verbose: int = 1, callback_after_eval=None
) -> tuple[Path, str]:
    """Continue the run in ``run_dir`` from its latest checkpoint to its config's
    ``n_timesteps``; return ``(run_dir, status)`` as :func:`train` does.

    Reads ``run_dir/config.yaml`` (the resolved config the run stored), restores the
    checkpoint (``PPO.load(..., force_reset=False)``, ``VecNormalize.load`` and the
    checkpoint's state: see :class:`~tracked_env.agents.callbacks.RolloutCheckpointCallback`)
    and trains on with ``learn(reset_num_timesteps=False)``, writing the final model,
    evaluations and checkpoints as the uninterrupted run would, bit for bit. ``meta.json``
    gets the checkpoint's steps appended to ``resumed_from``. A run whose meta says
    ``completed`` is left alone (status :data:`ALREADY_COMPLETED`). FileNotFoundError: no
    run folder or no complete checkpoint.
    """
    import torch as th

    from tracked_env.agents.callbacks import latest_checkpoint, restore_checkpoint_state

    run_dir = Path(run_dir)
    config_path = run_dir / "config.yaml"
    if not config_path.is_file():
        raise FileNotFoundError(f"--resume {run_dir}: no config.yaml there: not a run folder")
    cfg = read_hyperparameters(config_path)
    meta_path = run_dir / "meta.json"
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {"config": str(config_path)}
    if meta.get("status") == "completed":
        return run_dir, ALREADY_COMPLETED
    found = latest_checkpoint(run_dir / "checkpoints")
    if found is None:
        raise FileNotFoundError(
            f"--resume {run_dir}: no checkpoint in {run_dir / 'checkpoints'} (one "
            f"is written every save_freq = {cfg['save_freq']} steps and at a Ctrl-C); "
            f"train it again with --overwrite"
        )
    steps, files = found
    with open(files["state"], "rb") as fh:
        state = pickle.load(fh)
    if meta.get("versions", versions()) != versions():
        warnings.warn(
            f"--resume {run_dir}: library versions {versions()} differ from the run's "
            f"{meta['versions']}: the result may differ from an uninterrupted run",
            stacklevel=2,
        )
    meta.update(status="running", resumed_from=[*meta.get("resumed_from", []), steps])
    _write_meta(run_dir, meta)

    th.set_num_threads(cfg["torch_threads"])
    venv, eval_env = create_envs(cfg, (state, files["vecnormalize"]))
    model = _algo(cfg)[0].load(
        files["model"],
        env=venv,
        device="cpu",
        force_reset=False,
        tensorboard_log=str(run_dir / "tb"),
        verbose=verbose,
    )
    callbacks = create_callbacks(
        cfg, eval_env, run_dir, progress_bar and _on_terminal(), verbose, callback_after_eval
    )
    restore_checkpoint_state(state, callbacks)  # after load(), which reseeds the global RNGs
    _checkpointer(callbacks).stage = state.get("stage", 0)  # the stage the restored envs are of
    return _train_and_save(model, eval_env, cfg, callbacks, run_dir, meta, resumed=True)


def _train_and_save(model, eval_env, cfg, callbacks, run_dir, meta, resumed: bool):
    start = model.num_timesteps
    status, wall = learn(model, cfg, callbacks, resumed)
    venv = model.get_env()  # the last stage's
    steps = save_trained_model(model, venv, run_dir, status, _checkpointer(callbacks).interrupted_at)
    venv.close()
    eval_env.close()
    meta.update(
        status=status,
        timesteps=int(steps),
        wall_time_s=round(wall, 1),
        steps_per_s=round((steps - start) / wall, 1) if wall > 0 else None,
    )
    _write_meta(run_dir, meta)
    return run_dir, status


def read_hyperparameters(config_path: Path, env_kwargs: dict | None = None) -> dict:
    """The resolved, validated config (ConfigError naming the file and key), its
    ``env_kwargs`` updated with ``env_kwargs`` (each key replaced, None kept as a value)."""
    cfg = load_ppo_config(config_path)
    if not env_kwargs:
        return cfg
    return validate_ppo_config(
        {**cfg, "env_kwargs": {**cfg["env_kwargs"], **env_kwargs}}, f"{config_path} (--env-kwargs)"
    )


def prepare_run_dir(cfg: dict, config_path: Path, run_dir: Path, overwrite: bool) -> Path:
    """Check the env settings, then create ``run_dir`` with the resolved ``config.yaml``.

    FileExistsError if ``run_dir`` exists and ``overwrite`` is false (nothing touched);
    ConfigError if the env rejects the config's env_kwargs (nothing written).
    """
    if run_dir.exists() and not overwrite:
        raise FileExistsError(
            f"run folder {run_dir} exists; pass --overwrite to replace it or --name to choose another"
        )
    check_env(cfg, str(config_path))
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(
        f"# resolved from {config_path}\n" + yaml.safe_dump(cfg, sort_keys=False), encoding="utf-8"
    )
    return run_dir


def create_envs(cfg: dict, checkpoint=None):
    """``(training VecNormalize, evaluation VecNormalize)``: the first stage's training envs
    (:func:`stage_vec_env`; without a curriculum the config's env, env k seeded with
    ``seed + k``), one evaluation env of the config's own env (the last stage's) seeded
    from ``seed + EVAL_SEED_OFFSET`` that normalises observations with the training
    statistics (EvalCallback syncs them) and leaves rewards raw. ``checkpoint``: ``(state,
    vecnormalize path)`` of a checkpoint to continue instead: its envs, under
    ``VecNormalize.load`` of its statistics with the running returns put back."""
    from stable_baselines3.common.vec_env import VecNormalize

    from tracked_env.agents.callbacks import restore_vec_env

    seed, norm = cfg["seed"], cfg["normalize"]
    if checkpoint is None:
        inner = stage_vec_env(cfg, 0)
        venv = VecNormalize(inner, gamma=cfg["gamma"], **normalize_kwargs(norm, inner))
        eval_venv = build_vec_env(
            {**cfg, "env_kwargs": validation_env_kwargs(cfg)}, 1, seed + EVAL_SEED_OFFSET, "dummy"
        )
    else:
        state, vecnormalize_path = checkpoint
        venv = VecNormalize.load(str(vecnormalize_path), restore_vec_env(state["vec_env"]))
        venv.returns = state["vec_normalize_returns"]  # VecNormalize.save leaves them out
        eval_venv = state["eval_vec_env"]
    eval_norm = normalize_kwargs({"norm_obs": norm["norm_obs"], "clip_obs": norm["clip_obs"]}, eval_venv)
    eval_env = VecNormalize(eval_venv, training=False, norm_reward=False, **eval_norm)
    return venv, eval_env


def validation_env_kwargs(cfg: dict) -> dict:
    """The evaluation env's kwargs: the config's, and on an env with a task bank (the
    TrackedTerrain*-v1 levels) its validation split's maps (``split: val``, every one of them)
    instead of the training maps, so that the training curve shows generalisation to unseen
    maps, as the held-out test split does."""
    from tracked_env.registration import ENV_IDS, env_entry

    kwargs = cfg["env_kwargs"]
    registered = env_entry(cfg["env_id"]).kwargs if cfg["env_id"] in ENV_IDS else {}
    if {**registered, **kwargs}.get("task_bank") is None:
        return kwargs
    return {**{k: v for k, v in kwargs.items() if k != "num_maps"}, "split": "val"}


def normalize_kwargs(norm: dict, venv) -> dict:
    """VecNormalize's keywords from the config's ``normalize`` for ``venv``: on a Dict
    observation only its entries that are not images are normalised (``norm_obs_keys``;
    an image, uint8 in [0, 255], is scaled by the policy's preprocessing)."""
    from gymnasium import spaces
    from stable_baselines3.common.preprocessing import is_image_space

    space = venv.observation_space
    if not isinstance(space, spaces.Dict):
        return norm
    return {**norm, "norm_obs_keys": [k for k, s in space.spaces.items() if not is_image_space(s)]}


def stage_vec_env(cfg: dict, stage: int):
    """The training VecEnv (not normalised) of stage ``stage`` of ``curriculum_stages(cfg)``:
    ``n_envs`` envs with that stage's env_kwargs, env k seeded with ``seed + stage *
    n_envs + k`` at its first reset (below ``seed + EVAL_SEED_OFFSET``: at most
    ``MAX_STAGES`` stages of at most 64 envs)."""
    env_kwargs = curriculum_stages(cfg)[stage][1]
    return build_vec_env(
        {**cfg, "env_kwargs": env_kwargs}, cfg["n_envs"], cfg["seed"] + stage * cfg["n_envs"], cfg["vec_env"]
    )


def enter_stage(model, cfg: dict, stage: int, callbacks: list) -> None:
    """Move training on to stage ``stage`` of a curriculum: the model gets that stage's
    envs (:func:`stage_vec_env`) under a new VecNormalize that carries on the old one's
    observation and return statistics, and is reset (``set_env(force_reset=True)``: the
    episodes under way are dropped, and SB3's next ``learn`` resets the new envs); the old
    envs are closed, the SafetyLogCallback's running episode sums dropped and the
    checkpointer told the stage its snapshots are of."""
    import copy

    from stable_baselines3.common.vec_env import VecNormalize

    from tracked_env.agents.callbacks import SafetyLogCallback

    old = model.get_env()
    inner = stage_vec_env(cfg, stage)
    venv = VecNormalize(inner, gamma=cfg["gamma"], **normalize_kwargs(cfg["normalize"], inner))
    if old.norm_obs:  # VecNormalize has no obs_rms without it
        venv.obs_rms = copy.deepcopy(old.obs_rms)
    venv.ret_rms = copy.deepcopy(old.ret_rms)
    old.close()
    model.set_env(venv, force_reset=True)
    for callback in callbacks:
        if isinstance(callback, SafetyLogCallback):
            callback.drop_running_episodes()
    _checkpointer(callbacks).stage = stage


def _algo(cfg: dict):
    """``(model class, its extra arguments)`` of the config's ``algo``."""
    from stable_baselines3 import PPO

    if cfg["algo"] == "ppo_lagrangian":
        from tracked_env.agents.algos.ppo_lagrangian import PPOLagrangian

        return PPOLagrangian, {"cost_limit": cfg["cost_limit"], "lagrangian": cfg["lagrangian"]}
    return PPO, {}


def create_model(cfg: dict, venv, run_dir: Path, verbose: int):
    """The PPO (or, with ``algo: ppo_lagrangian``, PPO-Lagrangian) model on ``venv`` (CPU,
    the config's seed, TensorBoard logs in ``run_dir/tb``; a Box observation's rollouts in
    a ``StepMajorRolloutBuffer``, SB3's samples without its copy of the observations)."""
    from gymnasium import spaces
    from stable_baselines3 import PPO

    from tracked_env.agents.buffers import StepMajorRolloutBuffer

    algo, extra = _algo(cfg)
    if algo is PPO and isinstance(venv.observation_space, spaces.Box):
        extra["rollout_buffer_class"] = StepMajorRolloutBuffer  # SB3's samples, one copy fewer
    return algo(
        cfg["policy"],
        venv,
        policy_kwargs=sb3_policy_kwargs(cfg["policy_kwargs"]),
        seed=cfg["seed"],
        device="cpu",
        tensorboard_log=str(run_dir / "tb"),
        verbose=verbose,
        **{k: cfg[k] for k in PPO_ARGUMENTS},
        **extra,
    )


def sb3_policy_kwargs(pk: dict) -> dict:
    """SB3's ``policy_kwargs`` for a validated config's ``policy_kwargs``, with the names of
    the activation function and of the features extractor (``FEATURES_EXTRACTORS`` of
    agents/config.py; none given: SB3's default extractor) resolved to their classes."""
    import torch as th

    from tracked_env.agents.extractors import DenseExtractor, GridCNNExtractor

    out = {
        "net_arch": list(pk["net_arch"]),
        "ortho_init": pk["ortho_init"],
        "log_std_init": pk["log_std_init"],
        "activation_fn": {"tanh": th.nn.Tanh, "relu": th.nn.ReLU, "elu": th.nn.ELU}[pk["activation_fn"]],
    }
    name = pk["features_extractor_class"]
    if name is not None:
        out["features_extractor_class"] = {"grid_cnn": GridCNNExtractor, "dense": DenseExtractor}[name]
        out["features_extractor_kwargs"] = dict(pk["features_extractor_kwargs"])
        if name == "dense":  # the shared layer has the policy's activation
            out["features_extractor_kwargs"]["activation_fn"] = out["activation_fn"]
    return out


def create_callbacks(
    cfg: dict, eval_env, run_dir: Path, progress_bar: bool, verbose: int, callback_after_eval=None
) -> list:
    """Ctrl-C handling (first), safety scalars, resumable checkpoints at rollout boundaries,
    evaluation with the best model and its VecNormalize statistics, (``progress_bar``)
    SB3's progress bar, and (``thread_callbacks``) one torch thread during rollouts."""
    from stable_baselines3.common.callbacks import EvalCallback, ProgressBarCallback

    from tracked_env.agents.callbacks import (
        RolloutCheckpointCallback,
        SafetyLogCallback,
        SaveVecNormalizeCallback,
        StopOnSignalCallback,
    )

    stop, safety = StopOnSignalCallback(), SafetyLogCallback()
    evaluation = EvalCallback(
        eval_env,
        n_eval_episodes=cfg["n_eval_episodes"],
        eval_freq=max(cfg["eval_freq"] // cfg["n_envs"], 1),
        log_path=str(run_dir / "eval"),
        best_model_save_path=str(run_dir / "best"),
        deterministic=True,
        callback_on_new_best=SaveVecNormalizeCallback(run_dir / "best" / "vecnormalize.pkl"),
        callback_after_eval=callback_after_eval,
        verbose=verbose,
    )
    callbacks = [
        stop,
        safety,
        RolloutCheckpointCallback(
            cfg["save_freq"], run_dir / "checkpoints", stop, eval_env, stateful=(safety, evaluation)
        ),
        evaluation,
    ]
    if progress_bar:
        callbacks.append(ProgressBarCallback())
    return callbacks + thread_callbacks(cfg)


def thread_callbacks(cfg: dict) -> list:
    """With ``torch_threads`` > 1, the callback that keeps torch to 1 thread during rollouts
    (``RolloutThreadsCallback``); else none."""
    from tracked_env.agents.callbacks import RolloutThreadsCallback

    return [RolloutThreadsCallback(cfg["torch_threads"])] if cfg["torch_threads"] > 1 else []


def learn(model, cfg: dict, callbacks: list, resumed: bool = False) -> tuple[str, float]:
    """``model.learn`` up to the config's ``n_timesteps`` (``resumed``: on from the model's
    ``num_timesteps``, ``reset_num_timesteps=False``); ``(status, wall time [s])``.

    With a ``curriculum``, one ``model.learn`` per stage of ``curriculum_stages(cfg)``, from
    the one the model's envs are of (the RolloutCheckpointCallback's ``stage``) on: each
    trains to the first rollout boundary at or after the stage's end, then
    :func:`enter_stage` moves on to the next (a stage already at its end, as at a
    checkpoint written there, is only left). The
    constant learning rate and clip range make this the same update rule as one ``learn``.

    ``callbacks[0]`` is the StopOnSignalCallback: when it stopped training after a Ctrl-C
    the status is ``"interrupted"``; a second Ctrl-C (KeyboardInterrupt) is caught the same
    way.
    """
    from stable_baselines3.common.callbacks import CallbackList

    stop, stage = callbacks[0], _checkpointer(callbacks).stage
    stages = curriculum_stages(cfg)
    start = time.perf_counter()
    status, reset = "completed", not resumed
    try:
        for k in range(stage, len(stages)):
            if k > stage:
                enter_stage(model, cfg, k, callbacks)
            end = stages[k][0]
            if model.num_timesteps < end:
                model.learn(
                    total_timesteps=end - model.num_timesteps,
                    callback=CallbackList(callbacks),
                    tb_log_name="ppo",
                    reset_num_timesteps=reset,
                )
                reset = False
            if stop.stopping:
                status = "interrupted"
                break
    except KeyboardInterrupt:  # second Ctrl-C: save what there is anyway
        status = "interrupted"
    return status, time.perf_counter() - start


def save_trained_model(model, venv, run_dir: Path, status: str, interrupted_at: int | None = None) -> int:
    """``model.zip`` and ``vecnormalize.pkl`` in ``run_dir``; return the steps they hold.

    After a Ctrl-C stop at a rollout boundary (``interrupted_at`` [steps], where the
    interrupted checkpoint was written) they are copies of that checkpoint's (training
    stopped one env step later, a step that is discarded).
    """
    if status == "interrupted" and interrupted_at is not None:
        from tracked_env.agents.callbacks import checkpoint_files

        files = checkpoint_files(run_dir / "checkpoints", interrupted_at, interrupted=True)
        shutil.copyfile(files["model"], run_dir / "model.zip")
        shutil.copyfile(files["vecnormalize"], run_dir / "vecnormalize.pkl")
        return interrupted_at
    model.save(run_dir / "model.zip")
    venv.save(str(run_dir / "vecnormalize.pkl"))
    return model.num_timesteps


def _checkpointer(callbacks: list):
    from tracked_env.agents.callbacks import RolloutCheckpointCallback

    return next(c for c in callbacks if isinstance(c, RolloutCheckpointCallback))


def _on_terminal() -> bool:
    """Both output streams are terminals (the progress bar draws on stdout, warnings on
    stderr): a log file gets no carriage-return frames."""
    return sys.stdout.isatty() and sys.stderr.isatty()


def _write_meta(run_dir: Path, meta: dict) -> None:
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
