"""``tracked-env train``: PPO training from a YAML config (:func:`tracked_env.agents.train.train`),
or one run per seed in parallel (``--seeds``, :func:`tracked_env.agents.seeds.train_seeds`), or
a run continued from its last checkpoint (``--resume runs/<name>``,
:func:`tracked_env.agents.train.resume`; a multi-seed folder resumes its unfinished seeds one
after the other)."""

from __future__ import annotations

import json

from tracked_env.agents.commands.evaluate import env_kwargs

HELP = "train PPO or PPO-Lagrangian on a registered env from a YAML config (runs/<name>/)"


def add_arguments(parser) -> None:
    """The command's flags (light: no torch or SB3 import)."""
    parser.add_argument("--config", help="PPO YAML config, e.g. configs/ppo.yaml")
    parser.add_argument(
        "--resume",
        metavar="RUN_DIR",
        help="continue runs/<name> (or each unfinished runs/<name>/seed_<k>) from its "
        "last checkpoint to its config's n_timesteps, with the config it stored "
        "(no --config); same result as an uninterrupted run",
    )
    parser.add_argument("--name", help="run name (default: the config file's stem)")
    parser.add_argument("--runs-dir", help="parent folder of runs (default: runs)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (there is none anyway when the output is not a terminal)",
    )
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        metavar="K",
        help="train once per seed instead of the config's seed, in parallel, into "
        "runs/<name>/seed_<k>/ (evaluate --run runs/<name> aggregates them)",
    )
    parser.add_argument(
        "--env-kwargs",
        type=env_kwargs,
        default={},
        metavar="JSON",
        help="env keywords over the config's env_kwargs, as a JSON object (null: "
        "None, e.g. '{\"task_bank\": null}' draws episodes on the fly; "
        "Infinity for inf); the run's config.yaml stores the result",
    )
    parser.add_argument(
        "--jobs", type=int, help="[processes] seeds trained at once with --seeds (default: min(seeds, cores))"
    )


def run(args) -> int:
    """Train, print where the run is; 0 done, 130 interrupted (ValueError: bad input)."""
    from tracked_env.agents.train import EXIT_INTERRUPTED, train

    if args.resume is not None:
        given = [
            flag
            for flag, value in (
                ("--config", args.config),
                ("--name", args.name),
                ("--runs-dir", args.runs_dir),
                ("--overwrite", args.overwrite),
                ("--seeds", args.seeds),
                ("--jobs", args.jobs),
                ("--env-kwargs", args.env_kwargs),
            )
            if value
        ]
        if given:
            raise ValueError(
                f"--resume uses the run folder's own config.yaml and name: drop {', '.join(given)}"
            )
        return _resume(args.resume, progress_bar=not args.no_progress)
    if args.config is None:
        raise ValueError("give --config (a new run) or --resume RUN_DIR (continue one)")
    if args.jobs is not None and not args.seeds:
        raise ValueError("--jobs needs --seeds")
    args.runs_dir = args.runs_dir or "runs"
    try:
        if args.seeds:
            from tracked_env.agents.seeds import train_seeds

            results = train_seeds(
                args.config,
                args.seeds,
                name=args.name,
                runs_dir=args.runs_dir,
                overwrite=args.overwrite,
                jobs=args.jobs,
                echo=lambda line: print(line, flush=True),
                env_kwargs=args.env_kwargs,
            )
            statuses = {status for _, status in results.values()}
            parent = next(iter(results.values()))[0].parent
            if statuses != {"completed"}:
                return EXIT_INTERRUPTED if "interrupted" in statuses else 1
            print(f"next: tracked-env evaluate --run {parent}")
            return 0
        run_dir, status = train(
            args.config,
            name=args.name,
            runs_dir=args.runs_dir,
            overwrite=args.overwrite,
            progress_bar=not args.no_progress,
            env_kwargs=args.env_kwargs,
        )
    except FileExistsError as exc:
        raise ValueError(str(exc)) from None
    _report(run_dir, status)
    if status == "interrupted":
        return EXIT_INTERRUPTED
    print(f"next: tracked-env evaluate --run {run_dir}")
    return 0


def _resume(path, progress_bar: bool) -> int:
    """Resume a run folder, or each seed folder of a multi-seed folder in turn; 0 when all
    are completed, 130 interrupted, 1 when a seed could not be resumed (its error printed,
    the other seeds resumed); ValueError for a single run folder that cannot be resumed."""
    from pathlib import Path

    from tracked_env.agents.seeds import seed_run_dirs
    from tracked_env.agents.train import ALREADY_COMPLETED, EXIT_INTERRUPTED, resume

    path = Path(path)
    seeds = {} if (path / "config.yaml").is_file() else seed_run_dirs(path)
    failed = False
    for run_dir in seeds.values() or [path]:
        try:
            run_dir, status = resume(run_dir, progress_bar=progress_bar)
        except (FileNotFoundError, ValueError) as exc:
            if not seeds:
                raise ValueError(str(exc)) from None
            print(f"not resumed: {exc}", flush=True)
            failed = True
            continue
        if status == ALREADY_COMPLETED:
            print(f"{run_dir}: already completed, nothing to do", flush=True)
        else:
            _report(run_dir, status)
        if status == "interrupted":
            return EXIT_INTERRUPTED
    if failed:
        return 1
    print(f"next: tracked-env evaluate --run {path}")
    return 0


def _report(run_dir, status: str) -> None:
    meta = json.loads((run_dir / "meta.json").read_text())
    resumed = f" (resumed from step {meta['resumed_from'][-1]})" if meta.get("resumed_from") else ""
    print(
        f"{status}: {meta['timesteps']} steps{resumed} in {meta['wall_time_s']} s "
        f"({meta['steps_per_s']} steps/s) -> {run_dir}",
        flush=True,
    )
