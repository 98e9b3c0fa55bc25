"""The generator's, the terrain's and the segment model's compiled / shortcut paths give bit
for bit what the plain formulas they replace give: the soil patches' nearest seed (the k-d
tree), the smooth ReLU outside its evaluated band, the node gradient (numpy.gradient) and
its magnitude, ``Terrain.under`` and the egocentric grid (the Python queries), the default
judge (``solve_turn``) and a sub-step's motion (``steady_segment``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.special import ndtr

from tracked_env import load_soil, load_vehicle, solve_turn
from tracked_env.physics.catalogue import soil_names
from tracked_env.physics.kinematics import steady_segment
from tracked_env.terrain import Terrain, default_palette
from tracked_env.terrain.drive import SolverJudge, _move
from tracked_env.terrain.generate import (
    _RELU_LINEAR_Z,
    _RELU_ZERO_Z,
    _nearest_seed,
    _smooth_relu,
)
from tracked_env.terrain.surface import slope_magnitude

SOILS = tuple(s for s, _ in default_palette())


def kd_tree_nearest(xs, seeds):
    gx, gy = np.meshgrid(xs, xs)
    return cKDTree(seeds).query(np.column_stack([gx.ravel(), gy.ravel()]))[1].reshape(gx.shape)


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


@pytest.mark.parametrize("n, cell, count", [(121, 1.0, 23), (61, 0.5, 70), (3, 1.0, 1), (38, 0.3, 5)])
def test_nearest_seed_is_the_k_d_trees(n, cell, count):
    rng = np.random.default_rng(n + count)
    xs = np.arange(n) * cell
    for _ in range(20):
        seeds = rng.uniform(0.0, xs[-1], (count, 2))
        nearest = np.empty((n, n), np.int64)
        assert not _nearest_seed(xs, seeds, nearest)
        np.testing.assert_array_equal(nearest, kd_tree_nearest(xs, seeds))


def test_a_tie_between_two_seeds_is_reported():
    xs = np.arange(11) * 1.0
    seeds = np.array([[5.0, 3.3], [5.0, 6.7]])  # node (5, 5) is equally far from both
    assert _nearest_seed(xs, seeds, np.empty((11, 11), np.int64))
    assert not _nearest_seed(xs, seeds + [0.0, 0.1], np.empty((11, 11), np.int64))


def direct_smooth_relu(x, sigma):
    z = x / sigma
    return x * ndtr(z) + sigma * np.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)


@pytest.mark.parametrize(
    "sigma", [1.0, math.tan(math.radians(40.0)), math.tan(math.radians(20.0)), 0.01, 7.0]
)
def test_smooth_relu_is_the_formula_everywhere(sigma):
    z = np.concatenate([np.linspace(-1000.0, 1000.0, 400_001), np.linspace(-45.0, 15.0, 200_001)])
    x = z * sigma
    edges = np.array([_RELU_ZERO_Z, _RELU_LINEAR_Z]) * sigma
    x = np.concatenate(
        [
            x,
            edges,
            np.nextafter(edges, -np.inf),
            np.nextafter(edges, np.inf),
            [0.0, -0.0, 1e-300, -1e-300, 1e100, -1e100],
        ]
    )
    np.testing.assert_array_equal(bits(_smooth_relu(x, sigma)), bits(direct_smooth_relu(x, sigma)))
    assert np.isnan(_smooth_relu(np.array([np.nan]), sigma)).all()


@pytest.mark.parametrize("shape", [(121, 121), (3, 3), (7, 40), (33, 4)])
def test_node_gradient_is_numpys(shape):
    rng = np.random.default_rng(shape[0] * shape[1])
    big = rng.normal(0.0, 3.0, (shape[0] + 5, shape[1] + 7))
    for heights, cell in (
        (big[: shape[0], : shape[1]], 0.7),
        (np.ascontiguousarray(big[: shape[0], : shape[1]]), 1.0),
    ):
        gy, gx = np.gradient(heights, cell, edge_order=2)
        terrain = Terrain(heights, np.zeros(shape, np.int64), SOILS, cell)
        np.testing.assert_array_equal(bits(terrain._fields[1]), bits(gx))
        np.testing.assert_array_equal(bits(terrain._fields[2]), bits(gy))
        np.testing.assert_array_equal(bits(slope_magnitude(heights, cell)), bits(np.hypot(gx, gy)))


def test_two_node_grids_keep_first_order_differences():
    heights = np.array([[0.0, 1.0, 3.0], [2.0, 2.5, 4.0]])
    gy, gx = np.gradient(heights, 0.5, edge_order=1)
    terrain = Terrain(heights, np.zeros((2, 3), np.int64), SOILS, 0.5)
    np.testing.assert_array_equal(terrain._fields[1], gx)
    np.testing.assert_array_equal(terrain._fields[2], gy)


def random_terrain(seed, shape=(37, 45), cell=0.7, origin=(-3.0, 2.0)):
    rng = np.random.default_rng(seed)
    heights = np.cumsum(rng.normal(0.0, 0.4, shape), axis=0)
    return Terrain(heights, rng.integers(0, len(SOILS), shape), SOILS, cell, origin), rng


def test_under_is_the_python_queries():
    """``Terrain.under`` (one compiled call) is ``height``, ``inclination`` (the ``math``
    formulas) and ``soil_at`` bit for bit, at any heading."""
    terrain, rng = random_terrain(1)
    x_min, x_max, y_min, y_max = terrain.extent_m
    for k in range(3000):
        x, y = float(rng.uniform(x_min, x_max)), float(rng.uniform(y_min, y_max))
        psi = float(rng.uniform(-math.pi, math.pi) if k % 2 else rng.uniform(-50.0, 50.0))
        contact = terrain.under(x, y, psi)
        assert (contact.height_m, (contact.grade_rad, contact.side_slope_rad), contact.soil_index) == (
            terrain.height(x, y),
            terrain.inclination(x, y, psi),
            terrain.soil_at(x, y),
        )
        assert contact.soil is SOILS[contact.soil_index]
    with pytest.raises(ValueError, match="outside the map"):
        terrain.under(x_max + 1e-9, y_min, 0.0)


def test_egocentric_grid_is_the_python_point_queries():
    """The compiled egocentric grid (heading trigonometry included) is the point queries at
    x + f cos - l sin, y + f sin + l cos (``math``) bit for bit, off-map cells flagged."""
    terrain, rng = random_terrain(2)
    x_min, x_max, y_min, y_max = terrain.extent_m
    for _ in range(40):
        x, y = float(rng.uniform(x_min, x_max)), float(rng.uniform(y_min, y_max))
        psi = float(rng.uniform(-4.0, 4.0))
        grid = terrain.egocentric_grid(x, y, psi, 6.0, 1.5)
        c, s = math.cos(psi), math.sin(psi)
        for a, f in enumerate(grid.forward_m):
            for b, left in enumerate(grid.left_m):
                px, py = x + f * c - left * s, y + f * s + left * c
                inside = terrain.inside(px, py)
                assert grid.inside[a, b] == inside
                if inside:
                    assert grid.relative_height_m[a, b] == terrain.height(px, py) - terrain.height(x, y)
                    assert grid.soil_index[a, b] == terrain.soil_at(px, py)
                else:
                    assert (grid.relative_height_m[a, b], grid.soil_index[a, b]) == (0.0, -1)


def test_solver_judge_is_solve_turn():
    """``SolverJudge`` (packed parameters, one reused kernel row) returns ``solve_turn``'s
    TurnResult, every field bit for bit (repr), over the catalogue's soils, straight and
    turning both ways, on slopes, speeding up and slowing down, cold and warm; verdicts
    traversable and failing alike."""
    vehicle = load_vehicle("kar")
    judge = SolverJudge(vehicle)
    rng = np.random.default_rng(3)
    reasons = set()
    for name in soil_names():
        for soil in (load_soil(name), load_soil(name)):  # a second, equal Soil object
            for _ in range(12):
                speed = float(rng.uniform(0.3, 6.0))
                kappa = float(rng.choice([0.0, 1.0, -1.0]) * rng.uniform(0.01, 0.5))
                grade, side = (float(v) for v in rng.uniform(-0.5, 0.5, 2))
                accel = float(rng.uniform(-3.0, 3.0))
                guess = None if rng.random() < 0.5 else float(rng.uniform(0.05, 1.0))
                got = judge(soil, 0, speed, kappa, grade, side, accel, mu_guess=guess)
                if kappa == 0.0:
                    want = solve_turn(
                        vehicle, soil, speed, math.inf, grade=grade, side_slope=side, acceleration=accel
                    )
                else:
                    want = solve_turn(
                        vehicle,
                        soil,
                        speed,
                        1.0 / abs(kappa),
                        turn="left" if kappa > 0.0 else "right",
                        grade=grade,
                        side_slope=side,
                        acceleration=accel,
                        mu_guess=guess,
                    )
                assert repr(got) == repr(want)
                reasons.add(got.reason)
    assert None in reasons and len(reasons) >= 3


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((2000.0, 0.1, 0.0, 0.0, 0.0), {}, "speed"),
        ((2.0, 0.1, math.nan, 0.0, 0.0), {}, "grade"),
        ((2.0, 0.1, 0.0, 2.0, 0.0), {}, "side_slope"),
        ((2.0, 0.1, 0.0, 0.0, math.inf), {}, "acceleration"),
        ((2.0, 0.1, 0.0, 0.0, 0.0), {"mu_guess": -1.0}, "mu_guess"),
        ((2.0, 0.1, 0.0, 0.0, 0.0), {"mu_guess": math.nan}, "mu_guess"),
    ],
)
def test_solver_judge_refuses_what_solve_turn_refuses(args, kwargs, match):
    judge = SolverJudge(load_vehicle("kar"))
    with pytest.raises(ValueError, match=match):
        judge(load_soil("kar-dry-sand"), 0, *args, **kwargs)
    with pytest.raises(ValueError, match="soil must be a Soil"):
        judge("kar-dry-sand", 0, 2.0, 0.1, 0.0, 0.0, 0.0)
    # an int speed is solve_turn's business, with the same answer
    soil = load_soil("kar-dry-sand")
    assert repr(judge(soil, 0, 2, 0.0, 0.0, 0.0, 0.0)) == repr(
        solve_turn(load_vehicle("kar"), soil, 2, math.inf)
    )


def test_substep_motion_is_steady_segment():
    """A sub-step's compiled motion is ``steady_segment`` (Python floats) bit for bit,
    straight and turning both ways, the heading wrapped."""
    rng = np.random.default_rng(4)
    for k in range(3000):
        x, y = (float(v) for v in rng.uniform(-100.0, 100.0, 2))
        psi = float(rng.uniform(-math.pi, math.pi))
        speed, h = float(rng.uniform(0.1, 5.0)), float(rng.uniform(0.05, 1.0))
        radius = math.inf if k % 3 == 0 else float(rng.uniform(1.5, 50.0))
        s0, sigma = float(rng.uniform(-0.5, 0.5)), float(rng.choice([1.0, -1.0]))
        gx, gy = (float(v) for v in rng.uniform(-100.0, 100.0, 2))
        end, centre, angle, closest = steady_segment(x, y, psi, speed, radius, s0, sigma, h, gx, gy)
        assert _move(x, y, psi, speed, radius, s0, sigma, h, gx, gy) == (*end, *centre, angle, closest)


class PythonLoopJudge(SolverJudge):
    """A ``SolverJudge`` that ``drive_segment`` does not recognise: its Python sub-step loop."""


def _exact(value):
    """``value`` with every float replaced by its hex form (so -0.0 differs from 0.0)."""
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, tuple):
        return tuple(_exact(v) for v in value)
    return value


def _segment_record(seg):
    """Every number of a segment, its sub-steps' verdicts included, exactly."""
    subs = tuple(
        (
            s.pose,
            s.speed_m_s,
            s.acceleration_m_s2,
            s.grade_rad,
            s.side_slope_rad,
            s.soil_index,
            tuple(sorted(vars(s.verdict).items())),
            s.duration_s,
            s.centre,
            s.angle_rad,
        )
        for s in seg.substeps
    )
    return _exact(
        (subs, seg.failed, seg.reason, seg.final_pose, seg.final_speed_m_s, seg.closest_m, seg.left_map)
    )


@pytest.mark.parametrize("warm", [False, True])
def test_compiled_segment_loop_is_the_python_loop(warm):
    """``drive_segment`` with a ``SolverJudge`` runs its compiled loop (``_drive_loop``):
    over 400 random segments on generated terrain (turns both ways, straight runs, ramps,
    failures, segments leaving the map, with and without a goal, cold and warm-started)
    every sub-step, verdict and end is the Python loop's, bit for bit."""
    from tracked_env.terrain import TerrainConfig, generate_terrain
    from tracked_env.terrain.drive import SubStepTable, drive_segment

    vehicle = load_vehicle("kar")
    rng = np.random.default_rng(11)
    ends = {"failed": 0, "left_map": 0, "driven": 0}
    for t in range(8):
        terrain = generate_terrain(
            np.random.default_rng(100 + t), TerrainConfig(), (20.0, 20.0), (100.0, 100.0)
        )
        x_min, x_max, y_min, y_max = terrain.extent_m
        fast, slow = SolverJudge(vehicle), PythonLoopJudge(vehicle)
        for _ in range(50):
            pose = (
                float(rng.uniform(x_min, x_max)),
                float(rng.uniform(y_min, y_max)),
                float(rng.uniform(-math.pi, math.pi)),
            )
            v0, v1 = (float(v) for v in rng.uniform(0.3, 6.0, 2))
            kappa = float(rng.choice([0.0, 1.0]) * rng.uniform(-1 / 3.0, 1 / 3.0))
            goal = (
                None
                if rng.uniform() < 0.3
                else (float(rng.uniform(x_min, x_max)), float(rng.uniform(y_min, y_max)))
            )
            dt = float(rng.choice([1.0, 4.0]))
            kwargs = dict(straight_curvature=1e-4 / 3.0, goal=goal, mu_guess=math.nan if warm else None)
            a = drive_segment(vehicle, terrain, pose, v0, v1, kappa, dt, judge=fast, **kwargs)
            b = drive_segment(vehicle, terrain, pose, v0, v1, kappa, dt, judge=slow, **kwargs)
            assert isinstance(a.substeps, SubStepTable) and isinstance(b.substeps, tuple)
            assert _segment_record(a) == _segment_record(b)
            assert a.verdict == b.verdict and a.substeps == b.substeps
            ends["failed" if a.failed else "left_map" if a.left_map else "driven"] += 1
    assert min(ends.values()) >= 10, ends  # every way a segment ends was compared
