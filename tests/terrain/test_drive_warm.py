"""drive_segment's warm start (``mu_guess``): the same segments as the cold start to the
fixed point's tolerance, the guess chained from sub-step to sub-step, and fewer fixed-point
evaluations on the sub-steps after the first."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tracked_env import load_soil, load_vehicle
from tracked_env.terrain import Terrain
from tracked_env.terrain.drive import SolverJudge, drive_segment

VEHICLE = load_vehicle("kar")
SOILS = (load_soil("kar-dry-sand"), load_soil("sandy-loam-22"), load_soil("lean-clay-32"))
STRAIGHT = 1e-4 / 3.0


def hills():
    """Smooth hills (slopes up to ~20 deg) with three soil bands, 100 m x 100 m."""
    xs = np.arange(101.0)
    x, y = np.meshgrid(xs, xs)
    heights = 4.0 * np.sin(x / 9.0) * np.cos(y / 13.0) + 0.05 * x
    soil = (x // 20 + y // 35).astype(int) % len(SOILS)
    return Terrain(heights, soil, SOILS, 1.0, (0.0, 0.0))


def drives(rng, n):
    """n random segments: pose, speeds [m/s], curvature [1/m]."""
    for _ in range(n):
        pose = (float(rng.uniform(20, 80)), float(rng.uniform(20, 80)), float(rng.uniform(-3, 3)))
        v0, v1 = (float(v) for v in rng.uniform(0.5, 4.5, 2))
        kappa = float(rng.choice([0.0, 1.0]) * rng.uniform(-1 / 3.0, 1 / 3.0))
        yield pose, v0, v1, kappa


def test_warm_segments_are_the_cold_ones():
    terrain, rng = hills(), np.random.default_rng(4)
    evals = {"cold": 0, "warm": 0}
    compared = 0
    for pose, v0, v1, kappa in drives(rng, 120):
        cold = drive_segment(VEHICLE, terrain, pose, v0, v1, kappa, 1.0, straight_curvature=STRAIGHT)
        warm = drive_segment(
            VEHICLE, terrain, pose, v0, v1, kappa, 1.0, straight_curvature=STRAIGHT, mu_guess=math.nan
        )
        assert len(warm.substeps) == len(cold.substeps)
        assert (warm.failed, warm.reason, warm.left_map) == (cold.failed, cold.reason, cold.left_map)
        assert warm.final_pose == pytest.approx(cold.final_pose, abs=1e-5)
        for w, c in zip(warm.substeps, cold.substeps):
            assert w.verdict.reason == c.verdict.reason
            if c.verdict.mu_t:
                assert w.verdict.mu_t == pytest.approx(c.verdict.mu_t, rel=2e-5)
                compared += 1
            if c.verdict.traversable and w is not warm.substeps[0]:  # warm-started ones
                evals["cold"] += c.verdict.evaluations
                evals["warm"] += w.verdict.evaluations
    assert compared > 100
    assert evals["warm"] < evals["cold"]


def test_the_guess_is_chained():
    calls = []
    solver = SolverJudge(VEHICLE)

    def judge(*args, mu_guess=None):
        calls.append(mu_guess)
        return solver(*args, mu_guess=mu_guess)

    terrain = hills()
    seg = drive_segment(
        VEHICLE,
        terrain,
        (50.0, 50.0, 0.0),
        2.0,
        3.0,
        0.2,
        2.0,
        straight_curvature=STRAIGHT,
        judge=judge,
        mu_guess=math.nan,
    )
    mus = [s.verdict.mu_t for s in seg.substeps]
    assert len(mus) > 3 and all(mu > 0 for mu in mus)
    assert calls == [None] + mus[:-1]  # NaN: no guess, then the sub-step before's
    calls.clear()
    drive_segment(
        VEHICLE,
        terrain,
        (50.0, 50.0, 0.0),
        2.0,
        3.0,
        0.2,
        2.0,
        straight_curvature=STRAIGHT,
        judge=judge,
        mu_guess=mus[0],
    )
    assert calls[0] == mus[0]
    # straight running (no fixed point) passes the first guess on unchanged
    calls.clear()
    straight = drive_segment(
        VEHICLE,
        terrain,
        seg.final_pose,
        3.0,
        3.0,
        0.0,
        1.0,
        straight_curvature=STRAIGHT,
        judge=judge,
        mu_guess=0.4,
    )
    assert calls == [0.4] * len(straight.substeps)
    # without mu_guess the judge is called with its seven arguments (a cached table's)
    seven = []
    drive_segment(
        VEHICLE,
        terrain,
        (50.0, 50.0, 0.0),
        2.0,
        3.0,
        0.2,
        1.0,
        straight_curvature=STRAIGHT,
        judge=lambda *a: seven.append(a) or solver(*a),
    )
    assert seven and all(len(a) == 7 for a in seven)
