"""How far does a planner get on TrackedTerrain-v0 when it knows the terrain only near the
vehicle? ``PlannerPolicy`` with ``horizon_m`` (``LatticePlanner``: the search ends at the
first node that far from the vehicle, scored by the route field's time to go, and the
policy plans afresh at every step) against the full planner, on validation episodes with
the detour check (the evaluation's distribution; reset seeds from ``--seed-base``, never
the held-out set's).

A policy that sees the env's egocentric grid (``perception_radius_m``, default 10 m) has
less than such a planner: it perceives the soil as a class or a noisy strength, not its
parameters, and the route hint gives the route field at its own node only. So the
planner's success at a horizon bounds what a policy with that view can reach (the terrain
policy's target, docs/results.md "The terrain policy").

On a TrackedTerrain-v1 level (``--env TrackedTerrainEasy-v1``) episode k is task k of the
level's test split (the split ``tracked-env evaluate`` reports): the bound for a policy that
drives that level with the local view alone (without the map views).

    python benchmarks/planner_horizon.py [--horizons 10 20 40 inf] [--episodes 60]
        [--seed-base 1500000] [--env TrackedTerrain-v0]
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym

from tracked_env import REASONS
from tracked_env.agents.evaluation.metrics import wilson_interval
from tracked_env.baselines.planner import PlannerPolicy
from tracked_env.envs.episodes import TRUNCATIONS, run_episodes, tally
from tracked_env.registration import ENVS, env_entry

TERRAIN_IDS = tuple(e.id for e in ENVS if e.family == "terrain")


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--horizons",
        type=float,
        nargs="+",
        default=[10.0, 20.0, 40.0, math.inf],
        help="search horizons [m] (inf: the whole map)",
    )
    parser.add_argument("--episodes", type=int, default=60, help="episodes per horizon")
    parser.add_argument("--seed-base", type=int, default=1_500_000, help="first reset seed")
    parser.add_argument(
        "--env",
        choices=TERRAIN_IDS,
        default=TERRAIN_IDS[0],
        help="the terrain env (a v1 level: its test split's tasks 0..episodes-1)",
    )
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    banked = bool(env_entry(args.env).kwargs.get("task_bank"))
    env = gym.make(args.env, **({"split": "test"} if banked else {"detour_check": "planner"}))
    if banked and args.episodes > env.unwrapped.task_bank.size("test"):
        parser.error(
            f"--episodes: the test split holds {env.unwrapped.task_bank.size('test')} tasks, "
            f"got {args.episodes}"
        )
    seeds = range(args.seed_base, args.seed_base + args.episodes)
    options = (lambda seed: {"task": seed - args.seed_base}) if banked else None
    print(
        "| horizon [m] | success [95 % CI] | physical failures | cost per episode | top failures "
        "| wall time |"
    )
    print("|---|---|---|---|---|---|")
    for horizon in args.horizons:
        start = time.perf_counter()
        result = tally(run_episodes(env, PlannerPolicy(env, horizon_m=horizon), seeds, options=options))
        counts, n = result["counts"], args.episodes
        lo, hi = wilson_interval(counts["success"], n)
        failures = sorted(((counts[r], r) for r in (*REASONS, *TRUNCATIONS) if counts[r]), reverse=True)
        cost = result["mean_cost"] * result["mean_steps"]
        print(
            f"| {horizon:g} | {counts['success']}/{n} = {100 * counts['success'] / n:.1f} % "
            f"[{100 * lo:.1f}, {100 * hi:.1f}] | {100 * result['rates']['physical_failure']:.1f} % | "
            f"{cost:.2f} | {', '.join(f'{r} {k}' for k, r in failures[:3]) or '-'} | "
            f"{time.perf_counter() - start:.0f} s |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
