"""Prior maps and the perceived terrain (tracked_env/terrain/prior.py): reductions with
closed forms (a plane's block mean is the plane, a constant stays constant, one soil stays
that soil, a half-plane's majority class and the tie rule), the prior's grid, and
``perceived_terrain``'s disk, seam blend and errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tracked_env import load_soil
from tracked_env.terrain import Terrain, perceived_terrain, prior_map, prior_on_grid

SAND, LOAM, CLAY = load_soil("kar-dry-sand"), load_soil("ehlert-sandy-loam"), load_soil("lean-clay-22")
PALETTE = (SAND, LOAM, CLAY)
SIZE_M = 120


def field_terrain(heights=None, soil=None, size=SIZE_M, cell=1.0, origin=(0.0, 0.0)):
    n = int(round(size / cell)) + 1
    xs = origin[0] + cell * np.arange(n)
    gx, gy = np.meshgrid(xs, origin[1] + cell * np.arange(n))
    h = np.zeros(gx.shape) if heights is None else heights(gx, gy)
    s = np.zeros(gx.shape, int) if soil is None else soil(gx, gy)
    return Terrain(h, s, PALETTE, cell, origin)


def nodes_of(terrain):
    x0, y0 = terrain.origin_m
    ny, nx = terrain.shape
    return np.meshgrid(x0 + terrain.cell_size_m * np.arange(nx), y0 + terrain.cell_size_m * np.arange(ny))


def plane(x, y):
    return 0.1 * x - 0.05 * y + 2.0


# ---- prior_map -------------------------------------------------------------------------------
def test_prior_of_120_m_at_6_m_has_21_by_21_nodes_over_the_same_extent():
    terrain = field_terrain(origin=(-4.0, 7.0))
    prior = prior_map(terrain, 6.0)
    assert prior.shape == (21, 21) and prior.cell_size_m == 6.0
    assert prior.extent_m == terrain.extent_m == (-4.0, 116.0, 7.0, 127.0)
    assert prior.palette == PALETTE
    # a cell that does not divide the extent: the nodes that cover it (0, 7, ..., 126 m from it)
    uneven = prior_map(terrain, 7.0)
    assert uneven.shape == (19, 19) and uneven.extent_m == (-4.0, 122.0, 7.0, 133.0)


def test_a_planes_prior_heights_are_the_plane_at_interior_nodes():
    """The mean over a square centred on the node of a plane is the plane there (the
    nodes whose 7 x 7 window lies on the map: every node but the edge ones)."""
    terrain = field_terrain(plane)
    prior = prior_map(terrain, 6.0)
    px, py = nodes_of(prior)
    np.testing.assert_allclose(prior.heights_m[1:-1, 1:-1], plane(px, py)[1:-1, 1:-1], rtol=0, atol=1e-12)
    # at the map's edge the repeated edge values pull the mean inwards: corner (0, 0) means
    # heights over x, y in [0, 3] with x = 0 and y = 0 counted 4 times of 7 = 0.1 * 6/7 - 0.05 * 6/7 + 2
    assert prior.heights_m[0, 0] == pytest.approx(2.0 + 0.05 * 6 / 7, abs=1e-12)


def test_the_prior_at_the_terrains_own_cell_is_the_terrain():
    rng = np.random.default_rng(3)
    terrain = field_terrain(lambda x, y: rng.normal(size=x.shape), lambda x, y: rng.integers(0, 3, x.shape))
    prior = prior_map(terrain, 1.0)
    assert np.array_equal(prior.heights_m, terrain.heights_m)
    assert np.array_equal(prior.soil_index, terrain.soil_index)


def test_a_constant_field_and_a_single_soil_stay_as_they_are():
    terrain = field_terrain(lambda x, y: np.full(x.shape, 3.25), lambda x, y: np.full(x.shape, 2))
    for cell_m in (6.0, 7.5, 40.0):
        prior = prior_map(terrain, cell_m)
        assert np.all(prior.heights_m == 3.25) and np.all(prior.soil_index == 2)


def test_a_half_plane_map_gives_each_side_its_soil_and_the_boundary_node_its_majority():
    """Loam (1) at x <= 62 m, sand (0) beyond: the prior node at x = 60 m counts columns
    57..63 m, 6 of loam and 1 of sand (loam); the node at x = 66 m columns 63..69 m, all sand."""
    terrain = field_terrain(soil=lambda x, y: np.where(x <= 62.0, 1, 0))
    prior = prior_map(terrain, 6.0)
    px, _ = nodes_of(prior)
    expected = np.where(px <= 60.0, 1, 0)
    assert np.array_equal(prior.soil_index, expected)
    # loam wherever at least 4 of the 7 columns are: loam at x <= 60 m, columns 57..60 (4)
    # loam and 61..63 (3) sand at the node x = 60 m: still loam
    shifted = prior_map(field_terrain(soil=lambda x, y: np.where(x <= 60.0, 1, 0)), 6.0)
    assert np.array_equal(shifted.soil_index, expected)
    # x <= 59 m: 3 loam, 4 sand: sand
    fewer = prior_map(field_terrain(soil=lambda x, y: np.where(x <= 59.0, 1, 0)), 6.0)
    assert np.array_equal(fewer.soil_index, np.where(px <= 54.0, 1, 0))


@pytest.mark.parametrize("low, high", [(0, 1), (1, 0)])
def test_a_tie_takes_the_lower_palette_index(low, high):
    """Columns x < 60 m one soil, x > 60 m another, x = 60 m clay (2): the prior node at
    x = 60 m counts 21 nodes of each of the first two (and 7 of clay), a tie: the lower
    index (0), whichever side it lies on."""
    terrain = field_terrain(soil=lambda x, y: np.where(x < 60.0, low, np.where(x > 60.0, high, 2)))
    prior = prior_map(terrain, 6.0)
    assert np.all(prior.soil_index[:, 10] == 0)
    assert np.all(prior.soil_index[:, 9] == low) and np.all(prior.soil_index[:, 11] == high)


@pytest.mark.parametrize("cell_m", [0.5, 0.0, -6.0, math.nan, math.inf])
def test_a_cell_below_the_terrains_or_not_finite_is_refused(cell_m):
    with pytest.raises(ValueError, match="cell_m"):
        prior_map(field_terrain(), cell_m)


# ---- prior_on_grid and perceived_terrain -----------------------------------------------------
def test_prior_on_grid_is_the_prior_sampled_at_the_fine_nodes():
    terrain = field_terrain(plane, lambda x, y: np.where(x <= 62.0, 1, 0))
    prior = prior_map(terrain, 6.0)
    base = prior_on_grid(terrain, prior)
    assert base.shape == terrain.shape and base.palette == PALETTE
    gx, gy = nodes_of(terrain)
    inner = (gx >= 6) & (gx <= 114) & (gy >= 6) & (gy <= 114)  # between interior prior nodes
    np.testing.assert_allclose(base.heights_m[inner], plane(gx, gy)[inner], rtol=0, atol=1e-12)
    # soil of the nearest prior node: loam up to x = 63 m (nearest node 60 m), sand beyond
    assert np.array_equal(base.soil_index[0], np.where(gx[0] < 63.0, 1, 0))
    other = Terrain(prior.heights_m, prior.soil_index, (SAND, LOAM, CLAY, SAND.replace(name="x")), 6.0)
    with pytest.raises(ValueError, match="palette"):
        prior_on_grid(terrain, other)


@pytest.fixture(scope="module")
def bumpy():
    """A terrain whose true heights and soils differ from its 6 m prior almost everywhere."""
    rng = np.random.default_rng(7)
    terrain = field_terrain(
        lambda x, y: np.sin(x / 3.0) * np.cos(y / 4.0) * 2.0 + 0.05 * x,
        lambda x, y: rng.integers(0, 3, x.shape),
    )
    return terrain, prior_on_grid(terrain, prior_map(terrain, 6.0))


def test_a_huge_radius_without_blend_is_the_true_terrain(bumpy):
    terrain, base = bumpy
    seen = perceived_terrain(terrain, base, 60.0, 60.0, radius_m=500.0, blend_m=0.0)
    assert np.array_equal(seen.heights_m, terrain.heights_m)
    assert np.array_equal(seen.soil_index, terrain.soil_index)
    assert (seen.cell_size_m, seen.origin_m, seen.palette) == (1.0, (0.0, 0.0), PALETTE)


def test_a_tiny_radius_is_the_prior_away_from_the_disk(bumpy):
    terrain, base = bumpy
    x, y, radius = 40.2, 71.7, 0.5
    seen = perceived_terrain(terrain, base, x, y, radius_m=radius, blend_m=0.2)
    gx, gy = nodes_of(terrain)
    away = np.hypot(gx - x, gy - y) > radius
    assert away.sum() == away.size - 1  # one node, (40, 72) m, lies within 0.5 m
    assert np.array_equal(seen.heights_m[away], base.heights_m[away])
    assert np.array_equal(seen.soil_index[away], base.soil_index[away])
    assert seen.soil_index[72, 40] == terrain.soil_index[72, 40]


def test_the_seam_blends_heights_linearly_and_keeps_the_true_soil(bumpy):
    """radius 10 m, blend 2 m: nodes within 8 m true, 9 m from the centre the mean of true
    and prior, 9.5 m a quarter true, beyond 10 m the prior; the soil is true up to 10 m."""
    terrain, base = bumpy
    x, y = 50.0, 60.0
    seen = perceived_terrain(terrain, base, x, y, radius_m=10.0, blend_m=2.0)
    true_h, prior_h = terrain.heights_m, base.heights_m
    assert not np.isclose(true_h[60, 59], prior_h[60, 59])  # the test distinguishes them
    for (j, i), w in {
        (60, 42): 1.0,
        (60, 59): 0.5,
        (51, 50): 0.5,
        (60, 40): 0.0,
        (60, 39): 0.0,
        (66, 58): 0.0,
    }.items():  # r = 8, 9, 9, 10, 11 and 10 m
        r = math.hypot(i - x, j - y)
        assert seen.heights_m[j, i] == pytest.approx(w * true_h[j, i] + (1 - w) * prior_h[j, i], abs=1e-12), r
        assert seen.soil_index[j, i] == (terrain if r <= 10.0 else base).soil_index[j, i]
    # r = 9.5 m lies between nodes: a node at r in (8, 10) weighs the truth (10 - r) / 2
    j, i = 60 + 3, 50 + 9  # r = sqrt(90) = 9.487 m
    w = (10.0 - math.hypot(9, 3)) / 2.0
    assert seen.heights_m[j, i] == pytest.approx(w * true_h[j, i] + (1 - w) * prior_h[j, i], abs=1e-12)


def test_perceived_terrain_errors_name_the_parameter(bumpy):
    terrain, base = bumpy
    with pytest.raises(ValueError, match=r"blend_m \[m\] must be in \[0, radius_m = 10\]"):
        perceived_terrain(terrain, base, 60.0, 60.0, radius_m=10.0, blend_m=12.0)
    with pytest.raises(ValueError, match="blend_m"):
        perceived_terrain(terrain, base, 60.0, 60.0, radius_m=10.0, blend_m=-1.0)
    with pytest.raises(ValueError, match="radius_m"):
        perceived_terrain(terrain, base, 60.0, 60.0, radius_m=0.0, blend_m=0.0)
    small = field_terrain(size=60)
    with pytest.raises(ValueError, match="base must lie on the terrain's grid.*prior_on_grid"):
        perceived_terrain(terrain, prior_on_grid(small, prior_map(small, 6.0)), 30.0, 30.0, 10.0)
    moved = field_terrain(origin=(1.0, 0.0))
    with pytest.raises(ValueError, match="base must lie on the terrain's grid"):
        perceived_terrain(terrain, prior_on_grid(moved, prior_map(moved, 6.0)), 30.0, 30.0, 10.0)
