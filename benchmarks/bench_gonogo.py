"""Go/no-go table builds: the tables of the terrain env's planner, timed, with the map
evaluations of their solves (docs/model.md §4: steep slopes make many failing solves, where
the solver looks for the largest root of eq 30).

The planner is ``LatticePlanner.from_env`` on TrackedTerrain-v0's defaults (Kar's vehicle;
5 speeds, curvatures 0, 1/6 and 1/3 1/m, a_x -1, 0 and 1 m/s^2, grades and side slopes from
-45 to 45 deg by 3 deg: 43 245 solves a soil, bracketing tables), over the env's default
palette. Per soil: the build's wall time (``GoNoGoTable.build_s``, the median of
``--repeats`` builds) and the map evaluations of its solves (``kernel.solve_many`` on the
same grid, cold starts as in the build; the same in every run, unlike the wall time on
shared cores).

    python benchmarks/bench_gonogo.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics

import gymnasium as gym
import numpy as np

import tracked_env as te
from tracked_env.baselines.gonogo_cache import GoNoGoTable
from tracked_env.baselines.planner import LatticePlanner
from tracked_env.envs.terrain_config import CLAY_SOILS
from tracked_env.physics import kernel as K
from tracked_env.physics import solver as S
from tracked_env.terrain import default_palette


def evaluations(vehicle, soil, axes) -> int:
    """Map evaluations of the left turns (and straight runs) of the grid ``axes`` (grades,
    sides, speeds, curvatures, accelerations), as a table solves them."""
    grades, sides, speeds, curvatures, accelerations = axes
    radii = np.where(curvatures > 0, 1.0 / np.where(curvatures > 0, curvatures, 1.0), np.inf)
    grid = np.broadcast_arrays(
        speeds[None, None, :, None, None],
        radii[None, None, None, :, None],
        grades[:, None, None, None, None],
        sides[None, :, None, None, None],
        accelerations[None, None, None, None, :],
    )
    flat = [np.ascontiguousarray(a.ravel(), dtype=float) for a in grid]
    out = np.empty((flat[0].size, K.N_OUT))
    quad = te.DEFAULT_QUADRATURE
    K.solve_many(
        S._params(vehicle, soil, "left"),
        *flat,
        K.GENERAL,
        0.0,
        *quad.nodes(),
        quad.tol,
        np.full(flat[0].size, np.nan),
        out,
    )
    return int(out[:, K.O_EVALS].sum())


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="builds per soil (median taken)")
    return parser


def main() -> None:
    parser = build_parser()
    args = parser.parse_args()
    env = gym.make("TrackedTerrain-v0")
    planner = LatticePlanner.from_env(env)
    vehicle, axes = planner.vehicle, planner.cache.axes
    soils = [soil for soil, _ in default_palette()] + [te.load_soil(name) for name, _ in CLAY_SOILS]
    te.solve_turn(vehicle, soils[0], 1.0, 5.0)  # compiled (cached on disk) before the timing
    total_s = total_evals = 0
    for soil in soils:
        times = [
            GoNoGoTable(vehicle, soil, *axes, bracket=planner.cache.bracket).build_s
            for _ in range(args.repeats)
        ]
        build_s, evals = statistics.median(times), evaluations(vehicle, soil, axes)
        total_s += build_s
        total_evals += evals
        print(f"{soil.name:24s} {build_s:6.2f} s  {evals:9,d} map evaluations")
    solves = np.prod([a.size for a in axes])
    print(
        f"{len(soils)} tables of {solves:,d} solves: {total_s:.2f} s, {total_evals:,d} map "
        f"evaluations ({total_evals / (len(soils) * solves):.2f} a solve)"
    )


if __name__ == "__main__":
    main()
