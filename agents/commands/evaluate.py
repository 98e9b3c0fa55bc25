"""``tracked-env evaluate``: a policy and the baselines on the held-out set
(:func:`tracked_env.agents.evaluation.evaluate`)."""

from __future__ import annotations

import csv
from pathlib import Path

HELP = "evaluate a trained (or the shipped) policy and the baselines; report.md + CSVs + pictures"


def add_arguments(parser) -> None:
    """The command's flags (no torch or SB3 import)."""
    from tracked_env.agents.evaluation.episodes import DEFAULT_EPISODES

    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="a training run folder (runs/<name>)")
    src.add_argument("--pretrained", action="store_true",
                     help="the policy shipped in agents/pretrained/ (default env settings)")
    parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES,
                        help=f"episodes per policy (default {DEFAULT_EPISODES})")
    parser.add_argument("--soils", nargs="+", metavar="SOIL",
                        help="force these soils (catalogue names or YAML paths), cycling; "
                             "default: the held-out set (the env's default distribution + HELD_OUT_SOILS)")
    parser.add_argument("--out", help="output folder (default: <run>/eval-report, or "
                                      "eval-pretrained with --pretrained)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (there is none anyway when the output is not a terminal)")


def run(args) -> int:
    """Evaluate, print the outcome table and where the report is (ValueError: bad input)."""
    from tracked_env.agents.config import SCHEMA, load_ppo_config
    from tracked_env.agents.evaluation import evaluate, evaluation_episodes
    from tracked_env.agents.policy import PPOPolicy

    if args.pretrained:
        policy = PPOPolicy.pretrained()
        cfg = {"env_id": SCHEMA["env_id"].default, "env_kwargs": {}}  # the default env
        out = Path(args.out or "eval-pretrained")
        source, training_log, title = "agents/pretrained (shipped)", None, "ppo-pretrained"
    else:
        run_dir = Path(args.run)
        if not (run_dir / "config.yaml").is_file():
            return _run_seeds(args, run_dir)
        cfg = load_ppo_config(run_dir / "config.yaml")
        policy = PPOPolicy.from_dir(run_dir)
        out = Path(args.out) if args.out else run_dir / "eval-report"
        source, training_log, title = str(run_dir), run_dir / "eval" / "evaluations.npz", "ppo"
    report = evaluate(policy, cfg["env_kwargs"], out, episodes=evaluation_episodes(args.episodes, args.soils),
                      env_id=cfg["env_id"], title=title, source=source, training_log=training_log,
                      progress=not args.no_progress)
    with open(report.parent / "summary.csv", newline="") as fh:
        for row in csv.DictReader(fh):
            print(f"{row['policy']:>16}: success {100 * float(row['success_rate']):5.1f} % "
                  f"[{100 * float(row['success_ci_low']):.1f}, {100 * float(row['success_ci_high']):.1f}], "
                  f"physical failures {100 * float(row['physical_failure_rate']):5.1f} %, "
                  f"cost rate {float(row['cost_rate_per_step']):.3f} /step")
    print(f"report: {report}")
    return 0


def _run_seeds(args, run_dir: Path) -> int:
    """A multi-seed run folder (``tracked-env train --seeds``): each seed, then the
    aggregate across seeds (:func:`tracked_env.agents.seeds.evaluate_seeds`)."""
    from tracked_env.agents.evaluation import evaluation_episodes
    from tracked_env.agents.seeds import evaluate_seeds, seed_run_dirs

    if not seed_run_dirs(run_dir):
        raise ValueError(f"--run {run_dir}: not a training run folder (no config.yaml) nor a "
                         f"multi-seed one (no seed_<k>/config.yaml)")
    out = Path(args.out) if args.out else run_dir / "eval-report"
    path = evaluate_seeds(run_dir, out, evaluation_episodes(args.episodes, args.soils),
                          progress=not args.no_progress)
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            print(f"{row['policy']:>16}: success {100 * float(row['success_mean']):5.1f} % mean of "
                  f"{row['seeds']} seeds [{100 * float(row['success_ci_low']):.1f}, "
                  f"{100 * float(row['success_ci_high']):.1f}] (t, 95 %), pooled "
                  f"{100 * float(row['pooled_success']):.1f} %, physical failures "
                  f"{100 * float(row['physical_failure_rate_mean']):5.1f} %")
    print(f"per seed: {out}/seed_<k>/report.md; across seeds: {path}")
    return 0
