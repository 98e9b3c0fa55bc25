"""Solver benchmark: one default-accuracy solve against a Pendulum-v1 step, batch throughput,
the cost of slopes (docs/model.md §9), and the default accuracy against the fine grid.

Run: python benchmarks/bench_solver.py [--repeats N]

Prints (all measured in this run, on this machine):
- the median wall time of one ``solve_turn`` over a spread of cases [us], and its ratio to
  the median time of one ``gymnasium.make("Pendulum-v1")`` step (pre-drawn random actions);
- batched throughput of ``solve_turns`` [solves/s] and the time of a 10,000-case batch [s],
  with the share of it spent in the compiled kernel (``kernel.solve_many`` timed alone on
  the same cases; the rest is the Python wrapper: checks, broadcasting, masked arrays);
- the same two on slopes (grade and side slope within +-3 deg, acceleration within
  +-0.5 m/s^2, drawn per case), timed interleaved with level ground, and their ratios to it
  (with the mean fixed-point evaluations of each, as the problems themselves differ);
- the worst relative error of the default accuracy against ``FINE_QUADRATURE`` over the
  traversable cases (mu_t, s0, sprocket speeds relative; thrusts relative to the larger
  thrust of the pair; slips relative, with a floor of 1e-3).
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

import tracked_env as te
from tracked_env.physics import kernel as K
from tracked_env.physics import solver as S

CASES = [
    (v, s)
    for v, s in (
        ("kar", "kar-dry-sand"),
        ("chiang", "ehlert-sandy-loam"),
        ("kar", "dry-sand"),
        ("chiang", "clayey-soil-38"),
        ("kar", "snow-us"),
    )
]


def spread(rng: np.random.Generator, n: int):
    speeds = rng.uniform(0.3, 5.0, n)
    radii = np.exp(rng.uniform(np.log(1.5), np.log(200.0), n))
    return speeds, radii


SLOPE_MAX_RAD = np.radians(3.0)
ACCELERATION_MAX_M_S2 = 0.5


def slopes(rng: np.random.Generator, n: int) -> dict:
    """Keyword arrays (grade, side_slope [rad], acceleration [m/s^2]) of n sloped cases."""
    return {
        "grade": rng.uniform(-SLOPE_MAX_RAD, SLOPE_MAX_RAD, n),
        "side_slope": rng.uniform(-SLOPE_MAX_RAD, SLOPE_MAX_RAD, n),
        "acceleration": rng.uniform(-ACCELERATION_MAX_M_S2, ACCELERATION_MAX_M_S2, n),
    }


def time_per_call(fn, calls: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time of ``calls`` calls [s]."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        samples.append((time.perf_counter() - t0) / calls)
    return statistics.median(samples)


def pendulum_step(repeats: int) -> float:
    env = gym.make("Pendulum-v1")
    env.reset(seed=0)
    actions = [env.action_space.sample() for _ in range(2000)]
    it = iter(actions * 1000)
    return time_per_call(lambda: env.step(next(it)), 2000, repeats)


def single_solve(repeats: int) -> tuple[float, float, float, float]:
    """Median time of one solve_turn [s] on level ground and on slopes (interleaved, case by
    case), and the mean fixed-point evaluations of each."""
    rng = np.random.default_rng(0)
    pairs = [(te.load_vehicle(v), te.load_soil(s)) for v, s in CASES]
    speeds, radii = spread(rng, 400)
    tilt = slopes(rng, 400)
    args = [(*pairs[k % len(pairs)], float(speeds[k]), float(radii[k])) for k in range(400)]
    kwargs = [{key: float(v[k]) for key, v in tilt.items()} for k in range(400)]
    evals = {"level": [], "slope": []}
    for a, kw in zip(args, kwargs):  # warm-up (compilation is cached on disk, parameter vectors in memory)
        evals["level"].append(te.solve_turn(*a).evaluations)
        evals["slope"].append(te.solve_turn(*a, **kw).evaluations)
    level, sloped = [], []
    for a, kw in zip(args, kwargs):
        level.append(time_per_call(lambda: te.solve_turn(*a), 20, repeats))
        sloped.append(time_per_call(lambda: te.solve_turn(*a, **kw), 20, repeats))
    return (
        statistics.median(level),
        statistics.median(sloped),
        statistics.mean(evals["level"]),
        statistics.mean(evals["slope"]),
    )


def batch_throughput(repeats: int) -> tuple[float, float, float]:
    """Time of a 10,000-case solve_turns [s] on level ground and on slopes, and of the
    compiled kernel alone on the level cases (interleaved)."""
    vehicle, soil = te.load_vehicle("kar"), te.load_soil("kar-dry-sand")
    rng = np.random.default_rng(1)
    speeds, radii = spread(rng, 10_000)
    tilt = slopes(rng, 10_000)
    te.solve_turns(vehicle, soil, speeds[:10], radii[:10])
    zeros, no_guess = np.zeros(speeds.size), np.full(speeds.size, np.nan)
    out = np.empty((speeds.size, K.N_OUT))
    quad = te.DEFAULT_QUADRATURE
    params = S._params(vehicle, soil, "left")

    def kernel_only():
        K.solve_many(
            params, speeds, radii, zeros, zeros, zeros, K.GENERAL, 0.0, *quad.nodes(), quad.tol, no_guess, out
        )

    level, sloped, kernel = [], [], []
    for _ in range(repeats):
        level.append(time_per_call(lambda: te.solve_turns(vehicle, soil, speeds, radii), 1, 1))
        sloped.append(time_per_call(lambda: te.solve_turns(vehicle, soil, speeds, radii, **tilt), 1, 1))
        kernel.append(time_per_call(kernel_only, 1, 1))
    return statistics.median(level), statistics.median(sloped), statistics.median(kernel)


def worst_error() -> tuple[float, str]:
    rng = np.random.default_rng(2)
    worst, where = 0.0, ""
    for v, s in CASES:
        vehicle, soil = te.load_vehicle(v), te.load_soil(s)
        speeds, radii = spread(rng, 60)
        a = te.solve_turns(vehicle, soil, speeds, radii)
        b = te.solve_turns(vehicle, soil, speeds, radii, quadrature=te.FINE_QUADRATURE)
        ok = b.traversable & a.traversable
        scale = np.maximum(abs(b.thrust_outer_n), abs(b.thrust_inner_n))[ok]
        errors = {
            "mu_t": abs(a.mu_t - b.mu_t)[ok] / b.mu_t[ok],
            "turn_centre_shift_m": abs(a.turn_centre_shift_m - b.turn_centre_shift_m)[ok]
            / b.turn_centre_shift_m[ok],
            "thrust_outer_n": abs(a.thrust_outer_n - b.thrust_outer_n)[ok] / scale,
            "thrust_inner_n": abs(a.thrust_inner_n - b.thrust_inner_n)[ok] / scale,
            "slip_outer": abs(a.slip_outer - b.slip_outer)[ok] / np.maximum(abs(b.slip_outer[ok]), 1e-3),
            "slip_inner": abs(a.slip_inner - b.slip_inner)[ok] / np.maximum(abs(b.slip_inner[ok]), 1e-3),
            "sprocket_speed_outer_rad_s": abs(a.sprocket_speed_outer_rad_s - b.sprocket_speed_outer_rad_s)[ok]
            / abs(b.sprocket_speed_outer_rad_s[ok]),
        }
        mismatched = int((a.reason != b.reason).sum())
        if mismatched:
            print(f"  note: {mismatched} verdict(s) differ between default and fine on {v}/{s}")
        for key, err in errors.items():
            e = float(np.max(err))
            if e > worst:
                worst, where = e, f"{key} ({v} on {s})"
    return worst, where


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (median taken)")
    return parser


def main() -> None:
    parser = build_parser()
    args = parser.parse_args()
    pend = pendulum_step(args.repeats)
    solve, solve_slope, evals, evals_slope = single_solve(args.repeats)
    batch_t, batch_slope, batch_kernel = batch_throughput(args.repeats)
    worst, where = worst_error()
    print(f"Pendulum-v1 step (gymnasium.make, random actions): {pend * 1e6:8.1f} us")
    print(
        f"solve_turn, default accuracy (median over 400 cases): {solve * 1e6:8.1f} us"
        f"  = {solve / pend:.2f} x Pendulum step"
    )
    print(
        f"solve_turns, 10,000 cases: {batch_t:.3f} s  = {10_000 / batch_t:,.0f} solves/s"
        f"  = {batch_t / pend:,.0f} x Pendulum step; the kernel alone {batch_kernel:.3f} s "
        f"({batch_kernel / batch_t:.0%})"
    )
    print(
        f"on slopes (grade, side slope within +-{np.degrees(SLOPE_MAX_RAD):g} deg, acceleration "
        f"within +-{ACCELERATION_MAX_M_S2:g} m/s^2): solve_turn {solve_slope * 1e6:.1f} us = "
        f"{solve_slope / solve:.3f} x level; 10,000-case batch {batch_slope:.3f} s = "
        f"{batch_slope / batch_t:.3f} x level; mean fixed-point evaluations {evals_slope:.2f} "
        f"(level {evals:.2f})"
    )
    print(f"worst relative error, default vs fine grid: {worst:.3%}  [{where}]")


if __name__ == "__main__":
    main()
