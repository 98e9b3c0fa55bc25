"""``tracked-env train``: PPO training from a YAML config (delegates to tracked_env.agents.train)."""

from __future__ import annotations

HELP = "train PPO on TrackedSoftSoil-v0 from a YAML config (runs/<name>/)"


def add_arguments(parser) -> None:
    from tracked_env.agents.train import add_arguments as agents_arguments  # light: no torch/sb3 import

    agents_arguments(parser)


def run(args) -> int:
    from tracked_env.agents.train import run as agents_run

    return agents_run(args)
