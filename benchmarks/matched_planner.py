"""The information-matched planner against the privileged one on the hard level.

``planner_matched`` (``tracked_env.baselines.matched``: the lattice planner on the prior
map and the local view only) and ``planner`` (the whole true map) on TrackedTerrain-v0's
defaults with the detour check and ``accel_max_m_s2`` 2 m/s^2 (what TrackedTerrain-v1 Hard
will be), the prior map at ``--prior-cell`` (``WithPriorMap``), on fresh reset seeds from
``--seed-base``. Prints a Markdown row per policy: success and every outcome that occurred,
the mean and 95th-percentile decision time and the wall time per episode (the episodes'
resets, with their detour checks, are made once before the policies run, so that neither
pays them; the go/no-go tables of a policy's first use are in its time).

    python benchmarks/matched_planner.py [--episodes 100] [--seed-base 3000000]
        [--policies planner_matched planner] [--prior-cell 6]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from tracked_env.agents.evaluation.metrics import wilson_interval
from tracked_env.baselines import make_policy
from tracked_env.baselines.matched import PRIOR_CELL_M, WithPriorMap
from tracked_env.envs.episodes import OUTCOMES, run_episodes, tally

HARD = {"detour_check": "planner", "accel_max_m_s2": 2.0}
"""v0's defaults with the detour check and the v1 speed-ramp limit: v1 Hard."""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100, help="episodes per policy")
    parser.add_argument("--seed-base", type=int, default=3_000_000, help="first reset seed")
    parser.add_argument("--policies", nargs="+", default=["planner_matched", "planner"])
    parser.add_argument("--prior-cell", type=float, default=PRIOR_CELL_M, help="prior map cell [m]")
    args = parser.parse_args(argv)
    seeds = range(args.seed_base, args.seed_base + args.episodes)
    print("| policy | success [95 % CI] | physical failures | failures | mean decision [ms] "
          "| 95th pct decision [ms] | wall per episode [s] |")
    print("|---|---|---|---|---|---|---|")
    env = WithPriorMap(gym.make("TrackedTerrain-v0", **HARD), args.prior_cell)
    for seed in seeds:   # the detour checks, once: their searches stay in the plan cache
        env.reset(seed=seed)
    for name in args.policies:
        policy = make_policy(name, env)
        start = time.perf_counter()
        episodes = run_episodes(env, policy, seeds)
        wall = (time.perf_counter() - start) / args.episodes
        result, n = tally(episodes), args.episodes
        counts = result["counts"]
        lo, hi = wilson_interval(counts["success"], n)
        failures = ", ".join(f"{o} {counts[o]}" for o in OUTCOMES if o != "success" and counts[o])
        d = 1e3 * np.array(policy.decision_times_s)
        print(f"| {name} | {counts['success']}/{n} = {100 * counts['success'] / n:.1f} % "
              f"[{100 * lo:.1f}, {100 * hi:.1f}] | {100 * result['rates']['physical_failure']:.1f} % "
              f"| {failures or '-'} | {d.mean():.1f} | {np.percentile(d, 95):.1f} | {wall:.2f} |",
              flush=True)
        bad = [ep.seed for ep in episodes if ep.outcome != "success"]
        print(f"<!-- {name}: seeds not reached: {bad} -->", flush=True)
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
