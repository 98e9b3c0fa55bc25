"""``tracked-env tune``: an Optuna hyperparameter search over a config's ``search:`` block
(:func:`tracked_env.agents.tune.tune`)."""

from __future__ import annotations

HELP = "Optuna search over a config's search: block (shared storage, pruning, best config YAML)"


def add_arguments(parser) -> None:
    """The command's flags (light: no optuna, torch or SB3 import)."""
    from tracked_env.agents.tune import DEFAULT_STORAGE, VALIDATION_EPISODES, VALIDATION_SEED_BASE

    parser.add_argument(
        "--config", required=True, help="PPO config with a search: block, e.g. configs/tune_terrain.yaml"
    )
    parser.add_argument("--trials", type=int, required=True, help="trials this worker runs")
    parser.add_argument(
        "--storage",
        default=DEFAULT_STORAGE,
        help=f"Optuna storage, any SQLAlchemy URL (default {DEFAULT_STORAGE}); "
        f"workers with the same URL and study name share the study",
    )
    parser.add_argument("--study-name", help="study name (default: the config file's stem)")
    parser.add_argument(
        "--n-timesteps", type=int, help="[steps] training steps per trial (default: the config's n_timesteps)"
    )
    parser.add_argument(
        "--out", help="folder of the trial runs and best.yaml (default: runs/tune/<study name>)"
    )
    parser.add_argument(
        "--seed", type=int, help="TPE sampler seed (default: the config's seed); give each worker its own"
    )
    parser.add_argument(
        "--baseline-trial",
        action="store_true",
        help="first run the config's own values of the searched keys (the "
        "hand-picked reference; once per study)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=VALIDATION_EPISODES,
        help=f"validation episodes per trial (reset seeds {VALIDATION_SEED_BASE}..; "
        f"default {VALIDATION_EPISODES})",
    )


def run(args) -> int:
    """Run the trials, one line each; 0 done, 130 interrupted (ValueError: bad input)."""
    from importlib.util import find_spec

    if find_spec("optuna") is None:
        raise ValueError('tracked-env tune needs Optuna: pip install -e ".[train,tune]"')
    from tracked_env.agents.train import EXIT_INTERRUPTED
    from tracked_env.agents.tune import tune

    try:
        tune(
            args.config,
            args.trials,
            storage=args.storage,
            study_name=args.study_name,
            n_timesteps=args.n_timesteps,
            out=args.out,
            seed=args.seed,
            episodes=args.episodes,
            baseline_trial=args.baseline_trial,
            echo=lambda line: print(line, flush=True),
        )
    except KeyboardInterrupt:
        print("interrupted: the running trial is marked failed in the study", flush=True)
        return EXIT_INTERRUPTED
    return 0
