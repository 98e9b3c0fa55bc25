"""Procedural terrain: reproducibility, the slope rescaling, soil patches, the features
across the start-goal line (checked against the §9 straight-running limits of the reference
model) and configuration errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_model import straight_limits
from scipy.stats import norm

from tracked_env import load_soil, load_vehicle
from tracked_env.config import ConfigError
from tracked_env.terrain import (
    EDGE_ROUNDING_M,
    Feature,
    TerrainConfig,
    default_palette,
    generate_terrain,
    soft_kar_sand,
)

START, GOAL = (10.0, 60.0), (110.0, 60.0)
KAR = load_vehicle("kar")


def node_slopes(terrain):
    gy, gx = np.gradient(terrain.heights_m, terrain.cell_size_m, edge_order=2)
    return np.hypot(gx, gy)


def climb_limit_deg(soil):
    return math.degrees(straight_limits(KAR, soil)["grade_up"][0])


# ---- reproducibility ---------------------------------------------------------------------
def test_the_same_generator_state_gives_the_same_terrain():
    cfg = TerrainConfig(features=(Feature("ridge", offset_m=10.0), Feature("hollow", at=0.8)))
    a = generate_terrain(np.random.default_rng(42), cfg, START, GOAL)
    b = generate_terrain(np.random.default_rng(42), cfg, START, GOAL)
    np.testing.assert_array_equal(a.heights_m, b.heights_m)
    np.testing.assert_array_equal(a.soil_index, b.soil_index)
    assert a.palette == b.palette
    c = generate_terrain(np.random.default_rng(43), cfg, START, GOAL)
    assert not np.array_equal(a.heights_m, c.heights_m)
    # one Generator, two draws: the second terrain differs, and the state advanced alike
    rng1, rng2 = np.random.default_rng(7), np.random.default_rng(7)
    first = generate_terrain(rng1)
    generate_terrain(rng2)
    assert not np.array_equal(first.heights_m, generate_terrain(rng1).heights_m)
    assert rng1.bit_generator.state != rng2.bit_generator.state
    generate_terrain(rng2)
    assert rng1.bit_generator.state == rng2.bit_generator.state


def test_the_default_map():
    terrain = generate_terrain(np.random.default_rng(0))
    assert terrain.shape == (121, 121) and terrain.extent_m == (0.0, 120.0, 0.0, 120.0)
    assert terrain.heights_m.min() == 0.0
    assert terrain.palette == tuple(soil for soil, _ in default_palette())
    slopes = np.degrees(np.arctan(node_slopes(terrain)))
    # the limits of docs/model.md §9 are reached in places, most of the arena is drivable
    assert slopes.max() == pytest.approx(35.0)
    assert 0.01 < (slopes > 25).mean() < 0.2
    assert (slopes < 20).mean() > 0.6


# ---- hills -------------------------------------------------------------------------------
@pytest.mark.parametrize("max_slope_deg, roughness", [(10.0, 0.0), (35.0, 0.15), (50.0, 1.0)])
def test_the_steepest_slope_is_the_one_asked_for(max_slope_deg, roughness):
    cfg = TerrainConfig(size_m=80.0, max_slope_deg=max_slope_deg, roughness=roughness)
    terrain = generate_terrain(np.random.default_rng(1), cfg)
    target = math.tan(math.radians(max_slope_deg))
    assert node_slopes(terrain).max() == pytest.approx(target, rel=1e-12)
    # between the nodes the interpolated gradient is a convex blend: never steeper
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0, 80, 20000), rng.uniform(0, 80, 20000)
    assert np.hypot(*terrain.gradient(x, y)).max() <= target * (1 + 1e-12)
    # the bilinear surface's own cell slopes (finite differences) are within a few per cent
    h, cell = terrain.heights_m, terrain.cell_size_m
    dx = (h[:, 1:] - h[:, :-1]) / cell
    dy = (h[1:, :] - h[:-1, :]) / cell
    cell_slope = np.hypot((dx[1:] + dx[:-1]) / 2, (dy[:, 1:] + dy[:, :-1]) / 2)
    assert cell_slope.max() == pytest.approx(target, rel=0.05)


def test_flat_and_rough():
    flat = generate_terrain(np.random.default_rng(0), TerrainConfig(size_m=40.0, max_slope_deg=0.0))
    assert (flat.heights_m == 0).all()
    smooth, rough = (
        generate_terrain(np.random.default_rng(0), TerrainConfig(size_m=60.0, roughness=r))
        for r in (0.0, 1.0)
    )

    # roughness adds short-wavelength relief: the second differences grow relative to slope
    def curvature(t):
        return np.abs(np.diff(t.heights_m, 2, axis=1)).mean() / node_slopes(t).mean()

    assert curvature(rough) > 2 * curvature(smooth)


# ---- soil patches ------------------------------------------------------------------------
def test_patches_cover_the_palette_in_proportion_to_the_weights():
    soils = tuple(load_soil(n) for n in ("kar-dry-sand", "lean-clay-32", "snow-us", "dry-sand"))
    weights = (4.0, 2.0, 1.0, 1.0)
    cfg = TerrainConfig(
        size_m=600.0, cell_size_m=3.0, patch_size_m=12.0, max_slope_deg=10.0, palette=soils, weights=weights
    )
    terrain = generate_terrain(np.random.default_rng(5), cfg)
    assert terrain.palette == soils
    share = np.bincount(terrain.soil_index.ravel(), minlength=4) / terrain.soil_index.size
    np.testing.assert_allclose(share, np.array(weights) / 8, atol=0.04)
    # a weight-0 soil is never laid as a patch
    cfg0 = cfg.replace(weights=(1.0, 0.0, 1.0, 1.0), size_m=300.0)
    assert 1 not in generate_terrain(np.random.default_rng(5), cfg0).soil_index


def test_one_patch_per_patch_area():
    """With many equally likely soils neighbouring patches rarely share one, so the connected
    regions count the Voronoi seeds: round(area / patch_size_m^2)."""
    from scipy.ndimage import label

    kar = load_soil("kar-dry-sand")
    palette = tuple(kar.replace(name=f"sand-{k}") for k in range(60))
    for size, seeds in ((30.0, 16), (20.0, 36)):
        regions = []
        for seed in range(5):
            soil = generate_terrain(
                np.random.default_rng(seed),
                TerrainConfig(patch_size_m=size, palette=palette, max_slope_deg=5.0),
            ).soil_index
            regions.append(sum(label(soil == k, np.ones((3, 3)))[1] for k in np.unique(soil)))
        assert max(regions) <= seeds and np.mean(regions) > 0.9 * seeds


# ---- features ------------------------------------------------------------------------------
def _pair(*features, seed=3):
    """(terrain without, terrain with the features, the height change [m] at each node):
    the same Generator state draws the same hills and patches."""
    cfg = TerrainConfig(features=features)
    plain = generate_terrain(np.random.default_rng(seed), cfg.replace(features=()))
    shaped = generate_terrain(np.random.default_rng(seed), cfg, START, GOAL)
    change = shaped.heights_m - plain.heights_m
    return plain, shaped, change - change[0, 0]  # the corner: far from every feature


def _axis_distance(feat):
    xs = np.arange(121.0)
    gx, gy = np.meshgrid(xs, xs)
    return np.hypot(gx - 60, gy - np.clip(gy, 60 - feat.length_m / 2, 60 + feat.length_m / 2))


def _shown(feat, terrain, change):
    """Along the start-goal line (heading +x) every 5 cm: x [m], grade [deg], the soil of
    the nearest node, and where the feature's surface shows there (the smooth max or min
    moved the nearest node by more than it does where both surfaces meet: 0.4 x
    tan(slope) x EDGE_ROUNDING_M)."""
    x = np.arange(START[0], GOAL[0], 0.05)
    y = np.full_like(x, START[1])
    grade, _ = terrain.inclination(x, y, 0.0)
    meet = 0.4 * math.tan(math.radians(feat.slope_deg)) * EDGE_ROUNDING_M
    nearest = np.round(x).astype(int)
    return x, np.degrees(grade), terrain.soil_at(x, y), np.abs(change[int(START[1]), nearest]) > meet


def _crest(feat):
    """The rounded top's level below height_m [m]: 2 tan(slope) R(-top/2) (docs/terrain.md)."""
    a, r = feat.top_m / 2, EDGE_ROUNDING_M
    relu = -a * norm.cdf(-a / r) + r * norm.pdf(a / r)
    return feat.height_m - 2 * math.tan(math.radians(feat.slope_deg)) * relu


def test_a_ridge_only_raises_and_only_where_it_shows():
    feat = Feature("ridge")
    plain, ridged, change = _pair(feat)
    assert change.min() > -1e-9  # a smooth maximum never lowers
    # the crest is height_m above the ground at the centre
    assert change[60, 60] == pytest.approx(_crest(feat), abs=1e-3)
    # beyond where the flank falls below the lowest hill, nothing changes
    reach = (
        feat.top_m / 2
        + (feat.height_m + np.ptp(plain.heights_m)) / math.tan(math.radians(feat.slope_deg))
        + 3
    )
    assert np.abs(change[_axis_distance(feat) > reach]).max() < 1e-6
    assert (ridged.soil_index == plain.soil_index).all()  # a ridge keeps the soil
    # never steeper than the hills or the flank
    assert node_slopes(ridged).max() <= math.tan(math.radians(feat.slope_deg)) * (1 + 1e-9)


def test_the_ridge_blocks_the_line_at_every_heading():
    feat = Feature("ridge")
    for seed in range(4):
        _, terrain, change = _pair(feat, seed=seed)
        _, grade, _, shown = _shown(feat, terrain, change)
        assert grade[shown].max() == pytest.approx(feat.slope_deg, abs=0.5)  # up the front
        assert grade[shown].min() == pytest.approx(-feat.slope_deg, abs=0.5)  # down the back
    # the default flank beats Kar's climb and slide on every soil of the default palette at
    # any heading: on a plane of slope a, heading phi off the fall line, tan(grade) = tan a
    # cos phi and sin(side slope) = sin a sin phi (docs/terrain.md)
    a = math.radians(feat.slope_deg)
    for soil, _ in default_palette():
        limits = straight_limits(KAR, soil)
        up, side = limits["grade_up"][0], limits["side"][0]
        assert (math.tan(up) / math.tan(a)) ** 2 + (math.sin(side) / math.sin(a)) ** 2 < 1


def test_the_soft_hollow_is_entered_but_not_left():
    feat = Feature("hollow")
    soft_limits = straight_limits(KAR, soft_kar_sand())
    for seed in range(4):
        plain, terrain, change = _pair(feat, seed=seed)
        assert change.max() < 1e-9  # a smooth minimum never raises
        assert change[60, 60] == pytest.approx(-_crest(feat), abs=1e-3)
        x, grade, soil, shown = _shown(feat, terrain, change)
        soft = terrain.palette.index(soft_kar_sand())
        assert (soil[shown] == soft).all()
        # the wall the vehicle would have to climb out of it, along the line: the full slope
        exit_wall = grade[shown & (x > 60)].max()
        assert exit_wall < feat.slope_deg + 0.1
        assert climb_limit_deg(soft_kar_sand()) < exit_wall - 3  # no way up
        assert -math.degrees(soft_limits["grade_down"][0]) > feat.slope_deg + 5  # no skid in
        untouched = np.abs(change) < 1e-3
        assert (terrain.soil_index[untouched] == plain.soil_index[untouched]).all()


def test_the_climb_is_weak_on_the_line_and_firm_beside_it():
    feat = Feature("climb")
    plain, terrain, change = _pair(feat)
    x, grade, soil, shown = _shown(feat, terrain, change)
    soft = terrain.palette.index(soft_kar_sand())
    assert (soil[shown] == soft).all()
    assert change[60, 60] == pytest.approx(_crest(feat), abs=1e-3)
    assert grade[shown].max() == pytest.approx(feat.slope_deg, abs=0.5)
    firm = climb_limit_deg(load_soil("kar-dry-sand"))
    assert climb_limit_deg(soft_kar_sand()) < feat.slope_deg < firm
    # beyond the soil band the patches are untouched
    rows = np.abs(np.arange(121.0) - 60) > feat.soil_band_m
    assert (terrain.soil_index[rows] == plain.soil_index[rows]).all()
    assert (terrain.soil_index[~rows] == soft).sum() > 0


def test_features_follow_the_start_goal_line():
    start, goal = (20.0, 20.0), (100.0, 100.0)
    terrain = generate_terrain(
        np.random.default_rng(0),
        TerrainConfig(max_slope_deg=0.0, features=(Feature("ridge", at=0.25),)),
        start,
        goal,
    )
    crossing = (40.0, 40.0)
    assert terrain.height(*crossing) == pytest.approx(terrain.heights_m.max(), abs=1e-6)
    # the axis runs across the line, 25 m either way (length 50 m)
    for along_axis in ((30.0, 50.0), (50.0, 30.0)):
        assert terrain.height(*along_axis) == pytest.approx(terrain.heights_m.max(), abs=1e-6)
    assert terrain.height(20.0, 60.0) < terrain.heights_m.max() - 1  # beyond its end
    grade, side = terrain.inclination(*crossing, math.pi / 4)
    assert grade == pytest.approx(0.0, abs=1e-6)


def test_a_shifted_feature_still_crosses_the_line():
    feat = Feature("ridge", offset_m=16.0)
    crest = []
    for seed in range(8):
        _, terrain, change = _pair(feat, seed=seed)
        _, grade, _, shown = _shown(feat, terrain, change)
        assert grade[shown].max() > feat.slope_deg - 1
        crest.append(np.flatnonzero(change[:, 60] > _crest(feat) - 0.1).mean())
    assert np.ptp(crest) > 10  # the axis centre moves along the axis


# ---- errors ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes, message",
    [
        ({"max_slope_deg": 80.0}, r"max_slope_deg \[deg\] must be in \[0, 80\), got 80"),
        ({"cell_size_m": -1.0}, r"cell_size_m \[m\] must be in \(0, 10000\)"),
        ({"size_m": 1.0, "cell_size_m": 1.0}, r"size_m \[m\] must be at least 2 cells"),
        ({"roughness": float("nan")}, r"roughness \[-\]"),
        ({"palette": ()}, r"palette must be a non-empty tuple of Soil"),
        ({"palette": (load_soil("kar-dry-sand"),), "weights": (1.0, 2.0)}, r"one number per palette soil"),
        (
            {"palette": (load_soil("kar-dry-sand"),), "weights": (-1.0,)},
            r"weights\[0\] \[-\] must be in \[0, inf\)",
        ),
        ({"palette": (load_soil("kar-dry-sand"),), "weights": (0,)}, r"weights \[-\] must not all be 0"),
        ({"weights": (1.0,)}, r"weights \[-\] need a palette"),
        ({"features": ("ridge",)}, r"features must be a tuple of Feature"),
    ],
)
def test_bad_config_is_refused(changes, message):
    with pytest.raises(ConfigError, match=message):
        TerrainConfig(**changes)


@pytest.mark.parametrize(
    "kind, changes, message",
    [
        ("dune", {}, r"kind must be one of"),
        ("ridge", {"slope_deg": 90.0}, r"slope_deg \[deg\] must be in \(0, 80\)"),
        ("ridge", {"at": 1.5}, r"at \[-\] must be in \[0, 1\]"),
        ("hollow", {"height_m": 0.0}, r"height_m \[m\] must be in \(0, 1000\)"),
        (
            "ridge",
            {"offset_m": 17.0},
            r"offset_m \[m\] must be in \[0, length_m / 2 - footprint_m\] = \[0, 16.8",
        ),
        ("climb", {"soil": "snow-us"}, r"soil must be a Soil or None"),
    ],
)
def test_bad_feature_is_refused(kind, changes, message):
    with pytest.raises(ValueError, match=message):
        Feature(kind, **changes)


def test_features_need_a_start_and_goal_on_the_map():
    cfg = TerrainConfig(features=(Feature("ridge"),))
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"start_m and goal_m \[m\] are needed"):
        generate_terrain(rng, cfg)
    with pytest.raises(ValueError, match=r"goal_m \[m\] must be a point \(x, y\) on the map"):
        generate_terrain(rng, cfg, START, (130.0, 60.0))
    with pytest.raises(ValueError, match=r"goal_m \[m\] must differ from start_m"):
        generate_terrain(rng, cfg, START, START)
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        generate_terrain(np.random.RandomState(0), cfg, START, GOAL)


def test_config_from_a_mapping():
    cfg = TerrainConfig.from_dict(
        {
            "max_slope_deg": 28,
            "palette": [
                "kar-dry-sand",
                {
                    "name": "wet",
                    "cohesion_pa": 500.0,
                    "friction_angle_deg": 20.0,
                    "shear_deformation_modulus_m": 0.03,
                    "cone_index_pa": 100e3,
                },
            ],
            "weights": [3, 1],
            "features": [
                {"kind": "ridge", "at": 0.3},
                {"kind": "hollow", "soil": "lean-clay-32"},
                {"kind": "climb", "soil": None},
            ],
        }
    )
    assert cfg.max_slope_deg == 28.0 and cfg.weights == (3.0, 1.0)
    assert [s.name for s in cfg.palette] == ["kar-dry-sand", "wet"]
    assert cfg.features[0] == Feature("ridge", at=0.3)
    assert cfg.features[1].soil == load_soil("lean-clay-32") and cfg.features[2].soil is None
    for data, message in [
        ({"max_slope_deg": 95}, r"terrain: max_slope_deg \[deg\] must be in \[0, 80\)"),
        ({"hills": 3}, r"terrain: unknown key\(s\) hills"),
        ({"features": [{"at": 0.5}]}, r"features\[0\]: missing required key kind"),
        ({"features": [{"kind": "ridge", "heigth_m": 3}]}, r"features\[0\]: unknown key\(s\) heigth_m"),
        (
            {"features": [{"kind": "ridge", "length_m": -3}]},
            r"features\[0\]: feature 'ridge': length_m \[m\] must be in \[0, 10000\)",
        ),
        ({"palette": ["no-such-soil"]}, r"palette\[0\]: unknown soil 'no-such-soil'"),
    ]:
        with pytest.raises(ConfigError, match=message):
            TerrainConfig.from_dict(data)
