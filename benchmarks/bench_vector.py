"""Throughput of an env's native vector env (TrackedSoftSoil-v0 by default, ``--env-id
TrackedTerrain-v0``) against a single env and SB3's SubprocVecEnv, and of PPO training on
configs/ppo.yaml against the recipe it replaced; all in the same run, reported as ratios
(the native vector env's targets, on TrackedSoftSoil-v0: native at N = 256 >= 10x a single
env and >= 10x SubprocVecEnv with 8 workers; PPO >= 2x). The PPO comparison is
TrackedSoftSoil-v0's only.

- single env: ``gymnasium.make`` (default settings and wrappers), random actions drawn
  beforehand, resets included;
- native: ``gymnasium.make_vec(..., num_envs=N, vectorization_mode="vector_entry_point")``,
  SAME_STEP autoresets included;
- subproc: SB3's ``make_vec_env`` over ``tracked_env.agents.envs.make_env`` with
  SubprocVecEnv (its autoresets included);
- PPO: ``configs/ppo.yaml`` (the native vector env, 32 envs x 64 steps per rollout) for
  ``--ppo-steps`` env steps (no evaluation, no checkpoints) against the recipe it replaced
  (``BEFORE``: SubprocVecEnv with 8 workers x 256 steps, the same 2048-step rollout), and
  the same 8 x 256 on the native env, to split the gain between the vector env and the
  wider rollout; the wall time split into rollout collection (env steps plus the policy's
  forward passes) and the updates. ``--ppo-config`` times PPO on the given training
  configs instead (e.g. configs/ppo_terrain_v1.yaml: TrackedTerrainHard-v1, MLP on the flat
  observation; configs/ppo_terrain_v1_cnn.yaml: the Dict observation with the CNN). On a
  level with a task bank every training map is generated first (a reset into each, timed
  and reported apart), as a training run has them after its first pass over the bank.

Env steps/s are per env step (a vector step of N envs counts N). The env measurements are
repeated ``--repeats`` times, interleaved, and their medians reported.

    python benchmarks/bench_vector.py [--env-id TrackedSoftSoil-v1]
        [--num-envs 256] [--steps 40] [--single-steps 4000] [--workers 8] [--repeats 3]
        [--ppo-steps 50000] [--no-ppo]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import tracked_env  # noqa: F401  (registers the env)
from tracked_env.registration import ENVS

ENV_ID = "TrackedSoftSoil-v0"
ENV_IDS = tuple(e.id for e in ENVS)
CONFIG = Path(__file__).resolve().parents[1] / "configs" / "ppo.yaml"


def single_env_rate(env_id: str, steps: int, seed: int = 0) -> float:
    """Env steps/s of one ``gymnasium.make`` env."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


class _Timed:
    """``rate``: env steps/s of stepping ``self.envs`` through ``self.actions`` (steps, N, 2)."""

    def rate(self) -> float:
        start = time.perf_counter()
        for a in self.actions:
            self.envs.step(a)
        return self.actions.size / 2 / (time.perf_counter() - start)


class _Native(_Timed):
    def __init__(self, env_id: str, n: int, steps: int, seed: int = 0):
        self.envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
        self.actions = np.random.default_rng(seed).uniform(-1, 1, (steps, n, 2)).astype(np.float32)
        self.envs.reset(seed=seed)
        for a in self.actions[:3]:  # warm up (numba dispatch)
            self.envs.step(a)


class _Subproc(_Timed):
    def __init__(self, env_id: str, workers: int, steps: int, seed: int = 0):
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import SubprocVecEnv

        from tracked_env.agents.envs import make_env

        self.envs = make_vec_env(
            make_env, n_envs=workers, seed=seed, vec_env_cls=SubprocVecEnv, env_kwargs={"env_id": env_id}
        )
        self.actions = np.random.default_rng(seed).uniform(-1, 1, (steps, workers, 2)).astype(np.float32)
        self.envs.reset()
        for a in self.actions[:10]:
            self.envs.step(a)


BEFORE = {"vec_env": "subproc", "n_envs": 8, "n_steps": 256}
"""configs/ppo.yaml's rollout before the native vector env (the recipe it replaced):
SubprocVecEnv, 8 workers x 256 steps."""


def ppo_throughput(overrides: dict, steps: int, config=CONFIG) -> dict:
    """PPO on ``config`` (default configs/ppo.yaml) with ``overrides`` (config keys) for
    ``steps`` env steps: total, rollout and update wall time [s] and env steps/s."""
    from stable_baselines3.common.callbacks import BaseCallback

    from tracked_env.agents.config import load_ppo_config
    from tracked_env.agents.train import create_envs, create_model, thread_callbacks

    class _Clock(BaseCallback):
        def __init__(self):
            super().__init__()
            self.rollout_s = 0.0

        def _on_rollout_start(self) -> None:
            self._start = time.perf_counter()

        def _on_rollout_end(self) -> None:
            self.rollout_s += time.perf_counter() - self._start

        def _on_step(self) -> bool:
            return True

    import torch as th

    cfg = {**load_ppo_config(config), **overrides}
    maps_s = _first_pass(cfg)
    th.set_num_threads(cfg["torch_threads"])
    venv, eval_env = create_envs(cfg)
    with tempfile.TemporaryDirectory() as tmp:
        model = create_model(cfg, venv, Path(tmp), verbose=0)
        clock = _Clock()
        start = time.perf_counter()
        model.learn(total_timesteps=steps, callback=[clock, *thread_callbacks(cfg)])
        total = time.perf_counter() - start
    venv.close()
    eval_env.close()
    done = model.num_timesteps
    return {
        "total_s": total,
        "rollout_s": clock.rollout_s,
        "update_s": total - clock.rollout_s,
        "steps": done,
        "rate": done / total,
        "maps_s": maps_s,
    }


def _first_pass(cfg: dict) -> float:
    """Wall time [s] of a reset into every training map of ``cfg``'s env (0 without a task
    bank): the maps are then in this process's memory, as after a run's first pass."""
    env = gym.make(cfg["env_id"], **cfg["env_kwargs"])
    u = env.unwrapped
    start = time.perf_counter()
    for k in range(u.task_bank.size(u.split) if getattr(u, "task_bank", None) else 0):
        env.reset(options={"task": k})
    env.close()
    return time.perf_counter() - start


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env-id", default=ENV_ID, choices=ENV_IDS, help="the env (PPO: TrackedSoftSoil-v0 only)"
    )
    parser.add_argument("--num-envs", type=int, default=256, help="native vector env size N")
    parser.add_argument("--steps", type=int, default=40, help="vector steps per repeat")
    parser.add_argument("--single-steps", type=int, default=4000, help="single-env steps per repeat")
    parser.add_argument("--workers", type=int, default=8, help="SubprocVecEnv workers")
    parser.add_argument("--subproc-steps", type=int, default=500, help="SubprocVecEnv steps per repeat")
    parser.add_argument("--repeats", type=int, default=3, help="repeats (median reported)")
    parser.add_argument("--ppo-steps", type=int, default=50_000, help="PPO env steps per vec_env")
    parser.add_argument("--no-ppo", action="store_true", help="skip the PPO comparison")
    parser.add_argument(
        "--ppo-config",
        action="append",
        type=Path,
        default=[],
        help="instead of the comparison: PPO throughput of this training config "
        "(repeatable), e.g. configs/ppo_terrain_v1.yaml",
    )
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)

    env_id = args.env_id
    single_env_rate(env_id, 300)  # warm up
    native = _Native(env_id, args.num_envs, args.steps)
    subproc = _Subproc(env_id, args.workers, args.subproc_steps)
    rates = {"single": [], "native": [], "subproc": []}
    for _ in range(args.repeats):  # interleaved, so that a load change hits all
        rates["single"].append(single_env_rate(env_id, args.single_steps))
        rates["native"].append(native.rate())
        rates["subproc"].append(subproc.rate())
    subproc.envs.close()
    med = {key: statistics.median(v) for key, v in rates.items()}
    n = args.num_envs
    print(f"{env_id} env steps/s (median of {args.repeats}):")
    print(f"  single env (gymnasium.make):         {med['single']:10.0f}")
    print(f"  native vector env, N = {n:<4d}         {med['native']:10.0f}")
    print(f"  SB3 SubprocVecEnv, {args.workers} workers:       {med['subproc']:10.0f}")
    vs_single, vs_subproc = med["native"] / med["single"], med["native"] / med["subproc"]
    targets = env_id == ENV_ID  # the native vector env's targets are TrackedSoftSoil-v0's
    print(
        f"  native / single:  {vs_single:6.2f} x"
        + (f" (target >= 10 x, stretch 20 x): {'met' if vs_single >= 10 else 'not met'}" if targets else "")
    )
    print(
        f"  native / subproc: {vs_subproc:6.2f} x"
        + (f" (target >= 10 x): {'met' if vs_subproc >= 10 else 'not met'}" if targets else "")
    )
    for path in args.ppo_config:
        r = ppo_throughput({}, args.ppo_steps, path)
        print(
            f"PPO on {path}, {r['steps']} steps: {r['rate']:8.0f} env steps/s (wall "
            f"{r['total_s']:6.1f} s: rollouts {r['rollout_s']:6.1f} s, updates "
            f"{r['update_s']:6.1f} s; the training maps' first pass before it: {r['maps_s']:.1f} s)"
        )
    if args.no_ppo or args.ppo_config or env_id != ENV_ID:
        return 0
    print(f"PPO, {args.ppo_steps} steps:")
    runs = {
        "configs/ppo.yaml": {},
        "before: subproc, 8 x 256": BEFORE,
        "native, 8 x 256": {**BEFORE, "vec_env": "native"},
    }
    ppo = {label: ppo_throughput(overrides, args.ppo_steps) for label, overrides in runs.items()}
    for label, r in ppo.items():
        print(
            f"  {label:26s} {r['rate']:8.0f} steps/s  (wall {r['total_s']:6.1f} s: rollouts "
            f"{r['rollout_s']:6.1f} s, updates {r['update_s']:6.1f} s)"
        )
    ratio = ppo["configs/ppo.yaml"]["rate"] / ppo["before: subproc, 8 x 256"]["rate"]
    print(
        f"  configs/ppo.yaml / before: {ratio:6.2f} x (target >= 2 x): {'met' if ratio >= 2 else 'not met'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
