"""Render the last frame of one episode per registered env id into docs/_static/.

    python docs/_scripts/render_frames.py [--seed 0] [ENV_ID ...]

Each env is made with ``render_mode="rgb_array"`` and driven by its strongest baseline
(``oracle`` on the TrackedSoftSoil envs, ``planner`` on the terrain envs) from reset seed
``--seed``; the frame after the episode's last step is written as ``<env id>.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
from PIL import Image

import tracked_env  # noqa: F401  (registers the ids)
from tracked_env.baselines import make_policy
from tracked_env.envs.episodes import run_episode
from tracked_env.registration import ENV_IDS, env_family

STATIC = Path(__file__).resolve().parents[1] / "_static"
POLICY = {"soft_soil": "oracle", "terrain": "planner"}


def render(env_id: str, seed: int) -> Path:
    env = gym.make(env_id, render_mode="rgb_array").unwrapped
    policy = make_policy(POLICY[env_family(env_id)], env, seed=seed)
    episode = run_episode(env, policy, seed=seed)
    out = STATIC / f"{env_id}.png"
    Image.fromarray(env.render()).save(out)
    env.close()
    print(f"{env_id}: {episode.outcome} after {episode.length} steps -> {out}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_ids", nargs="*", default=list(ENV_IDS), help="default: every id")
    parser.add_argument("--seed", type=int, default=0, help="reset seed")
    args = parser.parse_args()
    for env_id in args.env_ids:
        render(env_id, args.seed)


if __name__ == "__main__":
    main()
