"""The information-matched planner on chosen test tasks of a v1 level, task by task.

``python benchmarks/matched_tasks.py --env TrackedTerrainHard-v1 --tasks 0-6`` runs
``make_policy("planner_matched", env)`` on each test task (episode k = test task k, as
``calibrate_env.py`` runs it) and prints, per task, a JSON line: the outcome, the steps, the
plans made, whether the first plan reached the goal (``first_plan_reached``: false where
the terrain the policy knew at the start walls the goal in, as a coarse prior can where the
truth does not), the episode's CPU time (``time.process_time``) and wall time [s], and the
decision times [ms] median and max, CPU and wall (the first decision of the process builds
the go/no-go tables of the palette's soils: several seconds); then a summary. On shared
cores the CPU times are the ones to compare. ``--env-kwargs`` sets env keywords over the
level's (e.g. a finer prior map, ``map_resolution_m``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from calibrate_env import _make_env  # noqa: E402

from tracked_env.baselines import make_policy  # noqa: E402
from tracked_env.envs.episodes import run_episode  # noqa: E402
from tracked_env.physics.solver import REASONS  # noqa: E402


def _tasks(text) -> list:
    """'0-6' or '0,3,5' (or a mix) -> task indices."""
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="TrackedTerrainHard-v1")
    parser.add_argument("--tasks", type=_tasks, default=_tasks("0-6"), help="e.g. 0-6 or 0,3,5")
    parser.add_argument(
        "--env-kwargs",
        type=json.loads,
        default={},
        help='env keywords over the level\'s, JSON (e.g. \'{"map_resolution_m": 3}\')',
    )
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    env = _make_env(args.env, True, args.env_kwargs)
    policy = make_policy("planner_matched", env, seed=0)
    cpu, first = [], {}
    predict = policy.predict

    def timed(*a, **k):
        c0 = time.process_time()
        out = predict(*a, **k)
        cpu.append(time.process_time() - c0)
        first.setdefault("reached", policy._plan is not None and policy._plan.reached)
        return out

    policy.predict = timed
    outcomes, walled = [], []
    for task in args.tasks:
        n0, p0 = len(cpu), policy.plans
        first.clear()
        c0, w0 = time.process_time(), time.perf_counter()
        ep = run_episode(env, policy, seed=task, options={"task": task})
        c, w = 1e3 * np.array(cpu[n0:]), 1e3 * np.array(policy.decision_times_s[n0:])
        outcomes.append(ep.outcome)
        walled.append(not first["reached"])
        print(
            json.dumps(
                {
                    "task": task,
                    "outcome": ep.outcome,
                    "steps": ep.length,
                    "plans": policy.plans - p0,
                    "first_plan_reached": first["reached"],
                    "cpu_s": round(time.process_time() - c0, 1),
                    "wall_s": round(time.perf_counter() - w0, 1),
                    "decision_cpu_ms_median_max": [round(float(np.median(c)), 1), round(float(c.max()))],
                    "decision_wall_ms_median_max": [round(float(np.median(w)), 1), round(float(w.max()))],
                }
            ),
            flush=True,
        )
    c, w = 1e3 * np.array(cpu), 1e3 * np.array(policy.decision_times_s)
    print(
        f"{args.env}: {len(outcomes)} tasks, success {outcomes.count('success')}, physical failures "
        f"{sum(o in REASONS for o in outcomes)}; no first plan reached the goal in {sum(walled)} "
        f"(physical failures of them {sum(o in REASONS for o, w in zip(outcomes, walled) if w)}); "
        f"decision CPU [ms] median {np.median(c):.1f}, "
        f"95th percentile {np.percentile(c, 95):.0f}, max {c.max():.0f}; wall [ms] median "
        f"{np.median(w):.1f}, max {w.max():.0f} over {c.size} steps"
    )
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
