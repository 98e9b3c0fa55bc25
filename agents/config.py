"""The PPO training config: an RL-Zoo-style YAML file, every key validated.

One flat mapping, like an RL Zoo hyperparameter entry (``env_id``, ``env_kwargs``,
``n_envs``, ``n_timesteps``, ``policy``, ``policy_kwargs``, ``normalize``, the PPO
hyperparameters) plus the run's bookkeeping (``seed``, evaluation and checkpoint
frequencies, ``vec_env``, ``torch_threads``). :func:`load_ppo_config` returns the
fully resolved config (defaults filled in), which is what a run stores. Unknown keys,
wrong types and out-of-range values raise :class:`tracked_env.config.ConfigError`
naming the file and key, before anything is trained. ``env_kwargs`` are checked by
the environment itself (:func:`tracked_env.agents.train.train` builds one env before training).

A config may derive from another: ``base: ppo.yaml`` (a path relative to the deriving
file) loads that file first (itself possibly derived) and deep-merges this one over it:
mappings merge key by key, any other value replaces the base's, and ``null`` removes the
base's key (back to its default). A missing base file or a cycle of bases is a
ConfigError naming the file and the ``base`` key.

Units: timesteps are environment steps summed over all parallel envs; ``[1/step]``
is per optimiser step.
"""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path

from tracked_env.agents.algos.lagrange import COST_LIMIT, LAGRANGIAN_SCHEMA
from tracked_env.config import ConfigError, Key, load_yaml, validate

FAILURE_COSTS = ("step", "to_time_limit")
"""What a training env charges for a step that ends its episode in a failure (``failure_cost``):
"step", the env's own cost (1, as for one step in the hazard zone); "to_time_limit", that
and 1 for each step left to the time limit (:class:`tracked_env.agents.wrappers.FailureCost`)."""

MAX_TRAIN_SEED = 999_999
"""Training seeds are in [0, MAX_TRAIN_SEED]; held-out evaluation seeds lie above it."""

SCHEMA = {
    "env_id": Key(str, default="TrackedSoftSoil-v0"),
    "env_kwargs": Key(dict, default={}),
    "cost_penalty": Key(float, "reward per unit cost", "[0, 1000]", default=0.0),
    # training-only cost shaping: what a step that ends its episode in a failure costs
    "failure_cost": Key(str, default="step", choices=FAILURE_COSTS),
    "n_envs": Key(int, "envs", "[1, 64]", default=2),
    "n_timesteps": Key(int, "steps", "[1, 1e9]"),
    "seed": Key(int, "-", f"[0, {MAX_TRAIN_SEED}]", default=0),
    # MultiInputPolicy: for a Dict observation (algo ppo only)
    "policy": Key(str, default="MlpPolicy", choices=("MlpPolicy", "MultiInputPolicy")),
    # the learner: SB3's PPO, or PPO-Lagrangian with a cost budget (agents/algos)
    "algo": Key(str, default="ppo", choices=("ppo", "ppo_lagrangian")),
    "cost_limit": replace(COST_LIMIT, default=None),  # ppo_lagrangian only
    "lagrangian": Key(dict, default={}),  # ppo_lagrangian only: LAGRANGIAN_SCHEMA
    "policy_kwargs": Key(dict, default={}),
    # the agent's actions: the env's Box, or the lattice planner's moves as Discrete
    # (agents/wrappers.py LatticeActions; not with vec_env: native)
    "action_space": Key(str, default="continuous", choices=("continuous", "lattice")),
    "normalize": Key(dict, default={}),
    # PPO hyperparameters (stable_baselines3.PPO arguments, same names)
    "learning_rate": Key(float, "1/step", "(0, 1)", default=3e-4),
    "n_steps": Key(int, "steps per env", "[2, 1e6]", default=1024),
    "batch_size": Key(int, "steps", "[2, 1e7]", default=64),
    "n_epochs": Key(int, "epochs", "[1, 1000]", default=10),
    "gamma": Key(float, "-", "(0, 1]", default=0.99),
    "gae_lambda": Key(float, "-", "[0, 1]", default=0.95),
    "clip_range": Key(float, "-", "(0, 10]", default=0.2),
    "ent_coef": Key(float, "-", "[0, 10]", default=0.0),
    "vf_coef": Key(float, "-", "[0, 100]", default=0.5),
    "max_grad_norm": Key(float, "-", "(0, 1e6]", default=0.5),
    "target_kl": Key(float, "-", "(0, 10]", default=None),
    # evaluation during training (EvalCallback) and checkpoints at rollout boundaries
    # (callbacks.RolloutCheckpointCallback)
    "eval_freq": Key(int, "steps", "[1, 1e9]", default=20_000),
    "n_eval_episodes": Key(int, "episodes", "[1, 10000]", default=20),
    "save_freq": Key(int, "steps", "[1, 1e9]", default=100_000),
    # execution
    "vec_env": Key(str, default="subproc", choices=("native", "subproc", "dummy")),
    "torch_threads": Key(int, "threads", "[1, 256]", default=1),
    # expert-guided pretraining before PPO (agents/imitation.py): PRETRAIN_SCHEMA;
    # {} or null: none; any key given turns it on with the others at their defaults
    "pretrain": Key(dict, default=None),
    # training stages before the config's own env (a curriculum): a list of
    # CURRICULUM_STAGE_SCHEMA mappings, run in order; [] or null: none (curriculum_stages)
    "curriculum": Key(list, default=None),
}

GRID_CNN_SCHEMA = {
    "cnn_channels": Key(int, "feature maps", "[1, 256]", default=16),
    "cnn_features": Key(int, "features per grid", "[1, 4096]", default=64),
}
"""The ``features_extractor_kwargs`` of ``grid_cnn`` (:class:`tracked_env.agents.extractors.GridCNNExtractor`,
which takes its defaults and ranges from here): the output channels of every convolution
and the features each grid's CNN outputs."""

DENSE_SCHEMA = {
    "features": Key(int, "features", "[1, 4096]", default=64),
}
"""The ``features_extractor_kwargs`` of ``dense`` (:class:`tracked_env.agents.extractors.DenseExtractor`):
the width of the one dense layer that the actor and the critic share."""

FEATURES_EXTRACTORS = {"grid_cnn": GRID_CNN_SCHEMA, "dense": DENSE_SCHEMA}
"""The features extractors a config may name in ``policy_kwargs: features_extractor_class``,
each with the schema of its ``features_extractor_kwargs`` (the names resolve to classes in
:func:`tracked_env.agents.train.sb3_policy_kwargs`)."""

POLICY_KWARGS_SCHEMA = {
    "net_arch": Key(list, default=[64, 64]),
    "activation_fn": Key(str, default="tanh", choices=("tanh", "relu", "elu")),
    "ortho_init": Key(bool, default=True),
    "log_std_init": Key(float, "-", "[-20, 5]", default=0.0),
    # a name of FEATURES_EXTRACTORS; null: SB3's default for the policy (MlpPolicy flattens the
    # observation, MultiInputPolicy's CombinedExtractor flattens every key but uint8 images)
    "features_extractor_class": Key(str, default=None, choices=tuple(FEATURES_EXTRACTORS)),
    "features_extractor_kwargs": Key(dict, default={}),  # the named extractor's schema
}

NORMALIZE_SCHEMA = {
    "norm_obs": Key(bool, default=True),
    "norm_reward": Key(bool, default=True),
    "clip_obs": Key(float, "-", "(0, 1e6]", default=10.0),
    "clip_reward": Key(float, "-", "(0, 1e6]", default=10.0),
}


PRETRAIN_SCHEMA = {
    "expert": Key(str, default="planner"),  # a policy name of tracked_env.baselines for the env
    "episodes": Key(int, "episodes", "[1, 1e5]", default=600),  # expert demonstrations
    "dagger_rounds": Key(int, "rounds", "[0, 100]", default=2),
    "dagger_episodes": Key(int, "episodes per round", "[1, 1e5]", default=200),
    # probability of the expert's action in the first DAgger round (0 in the later ones)
    "dagger_beta": Key(float, "-", "[0, 1]", default=0.5),
    "epochs": Key(int, "epochs per fit", "[1, 10000]", default=30),  # a fit after each round
    "batch_size": Key(int, "samples", "[1, 1e7]", default=512),
    "learning_rate": Key(float, "1/step", "(0, 1)", default=1e-3),
    "jobs": Key(int, "processes", "[1, 64]", default=2),
    # env kwargs over the config's env_kwargs for the demonstration and DAgger episodes only,
    # e.g. {detour_check: planner}: episodes with a safe route; the observation must not change
    "env_kwargs": Key(dict, default={}),
}
CURRICULUM_STAGE_SCHEMA = {
    "n_timesteps": Key(int, "steps", "[1, 1e9]"),  # the stage's length
    # env kwargs deep-merged over the config's env_kwargs for this stage (null removes a key);
    # the observation and action spaces must stay the config env's
    "env_kwargs": Key(dict, default={}),
}
MAX_STAGES = 8
"""At most this many curriculum stages (their envs' reset seeds stay below the evaluation
env's, tracked_env.agents.train.stage_vec_env)."""
MAX_PRETRAIN_EPISODES = 100_000
"""At most this many pretraining episodes in all (their reset seeds are distinct training seeds)."""


def validate_ppo_config(data: dict, where: str) -> dict:
    """Validate a raw config mapping; return the fully resolved config (a new dict).

    ``normalize`` may be ``true``/``false`` (RL Zoo style) or a mapping of
    VecNormalize options; it resolves to the mapping (``false``: nothing normalised).
    """
    if isinstance(data, dict) and isinstance(data.get("normalize"), bool):
        on = data["normalize"]
        data = {**data, "normalize": {"norm_obs": on, "norm_reward": on}}
    cfg = copy.deepcopy(validate(data, SCHEMA, where))  # no shared mutable defaults
    cfg["policy_kwargs"] = _validate_policy_kwargs(cfg["policy_kwargs"], f"{where}: policy_kwargs")
    cfg["normalize"] = validate(cfg["normalize"], NORMALIZE_SCHEMA, f"{where}: normalize")
    if cfg["algo"] == "ppo_lagrangian":
        if cfg["cost_limit"] is None:
            raise ConfigError(
                f"{where}: algo ppo_lagrangian needs cost_limit [cost per episode], in [0, 1e9]"
            )
        cfg["lagrangian"] = validate(cfg["lagrangian"], LAGRANGIAN_SCHEMA, f"{where}: lagrangian")
        if cfg["policy"] == "MultiInputPolicy":
            raise ConfigError(
                f"{where}: policy: MultiInputPolicy needs algo: ppo (PPO-Lagrangian's "
                f"rollout buffer holds flat observations only)"
            )
    elif cfg["cost_limit"] is not None or cfg["lagrangian"]:
        raise ConfigError(
            f"{where}: cost_limit and lagrangian apply to algo: ppo_lagrangian only (algo is {cfg['algo']!r})"
        )
    if cfg["action_space"] == "lattice" and cfg["vec_env"] == "native":
        raise ConfigError(
            f"{where}: action_space: lattice needs vec_env subproc or dummy (the native "
            f"vector env takes continuous actions only)"
        )
    cfg["pretrain"] = _validate_pretrain(cfg["pretrain"], f"{where}: pretrain") if cfg["pretrain"] else {}
    cfg["curriculum"] = _validate_curriculum(cfg["curriculum"] or [], cfg["n_timesteps"], where)
    arch = cfg["policy_kwargs"]["net_arch"]
    if not arch or not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 4096 for n in arch):
        raise ConfigError(
            f"{where}: policy_kwargs: net_arch [units] must be a non-empty list of "
            f"layer widths, integers in [1, 4096], got {arch!r}"
        )
    rollout = cfg["n_steps"] * cfg["n_envs"]
    if cfg["batch_size"] > rollout or rollout % cfg["batch_size"]:
        raise ConfigError(
            f"{where}: batch_size [steps] must divide n_steps * n_envs = {rollout} "
            f"(the rollout size), got {cfg['batch_size']}"
        )
    return cfg


def _validate_policy_kwargs(data: dict, where: str) -> dict:
    """The resolved ``policy_kwargs`` (POLICY_KWARGS_SCHEMA keys, fresh objects, not the
    schema's defaults) with the named features extractor's ``features_extractor_kwargs``
    resolved against its schema too."""
    pk = copy.deepcopy(validate(data, POLICY_KWARGS_SCHEMA, where))
    name = pk["features_extractor_class"]
    if name is not None:
        pk["features_extractor_kwargs"] = validate(
            pk["features_extractor_kwargs"],
            FEATURES_EXTRACTORS[name],
            f"{where}: features_extractor_kwargs ({name})",
        )
    elif pk["features_extractor_kwargs"]:
        raise ConfigError(
            f"{where}: features_extractor_kwargs need a features_extractor_class, one of "
            f"{', '.join(FEATURES_EXTRACTORS)}"
        )
    return pk


def _validate_pretrain(data: dict, where: str) -> dict:
    """The resolved ``pretrain`` block (a non-empty mapping of PRETRAIN_SCHEMA keys); the
    expert's name is checked against the env's policies when pretraining starts."""
    from tracked_env.baselines import POLICIES, TERRAIN_POLICIES

    pre = validate(data, PRETRAIN_SCHEMA, where)
    names = tuple(dict.fromkeys((*POLICIES, *TERRAIN_POLICIES)))
    if pre["expert"] not in names:
        raise ConfigError(
            f"{where}: expert must be a policy name of tracked_env.baselines, one of "
            f"{', '.join(names)}; got {pre['expert']!r}"
        )
    total = pre["episodes"] + pre["dagger_rounds"] * pre["dagger_episodes"]
    if total > MAX_PRETRAIN_EPISODES:
        raise ConfigError(
            f"{where}: episodes + dagger_rounds * dagger_episodes [episodes] must be at "
            f"most {MAX_PRETRAIN_EPISODES}, got {total}"
        )
    return pre


def _validate_curriculum(stages: list, n_timesteps: int, where: str) -> list:
    """The resolved ``curriculum`` (a list of CURRICULUM_STAGE_SCHEMA mappings) whose stages
    leave at least one step of ``n_timesteps`` to the config's own env."""
    if len(stages) > MAX_STAGES:
        raise ConfigError(
            f"{where}: curriculum [stages] must have at most {MAX_STAGES} stages, got {len(stages)}"
        )
    out = [
        validate(stage, CURRICULUM_STAGE_SCHEMA, f"{where}: curriculum[{i}]")
        for i, stage in enumerate(stages)
    ]
    total = sum(stage["n_timesteps"] for stage in out)
    if out and total >= n_timesteps:
        raise ConfigError(
            f"{where}: curriculum: the stages' n_timesteps [steps] must sum to less than "
            f"n_timesteps = {n_timesteps} (the config's own env trains the rest), "
            f"got {total}"
        )
    return out


def curriculum_stages(cfg: dict) -> list[tuple[int, dict]]:
    """The training stages of a validated config, in order: ``(end [steps], env_kwargs)``
    per ``curriculum`` stage (its env_kwargs deep-merged over the config's), then the
    config's own env up to ``n_timesteps``. Stage k trains until the first rollout
    boundary at or after its end (:func:`tracked_env.agents.train.learn`)."""
    stages, end = [], 0
    for stage in cfg["curriculum"]:
        end += stage["n_timesteps"]
        stages.append((end, deep_merge(cfg["env_kwargs"], stage["env_kwargs"])))
    return [*stages, (cfg["n_timesteps"], cfg["env_kwargs"])]


BASE = Key(str, "path relative to the config file")
"""The ``base`` key of a derived config (resolved before validation, not stored)."""


def load_ppo_config(path) -> dict:
    """Read (with its ``base`` chain merged in) and validate a PPO YAML config; errors name
    the file and the key."""
    return validate_ppo_config(load_raw_config(path), str(path))


def load_raw_config(path) -> dict:
    """The config file's mapping with its ``base`` chain deep-merged in (not yet validated)."""
    return _load_derived(Path(path), ())


def _load_derived(path: Path, chain: tuple) -> dict:
    data = load_yaml(path)
    if "base" not in data:
        return data
    try:
        base = BASE.check("base", data["base"])
    except ValueError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    base_path = path.parent / base
    if not base_path.is_file():
        raise ConfigError(f"{path}: base [{BASE.unit}]: {base_path} not found")
    chain = (*chain, path.resolve())
    if base_path.resolve() in chain:
        cycle = " -> ".join(str(p) for p in (*chain, base_path.resolve()))
        raise ConfigError(f"{path}: base [{BASE.unit}]: cycle of bases {cycle}")
    overrides = {k: v for k, v in data.items() if k != "base"}
    return deep_merge(_load_derived(base_path, chain), overrides)


def deep_merge(base: dict, overrides: dict) -> dict:
    """``base`` with ``overrides`` merged in (a new dict; the inputs are not changed):
    mappings merge recursively, other values replace, ``None`` removes the key."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
