"""Calibrated difficulty of TrackedSoftSoil-v0: the three baselines over the default distribution.

Runs random, naive and oracle (``tracked_env.baselines``) through
``tracked_env.envs.episodes.run_episodes`` (episode k reset with seed k, the policy seeded
with the first seed) and prints a Markdown table of outcomes, then checks the targets of the
environment issue: random succeeds in < 10 %, naive fails physically in >= 30 %, oracle
succeeds in >= 95 %. ``--per-soil`` adds the outcomes per soil.

    /work/venv/bin/python benchmarks/calibrate_env.py [--episodes 1000] [--per-soil]
"""

from __future__ import annotations

import argparse

from tracked_env.baselines import POLICIES, make_policy
from tracked_env.envs.episodes import OUTCOMES, run_episodes, tally
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv

TARGETS = {
    "random": ("success", "<", 0.10),
    "naive": ("physical_failure", ">=", 0.30),
    "oracle": ("success", ">=", 0.95),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000, help="episodes per policy")
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    parser.add_argument("--per-soil", action="store_true", help="also print outcomes per soil")
    args = parser.parse_args(argv)

    results = {}
    for name in POLICIES:
        env = TrackedSoftSoilEnv()
        policy = make_policy(name, env, seed=args.seed)
        seeds = range(args.seed, args.seed + args.episodes)
        results[name] = tally(run_episodes(env, policy, seeds, progress=True, desc=name))
        env.close()
    n = args.episodes
    head = ["policy", *OUTCOMES, "physical failure", "mean steps", "mean return", "cost / step"]
    print(f"\nTrackedSoftSoil-v0 defaults, {n} episodes per policy (seeds {args.seed}.."
          f"{args.seed + n - 1}); outcome shares in %\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name, res in results.items():
        cells = [f"{100 * res['counts'][o] / n:.1f}" for o in OUTCOMES]
        cells += [f"{100 * res['rates']['physical_failure']:.1f}", f"{res['mean_steps']:.1f}",
                  f"{res['mean_return']:.2f}", f"{res['mean_cost']:.3f}"]
        print(f"| {name} | " + " | ".join(cells) + " |")
    if args.per_soil:
        for name, res in results.items():
            print(f"\n{name}, outcomes per soil (episodes):")
            for soil, counts in sorted(res["per_soil"].items()):
                print(f"  {soil:26s} " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    ok = True
    print()
    for name, (key, op, threshold) in TARGETS.items():
        value = results[name]["rates"][key]
        met = value < threshold if op == "<" else value >= threshold
        ok &= met
        print(f"{name:6s} {key} = {100 * value:5.1f} % (target {op} {100 * threshold:g} %): "
              f"{'met' if met else 'NOT MET'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
