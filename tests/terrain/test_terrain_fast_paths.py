"""The generator's and the terrain's compiled / shortcut paths give bit for bit what the
plain formulas they replace give: the soil patches' nearest seed (the k-d tree), the smooth
ReLU outside its evaluated band, the node gradient (numpy.gradient) and its magnitude."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.special import ndtr

from tracked_env.terrain import Terrain, default_palette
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
    seeds = np.array([[5.0, 3.3], [5.0, 6.7]])       # node (5, 5) is equally far from both
    assert _nearest_seed(xs, seeds, np.empty((11, 11), np.int64))
    assert not _nearest_seed(xs, seeds + [0.0, 0.1], np.empty((11, 11), np.int64))


def direct_smooth_relu(x, sigma):
    z = x / sigma
    return x * ndtr(z) + sigma * np.exp(-0.5 * z * z) / math.sqrt(2 * math.pi)


@pytest.mark.parametrize("sigma", [1.0, math.tan(math.radians(40.0)), math.tan(math.radians(20.0)), 0.01, 7.0])
def test_smooth_relu_is_the_formula_everywhere(sigma):
    z = np.concatenate([np.linspace(-1000.0, 1000.0, 400_001), np.linspace(-45.0, 15.0, 200_001)])
    x = z * sigma
    edges = np.array([_RELU_ZERO_Z, _RELU_LINEAR_Z]) * sigma
    x = np.concatenate([x, edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf),
                        [0.0, -0.0, 1e-300, -1e-300, 1e100, -1e100]])
    np.testing.assert_array_equal(bits(_smooth_relu(x, sigma)), bits(direct_smooth_relu(x, sigma)))
    assert np.isnan(_smooth_relu(np.array([np.nan]), sigma)).all()


@pytest.mark.parametrize("shape", [(121, 121), (3, 3), (7, 40), (33, 4)])
def test_node_gradient_is_numpys(shape):
    rng = np.random.default_rng(shape[0] * shape[1])
    big = rng.normal(0.0, 3.0, (shape[0] + 5, shape[1] + 7))
    for heights, cell in ((big[: shape[0], : shape[1]], 0.7), (np.ascontiguousarray(big[:shape[0], :shape[1]]), 1.0)):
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
