"""Hyperparameter search with Optuna: ``tracked-env tune``.

    tracked-env tune --config configs/tune_terrain.yaml --trials 20 [--storage URL]
                     [--study-name S] [--n-timesteps T] [--out DIR] [--seed K]

The config is a PPO config (agents/config.py, ``base:`` allowed) plus a ``search:`` block
that maps dotted config keys to distributions::

    search:
      learning_rate: {float: [1.0e-4, 1.0e-3], log: true}
      n_epochs: {int: [5, 20]}
      policy_kwargs.log_std_init: {float: [-3.0, 0.0]}
      env_kwargs.failure_penalty: {categorical: [10.0, 30.0]}

Keys are top-level config keys or ``policy_kwargs.<key>``, ``normalize.<key>``,
``env_kwargs.<key>``, ``lagrangian.<key>`` (PPO-Lagrangian's multiplier update); not
``seed`` (a lucky seed is not a hyperparameter), nor ``cost_limit`` (the constraint
itself), nor the mappings as a whole. Each distribution's ends (every choice of a categorical) are checked
like the key itself when the config is loaded (the env checks env_kwargs); cross-key rules
such as ``batch_size`` dividing ``n_steps * n_envs`` are checked per trial, and a trial
that breaks one fails with that message while the search goes on.

Each trial trains the sampled config (``<out>/trial_<n>/``, a normal run folder, from
``<out>/trial_<n>.yaml``). Optuna's TPE sampler (seeded) proposes the values; the median
pruner gets the EvalCallback's success rate at each evaluation during training (its
env is seeded with ``seed + EVAL_SEED_OFFSET``, the training distribution) and stops a
trial that falls below the median of the earlier trials at the same step. A trial's value
is its **validation success**: the final model on ``VALIDATION_EPISODES`` episodes with
reset seeds ``VALIDATION_SEED_BASE + k``, between every training and EvalCallback seed
(at most ``MAX_TRAIN_SEED + EVAL_SEED_OFFSET``) and the held-out evaluation set
(``EVAL_SEED_BASE`` on), on the evaluation env (the run's env_kwargs without the
training-only keys, soils drawn from the env's default distribution; the evaluation's
``HELD_OUT_SOILS`` are never used here). The held-out set stays for
``tracked-env evaluate`` of the exported config.

Constrained configs (a ``cost_limit`` [cost per episode] key, PPO-Lagrangian): the mean
validation episode cost must not exceed it. The constraint ``cost - cost_limit <= 0`` is
given to Optuna (``trial.set_constraint``), so the TPE sampler models feasibility and
``study.best_trial`` is the best *feasible* trial; infeasible trials keep their success
as value and are marked ``feasible: false``.

Storage: any SQLAlchemy URL (default ``sqlite:///runs/tune.db``); workers that run this
command with the same ``--storage`` and ``--study-name`` (on one machine or many, e.g. a
``postgresql+psycopg://`` URL) share one study. ``--trials`` counts this worker's trials. Give
each worker its own ``--seed``: equally seeded samplers propose the same values. After its
trials a worker writes the study's best trial as ``<out>/best.yaml``: the resolved config
without ``search:``, trained for the trials' ``n_timesteps``, ready for
``tracked-env train --config <out>/best.yaml``.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from tracked_env.agents.algos.lagrange import LAGRANGIAN_SCHEMA
from tracked_env.agents.config import (
    NORMALIZE_SCHEMA,
    POLICY_KWARGS_SCHEMA,
    SCHEMA,
    load_raw_config,
    validate_ppo_config,
)
from tracked_env.agents.evaluation.episodes import EVAL_SEED_BASE, EvalEpisode
from tracked_env.config import ConfigError

DEFAULT_STORAGE = "sqlite:///runs/tune.db"
VALIDATION_SEED_BASE = 1_500_000
"""Validation episode k resets with seed VALIDATION_SEED_BASE + k: above every training and
EvalCallback seed (MAX_TRAIN_SEED + EVAL_SEED_OFFSET), below the held-out EVAL_SEED_BASE."""
VALIDATION_EPISODES = 100
PRUNER_STARTUP_TRIALS = 5
"""The median pruner prunes nothing before this many trials have finished."""

NESTED = {
    "policy_kwargs": POLICY_KWARGS_SCHEMA,
    "normalize": NORMALIZE_SCHEMA,
    "env_kwargs": None,
    "lagrangian": LAGRANGIAN_SCHEMA,
}
"""Mappings whose keys may be searched as ``<mapping>.<key>`` (env_kwargs: the env checks)."""
NOT_SEARCHABLE = {
    "seed": "a lucky seed is not a hyperparameter: train several seeds with tracked-env train --seeds",
    "cost_limit": "it is the constraint the search must meet, not a hyperparameter",
}
"""Keys that cannot be searched, and why."""
KINDS = ("float", "int", "categorical")


@dataclass(frozen=True)
class Dimension:
    """One searched key: ``key`` (dotted), ``kind`` (float, int or categorical), the range
    ``low``/``high`` with ``log`` (float, int) or the ``choices`` (categorical)."""

    key: str
    kind: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple = ()

    def suggest(self, trial):
        """The trial's value for this key (Optuna's suggest_* under the dotted name)."""
        if self.kind == "float":
            return trial.suggest_float(self.key, self.low, self.high, log=self.log)
        if self.kind == "int":
            return trial.suggest_int(self.key, self.low, self.high, log=self.log)
        return trial.suggest_categorical(self.key, list(self.choices))

    def contains(self, value) -> bool:
        """``value`` is one this dimension can propose."""
        if self.kind == "categorical":
            return value in self.choices
        return (
            isinstance(value, (int, float)) and not isinstance(value, bool) and self.low <= value <= self.high
        )

    def ends(self) -> tuple:
        """The values checked when the config is loaded: both ends, or every choice."""
        return self.choices if self.kind == "categorical" else (self.low, self.high)


def load_tune_config(path) -> tuple[dict, tuple[Dimension, ...]]:
    """``(resolved PPO config without search, dimensions)`` of a tune config; ConfigError
    naming the file and key for a bad config, search key or distribution."""
    where = str(path)
    raw = load_raw_config(path)
    search = raw.pop("search", None)
    cfg = validate_ppo_config(raw, where)
    if not isinstance(search, dict) or not search:
        raise ConfigError(
            f"{where}: search: expected a non-empty mapping of config keys to distributions, got {search!r}"
        )
    return cfg, tuple(_dimension(cfg, key, spec, f"{where}: search: {key}") for key, spec in search.items())


def _dimension(cfg: dict, key, spec, where: str) -> Dimension:
    if not isinstance(key, str):
        raise ConfigError(f"{where}: a search key must be a string, got {key!r}")
    parts = key.split(".")
    top = parts[0]
    if top in NOT_SEARCHABLE:
        raise ConfigError(f"{where}: {top} cannot be searched ({NOT_SEARCHABLE[top]})")
    if top not in SCHEMA:
        raise ConfigError(
            f"{where}: unknown config key {top!r}; searchable: "
            f"{', '.join(k for k in SCHEMA if k not in NOT_SEARCHABLE)}"
        )
    if top in NESTED:
        schema = NESTED[top]
        if len(parts) != 2 or (schema is not None and parts[1] not in schema):
            allowed = f"{top}.<env key>" if schema is None else ", ".join(f"{top}.{k}" for k in schema)
            raise ConfigError(f"{where}: not a searchable key; searchable in {top}: {allowed}")
        key_type = None if schema is None else schema[parts[1]].type
    elif len(parts) != 1:
        raise ConfigError(f"{where}: {top} is not a mapping; use the key {top!r}")
    else:
        key_type = SCHEMA[top].type
    dim = _parse_distribution(key, spec, where)
    if key_type is int and dim.kind == "float":
        raise ConfigError(f"{where}: {key} is an integer key: use {{int: [low, high]}} or a categorical")
    if key_type not in (None, int, float) and dim.kind != "categorical":
        raise ConfigError(f"{where}: {key} is not numeric: use {{categorical: [...]}}")
    for value in dim.ends():
        check_value(cfg, key, value, f"{where} = {value!r}")
    return dim


def _parse_distribution(key: str, spec, where: str) -> Dimension:
    form = "{float: [low, high]} (log: true optional), {int: [low, high]} or {categorical: [a, b, ...]}"
    if not isinstance(spec, dict):
        raise ConfigError(f"{where}: expected a distribution {form}, got {spec!r}")
    kinds = [k for k in spec if k in KINDS]
    extra = [k for k in spec if k not in (*KINDS, "log")]
    if len(kinds) != 1 or extra:
        raise ConfigError(
            f"{where}: expected exactly one of float, int, categorical (and log), i.e. {form}, got {spec!r}"
        )
    kind = kinds[0]
    log = spec.get("log", False)
    if not isinstance(log, bool) or (log and kind == "categorical"):
        raise ConfigError(f"{where}: log must be true or false, for float and int only, got {spec!r}")
    values = spec[kind]
    if kind == "categorical":
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}: categorical: expected a non-empty list of choices, got {values!r}")
        if any(isinstance(v, (dict, list)) for v in values):
            raise ConfigError(
                f"{where}: categorical: choices must be numbers, strings, booleans "
                f"or null (Optuna stores them), got {values!r}"
            )
        return Dimension(key, kind, choices=tuple(values))
    number = int if kind == "int" else (int, float)
    if (
        not isinstance(values, list)
        or len(values) != 2
        or not all(isinstance(v, number) and not isinstance(v, bool) for v in values)
        or not all(math.isfinite(v) for v in values)
        or not values[0] < values[1]
    ):
        raise ConfigError(
            f"{where}: {kind}: expected [low, high] with finite "
            f"{'integers' if kind == 'int' else 'numbers'} low < high, got {values!r}"
        )
    if log and values[0] <= 0:
        raise ConfigError(f"{where}: log: true needs low > 0, got {values!r}")
    low, high = (float(v) for v in values) if kind == "float" else values
    return Dimension(key, kind, low, high, log)


def value_at(cfg: dict, key: str):
    """The value of the dotted ``key`` in a resolved config (None where an env_kwargs key
    is left to the env's default)."""
    node = cfg
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    return node


def baseline_params(cfg: dict, dims, where: str) -> dict:
    """The config's own values of the searched keys (the hand-picked reference trial);
    ConfigError if one is unset or outside its distribution."""
    params = {d.key: value_at(cfg, d.key) for d in dims}
    bad = {k: v for (k, v), d in zip(params.items(), dims) if not d.contains(v)}
    if bad:
        raise ConfigError(
            f"{where}: --baseline-trial: the config's own value is unset or outside "
            f"the search distribution for {bad}"
        )
    return params


def with_value(cfg: dict, key: str, value) -> dict:
    """A copy of ``cfg`` with the dotted ``key`` set to ``value``."""
    out = copy.deepcopy(cfg)
    *parents, last = key.split(".")
    node = out
    for p in parents:
        node = node.setdefault(p, {})
    node[last] = copy.deepcopy(value)
    return out


def check_value(cfg: dict, key: str, value, where: str) -> dict:
    """``cfg`` with ``key = value``, validated like a config (env_kwargs: by building the
    env); ConfigError naming ``where``."""
    from tracked_env.agents.envs import check_env

    out = validate_ppo_config(with_value(cfg, key, value), where)
    if key.startswith("env_kwargs."):
        check_env(out, where)
    return out


def trial_config(cfg: dict, dims, params: dict, n_timesteps: int | None, where: str) -> dict:
    """The resolved config of one trial: ``cfg`` with each dimension's value from
    ``params`` (dotted key -> value) and, if given, ``n_timesteps``; ConfigError if the
    combination breaks a cross-key rule."""
    out = cfg
    for dim in dims:
        out = with_value(out, dim.key, params[dim.key])
    if n_timesteps is not None:
        out = {**out, "n_timesteps": n_timesteps}
    return validate_ppo_config(out, where)


def validation_episodes(n: int = VALIDATION_EPISODES) -> list[EvalEpisode]:
    """The validation set: ``n`` episodes, seeds ``VALIDATION_SEED_BASE + k``, soils drawn
    from the env's default distribution."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= EVAL_SEED_BASE - VALIDATION_SEED_BASE:
        raise ValueError(
            f"validation episodes [-] must be an integer in [1, "
            f"{EVAL_SEED_BASE - VALIDATION_SEED_BASE}], got {n!r}"
        )
    return [EvalEpisode(k, VALIDATION_SEED_BASE + k, None, "drawn") for k in range(n)]


def validate_run(run_dir, cfg: dict, episodes: list[EvalEpisode]) -> tuple[float, float]:
    """``(success share, mean episode cost)`` of the run's final model on ``episodes`` in
    the evaluation env (deterministic actions)."""
    from tracked_env.agents.evaluation import evaluation_env_kwargs, run_policies
    from tracked_env.agents.evaluation.metrics import success_share
    from tracked_env.agents.policy import PPOPolicy

    policy = PPOPolicy.from_dir(run_dir)
    runs = run_policies(
        {"ppo": lambda env: policy},
        evaluation_env_kwargs(cfg["env_kwargs"], cfg["env_id"]),
        episodes,
        env_id=cfg["env_id"],
        progress=False,
    )
    wins, n = success_share(runs)
    return wins / n, sum(r.run.cost for r in runs) / n


def _callback_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class ReportToTrial(BaseCallback):
        """EvalCallback's ``callback_after_eval``: reports the evaluation's success rate to
        the Optuna trial at the current timestep and stops training when the pruner says
        so (:attr:`pruned`)."""

        def __init__(self, trial):
            super().__init__()
            self.trial = trial
            self.pruned = False
            self.last = None

        def _on_step(self) -> bool:
            successes = self.parent.evaluations_successes[-1] if self.parent.evaluations_successes else []
            if not successes:
                raise RuntimeError("the evaluation env gives no info['is_success']; cannot tune for success")
            self.last = float(sum(successes) / len(successes))
            self.trial.report(self.last, self.num_timesteps)
            self.pruned = self.trial.should_prune()
            return not self.pruned

    return ReportToTrial


def tune(
    config_path,
    trials: int,
    storage: str = DEFAULT_STORAGE,
    study_name: str | None = None,
    n_timesteps: int | None = None,
    out=None,
    seed: int | None = None,
    episodes: int = VALIDATION_EPISODES,
    startup_trials: int = PRUNER_STARTUP_TRIALS,
    baseline_trial: bool = False,
    echo=print,
):
    """Run ``trials`` trials of the study (created or joined); return the Optuna study.

    ``study_name`` defaults to the config's stem, ``out`` to ``runs/tune/<study_name>``,
    ``seed`` (the sampler's) to the config's seed. ``baseline_trial``: first queue a trial
    with the config's own values of the searched keys (once per study: Optuna skips it if
    the study has it), the hand-picked reference the search is measured against. ``echo``
    gets one line per finished trial and one for the export. ConfigError for a bad
    config, before any trial.
    """
    import optuna

    config_path = Path(config_path)
    cfg, dims = load_tune_config(config_path)
    if n_timesteps is not None:
        validate_ppo_config({**cfg, "n_timesteps": n_timesteps}, f"{config_path} (--n-timesteps)")
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials [-] must be an integer >= 1, got {trials!r}")
    val_set = validation_episodes(episodes)
    study_name = study_name or config_path.stem
    out = Path(out) if out is not None else Path("runs") / "tune" / study_name
    out.mkdir(parents=True, exist_ok=True)
    _make_sqlite_folder(storage)
    cost_limit = cfg.get("cost_limit")

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=cfg["seed"] if seed is None else seed)
    pruner = optuna.pruners.MedianPruner(n_startup_trials=startup_trials)
    study = optuna.create_study(
        storage=open_storage(storage),
        study_name=study_name,
        direction="maximize",
        sampler=sampler,
        pruner=pruner,
        load_if_exists=True,
    )
    if baseline_trial:
        study.enqueue_trial(baseline_params(cfg, dims, str(config_path)), skip_if_exists=True)
    report_cls = _callback_class()

    def objective(trial):
        from tracked_env.agents.train import train

        name = f"trial_{trial.number:04d}"
        params = {d.key: d.suggest(trial) for d in dims}
        try:
            trial_cfg = trial_config(cfg, dims, params, n_timesteps, f"{config_path}: {name}")
        except ConfigError as exc:
            trial.set_user_attr("error", str(exc))
            raise
        trial_file = out / f"{name}.yaml"
        trial_file.write_text(
            _dump(trial_cfg, [f"trial {trial.number} of study {study_name!r}: {config_path} with {params}"]),
            encoding="utf-8",
        )
        trial.set_user_attr("run_dir", str(out / name))
        reporter = report_cls(trial)
        run_dir, status = train(
            trial_file,
            name=name,
            runs_dir=out,
            overwrite=True,
            progress_bar=False,
            verbose=0,
            callback_after_eval=reporter,
        )
        if status != "completed":
            raise KeyboardInterrupt
        if reporter.pruned:
            raise optuna.TrialPruned(
                f"success {reporter.last:.3f} below the median at step {reporter.model.num_timesteps}"
            )
        success, cost = validate_run(run_dir, trial_cfg, val_set)
        return record_validation(trial, success, cost, len(val_set), cost_limit)

    def progress(study, frozen):
        echo(progress_line(study, frozen, cost_limit))

    study.optimize(objective, n_trials=trials, catch=(ConfigError,), callbacks=[progress])
    best = export_best(study, cfg, dims, n_timesteps, out / "best.yaml", storage)
    echo(f"best: {best}" if best else "best: no completed (feasible) trial yet, nothing exported")
    return study


SCHEMA_RACE = ("already exists", "duplicate key", "database is locked", "UNIQUE constraint failed")
"""Errors of two workers creating a new storage's tables at once (SQLite, PostgreSQL)."""


def open_storage(url: str, attempts: int = 5):
    """Optuna's RDBStorage on ``url``. Workers started at once on a new database race to
    create its tables; the loser's error (one of ``SCHEMA_RACE``) is retried after a
    pause (0.5, 1, 1.5 ... s); any other error is a ValueError naming the URL (password
    hidden)."""
    import optuna
    from sqlalchemy.exc import SQLAlchemyError

    for attempt in range(1, attempts + 1):
        try:
            return optuna.storages.RDBStorage(url)
        except ImportError:
            raise ValueError(
                f"--storage {_shown(url)}: its database driver is not installed (the "
                f"tune extra has PostgreSQL's, psycopg: postgresql+psycopg://...)"
            ) from None
        except SQLAlchemyError as exc:
            if attempt == attempts or not any(words in str(exc) for words in SCHEMA_RACE):
                raise ValueError(
                    f"--storage {_shown(url)}: cannot open the database: {str(exc).splitlines()[0]}"
                ) from None
            time.sleep(0.5 * attempt)


def record_validation(trial, success: float, cost: float, episodes: int, cost_limit: float | None) -> float:
    """Store a trial's validation result in its user attributes (``validation_episodes``,
    ``episode_cost``; with a cost limit also ``feasible``, and Optuna's constraint
    ``cost_limit`` = cost - cost_limit, feasible when <= 0); return its value, the success."""
    trial.set_user_attr("validation_episodes", episodes)
    trial.set_user_attr("episode_cost", cost)
    if cost_limit is not None:
        trial.set_constraint("cost_limit", cost - cost_limit)
        trial.set_user_attr("feasible", cost <= cost_limit)
    return success


def progress_line(study, frozen, cost_limit=None) -> str:
    """One line for a finished trial: state, value, cost, best so far, wall time, values."""
    import optuna

    seconds = frozen.duration.total_seconds() if frozen.duration else float("nan")
    params = " ".join(f"{k}={_short(v)}" for k, v in frozen.params.items())
    state = frozen.state
    if state == optuna.trial.TrialState.COMPLETE:
        what = f"success {frozen.value:.3f}"
        if "episode_cost" in frozen.user_attrs:
            what += f", episode cost {frozen.user_attrs['episode_cost']:.3g}"
        if cost_limit is not None:
            what += (
                " (feasible)" if frozen.user_attrs.get("feasible") else f" (above cost_limit {cost_limit:g})"
            )
    elif state == optuna.trial.TrialState.PRUNED:
        steps = frozen.last_step
        what = f"pruned at step {steps} (success {frozen.intermediate_values.get(steps, float('nan')):.3f})"
    else:
        what = f"{state.name.lower()}: {frozen.user_attrs.get('error', 'see the warning above')}"
    try:
        best = f"best {study.best_value:.3f} (trial {study.best_trial.number})"
    except ValueError:
        best = "no best yet"
    return f"trial {frozen.number}: {what} | {best} | {seconds:.0f} s | {params}"


def _short(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def export_best(study, cfg: dict, dims, n_timesteps, path: Path, storage: str) -> Path | None:
    """Write the study's best (feasible) trial as a ready-to-train config; None if there is
    none yet."""
    try:
        best = study.best_trial
    except ValueError:
        return None
    best_cfg = trial_config(cfg, dims, best.params, n_timesteps, f"{path} (best trial {best.number})")
    cost = best.user_attrs.get("episode_cost")
    notes = [
        f"best trial {best.number} of study {study.study_name!r} "
        f"({_shown(storage)}), "
        f"{sum(t.state.name == 'COMPLETE' for t in study.trials)} complete trials",
        f"validation success {best.value:.3f} over {best.user_attrs.get('validation_episodes')} "
        f"episodes (reset seeds {VALIDATION_SEED_BASE}..), mean episode cost "
        f"{'n/a' if cost is None else f'{cost:.4g}'}",
        f"searched: {best.params}",
        f"n_timesteps is the trials' ({best_cfg['n_timesteps']}); raise it for a full run",
        f"train: tracked-env train --config {path}",
    ]
    path.write_text(_dump(best_cfg, notes), encoding="utf-8")
    return path


def _shown(storage: str) -> str:
    """The storage URL with its password hidden."""
    from sqlalchemy.engine import make_url

    return make_url(storage).render_as_string(hide_password=True)


def _dump(cfg: dict, notes: list[str]) -> str:
    return "".join(f"# {n}\n" for n in notes) + yaml.safe_dump(cfg, sort_keys=False)


def _make_sqlite_folder(storage: str) -> None:
    """Create the folder of a file-based SQLite URL (sqlite:///runs/tune.db -> runs/)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    try:
        url = make_url(storage)
    except ArgumentError:
        raise ValueError(f"--storage: not an SQLAlchemy database URL: {storage!r}") from None
    if url.get_backend_name() == "sqlite" and url.database not in (None, "", ":memory:"):
        Path(url.database).parent.mkdir(parents=True, exist_ok=True)
