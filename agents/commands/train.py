"""``tracked-env train``: PPO training from a YAML config (:func:`tracked_env.agents.train.train`),
or one run per seed in parallel (``--seeds``, :func:`tracked_env.agents.seeds.train_seeds`)."""

from __future__ import annotations

import json

HELP = "train PPO on TrackedSoftSoil-v0 from a YAML config (runs/<name>/)"


def add_arguments(parser) -> None:
    """The command's flags (light: no torch or SB3 import)."""
    parser.add_argument("--config", required=True, help="PPO YAML config, e.g. configs/ppo.yaml")
    parser.add_argument("--name", help="run name (default: the config file's stem)")
    parser.add_argument("--runs-dir", default="runs", help="parent folder of runs (default: runs)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (there is none anyway when the output is not a terminal)")
    parser.add_argument("--seeds", type=int, nargs="+", metavar="K",
                        help="train once per seed instead of the config's seed, in parallel, into "
                             "runs/<name>/seed_<k>/ (evaluate --run runs/<name> aggregates them)")
    parser.add_argument("--jobs", type=int,
                        help="[processes] seeds trained at once with --seeds (default: min(seeds, cores))")


def run(args) -> int:
    """Train, print where the run is; 0 done, 130 interrupted (ValueError: bad input)."""
    from tracked_env.agents.train import EXIT_INTERRUPTED, train

    if args.jobs is not None and not args.seeds:
        raise ValueError("--jobs needs --seeds")
    try:
        if args.seeds:
            from tracked_env.agents.seeds import train_seeds

            results = train_seeds(args.config, args.seeds, name=args.name, runs_dir=args.runs_dir,
                                  overwrite=args.overwrite, jobs=args.jobs,
                                  echo=lambda line: print(line, flush=True))
            statuses = {status for _, status in results.values()}
            parent = next(iter(results.values()))[0].parent
            if statuses != {"completed"}:
                return EXIT_INTERRUPTED if "interrupted" in statuses else 1
            print(f"next: tracked-env evaluate --run {parent}")
            return 0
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
