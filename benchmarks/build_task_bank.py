"""Build a TrackedTerrain-v1 task bank: verified episodes per split (tracked_env.envs.task_bank).

    python benchmarks/build_task_bank.py --level hard --train 500 --val 100 --test 1000

For each split, map seeds are tried in order from the split's base (``SEED_BASES``: train
0, val 1,000,000, test 2,000,000, so the splits are disjoint); seed s's episode is the one
``TrackedTerrainEnv.draw_map(s)`` draws with the level's keywords
(``tracked_env.registration.terrain_v1``). It is kept if the straight roll-in at the start
speed is traversable and the planner's full search finds a safe route to the goal
(``detour_exists(env, full=True)``, the ``detour_check="full"`` of episodes drawn on the
fly). The first ``n`` kept seeds of each split (in seed order, whatever the number of
workers) are written with their tasks and digests to
``tracked_env/envs/data/banks/<level>.npz`` (or ``--out``), with the build's commit, machine,
wall time and acceptance counts in its ``meta``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from tqdm import tqdm

from tracked_env.envs.task_bank import BANK_DIR, SPLITS, map_digest, write_bank
from tracked_env.registration import LEVELS, terrain_v1

SEED_BASES = {"train": 0, "val": 1_000_000, "test": 2_000_000}
"""First map seed tried per split."""

CHUNK = 8
"""Seeds per task handed to a worker."""

_ENV = None


def _init(level: str) -> None:
    global _ENV
    from tracked_env.envs.terrain_env import TrackedTerrainEnv

    _ENV = TrackedTerrainEnv(**{**terrain_v1(level), "task_bank": None})


def _check(seeds: list) -> list:
    """(seed, kept, task, digest, seconds) of each map seed."""
    from tracked_env.baselines.planner import detour_exists

    out = []
    for seed in seeds:
        t0 = time.perf_counter()
        roll_in = _ENV.draw_map(seed)
        kept = bool(roll_in.traversable) and detour_exists(_ENV, full=True)
        task = (*_ENV.start, _ENV.speed_m_s, *_ENV.goal)
        out.append((seed, kept, task, map_digest(_ENV.terrain), time.perf_counter() - t0))
    return out


def build(level: str, sizes: dict, workers: int, out: Path) -> dict:
    """Build and write the bank (module doc); returns its ``meta["build"]``."""
    t_start = time.perf_counter()
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent
    ).stdout.strip()
    rows, counts = {}, {}
    with ProcessPoolExecutor(workers, initializer=_init, initargs=(level,)) as pool:
        for split in SPLITS:
            want, kept, tried = sizes[split], [], 0
            base = SEED_BASES[split]
            bar = tqdm(total=want, desc=f"{level} {split}", unit="map", disable=None)
            next_seed = base
            pending = []
            results = {}
            while len(kept) < want:
                while len(pending) < 2 * workers:
                    pending.append(pool.submit(_check, list(range(next_seed, next_seed + CHUNK))))
                    next_seed += CHUNK
                for row in pending.pop(0).result():
                    results[row[0]] = row
                # take the kept seeds in order, as far as every earlier seed is known
                while base + tried in results and len(kept) < want:
                    row = results.pop(base + tried)
                    tried += 1
                    if row[1]:
                        kept.append(row)
                        bar.update(1)
            for f in pending:
                f.cancel()
            bar.close()
            rows[split] = [(r[0], r[2], r[3]) for r in kept]
            counts[split] = {"kept": len(kept), "tried": tried}
    from tracked_env.config import validate
    from tracked_env.envs.terrain_config import TERRAIN_ENV_SCHEMA

    values = validate({**terrain_v1(level), "task_bank": None}, TERRAIN_ENV_SCHEMA, "bank")
    build = {
        "command": f"python benchmarks/build_task_bank.py --level {level} "
        + " ".join(f"--{s} {sizes[s]}" for s in SPLITS),
        "commit": commit,
        "machine": f"{_cpu()}, {os.cpu_count()} cores",
        "workers": workers,
        "wall_time_s": round(time.perf_counter() - t_start, 1),
        "seed_bases": SEED_BASES,
        "counts": counts,
        "check": "straight roll-in traversable, detour_exists(env, full=True)",
    }
    write_bank(out, level, values, rows, build)
    return build


def _cpu() -> str:
    """The CPU's model name (/proc/cpuinfo), else the platform's machine."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--level", required=True, choices=sorted(LEVELS))
    for split, n in (("train", 500), ("val", 100), ("test", 1000)):
        parser.add_argument(f"--{split}", type=int, default=n, help=f"maps of the {split} split")
    parser.add_argument(
        "--workers", type=int, default=os.cpu_count(), help="worker processes (default: the cores)"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="output file (default tracked_env/envs/data/banks/<level>.npz)"
    )
    return parser


def main(argv=None) -> None:
    parser = build_parser()
    args = parser.parse_args(argv)
    sizes = {s: getattr(args, s) for s in SPLITS}
    for split, n in sizes.items():
        if n < 1:
            parser.error(f"--{split} [maps] must be >= 1, got {n}")
    info = build(args.level, sizes, args.workers, args.out or BANK_DIR / f"{args.level}.npz")
    print(json.dumps(info, indent=1))


if __name__ == "__main__":
    main()
