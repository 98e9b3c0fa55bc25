"""Time a ``TrackedSoftSoil-v0`` step against a ``Pendulum-v1`` step in the same run.

Both through ``gymnasium.make`` (default settings and wrappers), random actions drawn
beforehand, resets included when an episode ends. The two are timed in turn, repeat after
repeat, so that a change of machine load hits both; prints the medians of the mean time per
step and of the per-repeat ratio (target: at most 6x Pendulum).

    /work/venv/bin/python benchmarks/bench_env.py [--steps 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym

import tracked_env  # noqa: F401  (registers TrackedSoftSoil-v0)

TARGET_RATIO = 6.0


class _Runner:
    """One env made through gymnasium.make with a fixed sequence of random actions."""

    def __init__(self, env_id: str, steps: int, seed: int = 0):
        self.env = gym.make(env_id)
        self.env.action_space.seed(seed)
        self.actions = [self.env.action_space.sample() for _ in range(steps)]
        self.seed = seed
        self.run(self.actions[:500])  # warm up (numba dispatch, caches)

    def run(self, actions=None) -> float:
        """Mean wall time of one step [s] over the actions, resets included."""
        actions = self.actions if actions is None else actions
        env = self.env
        env.reset(seed=self.seed)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return (time.perf_counter() - start) / len(actions)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats (median reported)")
    args = parser.parse_args(argv)
    runners = {env_id: _Runner(env_id, args.steps) for env_id in ("Pendulum-v1", "TrackedSoftSoil-v0")}
    times = {env_id: [] for env_id in runners}
    for _ in range(args.repeats):  # interleaved, so that a load change hits both
        for env_id, runner in runners.items():
            times[env_id].append(runner.run())
    pendulum = statistics.median(times["Pendulum-v1"])
    tracked = statistics.median(times["TrackedSoftSoil-v0"])
    ratio = statistics.median(t / p for t, p in zip(times["TrackedSoftSoil-v0"], times["Pendulum-v1"]))
    print(f"Pendulum-v1 step:        {pendulum * 1e6:8.1f} us")
    print(f"TrackedSoftSoil-v0 step: {tracked * 1e6:8.1f} us (random actions, resets included)")
    print(f"ratio:                   {ratio:8.2f} x Pendulum (target <= {TARGET_RATIO:g} x): "
          f"{'OK' if ratio <= TARGET_RATIO else 'TOO SLOW'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
