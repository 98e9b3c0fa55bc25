"""Time a ``TrackedSoftSoil-v0``, ``-v1`` and a ``TrackedTerrain-v0`` step against a
``Pendulum-v1`` step in the same run.

All through ``gymnasium.make`` (default settings and wrappers), random actions drawn
beforehand. The envs are timed in turn, repeat after repeat, so that a change of machine
load hits all; prints the medians of the mean time per step and of the per-repeat ratio
(targets: at most 6x Pendulum for the soft-soil envs, 10x for the terrain env, sub-steps
included).

The soft-soil runs include the resets (cheap). A terrain-env reset generates a map (10-30 ms), which
would swamp the step, so its resets are excluded from the step time (the clock stops
around them); and since random actions end most terrain episodes within a step or two,
its actions are drawn from a gentler distribution (speeds in the lower half of the
range, curvatures within half the maximum) so that the timed steps are mostly traversed
multi-sub-step segments (the mean sub-step count is printed, and the mean mu_t fixed-point
evaluations per turning sub-step). Its episodes are drawn with ``detour_check="none"``:
the planner's detour check costs seconds per reset, and the reset is not timed there.

The terrain env's reset (a generated map, the start roll-in, the first observation) is
timed on its own row: ``--resets`` seeded resets (seeds 0, 1, ...) of the default env per
repeat, interleaved with the steps; early training episodes last a few steps, so there
the reset is most of the env's time.

    python benchmarks/bench_env.py [--steps 20000] [--repeats 5] [--resets 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import tracked_env  # noqa: F401  (registers both envs)

TARGETS = {"TrackedSoftSoil-v0": 6.0, "TrackedSoftSoil-v1": 6.0, "TrackedTerrain-v0": 10.0}
"""Largest acceptable step time, as a multiple of Pendulum-v1's."""


class _Runner:
    """One env made through gymnasium.make with a fixed sequence of random actions."""

    def __init__(self, env_id: str, steps: int, seed: int = 0):
        self.terrain = env_id == "TrackedTerrain-v0"
        self.env = gym.make(env_id, **({"detour_check": "none"} if self.terrain else {}))
        self.env.action_space.seed(seed)
        self.actions = [self.env.action_space.sample() for _ in range(steps)]
        if self.terrain:  # gentle: speeds in the lower half, curvatures within half the max
            self.actions = [a * np.float32(0.5) - np.array([0.5, 0.0], np.float32)
                            for a in self.actions]
        self.seed = seed
        self.substeps = []
        self.evaluations = []
        self.run(self.actions[:200])  # warm up (numba dispatch, caches)

    def run(self, actions=None) -> float:
        """Mean wall time of one step [s] over the actions (resets included for v0 and
        Pendulum, excluded for the terrain env)."""
        actions = self.actions if actions is None else actions
        env = self.env
        env.reset(seed=self.seed)
        clock = time.perf_counter
        self.substeps, self.evaluations = [], []
        if not self.terrain:
            start = clock()
            for a in actions:
                _, _, terminated, truncated, _ = env.step(a)
                if terminated or truncated:
                    env.reset()
            return (clock() - start) / len(actions)
        elapsed = 0.0
        self.resets = []
        for a in actions:
            start = clock()
            _, _, terminated, truncated, info = env.step(a)
            elapsed += clock() - start
            self.substeps.append(info["substeps"])
            self.evaluations.extend(s.verdict.evaluations
                                    for s in env.unwrapped.last_segment.substeps if s.verdict.mu_t)
            if terminated or truncated:
                start = clock()
                env.reset()
                self.resets.append(clock() - start)
        return elapsed / len(actions)


class _Resets:
    """Seeded resets of the default ``TrackedTerrain-v0`` (``detour_check`` "none")."""

    def __init__(self, count: int):
        self.env = gym.make("TrackedTerrain-v0", detour_check="none")
        self.count = count
        self.env.reset(seed=0)  # warm up

    def run(self) -> float:
        """Mean wall time of one reset [s] over seeds 0 .. count - 1."""
        clock = time.perf_counter
        start = clock()
        for seed in range(self.count):
            self.env.reset(seed=seed)
        return (clock() - start) / self.count


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per repeat")
    parser.add_argument("--terrain-steps", type=int, default=2000,
                        help="TrackedTerrain-v0 steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (median reported)")
    parser.add_argument("--resets", type=int, default=200,
                        help="TrackedTerrain-v0 seeded resets per repeat")
    args = parser.parse_args(argv)
    resets = _Resets(args.resets)
    reset_times = []
    runners = {"Pendulum-v1": _Runner("Pendulum-v1", args.steps),
               "TrackedSoftSoil-v0": _Runner("TrackedSoftSoil-v0", args.steps),
               "TrackedSoftSoil-v1": _Runner("TrackedSoftSoil-v1", args.steps),
               "TrackedTerrain-v0": _Runner("TrackedTerrain-v0", args.terrain_steps)}
    times = {env_id: [] for env_id in runners}
    for _ in range(args.repeats):  # interleaved, so that a load change hits all
        for env_id, runner in runners.items():
            times[env_id].append(runner.run())
        reset_times.append(resets.run())
    pendulum = statistics.median(times["Pendulum-v1"])
    print(f"Pendulum-v1 step:        {pendulum * 1e6:8.1f} us")
    for env_id, target in TARGETS.items():
        step = statistics.median(times[env_id])
        ratio = statistics.median(t / p for t, p in zip(times[env_id], times["Pendulum-v1"]))
        note = "random actions, resets included"
        if env_id == "TrackedTerrain-v0":
            subs = runners[env_id].substeps
            resets = runners[env_id].resets
            evals = runners[env_id].evaluations
            note = (f"gentle random actions, resets excluded, {sum(subs) / len(subs):.2f} "
                    f"sub-steps/step, {len(subs) / max(len(resets), 1):.1f} steps/episode, "
                    f"{statistics.mean(evals):.2f} fixed-point evaluations per turning "
                    f"sub-step, reset {statistics.median(resets) * 1e3:.1f} ms median")
        print(f"{env_id + ' step:':24s} {step * 1e6:8.1f} us ({note})")
        print(f"  ratio:                 {ratio:8.2f} x Pendulum (target <= {target:g} x): "
              f"{'OK' if ratio <= target else 'TOO SLOW'}")
    reset = statistics.median(reset_times)
    reset_ratio = statistics.median(r / p for r, p in zip(reset_times, times["Pendulum-v1"]))
    print(f"TrackedTerrain-v0 reset: {reset * 1e3:8.2f} ms (mean of {args.resets} seeded resets, "
          f"default env, detour_check none) = {reset_ratio:.0f} x a Pendulum step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
