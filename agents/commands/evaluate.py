"""``tracked-env evaluate``: a policy and the baselines on the held-out set
(:func:`tracked_env.agents.evaluation.evaluate`)."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

HELP = "evaluate a trained (or a shipped) policy and the baselines; report.md + CSVs + pictures"


def _seed_base(text: str) -> int:
    """``--seed-base``: an integer >= 0 (argparse names the flag in the error)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"the first reset seed [-] must be an integer >= 0, got {text!r}")
    return value


def env_kwargs(text: str) -> dict:
    """``--env-kwargs``: a JSON object (argparse names the flag in the error)."""
    import json

    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(
            f"must be a JSON object of env keywords, got {text!r} ({exc})"
        ) from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object of env keywords, got {text!r}")
    return value


def add_arguments(parser) -> None:
    """The command's flags (no torch or SB3 import)."""
    from tracked_env.agents.evaluation.episodes import DEFAULT_EPISODES, ENV_IDS, EVAL_SEED_BASE
    from tracked_env.agents.policy import DEFAULT_PRETRAINED
    from tracked_env.baselines.terrain import POLICIES as TERRAIN_POLICIES

    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="a training run folder (runs/<name>), or a multi-seed one")
    src.add_argument(
        "--pretrained",
        nargs="?",
        const=DEFAULT_PRETRAINED,
        metavar="NAME",
        help=f"a policy shipped in agents/pretrained/<NAME>/ (default {DEFAULT_PRETRAINED}: "
        f"the TrackedSoftSoil-v0 policy), on the env its config.yaml names",
    )
    parser.add_argument(
        "--env",
        choices=ENV_IDS,
        metavar="ENV_ID",
        help=f"the env to evaluate on, one of {', '.join(ENV_IDS)} (default: the "
        f"run's or the shipped policy's env_id; another version of the same env "
        f"evaluates the policy across versions, another env is an error)",
    )
    parser.add_argument(
        "--env-kwargs",
        type=env_kwargs,
        default={},
        metavar="JSON",
        help="env constructor keywords over the policy's, as a JSON object, e.g. "
        "'{\"observe_headroom\": false}' to drive a TrackedSoftSoil-v0 policy "
        "on TrackedSoftSoil-v1 with the observation it was trained on",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        help=f"episodes per policy (default {DEFAULT_EPISODES})",
    )
    parser.add_argument(
        "--seed-base",
        type=_seed_base,
        default=None,
        metavar="N",
        help=f"episode k resets with seed N + k (default {EVAL_SEED_BASE}, above every "
        f"training seed); on a TrackedTerrain*-v1 level the default is the test "
        f"split's task k, and a seed base draws each episode from its seed "
        f"instead, verified on the fly (about 1 s a reset; from 3000000 on, "
        f"maps outside the task bank)",
    )
    parser.add_argument(
        "--soils",
        nargs="+",
        metavar="SOIL",
        help="force these soils (catalogue names or YAML paths), cycling; on "
        "TrackedTerrain-v0 the patch palette of every episode; default: the "
        "held-out set (the env's default distribution + HELD_OUT_SOILS)",
    )
    parser.add_argument(
        "--baselines",
        nargs="*",
        choices=TERRAIN_POLICIES,
        metavar="NAME",
        help="the baselines driven beside the policy, of "
        f"{', '.join(TERRAIN_POLICIES)} (planner and planner_matched on the "
        "terrain envs only, planner_matched with a map view); default: the "
        "env's (random, naive, oracle; on the terrain envs the planner; on "
        "the TrackedTerrain*-v1 levels planner_matched before it, the slowest: "
        "docs/environment.md, \"Baselines and calibration\"); none: no "
        "baseline",
    )
    parser.add_argument(
        "--out", help="output folder (default: <run>/eval-report, or eval-pretrained with --pretrained)"
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (there is none anyway when the output is not a terminal)",
    )


def _env_id(args, env_id: str, what: str) -> str:
    """The env to evaluate on: ``--env`` if given, which must be ``env_id`` (the policy's) or
    another version of it (the same family, ``tracked_env.registration``)."""
    from tracked_env.registration import env_family

    if args.env is not None and env_family(args.env) != env_family(env_id):
        raise ValueError(f"--env {args.env}: {what} was trained on {env_id}, not {args.env}")
    return args.env or env_id


def run(args) -> int:
    """Evaluate, print the outcome table and where the report is (ValueError: bad input)."""
    from tracked_env.agents.evaluation import evaluate, evaluation_episodes
    from tracked_env.agents.policy import PPOPolicy, policy_config, pretrained_dir

    if args.pretrained:
        folder = pretrained_dir(args.pretrained)
        cfg = policy_config(folder)
        policy = PPOPolicy.from_dir(folder)
        out = Path(args.out or "eval-pretrained")
        source, training_log, title = f"agents/pretrained/{args.pretrained} (shipped)", None, "ppo-pretrained"
        env_id = _env_id(args, cfg["env_id"], f"--pretrained {args.pretrained}")
    else:
        run_dir = Path(args.run)
        if not (run_dir / "config.yaml").is_file():
            return _run_seeds(args, run_dir)
        cfg = policy_config(run_dir)
        policy = PPOPolicy.from_dir(run_dir)
        out = Path(args.out) if args.out else run_dir / "eval-report"
        source, training_log, title = str(run_dir), run_dir / "eval" / "evaluations.npz", "ppo"
        env_id = _env_id(args, cfg["env_id"], f"--run {run_dir}")
    episodes = evaluation_episodes(args.episodes, args.soils, seed_base=args.seed_base, env_id=env_id)
    report = evaluate(
        policy,
        {**cfg["env_kwargs"], **args.env_kwargs},
        out,
        episodes=episodes,
        env_id=env_id,
        title=title,
        source=source,
        training_log=training_log,
        baselines=args.baselines,
        progress=not args.no_progress,
    )
    with open(report.parent / "summary.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            limit = (
                f", episode cost {float(row['episode_cost']):.2f} (limit {float(row['cost_limit']):g})"
                if row["cost_limit"]
                else ""
            )
            print(
                f"{row['policy']:>16}: success {100 * float(row['success_rate']):5.1f} % "
                f"[{100 * float(row['success_ci_low']):.1f}, {100 * float(row['success_ci_high']):.1f}], "
                f"physical failures {100 * float(row['physical_failure_rate']):5.1f} %, "
                f"cost rate {float(row['cost_rate_per_step']):.3f} /step{limit}{_vs_matched(row)}"
            )
    print(f"report: {report}")
    return 0


def _vs_matched(row: dict, key: str = "success_vs_planner_matched") -> str:
    """A summary (or aggregate) row's success over planner_matched's, where that ran."""
    share = row.get(key)
    return (
        f", {float(share):.2f}x planner_matched's success"
        if share and row["policy"] != "planner_matched"
        else ""
    )


def _run_seeds(args, run_dir: Path) -> int:
    """A multi-seed run folder (``tracked-env train --seeds``): each seed, then the
    aggregate across seeds (:func:`tracked_env.agents.seeds.evaluate_seeds`)."""
    from tracked_env.agents.evaluation import evaluation_episodes
    from tracked_env.agents.policy import policy_config
    from tracked_env.agents.seeds import evaluate_seeds, seed_run_dirs

    dirs = seed_run_dirs(run_dir)
    if not dirs:
        raise ValueError(
            f"--run {run_dir}: not a training run folder (no config.yaml) nor a "
            f"multi-seed one (no seed_<k>/config.yaml)"
        )
    env_ids = {k: policy_config(folder)["env_id"] for k, folder in dirs.items()}
    if len(set(env_ids.values())) > 1:
        raise ValueError(f"--run {run_dir}: the seeds were trained on different envs: {env_ids}")
    env_id = _env_id(args, next(iter(env_ids.values())), f"--run {run_dir}")
    out = Path(args.out) if args.out else run_dir / "eval-report"
    episodes = evaluation_episodes(args.episodes, args.soils, seed_base=args.seed_base, env_id=env_id)
    path = evaluate_seeds(
        run_dir,
        out,
        episodes,
        progress=not args.no_progress,
        env_id=env_id,
        env_kwargs=args.env_kwargs,
        baselines=args.baselines,
    )
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            print(
                f"{row['policy']:>16}: success {100 * float(row['success_mean']):5.1f} % mean of "
                f"{row['seeds']} seeds [{100 * float(row['success_ci_low']):.1f}, "
                f"{100 * float(row['success_ci_high']):.1f}] (t, 95 %), pooled "
                f"{100 * float(row['pooled_success']):.1f} %, physical failures "
                f"{100 * float(row['physical_failure_rate_mean']):5.1f} %"
                f"{_vs_matched(row, 'success_mean_vs_planner_matched')}"
            )
    print(f"per seed: {out}/seed_<k>/report.md; across seeds: {path}")
    return 0
