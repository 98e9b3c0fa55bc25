"""Multi-seed runs: one config trained with several seeds in parallel, and the evaluations
of its seeds aggregated.

    tracked-env train --config C --seeds 0 1 2 [--jobs J]   # runs/<name>/seed_<k>/
    tracked-env evaluate --run runs/<name>                   # each seed, then across seeds

Each ``seed_<k>/`` is an ordinary run folder (:func:`tracked_env.agents.train.train` with
``seed=k``), trained in its own process, at most ``jobs`` (default: the core count) at
once. The evaluation runs :func:`tracked_env.agents.evaluation.evaluate` on every seed's
folder (same held-out episodes) into ``<out>/seed_<k>/`` and writes ``seeds.csv`` (every
seed's summary rows) and ``aggregate.csv``: per policy the mean over seeds of the success
rate, with a 95 % Student-t interval of that mean across seeds (the spread of training
outcomes; NaN for one seed), the pooled success over all seeds' episodes with its Wilson
interval (:func:`tracked_env.agents.evaluation.metrics.wilson_interval`), and the means of
the physical-failure rate, cost rate [1/step] and episode cost.
"""

from __future__ import annotations

import csv
import os
import re
from pathlib import Path

SEED_DIR = "seed_{}"
SEED_DIR_PATTERN = re.compile(r"seed_(\d+)")


def seed_run_dirs(run_dir) -> dict[int, Path]:
    """``seed -> run folder`` of a multi-seed run folder (``seed_<k>/`` holding a
    config.yaml), by seed; empty for anything else."""
    run_dir = Path(run_dir)
    found = {}
    for child in run_dir.iterdir() if run_dir.is_dir() else ():
        m = SEED_DIR_PATTERN.fullmatch(child.name)
        if m and (child / "config.yaml").is_file():
            found[int(m.group(1))] = child
    return dict(sorted(found.items()))


def train_seeds(
    config_path,
    seeds,
    name: str | None = None,
    runs_dir="runs",
    overwrite: bool = False,
    jobs: int | None = None,
    echo=print,
    env_kwargs: dict | None = None,
) -> dict[int, tuple[Path, str]]:
    """Train ``config_path`` once per seed into ``<runs_dir>/<name>/seed_<k>/``, up to
    ``jobs`` processes at once (default: min(seeds, cores)); ``seed -> (run_dir, status)``.

    The config, the seeds and the run folders are checked before any process starts
    (ConfigError, ValueError, FileExistsError). ``echo`` gets a line per finished seed.
    On Ctrl-C the running seeds stop and save (each run's own handling), the ones not
    started are dropped. ``env_kwargs``: as :func:`tracked_env.agents.train.train`'s.
    """
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    from tracked_env.agents.config import validate_ppo_config
    from tracked_env.agents.train import read_hyperparameters, train

    config_path = Path(config_path)
    seeds = list(seeds)
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds: expected distinct seeds, got {seeds}")
    cfg = read_hyperparameters(config_path, env_kwargs)
    for k in seeds:
        validate_ppo_config({**cfg, "seed": k}, f"{config_path} (--seeds)")
    name = name or config_path.stem
    for k in seeds:
        run_dir = Path(runs_dir) / name / SEED_DIR.format(k)
        if run_dir.exists() and not overwrite:
            raise FileExistsError(
                f"run folder {run_dir} exists; pass --overwrite to replace it or --name to choose another"
            )
    jobs = jobs or min(len(seeds), os.cpu_count() or 1)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"--jobs [processes] must be an integer >= 1, got {jobs!r}")
    results = {}
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        futures = {
            k: pool.submit(
                train,
                config_path,
                name=f"{name}/{SEED_DIR.format(k)}",
                runs_dir=runs_dir,
                overwrite=overwrite,
                progress_bar=False,
                verbose=0,
                seed=k,
                env_kwargs=env_kwargs,
            )
            for k in seeds
        }
        for k, future in futures.items():
            while True:
                try:
                    results[k] = future.result()
                    break
                except KeyboardInterrupt:  # the running seeds save and stop by themselves
                    for f in futures.values():
                        f.cancel()
                except Exception as exc:  # CancelledError, or the run's own error
                    results[k] = (Path(runs_dir) / name / SEED_DIR.format(k), f"not trained: {exc!r}")
                    break
            echo(f"seed {k}: {results[k][1]} -> {results[k][0]}")
    return results


def evaluate_seeds(
    run_dir,
    out,
    episodes,
    progress: bool = True,
    env_id: str | None = None,
    env_kwargs: dict | None = None,
    baselines=None,
) -> Path:
    """Evaluate every seed of a multi-seed run folder into ``out/seed_<k>/`` and aggregate
    them into ``out/seeds.csv`` and ``out/aggregate.csv``; returns the aggregate's path.
    ``env_id`` (default: each seed's own), ``env_kwargs`` (over the seed's) and ``baselines``
    (default: the env's) as ``tracked-env evaluate --env``, ``--env-kwargs``, ``--baselines``."""
    from tracked_env.agents.config import load_ppo_config
    from tracked_env.agents.evaluation import evaluate
    from tracked_env.agents.policy import PPOPolicy

    dirs = seed_run_dirs(run_dir)
    if not dirs:
        raise ValueError(f"--run {run_dir}: no seed_<k>/ run folders")
    out = Path(out)
    summaries, baseline_runs = {}, {}  # the baselines run once for seeds with the same eval env
    for k, folder in dirs.items():
        cfg = load_ppo_config(folder / "config.yaml")
        report = evaluate(
            PPOPolicy.from_dir(folder),
            {**cfg["env_kwargs"], **(env_kwargs or {})},
            out / SEED_DIR.format(k),
            episodes=episodes,
            env_id=env_id or cfg["env_id"],
            title="ppo",
            source=str(folder),
            training_log=folder / "eval" / "evaluations.npz",
            baseline_runs=baseline_runs,
            baselines=baselines,
            progress=progress,
        )
        with open(report.parent / "summary.csv", newline="") as fh:
            summaries[k] = list(csv.DictReader(fh))
    _write_csv(out / "seeds.csv", [{"seed": k, **row} for k, rows in summaries.items() for row in rows])
    return _write_csv(out / "aggregate.csv", aggregate(summaries))


def aggregate(summaries: dict[int, list[dict]]) -> list[dict]:
    """Per policy over the seeds' summary rows (``seed -> rows`` of
    ``metrics.summarise``, numbers or their CSV strings): ``seeds``, ``success_mean``,
    ``success_sd`` (sample), ``success_ci_low/high`` (95 % Student t of the mean; NaN for
    one seed), ``pooled_success`` with ``pooled_ci_low/high`` (Wilson, over all episodes),
    the means of ``physical_failure_rate``, ``cost_rate_per_step`` and ``episode_cost``, and
    where planner_matched ran ``success_mean_vs_planner_matched`` (success_mean over its)."""
    import numpy as np

    from tracked_env.agents.evaluation.metrics import mean_interval, wilson_interval

    by_policy: dict[str, list[dict]] = {}
    for rows in summaries.values():
        for row in rows:
            by_policy.setdefault(row["policy"], []).append(row)
    out = []
    for policy, rows in by_policy.items():
        rate = np.array([float(r["success_rate"]) for r in rows])
        n_ep = [int(r["episodes"]) for r in rows]
        wins = sum(round(float(r["success_rate"]) * n) for r, n in zip(rows, n_ep))
        mean = float(rate.mean())
        sd = float(rate.std(ddof=1)) if len(rows) > 1 else float("nan")
        lo, hi = mean_interval(rate)
        pooled_lo, pooled_hi = wilson_interval(wins, sum(n_ep))
        row = {
            "policy": policy,
            "seeds": len(rows),
            "success_mean": mean,
            "success_sd": sd,
            "success_ci_low": lo,
            "success_ci_high": hi,
            "pooled_success": wins / sum(n_ep),
            "pooled_ci_low": pooled_lo,
            "pooled_ci_high": pooled_hi,
        }
        for key in ("physical_failure_rate", "cost_rate_per_step", "episode_cost"):
            row[f"{key}_mean"] = float(np.mean([float(r[key]) for r in rows]))
        out.append(row)
    matched = next((r["success_mean"] for r in out if r["policy"] == "planner_matched"), None)
    if matched:
        for row in out:
            row["success_mean_vs_planner_matched"] = row["success_mean"] / matched
    return out


def _write_csv(path: Path, rows: list[dict]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return path
