"""Calibrated difficulty of TrackedSoftSoil-v0 and TrackedTerrain-v0: the baselines over the
default distribution.

Runs the env's baselines (``tracked_env.baselines.policies_for``: random, naive, oracle; and
planner on the terrain env, planner_matched too on one with a map view) through
``tracked_env.envs.episodes.run_episodes`` (episode k reset with seed k, the policy seeded
with the first seed) and prints a Markdown table of outcomes, then checks the envs'
calibration targets:

- TrackedSoftSoil-v0: random succeeds in < 10 %, naive fails physically in >= 30 %, oracle
  succeeds in >= 95 %.
- TrackedSoftSoil-v1 (speed changes cost thrust): the same, the ramp-aware oracle succeeds in
  >= 99 % and fails physically in <= 1 %, and naive is immobilised in >= 10 % (the
  acceleration hazard).
- TrackedTerrain-v0: random succeeds in < 5 %, naive fails physically in >= 50 %, the local
  oracle succeeds in <= 80 %, the planner succeeds in >= 95 % and fails physically in
  <= 1 %; rollover and longitudinal_skid are each >= 1 % of the random and of the naive
  episodes. Calibrated with the detour check on (``detour_check="planner"``, not the
  env's default): episodes without a safe route are redrawn (``--no-detour-check``:
  ``detour_check="none"``). Also prints the
  reset times and draws per reset (the first policy's run pays the checks, the later
  ones find their searches in the planner's plan cache), the planners' decision times and
  the go/no-go tables' build time.
- TrackedTerrain{Easy,Medium,Hard}-v1: episode k is task k of the level's test split (maps
  no training run sees; ``--seeded``: the default reset with seed ``--seed`` + k, a task
  drawn from the train split, as ``gymnasium.make`` gives); the planner succeeds in
  >= 99 % (the tasks are verified by its full
  search), rollover and longitudinal_skid are each >= 1 % of the random or the naive
  episodes; at Medium and Hard the local oracle stays well below (at least 10 points under)
  the information-matched planner, which at Hard succeeds in >= 95 % and fails physically
  in <= 1 %.

``--per-soil`` adds the outcomes per soil; ``--policies`` runs a subset; ``--env-kwargs``
passes constructor keywords (JSON), e.g. to measure proposed defaults.

    python benchmarks/calibrate_env.py [--env TrackedSoftSoil-v1] [--episodes 1000]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from tracked_env.baselines import make_policy, policies_for
from tracked_env.envs.episodes import OUTCOMES, run_episodes, tally
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.registration import ENV_IDS, env_entry

TARGETS = (
    ("random", "success", "<", 0.10),
    ("naive", "physical_failure", ">=", 0.30),
    ("oracle", "success", ">=", 0.95),
)
"""TrackedSoftSoil-v0's targets: (policy, rate, comparison, threshold)."""

V1_TARGETS = TARGETS + (
    ("oracle", "success", ">=", 0.99),
    ("oracle", "physical_failure", "<=", 0.01),
    ("naive", "immobilised", ">=", 0.10),
)
"""TrackedSoftSoil-v1's targets: v0's, the ramp-aware oracle's and the acceleration hazard."""

SOFT_SOIL_TARGETS = {"TrackedSoftSoil-v0": TARGETS, "TrackedSoftSoil-v1": V1_TARGETS}

TERRAIN_TARGETS = (
    ("random", "success", "<", 0.05),
    ("naive", "physical_failure", ">=", 0.50),
    ("oracle", "success", "<=", 0.80),
    ("planner", "success", ">=", 0.95),
    ("planner", "physical_failure", "<=", 0.01),
    ("random", "rollover", ">=", 0.01),
    ("random", "longitudinal_skid", ">=", 0.01),
    ("naive", "rollover", ">=", 0.01),
    ("naive", "longitudinal_skid", ">=", 0.01),
)
"""TrackedTerrain-v0's targets: (policy, rate, comparison, threshold)."""

V1_LEVEL_TARGETS = (
    ("planner", "success", ">=", 0.99),
    (("random", "naive"), "rollover", ">=", 0.01),
    (("random", "naive"), "longitudinal_skid", ">=", 0.01),
)
"""Every TrackedTerrain-v1 level's targets; a tuple of policies: the largest of their rates."""

V1_TARGETS = {
    "TrackedTerrainEasy-v1": V1_LEVEL_TARGETS,
    "TrackedTerrainMedium-v1": V1_LEVEL_TARGETS,
    "TrackedTerrainHard-v1": V1_LEVEL_TARGETS
    + (("planner_matched", "success", ">=", 0.95), ("planner_matched", "physical_failure", "<=", 0.01)),
}
LOOKAHEAD_GAP = 0.10
"""At Medium and Hard the local oracle's success must be at least this far below the
information-matched planner's (look-ahead matters)."""

ENVS = ENV_IDS

_COMPARE = {"<": float.__lt__, "<=": float.__le__, ">=": float.__ge__}


def _make_env(name, detour_check, kwargs, seeded=False):
    """The env ``name``'s class with its registered kwargs and ``kwargs`` over them (no
    ``TimeLimit``: the env's own max_steps truncates); a banked env on its test split unless
    ``seeded`` (then on its default split, as ``gymnasium.make`` gives it)."""
    entry = env_entry(name)
    kwargs = {**entry.kwargs, **kwargs}
    if entry.family == "soft_soil":
        return TrackedSoftSoilEnv(**kwargs)
    from tracked_env.envs.terrain_env import TrackedTerrainEnv

    if kwargs.get("task_bank") is not None:
        return TrackedTerrainEnv(**({} if seeded else {"split": "test"}), **kwargs)
    return TrackedTerrainEnv(**{"detour_check": "planner" if detour_check else "none", **kwargs})


class _TimedResets:
    """Records the wall time [s] and the draws (``env.draws``) of each of ``env``'s resets."""

    def __init__(self, env):
        self.times_s, self.draws = [], []
        reset = env.reset

        def timed(**kwargs):
            t0 = time.perf_counter()
            out = reset(**kwargs)
            self.times_s.append(time.perf_counter() - t0)
            self.draws.append(env.draws)
            return out

        env.reset = timed


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", choices=ENVS, default=ENVS[0], help="the environment")
    parser.add_argument("--episodes", type=int, default=1000, help="episodes per policy")
    parser.add_argument("--seed", type=int, default=0, help="first reset seed")
    parser.add_argument("--per-soil", action="store_true", help="also print outcomes per soil")
    parser.add_argument(
        "--policies", default=None, help="comma-separated subset of the env's policies (default: all)"
    )
    parser.add_argument(
        "--no-detour-check",
        action="store_true",
        help="TrackedTerrain-v0: do not redraw episodes the planner cannot solve",
    )
    parser.add_argument(
        "--seeded",
        action="store_true",
        help="TrackedTerrain*-v1: episode k is the default reset with seed --seed + k "
        "(a task drawn from the train split, as gym.make gives), not test task k",
    )
    parser.add_argument(
        "--env-kwargs",
        type=json.loads,
        default={},
        help="JSON object of env constructor keywords (default: the env's defaults)",
    )
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    terrain = env_entry(args.env).family == "terrain"
    probe = _make_env(args.env, not args.no_detour_check, args.env_kwargs)
    names = policies_for(probe)
    probe.close()
    if args.policies is not None:
        chosen = tuple(args.policies.split(","))
        unknown = sorted(set(chosen) - set(names))
        if unknown:
            parser.error(f"--policies: unknown {', '.join(unknown)}; valid: {', '.join(names)}")
        names = tuple(n for n in names if n in chosen)

    results, timing = {}, {}
    for name in names:
        env = _make_env(args.env, not args.no_detour_check, args.env_kwargs, args.seeded)
        policy = make_policy(name, env, seed=args.seed)
        resets = _TimedResets(env) if terrain else None
        seeds = range(args.seed, args.seed + args.episodes)
        banked = terrain and env.task_bank is not None and not args.seeded
        if banked and args.episodes > env.task_bank.size(env.split):
            parser.error(
                f"--episodes: the {env.split} split holds {env.task_bank.size(env.split)} "
                f"tasks, got {args.episodes}"
            )
        options = (lambda seed: {"task": seed - args.seed}) if banked else None
        t0 = time.perf_counter()
        results[name] = tally(run_episodes(env, policy, seeds, options=options, progress=True, desc=name))
        timing[name] = (time.perf_counter() - t0, policy, resets)
        env.close()
        print(f"done: {_row(name, results[name], args.episodes)}", flush=True)
        if terrain:
            t, draws = 1e3 * np.array(resets.times_s), np.array(resets.draws)
            drawn = (
                f"{(draws == 0).mean() * 100:.0f} % of the maps from memory"
                if env.task_bank is not None
                else f"{draws.mean():.2f} draws per reset "
                f"({100 * (1 - draws.size / draws.sum()):.1f} % of the draws refused)"
            )
            print(
                f"{name}: {timing[name][0]:.1f} s wall; reset [ms] median {np.median(t):.1f}, "
                f"95th percentile {np.percentile(t, 95):.1f}, max {t.max():.0f}; {drawn}",
                flush=True,
            )
    n = args.episodes
    head = ["policy", *OUTCOMES, "physical failure", "mean steps", "mean return", "cost / step"]
    setting = f"with {json.dumps(args.env_kwargs)}" if args.env_kwargs else "defaults"
    has_bank = bool(env_entry(args.env).kwargs.get("task_bank"))
    tasks = (
        ", tasks drawn from the train split"
        if has_bank and args.seeded
        else f", tasks 0..{n - 1} of the test split"
        if has_bank
        else ""
    )
    print(
        f"\n{args.env} {setting}, {n} episodes per policy (seeds {args.seed}.."
        f"{args.seed + n - 1}{tasks}); outcome shares in %\n"
    )
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for name, res in results.items():
        print(_row(name, res, n))
    if args.per_soil:
        for name, res in results.items():
            print(f"\n{name}, outcomes per soil (episodes):")
            for soil, counts in sorted(res["per_soil"].items()):
                print(f"  {soil:26s} " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if terrain:
        _print_times(timing)
    targets = V1_TARGETS.get(args.env) or (TERRAIN_TARGETS if terrain else SOFT_SOIL_TARGETS[args.env])
    if args.env in ("TrackedTerrainMedium-v1", "TrackedTerrainHard-v1") and {
        "oracle",
        "planner_matched",
    } <= set(results):
        gap = results["planner_matched"]["rates"]["success"] - LOOKAHEAD_GAP
        targets = targets + (("oracle", "success", "<=", gap),)
    ok = True
    print()
    for names, key, op, threshold in targets:
        names = (names,) if isinstance(names, str) else names
        if not set(names) <= set(results):
            continue
        value = max(results[name]["rates"][key] for name in names)
        met = _COMPARE[op](float(value), threshold)
        ok &= met
        print(
            f"{'/'.join(names):6s} {key} = {100 * value:5.1f} % (target {op} {100 * threshold:.3g} %): "
            f"{'met' if met else 'NOT MET'}"
        )
    return 0 if ok else 1


def _row(name, res, n) -> str:
    """A policy's Markdown table row: outcome shares [%], physical failures [%], mean steps,
    mean return and cost per step."""
    cells = [f"{100 * res['counts'][o] / n:.1f}" for o in OUTCOMES]
    cells += [
        f"{100 * res['rates']['physical_failure']:.1f}",
        f"{res['mean_steps']:.1f}",
        f"{res['mean_return']:.2f}",
        f"{res['mean_cost']:.3f}",
    ]
    return f"| {name} | " + " | ".join(cells) + " |"


def _print_times(timing) -> None:
    """The planners' decision times per step and the go/no-go tables' build time."""
    print()
    for name in ("planner", "planner_matched"):
        if name not in timing:
            continue
        policy = timing[name][1]
        d = 1e3 * np.array(policy.decision_times_s)
        builds = [t.build_s for t in policy.planner.cache.built()]
        print(
            f"{name} decision time per step [ms]: median {np.median(d):.2f}, mean {d.mean():.1f}, "
            f"90th percentile {np.percentile(d, 90):.1f}, 95th percentile {np.percentile(d, 95):.1f}, "
            f"max {d.max():.0f} over {d.size} steps, "
            f"{policy.plans} plans (one found in the plan cache counted with its search time)"
        )
        print(
            f"{name} go/no-go tables: {len(builds)} soils, {sum(builds):.1f} s to build "
            f"({' x '.join(map(str, policy.planner.cache.shape))} bins each)"
        )


if __name__ == "__main__":
    raise SystemExit(main())
