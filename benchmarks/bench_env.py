"""Time the registered envs' steps against a ``Pendulum-v1`` step in the same run.

All through ``gymnasium.make`` (registered settings and wrappers), random actions drawn
beforehand. The envs are timed in turn, repeat after repeat, so that a change of machine
load hits all; prints the medians of the mean time per step and of the per-repeat ratio.
Each row says what it includes:

- "random, resets included" (every soft-soil id and every terrain id): uniform random
  actions, every reset inside the clock, as a training run pays them. Targets: at most 6x
  Pendulum for the soft-soil envs, 10x for the TrackedTerrain-v1 levels. On the v1 levels
  the warm-up first resets once into every training map (``options={"task": k}``), so the
  timed resets find their maps in memory, as a training run does after its first pass over
  the bank (the first use of a map, reported on the reset rows, generates it).
  TrackedTerrain-v0 generates a map at every reset (no target on this row).
- "gentle, resets excluded" (terrain ids): speeds in the lower half of the range and
  curvatures within half the maximum, the clock stopped around the resets, so that the
  timed steps are mostly traversed multi-sub-step segments (the mean sub-step count and
  fixed-point evaluations per turning sub-step are printed). Target for TrackedTerrain-v0:
  10x. Episodes drawn on the fly use ``detour_check="none"`` (the check costs seconds).
- reset rows: the median of ``--resets`` seeded resets per terrain id; on the v1 levels
  from memory (target 1 ms) and, separately, the first use of a map.

    python benchmarks/bench_env.py [--steps 20000] [--terrain-steps 4000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

from tracked_env.registration import ENV_IDS, ENVS

SOFT_SOIL_IDS = tuple(e.id for e in ENVS if e.family == "soft_soil")
TERRAIN_IDS = tuple(e.id for e in ENVS if e.family == "terrain")
BANKED_IDS = tuple(e.id for e in ENVS if e.kwargs.get("task_bank"))

TARGETS = {
    **{(i, "random"): 6.0 for i in SOFT_SOIL_IDS},
    **{(i, "random"): 10.0 for i in BANKED_IDS},
    ("TrackedTerrain-v0", "gentle"): 10.0,
}
"""Largest acceptable step time per (env id, row), as a multiple of Pendulum-v1's."""

RESET_TARGET_MS = 1.0
"""Largest acceptable median reset of a v1 level from memory [ms]."""


class _Runner:
    """One env made through gymnasium.make with a fixed sequence of random actions
    (``gentle``: the gentle distribution, resets outside the clock)."""

    def __init__(self, env_id: str, steps: int, gentle: bool = False, seed: int = 0):
        self.terrain = env_id in TERRAIN_IDS
        self.gentle = gentle
        kwargs = {"detour_check": "none"} if self.terrain and env_id not in BANKED_IDS else {}
        self.env = gym.make(env_id, **kwargs)
        self.env.action_space.seed(seed)
        self.actions = [self.env.action_space.sample() for _ in range(steps)]
        if gentle:  # speeds in the lower half, curvatures within half the max
            self.actions = [a * np.float32(0.5) - np.array([0.5, 0.0], np.float32) for a in self.actions]
        self.seed = seed
        self.first_use = []
        if env_id in BANKED_IDS:  # every training map once: generated, then in memory
            u = self.env.unwrapped
            for k in range(u.task_bank.size(u.split)):
                start = time.perf_counter()
                self.env.reset(options={"task": k})
                self.first_use.append(time.perf_counter() - start)
        self.run(self.actions[:200])  # warm up (numba dispatch, caches)

    def run(self, actions=None) -> float:
        """Mean wall time of one step [s] over the actions (resets included, but gentle)."""
        actions = self.actions if actions is None else actions
        env = self.env
        env.reset(seed=self.seed)
        clock = time.perf_counter
        self.substeps, self.evaluations, self.resets = [], [], []
        elapsed = 0.0
        start = clock()
        for a in actions:
            _, _, terminated, truncated, info = env.step(a)
            if self.gentle:
                self.substeps.append(info["substeps"])
                self.evaluations.extend(
                    s.verdict.evaluations for s in env.unwrapped.last_segment.substeps if s.verdict.mu_t
                )
            if terminated or truncated:
                if self.gentle:
                    elapsed += clock() - start
                t0 = clock()
                env.reset()
                self.resets.append(clock() - t0)
                if self.gentle:
                    start = clock()
        elapsed += clock() - start
        return elapsed / len(actions)


def _reset_median(env, count: int, seed: int) -> float:
    """Median wall time [s] of ``count`` seeded resets of ``env`` (seeds from ``seed``)."""
    times = []
    for k in range(count):
        t0 = time.perf_counter()
        env.reset(seed=seed + k)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="soft-soil steps per repeat")
    parser.add_argument("--terrain-steps", type=int, default=4000, help="terrain steps per repeat and row")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (median reported)")
    parser.add_argument("--resets", type=int, default=500, help="seeded resets per terrain id")
    parser.add_argument(
        "--envs", default=None, help="comma-separated subset of the registered ids (default: all)"
    )
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    ids = ENV_IDS if args.envs is None else tuple(args.envs.split(","))
    unknown = sorted(set(ids) - set(ENV_IDS))
    if unknown:
        parser.error(f"--envs: unknown {', '.join(unknown)}; valid: {', '.join(ENV_IDS)}")
    runners = {("Pendulum-v1", "random"): _Runner("Pendulum-v1", args.steps)}
    for env_id in ids:
        steps = args.terrain_steps if env_id in TERRAIN_IDS else args.steps
        runners[(env_id, "random")] = _Runner(env_id, steps)
        if env_id in TERRAIN_IDS:
            runners[(env_id, "gentle")] = _Runner(env_id, steps, gentle=True)
    times = {key: [] for key in runners}
    for _ in range(args.repeats):  # interleaved, so that a load change hits all
        for key, runner in runners.items():
            times[key].append(runner.run())
    base = times[("Pendulum-v1", "random")]
    print(f"Pendulum-v1 step: {statistics.median(base) * 1e6:8.1f} us")
    ok = True
    for (env_id, row), runner in runners.items():
        if env_id == "Pendulum-v1":
            continue
        step = statistics.median(times[(env_id, row)])
        ratio = statistics.median(t / p for t, p in zip(times[(env_id, row)], base))
        steps = len(runner.actions)
        note = f"random actions, resets included, {steps / max(len(runner.resets), 1):.1f} steps/episode"
        if row == "gentle":
            subs = runner.substeps
            note = (
                f"gentle random actions, resets excluded, {sum(subs) / len(subs):.2f} "
                f"sub-steps/step, {steps / max(len(runner.resets), 1):.1f} steps/episode, "
                f"{statistics.mean(runner.evaluations):.2f} fixed-point evaluations per "
                f"turning sub-step"
            )
        target = TARGETS.get((env_id, row))
        verdict = (
            ""
            if target is None
            else (f" (target <= {target:g} x): {'OK' if ratio <= target else 'TOO SLOW'}")
        )
        ok &= target is None or ratio <= target
        print(f"{env_id} step ({note}): {step * 1e6:.1f} us = {ratio:.2f} x Pendulum{verdict}")
    for env_id in ids:
        if env_id not in TERRAIN_IDS:
            continue
        runner = runners[(env_id, "random")]
        reset = _reset_median(runner.env, args.resets, 10_000)
        if env_id in BANKED_IDS:
            met = reset * 1e3 <= RESET_TARGET_MS
            ok &= met
            first = statistics.median(runner.first_use)
            print(
                f"{env_id} reset: {reset * 1e3:.3f} ms median of {args.resets} seeded resets "
                f"from memory (target <= {RESET_TARGET_MS:g} ms: {'OK' if met else 'TOO SLOW'}); "
                f"first use of a map {first * 1e3:.1f} ms median over the "
                f"{len(runner.first_use)} training maps"
            )
        else:
            print(
                f"{env_id} reset: {reset * 1e3:.2f} ms median of {args.resets} seeded resets "
                f"(a map generated each, detour_check none)"
            )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
