"""P(go) under soil uncertainty (tracked_env.go_probability, `tracked-env map --uncertainty`).

P(go) must be 1 where every plausible soil is safe, 0 deep in a failure region, strictly
between across the nominal boundary, reproducible from the seed, and every cell must agree
with solve_turns on the sampled soils; bad specifications must fail with a message naming
the entry.
"""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

import tracked_env as te
from tracked_env import cli, design
from tracked_env.design import uncertainty as U

KAR, KAR_SOIL = te.load_vehicle("kar"), te.load_soil("kar-dry-sand")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_safe_failed_and_boundary_cells():
    # Kar on Kar's sand at R = 8 m: crawling (0.5 m/s) is safe on every plausible soil; at
    # 8 m/s a/g = 0.82 is far beyond the lateral strength tan(phi) + 2blc/W = 0.55 of any
    # soil within a few sd; the nominal boundary lies in between.
    radii = np.array([8.0])
    speeds = np.linspace(0.5, 8.0, 31)
    nominal = te.solve_turns(KAR, KAR_SOIL, speeds[:, None], radii[None, :])
    edge = int(np.argmin(nominal.traversable[:, 0]))  # first failing speed
    assert nominal.traversable[:edge, 0].all() and not nominal.traversable[edge:, 0].any()
    result = te.go_probability(KAR, KAR_SOIL, speeds, radii, uncertainty=0.1, samples=64, seed=3)
    p = result.p_go[:, 0]
    assert result.p_go.shape == (31, 1)
    assert p[0] == 1.0 and result.likely_reason[0, 0] is None
    assert p[-1] == 0.0 and result.likely_reason[-1, 0] == nominal.reason[-1, 0]
    near = p[max(edge - 2, 0) : edge + 2]
    assert ((0 < near) & (near < 1)).any()
    for reason in te.REASONS:
        assert (result.reason_counts[reason] <= result.samples).all()
    assert np.allclose(p + sum(result.reason_counts[r][:, 0] for r in te.REASONS) / 64, 1.0)


def test_cells_agree_with_solve_turns_on_the_sampled_soils():
    speeds, radii = np.array([3.0, 6.0]), np.array([6.0, 30.0])
    spec = {"friction_angle_deg": {"distribution": "normal", "sd": 3.0}}
    result = te.go_probability(
        KAR, KAR_SOIL, speeds, radii, uncertainty=spec, samples=16, seed=7, grade=math.radians(5.0)
    )
    soils = U.sample_soils(KAR_SOIL, U.parse_uncertainty(spec, KAR_SOIL), 16, np.random.default_rng(7))
    go = sum(
        te.solve_turns(KAR, s, speeds[:, None], radii[None, :], grade=math.radians(5.0)).traversable
        for s in soils
    )
    np.testing.assert_array_equal(result.p_go, go / 16)
    assert len({s.friction_angle_deg for s in soils}) == 16
    assert {s.cohesion_pa for s in soils} == {KAR_SOIL.cohesion_pa}  # not named: nominal


def test_same_seed_same_map_other_seed_other_draws():
    speeds, radii = np.linspace(5.5, 8.0, 6), np.array([8.0, 10.0])
    a = te.go_probability(KAR, KAR_SOIL, speeds, radii, uncertainty=0.15, samples=32, seed=11)
    b = te.go_probability(KAR, KAR_SOIL, speeds, radii, uncertainty=0.15, samples=32, seed=11)
    np.testing.assert_array_equal(a.p_go, b.p_go)
    np.testing.assert_array_equal(a.likely_reason, b.likely_reason)
    draws = [
        U.sample_soils(KAR_SOIL, U.parse_uncertainty(0.15, KAR_SOIL), 8, np.random.default_rng(s))
        for s in (11, 12)
    ]
    assert draws[0] != draws[1]


def test_relative_spec_and_distributions():
    dists = {d.parameter: d for d in U.parse_uncertainty(0.2, KAR_SOIL)}
    # Kar's sand has c, phi, K and a cone index (no Bekker set)
    assert set(dists) == {"cohesion_pa", "friction_angle_deg", "shear_deformation_modulus_m", "cone_index_pa"}
    assert dists["friction_angle_deg"].scale == pytest.approx(0.2 * 28.0)
    rng = np.random.default_rng(0)
    spec = {
        "shear_deformation_modulus_m": {"distribution": "lognormal", "sigma": 0.3},
        "cone_index_pa": {"distribution": "uniform", "low": 6e5, "high": 9e5},
        "cohesion_pa": {"distribution": "uniform", "rel_half_width": 0.5},
        "friction_angle_deg": {"distribution": "normal", "rel_sd": 0.05},
    }
    soils = U.sample_soils(KAR_SOIL, U.parse_uncertainty(spec, KAR_SOIL), 4000, rng)
    k = np.array([s.shear_deformation_modulus_m for s in soils])
    ci = np.array([s.cone_index_pa for s in soils])
    c = np.array([s.cohesion_pa for s in soils])
    phi = np.array([s.friction_angle_deg for s in soils])
    assert np.median(k) == pytest.approx(0.025, rel=0.03)
    assert np.std(np.log(k)) == pytest.approx(0.3, rel=0.05)
    assert 6e5 <= ci.min() and ci.max() <= 9e5 and ci.mean() == pytest.approx(7.5e5, rel=0.01)
    assert 520 <= c.min() and c.max() <= 1560
    assert np.std(phi) == pytest.approx(0.05 * 28, rel=0.05)


def test_draws_outside_the_valid_range_are_redrawn():
    # phi ~ normal(28, 30) deg puts about a sixth of the draws below 0 deg: every one is drawn
    # again, so all soils are valid and the draws are the normal truncated to (0, 90) deg
    spec = {"friction_angle_deg": {"distribution": "normal", "sd": 30.0}}
    soils = U.sample_soils(KAR_SOIL, U.parse_uncertainty(spec, KAR_SOIL), 2000, np.random.default_rng(1))
    phi = np.array([s.friction_angle_deg for s in soils])
    assert 0 < phi.min() and phi.max() < 90
    assert (phi < 1.0).mean() < 0.02  # no pile-up on the bound, as clipping would give
    hopeless = {"friction_angle_deg": {"distribution": "uniform", "low": -20.0, "high": -10.0}}
    with pytest.raises(ValueError, match="friction_angle_deg"):
        U.sample_soils(KAR_SOIL, U.parse_uncertainty(hopeless, KAR_SOIL), 2, np.random.default_rng(0))


@pytest.mark.parametrize(
    "spec, match",
    [
        (-0.1, r"uncertainty \[-\] must be in"),
        (math.nan, r"uncertainty \[-\]"),
        ({}, "non-empty mapping"),
        ({"porosity": {"distribution": "normal", "sd": 1.0}}, "unknown soil parameter 'porosity'"),
        ({"bekker_n": {"distribution": "normal", "sd": 0.1}}, "has no bekker_n"),
        ({"cohesion_pa": {"distribution": "gamma"}}, "distribution one of normal, lognormal, uniform"),
        ({"cohesion_pa": "normal"}, "cohesion_pa: expected a mapping"),
        ({"cohesion_pa": {"distribution": "normal"}}, r"exactly one of sd \[Pa\] and rel_sd"),
        ({"cohesion_pa": {"distribution": "normal", "sd": 1.0, "rel_sd": 0.1}}, "exactly one"),
        ({"cohesion_pa": {"distribution": "normal", "sd": -5.0}}, r"sd \[Pa\] must be in \[0, inf\)"),
        ({"cohesion_pa": {"distribution": "normal", "sigma": 0.1}}, "unknown key"),
        ({"friction_angle_deg": {"distribution": "lognormal"}}, r"missing required key.*sigma"),
        ({"cone_index_pa": {"distribution": "uniform", "low": 9e5, "high": 6e5}}, r"low \[Pa\] must not"),
        ({"cone_index_pa": {"distribution": "uniform", "low": 9e5}}, "low and high"),
    ],
)
def test_bad_specs_are_rejected(spec, match):
    with pytest.raises(ValueError, match=match):
        U.parse_uncertainty(spec, KAR_SOIL)


def test_lognormal_needs_a_positive_nominal_and_yaml_specs(tmp_path):
    loam = te.load_soil("ehlert-sandy-loam")  # c = 0
    with pytest.raises(ValueError, match="nominal value > 0"):
        U.parse_uncertainty({"cohesion_pa": {"distribution": "lognormal", "sigma": 0.2}}, loam)
    path = tmp_path / "soil_uncertainty.yaml"
    path.write_text(
        "friction_angle_deg: {distribution: normal, sd: 2.0}\n"
        "cone_index_pa: {distribution: lognormal, sigma: 0.1}\n"
    )
    dists = U.parse_uncertainty(str(path), KAR_SOIL)
    assert [(d.parameter, d.distribution) for d in dists] == [
        ("friction_angle_deg", "normal"),
        ("cone_index_pa", "lognormal"),
    ]
    with pytest.raises(ValueError, match="config file not found"):
        U.parse_uncertainty(str(tmp_path / "missing.yaml"), KAR_SOIL)
    path.write_text("friction_angle_deg: {distribution: normal, sd: two}\n")
    with pytest.raises(ValueError, match=r"soil_uncertainty.yaml: friction_angle_deg: sd \[deg\]"):
        U.parse_uncertainty(str(path), KAR_SOIL)


def test_go_probability_rejects_bad_arguments():
    for kwargs, match in (
        ({"samples": 0}, r"samples \[-\]"),
        ({"seed": -1}, "seed"),
        ({"grade": 2.0}, r"grade \[rad\]"),
    ):
        with pytest.raises(ValueError, match=match):
            te.go_probability(KAR, KAR_SOIL, [1.0], [10.0], **{"samples": 2, **kwargs})


def test_map_command_with_uncertainty_writes_csv_and_contours(tmp_path, capsys):
    out = tmp_path / "pgo.png"
    code = cli.main(
        [
            "map",
            "--vehicle",
            "kar",
            "--soil",
            "kar-dry-sand",
            "--out",
            str(out),
            "--n-speed",
            "10",
            "--n-radius",
            "8",
            "--uncertainty",
            "0.1",
            "--samples",
            "12",
            "--seed",
            "5",
            "--grade-deg",
            "3",
        ]
    )
    assert code == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    with out.with_suffix(".csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 80 and list(rows[0]) == list(U.CSV_COLUMNS)
    p = np.array([float(r["p_go"]) for r in rows])
    assert ((p >= 0) & (p <= 1)).all() and p.max() == 1.0
    speeds, radii = design.grid_axes(KAR, n_speed=10, n_radius=8)
    again = te.go_probability(
        KAR, KAR_SOIL, speeds, radii, uncertainty=0.1, samples=12, seed=5, grade=math.radians(3.0)
    )
    np.testing.assert_array_equal(p, again.p_go.ravel())
    assert "P(go)" in capsys.readouterr().out
    assert (
        cli.main(
            [
                "map",
                "--vehicle",
                "kar",
                "--soil",
                "kar-dry-sand",
                "--out",
                str(out),
                "--uncertainty",
                "porosity.yaml",
            ]
        )
        == 2
    )
    assert "porosity.yaml" in capsys.readouterr().err


MVN = {
    "parameters": ["cohesion_pa", "friction_angle_deg", "shear_deformation_modulus_m"],
    "log_parameters": ["shear_deformation_modulus_m"],
    "mean": [1040.0, 28.0, math.log(0.025)],
    "covariance": [
        [90.0**2, -0.8 * 90.0 * 1.5, 0.3 * 90.0 * 0.2],
        [-0.8 * 90.0 * 1.5, 1.5**2, 0.0],
        [0.3 * 90.0 * 0.2, 0.0, 0.2**2],
    ],
}


def test_a_multivariate_normal_draws_correlated_parameters():
    # Kar's sand with c, phi, ln K correlated as in MVN: the sample covariance of 20000 draws
    # of (c, phi, ln K) matches the file's (sd within 3 %, correlation within 0.03); the cone
    # index, not named, stays nominal; K > 0 by construction
    dists = U.parse_uncertainty({"multivariate_normal": MVN}, KAR_SOIL)
    soils = U.sample_soils(KAR_SOIL, dists, 20000, np.random.default_rng(8))
    x = np.array(
        [[s.cohesion_pa, s.friction_angle_deg, math.log(s.shear_deformation_modulus_m)] for s in soils]
    )
    cov = np.array(MVN["covariance"])
    sample = np.cov(x.T)
    np.testing.assert_allclose(np.sqrt(np.diag(sample)), np.sqrt(np.diag(cov)), rtol=0.03)
    sd = np.sqrt(np.diag(cov))
    np.testing.assert_allclose(
        sample / np.outer(np.sqrt(np.diag(sample)), np.sqrt(np.diag(sample))),
        cov / np.outer(sd, sd),
        atol=0.03,
    )
    np.testing.assert_allclose(x.mean(axis=0), MVN["mean"], rtol=2e-3)
    assert {s.cone_index_pa for s in soils} == {KAR_SOIL.cone_index_pa}
    # beside a per-parameter entry, and through the map's go_probability
    spec = {"multivariate_normal": MVN, "cone_index_pa": {"distribution": "normal", "rel_sd": 0.1}}
    result = te.go_probability(KAR, KAR_SOIL, [2.0, 7.0], [8.0], uncertainty=spec, samples=16, seed=1)
    assert result.p_go[0, 0] == 1.0 and result.p_go[1, 0] == 0.0


def test_a_multivariate_normal_is_truncated_to_valid_soils_by_redrawing():
    # c ~ N(1040, 1000^2) Pa puts 15 % of the draws below 0: they are drawn again
    mvn = {
        "parameters": ["cohesion_pa", "friction_angle_deg"],
        "mean": [1040.0, 28.0],
        "covariance": [[1000.0**2, 0.0], [0.0, 1.0]],
    }
    soils = U.sample_soils(
        KAR_SOIL, U.parse_uncertainty({"multivariate_normal": mvn}, KAR_SOIL), 4000, np.random.default_rng(2)
    )
    c = np.array([s.cohesion_pa for s in soils])
    assert c.min() >= 0.0 and (c < 50.0).mean() < 0.03


@pytest.mark.parametrize(
    "change, match",
    [
        ({"mean": [1041.0, 28.0, math.log(0.025)]}, "the mean of cohesion_pa is 1041.0 Pa"),
        ({"parameters": ["cohesion_pa", "porosity", "shear_deformation_modulus_m"]}, "distinct soil"),
        ({"log_parameters": ["bekker_n"]}, "log_parameters must be among parameters"),
        ({"mean": [1040.0, 28.0]}, r"mean needs 3 numbers and covariance 3 x 3"),
        ({"covariance": [[1.0, 0.5, 0.0], [0.4, 1.0, 0.0], [0.0, 0.0, 1.0]]}, "symmetric"),
        ({"covariance": [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}, "positive semi-definite"),
        ({"mean": [1040.0, "x", 1.0]}, "numbers only"),
        ({"sd": 1.0}, "unknown key"),
    ],
)
def test_bad_multivariate_normals_are_rejected(change, match):
    with pytest.raises(ValueError, match=match):
        U.parse_uncertainty({"multivariate_normal": {**MVN, **change}}, KAR_SOIL)
    with pytest.raises(ValueError, match="named twice"):
        U.parse_uncertainty(
            {"multivariate_normal": MVN, "cohesion_pa": {"distribution": "normal", "sd": 1.0}}, KAR_SOIL
        )


# The (c, phi, K, CI) draws of 50 soils (seed 4) by the code of commit 7abe78f, before the
# multivariate normal existed (data/old_uncertainty_draws.json): the old forms must draw the
# same values. Compared to 1e-12, not bit for bit: numpy's exp (the lognormal's) may change
# its last bits between releases, and did between the file's first hash and numpy 2.4.6
OLD_DRAWS = json.loads((Path(__file__).parent / "data" / "old_uncertainty_draws.json").read_text())["draws"]


@pytest.mark.parametrize("form", sorted(OLD_DRAWS))
def test_the_old_forms_draw_the_same_values_as_before(form):
    spec, values = OLD_DRAWS[form]["spec"], OLD_DRAWS[form]["values"]
    soils = U.sample_soils(KAR_SOIL, U.parse_uncertainty(spec, KAR_SOIL), 50, np.random.default_rng(4))
    x = np.array(
        [[s.cohesion_pa, s.friction_angle_deg, s.shear_deformation_modulus_m, s.cone_index_pa] for s in soils]
    )
    np.testing.assert_allclose(x, values, rtol=1e-12, atol=0.0)
