"""``tracked-env evaluate``: a policy and the baselines on the held-out set (delegates to tracked_env.agents.evaluate)."""

from __future__ import annotations

HELP = "evaluate a trained (or the shipped) policy and the baselines; report.md + CSVs + pictures"


def add_arguments(parser) -> None:
    from tracked_env.agents.evaluate import add_arguments as agents_arguments  # light: no torch/sb3 import

    agents_arguments(parser)


def run(args) -> int:
    from tracked_env.agents.evaluate import run as agents_run

    return agents_run(args)
