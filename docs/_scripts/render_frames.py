"""Render the last frame of one episode per registered env id into docs/_static/.

    python docs/_scripts/render_frames.py [--seed 0] [ENV_ID ...]

Each frame is ``tracked-env rollout --out docs/_static/<env id>.png``: the env driven by its
strongest baseline (``oracle`` on the TrackedSoftSoil envs, ``planner`` on the terrain envs)
from reset seed ``--seed``, the frame after the episode's last step.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tracked_env.cli import main as cli
from tracked_env.registration import ENV_IDS, env_family

STATIC = Path(__file__).resolve().parents[1] / "_static"
POLICY = {"soft_soil": "oracle", "terrain": "planner"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=list(ENV_IDS), help="default: every id")
    parser.add_argument("--seed", type=int, default=0, help="reset seed")
    args = parser.parse_args()
    for env_id in args.env_ids:
        out = STATIC / f"{env_id}.png"
        cli(
            [
                "rollout",
                "--env",
                env_id,
                "--policy",
                POLICY[env_family(env_id)],
                "--seed",
                str(args.seed),
                "--out",
                str(out),
            ]
        )


if __name__ == "__main__":
    main()
