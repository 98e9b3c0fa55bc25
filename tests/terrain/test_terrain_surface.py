"""The Terrain queries: closed-form planes, the §9 inclination conventions against an
independent rotation, interpolation exactness, finite differences, the scalar and array
paths, the egocentric grid and validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracked_env import load_soil
from tracked_env.physics.kinematics import ARRAY
from tracked_env.terrain import Terrain, inclination_from_gradient

SAND = load_soil("kar-dry-sand")
CLAY = load_soil("lean-clay-32")


def grid_terrain(fn, nx=41, ny=31, cell=0.5, origin=(-3.0, 2.0), soil=None):
    xs = origin[0] + cell * np.arange(nx)
    ys = origin[1] + cell * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    soil = np.zeros((ny, nx), dtype=int) if soil is None else soil
    return Terrain(fn(gx, gy), soil, (SAND, CLAY), cell, origin)


def plane(a, b, c=1.5):
    return grid_terrain(lambda x, y: a * x + b * y + c)


def random_points(terrain, rng, n=200):
    x_min, x_max, y_min, y_max = terrain.extent_m
    return rng.uniform(x_min, x_max, n), rng.uniform(y_min, y_max, n)


# ---- inclination -----------------------------------------------------------------------------
@pytest.mark.parametrize("slope", [0.1, 0.5, 1.2])
def test_plane_tilted_along_x(slope):
    terrain = plane(slope, 0.0)
    up = math.atan(slope)
    # heading +x: straight uphill, no side slope; -x: straight downhill
    assert terrain.inclination(1.0, 5.0, 0.0) == pytest.approx((up, 0.0), abs=1e-12)
    assert terrain.inclination(1.0, 5.0, math.pi) == pytest.approx((-up, 0.0), abs=1e-12)
    # heading +y: the left side points to -x, the lower side: beta < 0; heading -y: beta > 0
    assert terrain.inclination(1.0, 5.0, math.pi / 2) == pytest.approx((0.0, -up), abs=1e-12)
    assert terrain.inclination(1.0, 5.0, -math.pi / 2) == pytest.approx((0.0, up), abs=1e-12)


def test_plane_at_45_degrees():
    s = 0.8
    theta, beta = plane(s, 0.0).inclination(2.0, 6.0, math.pi / 4)
    assert math.tan(theta) == pytest.approx(s / math.sqrt(2), rel=1e-12)
    # roll after pitch: sin(beta) = (g.n) / sqrt(1 + |g|^2), g.n = -s / sqrt(2)
    assert math.sin(beta) == pytest.approx(-s / math.sqrt(2) / math.sqrt(1 + s * s), rel=1e-12)
    # the steepest grade at any heading is the slope itself, as is the largest side slope
    headings = np.linspace(-math.pi, math.pi, 721)
    grades, sides = inclination_from_gradient(s, 0.0, headings, xp=ARRAY)
    assert grades.max() == pytest.approx(math.atan(s), rel=1e-6)
    assert sides.max() == pytest.approx(math.atan(s), rel=1e-6)


def test_inclination_matches_the_yaw_pitch_roll_rotation():
    """Body axes from intrinsic yaw psi, pitch -theta (nose up) about y, roll beta about x:
    the body z axis must be the surface normal, the body x axis tangent to it, and gravity in
    the body frame (sin theta, cos theta sin beta, cos theta cos beta) as docs/model.md §9."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        g = rng.normal(0, 0.8, 2)
        psi = rng.uniform(-math.pi, math.pi)
        theta, beta = inclination_from_gradient(g[0], g[1], psi)
        rot = Rotation.from_euler("ZYX", [psi, -theta, beta]).as_matrix()
        normal = np.array([-g[0], -g[1], 1.0]) / math.sqrt(1 + g @ g)
        np.testing.assert_allclose(rot[:, 2], normal, atol=1e-12)
        assert rot[:2, 0] @ [math.cos(psi), math.sin(psi)] > 0  # forward along the heading
        up_in_body = rot.T @ [0.0, 0.0, 1.0]
        np.testing.assert_allclose(
            up_in_body,
            [math.sin(theta), math.cos(theta) * math.sin(beta), math.cos(theta) * math.cos(beta)],
            atol=1e-12,
        )


def test_reversing_flips_grade_and_side_slope():
    terrain = grid_terrain(lambda x, y: np.sin(x / 3) * np.cos(y / 4) + 0.05 * x * y)
    rng = np.random.default_rng(0)
    x, y = random_points(terrain, rng)
    psi = rng.uniform(-math.pi, math.pi, x.shape)
    theta, beta = terrain.inclination(x, y, psi)
    theta_r, beta_r = terrain.inclination(x, y, psi + math.pi)
    np.testing.assert_allclose(theta_r, -theta, atol=1e-12)
    np.testing.assert_allclose(beta_r, -beta, atol=1e-12)


def test_mirror_image_flips_the_side_slope_only():
    """Mirroring the map in y (y -> -y) and the heading (psi -> -psi) keeps the grade and
    turns left into right."""

    def fn(x, y):
        return np.sin(x / 3) * np.cos(y / 4) + 0.07 * x * y + 0.2 * y

    cell, ny = 0.5, 31
    terrain = grid_terrain(fn, ny=ny, cell=cell, origin=(-3.0, 0.0))
    mirror = Terrain(
        terrain.heights_m[::-1], terrain.soil_index, terrain.palette, cell, (-3.0, -(ny - 1) * cell)
    )
    rng = np.random.default_rng(1)
    x, y = random_points(terrain, rng)
    psi = rng.uniform(-math.pi, math.pi, x.shape)
    theta, beta = terrain.inclination(x, y, psi)
    theta_m, beta_m = mirror.inclination(x, -y, -psi)
    np.testing.assert_allclose(theta_m, theta, atol=1e-12)
    np.testing.assert_allclose(beta_m, -beta, atol=1e-12)


# ---- interpolation -------------------------------------------------------------------------
def test_bilinear_height_and_gradient_are_exact_on_planes():
    a, b, c = 0.3, -0.7, 2.0
    terrain = plane(a, b, c)
    x, y = random_points(terrain, np.random.default_rng(2))
    np.testing.assert_allclose(terrain.height(x, y), a * x + b * y + c, atol=1e-12)
    gx, gy = terrain.gradient(x, y)
    np.testing.assert_allclose(gx, a, atol=1e-12)
    np.testing.assert_allclose(gy, b, atol=1e-12)
    # at the map's corners too (the edge differences are exact on planes)
    x_min, x_max, y_min, y_max = terrain.extent_m
    assert terrain.height(x_max, y_max) == pytest.approx(a * x_max + b * y_max + c, abs=1e-12)
    assert terrain.gradient(x_min, y_max) == pytest.approx((a, b), abs=1e-12)


def test_gradient_is_exact_on_quadratics_and_matches_the_heights_at_cell_centres():
    def fn(x, y):
        return 0.05 * x * x - 0.03 * x * y + 0.08 * y * y + 0.4 * x

    terrain = grid_terrain(fn)
    x, y = random_points(terrain, np.random.default_rng(4))
    gx, gy = terrain.gradient(x, y)
    np.testing.assert_allclose(gx, 0.1 * x - 0.03 * y + 0.4, atol=1e-12)
    np.testing.assert_allclose(gy, -0.03 * x + 0.16 * y, atol=1e-12)
    # a cell-centre finite difference of the bilinear height is the gradient there, exactly
    cell, (x0, y0) = terrain.cell_size_m, terrain.origin_m
    cx, cy = x0 + cell * (np.arange(5, 30) + 0.5), y0 + cell * (np.arange(3, 28) + 0.5)
    h = 1e-4
    fd_x = (terrain.height(cx + h, cy) - terrain.height(cx - h, cy)) / (2 * h)
    fd_y = (terrain.height(cx, cy + h) - terrain.height(cx, cy - h)) / (2 * h)
    gx, gy = terrain.gradient(cx, cy)
    np.testing.assert_allclose(fd_x, gx, atol=1e-8)
    np.testing.assert_allclose(fd_y, gy, atol=1e-8)


def test_gradient_agrees_with_finite_differences_on_a_smooth_field():
    """Away from the cell centres the bilinear height's slope differs from the continuous
    gradient by at most cell * max|h''| / 2; both converge to the true gradient."""

    def fn(x, y):
        return 2.0 * np.sin(x / 4) * np.cos(y / 5)

    curvature = 2.0 / 16  # max |h_xx| (and larger than |h_xy|, |h_yy|)
    for cell in (0.5, 0.25):
        terrain = grid_terrain(fn, nx=int(20 / cell) + 1, ny=int(15 / cell) + 1, cell=cell)
        x, y = random_points(terrain, np.random.default_rng(5))
        h = 1e-5
        fd_x = (terrain.height(x + h, y) - terrain.height(x - h, y)) / (2 * h)
        fd_y = (terrain.height(x, y + h) - terrain.height(x, y - h)) / (2 * h)
        gx, gy = terrain.gradient(x, y)
        assert np.abs(fd_x - gx).max() <= cell * curvature
        assert np.abs(fd_y - gy).max() <= cell * curvature
        true_x = 0.5 * np.cos(x / 4) * np.cos(y / 5)
        assert np.abs(gx - true_x).max() <= cell * cell * 0.05  # second order


def test_scalar_and_array_queries_agree():
    terrain = grid_terrain(
        lambda x, y: np.sin(x / 3) + 0.1 * x * y, soil=np.random.default_rng(0).integers(0, 2, (31, 41))
    )
    rng = np.random.default_rng(6)
    x, y = random_points(terrain, rng, 50)
    psi = rng.uniform(-4, 4, x.shape)
    heights, (gx, gy) = terrain.height(x, y), terrain.gradient(x, y)
    theta, beta = terrain.inclination(x, y, psi)
    soil = terrain.soil_at(x, y)
    for k in range(x.size):
        args = (float(x[k]), float(y[k]))
        assert terrain.height(*args) == pytest.approx(heights[k], abs=1e-13)
        assert terrain.gradient(*args) == pytest.approx((gx[k], gy[k]), abs=1e-13)
        assert terrain.inclination(*args, float(psi[k])) == pytest.approx((theta[k], beta[k]), abs=1e-13)
        assert terrain.soil_at(*args) == soil[k]
        contact = terrain.under(*args, float(psi[k]))
        assert (contact.height_m, contact.grade_rad, contact.side_slope_rad) == pytest.approx(
            (heights[k], theta[k], beta[k]), abs=1e-13
        )
        assert contact.soil is terrain.palette[soil[k]] and contact.soil_index == soil[k]


def test_soil_is_the_nearest_node_and_outside_raises():
    soil = np.zeros((31, 41), dtype=int)
    soil[10, 20] = 1
    terrain = grid_terrain(lambda x, y: 0 * x, soil=soil)
    x0, y0 = terrain.origin_m
    centre = (x0 + 20 * 0.5, y0 + 10 * 0.5)
    assert terrain.soil_at(*centre) == 1
    assert terrain.soil_at(centre[0] + 0.24, centre[1] - 0.24) == 1
    assert terrain.soil_at(centre[0] + 0.26, centre[1]) == 0
    assert terrain.under(*centre, 0.0).soil.name == "lean-clay-32"
    x_min, x_max, y_min, y_max = terrain.extent_m
    assert terrain.inside(x_max, y_min) and not terrain.inside(x_max + 1e-9, y_min)
    np.testing.assert_array_equal(terrain.inside([x_min, x_min - 1], [y_max, y_max]), [True, False])
    with pytest.raises(ValueError, match=r"outside the map: x must be in \[-3, 17\]"):
        terrain.height(x_max + 0.1, 5.0)
    with pytest.raises(ValueError, match="outside the map"):
        terrain.inclination(np.array([0.0, 0.0]), np.array([5.0, y_max + 1]), 0.0)


# ---- egocentric grid -----------------------------------------------------------------------
def test_egocentric_grid_of_a_plane():
    a, b = 0.2, -0.35
    terrain = plane(a, b)
    x, y, psi = 7.0, 9.0, 0.7
    view = terrain.egocentric_grid(x, y, psi, radius_m=3.0, resolution_m=0.5)
    np.testing.assert_allclose(view.forward_m, np.arange(-6, 7) * 0.5)
    np.testing.assert_allclose(view.left_m, view.forward_m)
    assert view.inside.all() and (view.soil_index == 0).all()
    along = a * math.cos(psi) + b * math.sin(psi)  # g.e
    left = -a * math.sin(psi) + b * math.cos(psi)  # g.n
    expected = view.forward_m[:, None] * along + view.left_m[None, :] * left
    np.testing.assert_allclose(view.relative_height_m, expected, atol=1e-12)
    assert view.relative_height_m[6, 6] == 0.0


def test_egocentric_grid_flags_points_off_the_map():
    soil = np.ones((31, 41), dtype=int)
    terrain = grid_terrain(lambda x, y: 0.1 * x, soil=soil)
    x_min, _, y_min, _ = terrain.extent_m
    view = terrain.egocentric_grid(x_min + 0.2, y_min + 5.0, 0.0, radius_m=1.0, resolution_m=0.5)
    behind = view.forward_m < -0.2  # heading +x: behind is x < x_min
    assert not view.inside[behind].any() and view.inside[~behind].all()
    assert (view.soil_index[behind] == -1).all() and (view.soil_index[~behind] == 1).all()
    assert (view.relative_height_m[behind] == 0.0).all()
    with pytest.raises(ValueError, match=r"resolution_m \[m\] must be in \(0, 1\]"):
        terrain.egocentric_grid(0.0, 5.0, 0.0, radius_m=1.0, resolution_m=2.0)


def test_egocentric_grid_is_the_point_queries():
    """Each grid point is the array query at its world position (heights relative to the
    one under the CG, bit for bit), also across the map's edge."""
    rng = np.random.default_rng(8)
    soil = rng.integers(0, 2, (31, 41))
    terrain = grid_terrain(lambda x, y: np.sin(x) * np.cos(0.7 * y) + 0.1 * x, soil=soil)
    x_min, x_max, y_min, y_max = terrain.extent_m
    for x, y, psi in [(1.0, 5.0, 0.3), (x_min + 0.3, y_max - 0.2, 2.5), (x_max, y_min, -1.0)]:
        view = terrain.egocentric_grid(x, y, psi, radius_m=2.0, resolution_m=0.4)
        f, left = view.forward_m[:, None], view.left_m[None, :]
        px = x + f * math.cos(psi) - left * math.sin(psi)
        py = y + f * math.sin(psi) + left * math.cos(psi)
        inside = terrain.inside(px, py)
        np.testing.assert_array_equal(view.inside, inside)
        assert 0 < inside.sum() and (inside.sum() < inside.size) == (x != 1.0)
        assert np.array_equal(
            view.relative_height_m[inside], terrain.height(px[inside], py[inside]) - terrain.height(x, y)
        )
        assert np.array_equal(view.soil_index[inside], terrain.soil_at(px[inside], py[inside]))


def test_the_map_corners_are_on_it():
    terrain = grid_terrain(lambda x, y: 0.3 * x - 0.2 * y)
    x_min, x_max, y_min, y_max = terrain.extent_m
    for x, y in [(x_min, y_min), (x_max, y_min), (x_min, y_max), (x_max, y_max)]:
        assert terrain.inside(x, y)
        assert terrain.height(x, y) == pytest.approx(0.3 * x - 0.2 * y, abs=1e-12)
        assert terrain.under(x, y, 0.0).height_m == terrain.height(x, y)
    with pytest.raises(ValueError, match="outside the map"):
        terrain.under(math.nan, y_min, 0.0)


# ---- validation ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "change, message",
    [
        ({"heights_m": np.full((3, 4), np.nan)}, r"heights_m \[m\] must be finite.*row 0, column 0"),
        ({"heights_m": np.zeros((1, 4)), "soil_index": np.zeros((1, 4), int)}, r"at least 2 x 2"),
        ({"soil_index": np.zeros((4, 3), int)}, r"soil_index \[-\] must have the shape of heights_m"),
        ({"soil_index": np.full((3, 4), 2)}, r"soil_index \[-\] must be in \[0, 1\].*got 2"),
        ({"soil_index": np.full((3, 4), -1)}, r"soil_index \[-\] must be in \[0, 1\]"),
        ({"soil_index": np.zeros((3, 4))}, r"soil_index \[-\] must hold integers"),
        ({"cell_size_m": 0.0}, r"cell_size_m \[m\] must be in \(0, 10000\)"),
        ({"cell_size_m": float("nan")}, r"cell_size_m \[m\]"),
        ({"origin_m": (0.0, float("inf"))}, r"origin_m \[m\] must be a pair"),
        ({"palette": ()}, r"palette must be a non-empty tuple of Soil"),
        ({"palette": ("kar-dry-sand",)}, r"palette must be a non-empty tuple of Soil"),
    ],
)
def test_bad_terrain_is_refused(change, message):
    args = {
        "heights_m": np.zeros((3, 4)),
        "soil_index": np.zeros((3, 4), int),
        "palette": (SAND, CLAY),
        "cell_size_m": 1.0,
        "origin_m": (0.0, 0.0),
    }
    with pytest.raises(ValueError, match=message):
        Terrain(**{**args, **change})


def test_terrain_arrays_are_read_only_copies():
    heights = np.zeros((3, 4))
    terrain = Terrain(heights, np.zeros((3, 4), int), (SAND,), 1.0)
    heights[0, 0] = 5.0
    assert terrain.heights_m[0, 0] == 0.0
    with pytest.raises(ValueError):
        terrain.heights_m[0, 0] = 1.0
