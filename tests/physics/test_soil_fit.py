"""Soil fits to measured tests (tracked_env.physics.soil_fit, docs/soil_fitting.md).

Known parameters must come back from synthetic curves made with them, exactly without noise and
within their intervals with it; the covariance must match the spread of fits over many noisy
replicates; the shipped Bendix 1968 subset must reproduce the published validation table; and
every bad input must fail naming the file, line and column.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import tracked_env as te
from tracked_env.config import ConfigError
from tracked_env.physics import soil_fit as F
from tracked_env.physics.catalogue import CATALOGUE_DIR, soil_yaml

MEASURED = CATALOGUE_DIR / "measured"
SHEAR_TRUE = {"cohesion_pa": 3000.0, "friction_angle_deg": 30.0, "shear_deformation_modulus_m": 0.012}
SIGMAS = (20e3, 50e3, 90e3)  # normal stresses [Pa]
J = np.linspace(0.004, 0.06, 15)  # shear displacements [m]
SINK_TRUE = {"bekker_n": 0.8, "bekker_kc": 20e3, "bekker_kphi": 900e3}
WIDTHS = (0.05, 0.1, 0.15)  # plate widths [m]
Z = np.linspace(0.002, 0.05, 12)  # sinkages [m]


def synthetic_rows(law, levels, xs, truth, noise, rng):
    """(level, x, y) rows of ``law(xs, level, *truth)`` plus normal noise of sd ``noise``."""
    rows = []
    for level in levels:
        y = law(xs, level, *truth.values())
        if noise:
            y = y + rng.normal(0.0, noise, xs.size)
        rows += [(level, x, v) for x, v in zip(xs, y)]
    return rows


def shear_rows(noise=0.0, rng=None):
    return synthetic_rows(F.shear_stress, SIGMAS, J, SHEAR_TRUE, noise, rng)


def sinkage_rows(noise=0.0, rng=None):
    return synthetic_rows(F.plate_pressure, WIDTHS, Z, SINK_TRUE, noise, rng)


def write(path, header, rows):
    path.write_text(
        ",".join(header) + "\n" + "".join(",".join(map(repr, map(float, r))) + "\n" for r in rows)
    )
    return path


def shear_csv(tmp_path, rows, name="shear.csv"):
    return write(tmp_path / name, F.SHEAR_COLUMNS, rows)


def sinkage_csv(tmp_path, rows, name="plates.csv"):
    return write(tmp_path / name, F.SINKAGE_COLUMNS, rows)


def test_noise_free_curves_give_back_the_parameters(tmp_path):
    shear = F.fit_shear(F.read_shear(shear_csv(tmp_path, shear_rows())))
    for name, value in SHEAR_TRUE.items():
        assert shear.value(name) == pytest.approx(value, rel=1e-6)
    assert shear.rms_residual < 1e-3 and shear.used.all()
    sink = F.fit_sinkage(F.read_sinkage(sinkage_csv(tmp_path, sinkage_rows())))
    for name, value in SINK_TRUE.items():
        assert sink.value(name) == pytest.approx(value, rel=1e-6)


def test_noisy_curves_give_the_parameters_within_their_intervals(tmp_path):
    rng = np.random.default_rng(5)
    shear = F.fit_shear(F.read_shear(shear_csv(tmp_path, shear_rows(500.0, rng))))
    sink = F.fit_sinkage(F.read_sinkage(sinkage_csv(tmp_path, sinkage_rows(300.0, rng))))
    for fit, truth in ((shear, SHEAR_TRUE), (sink, SINK_TRUE)):
        for name, value in truth.items():
            lo, hi = fit.interval(name)
            assert lo < value < hi, name
            assert lo < fit.value(name) < hi
    assert shear.rms_residual == pytest.approx(500.0, rel=0.25)  # the noise put in
    assert sink.rms_residual == pytest.approx(300.0, rel=0.25)
    k = shear.parameters.index("shear_deformation_modulus_m")
    assert shear.estimate[k] == pytest.approx(math.log(shear.value("shear_deformation_modulus_m")))


@pytest.mark.parametrize("kind", ["shear", "sinkage"])
def test_covariance_matches_the_spread_of_refits(kind, tmp_path):
    # the fit's covariance, averaged over replicates, against the sample covariance of the
    # estimates of 300 replicates with fresh noise: the standard deviations within 15 %, the
    # correlations within 0.1
    rng = np.random.default_rng(11)
    estimates, covariances = [], []
    for _ in range(300):
        if kind == "shear":
            fit = F.fit_shear(F.read_shear(shear_csv(tmp_path, shear_rows(800.0, rng))))
        else:
            fit = F.fit_sinkage(F.read_sinkage(sinkage_csv(tmp_path, sinkage_rows(500.0, rng))))
        estimates.append(fit.estimate)
        covariances.append(fit.covariance)
    sample = np.cov(np.array(estimates).T)
    predicted = np.mean(covariances, axis=0)
    sd_s, sd_p = np.sqrt(np.diag(sample)), np.sqrt(np.diag(predicted))
    np.testing.assert_allclose(sd_s, sd_p, rtol=0.15)
    np.testing.assert_allclose(sample / np.outer(sd_s, sd_s), predicted / np.outer(sd_p, sd_p), atol=0.1)


def test_a_humped_curve_is_fitted_up_to_its_peak(tmp_path):
    # dense soil: each curve falls by 15 % after its peak; the fit must use the rising branch
    # only and still recover the law's parameters exactly
    rows = []
    for s in SIGMAS:
        tau = F.shear_stress(J, s, *SHEAR_TRUE.values())
        peak = int(np.argmax(J > 0.04))
        tau[peak:] = tau[peak - 1] * np.linspace(0.99, 0.85, J.size - peak)
        rows += [(s, j, t) for j, t in zip(J, tau)]
    fit = F.fit_shear(F.read_shear(shear_csv(tmp_path, rows)))
    assert fit.used.sum() == 3 * int(np.argmax(J > 0.04))
    for name, value in SHEAR_TRUE.items():
        assert fit.value(name) == pytest.approx(value, rel=1e-6)
    assert fit.residual_envelope.friction_angle_deg < fit.peak_envelope.friction_angle_deg


def test_envelopes_are_straight_lines_through_the_curves_stresses(tmp_path):
    fit = F.fit_shear(F.read_shear(shear_csv(tmp_path, shear_rows())))
    env = fit.peak_envelope
    strength = np.array(SIGMAS) * math.tan(math.radians(30.0)) + 3000.0
    np.testing.assert_allclose(env.shear_stress_pa, strength * -np.expm1(-J[-1] / 0.012))
    assert env.friction_angle_deg == pytest.approx(
        math.degrees(math.atan(math.tan(math.radians(30.0)) * -math.expm1(-J[-1] / 0.012)))
    )
    assert env.cohesion_sd_pa == pytest.approx(0.0, abs=1e-6)


# The validation table of docs/soil_fitting.md (AM-68-1 Vol. II Figs. C-2B, C-3B, C-5B, C-6B):
# group -> (c [Pa], phi [deg], K [m], RMS residual [Pa], the report's phi [deg]: printed on
# Figs. C-2A (the 46.7 deg line the dataset matches to these tests), C-3A, C-5A; plotted on
# Fig. C-21 for C-6B, whose envelope has no angle printed)
PUBLISHED = {
    "b68-ds-fc-2b": (11317.6, 47.854, 1.2621e-3, 3952.8, 46.7),
    "b68-ds-fc-3b": (19407.3, 33.842, 8.3106e-4, 8932.4, 38.0),
    "b68-ds-fc-5b": (0.0, 28.105, 1.8376e-4, 8359.2, 29.0),
    "b68-ds-fc-6b": (30149.3, 37.219, 1.4231e-3, 10875.7, 44.6),
}


@pytest.mark.parametrize("group", sorted(PUBLISHED))
def test_the_shipped_bendix_groups_give_the_published_table(group):
    c, phi, k, rms, printed = PUBLISHED[group]
    fit = F.fit_shear(F.read_shear(MEASURED / f"{group}.csv"))
    assert fit.value("cohesion_pa") == pytest.approx(c, rel=1e-4, abs=0.5)
    assert fit.value("friction_angle_deg") == pytest.approx(phi, abs=1e-3)
    assert fit.value("shear_deformation_modulus_m") == pytest.approx(k, rel=1e-3)
    assert fit.rms_residual == pytest.approx(rms, rel=1e-3)
    assert fit.curves.n_curves == 3
    # the report's own friction angle lies within 3.5 deg of the peak envelope's
    # (docs/soil_fitting.md: the fit itself is 0.7 to 7.4 deg off, the Janosi-Hanamoto shape)
    assert abs(fit.peak_envelope.friction_angle_deg - printed) < 3.5


def test_fit_soil_keeps_the_base_soil_and_round_trips_through_yaml(tmp_path):
    fit = F.fit_soil(shear_csv(tmp_path, shear_rows()), base="kar-dry-sand", name="site")
    assert fit.soil.cone_index_pa == te.load_soil("kar-dry-sand").cone_index_pa
    assert fit.soil.friction_angle_deg == pytest.approx(30.0, rel=1e-6)
    path = tmp_path / "site.yaml"
    path.write_text(soil_yaml(fit.soil, "a comment"))
    assert te.load_soil(path) == fit.soil
    with_plates = F.fit_soil(
        shear_csv(tmp_path, shear_rows()), [sinkage_csv(tmp_path, sinkage_rows())], cone_index_pa=5e5
    )
    assert with_plates.soil.has_bekker and with_plates.soil.cone_index_pa == 5e5
    mvn = with_plates.uncertainty()["multivariate_normal"]
    assert mvn["parameters"] == [*F.SHEAR_PARAMETERS, *F.SINKAGE_PARAMETERS]
    cov = np.array(mvn["covariance"])
    assert (cov[:3, 3:] == 0).all() and np.allclose(cov[:3, :3], with_plates.shear.covariance)
    with pytest.raises(ConfigError, match="motion resistance model"):
        F.fit_soil(shear_csv(tmp_path, shear_rows()))


GOOD = "normal_stress_pa,shear_displacement_m,shear_stress_pa\n"


def _curves(sigmas=(20e3, 50e3)):
    return "".join(
        f"{s},{j},{0.5 * s * (1 - math.exp(-j / 0.01))}\n" for s in sigmas for j in (0.002, 0.005, 0.01, 0.02)
    )


@pytest.mark.parametrize(
    "text, match",
    [
        ("sigma,shear_displacement_m,shear_stress_pa\n" + _curves(), r"line 1: unknown column\(s\) 'sigma'"),
        ("normal_stress_pa,shear_displacement_m\n1,2\n", r"line 1: missing column\(s\) shear_stress_pa"),
        (GOOD, "no data rows"),
        (GOOD + "2e4,0.002,abc\n", r"line 2, column shear_stress_pa \[Pa\]: expected a number, got 'abc'"),
        (GOOD + "2e4,0.002,-5\n", r"line 2, column shear_stress_pa \[Pa\] must be in \[0, 1e\+08\)"),
        (GOOD + "2e4,0.002,nan\n", r"line 2, column shear_stress_pa \[Pa\] must be in"),
        (GOOD + "0,0.002,5\n", r"line 2, column normal_stress_pa \[Pa\] must be in \(0, 1e\+08\)"),
        (GOOD + "2e4,2.5,5e3\n", r"line 2, column shear_displacement_m \[m\] .*mm given as m"),
        (GOOD + "2e4,0.002\n", "line 2: expected 3 values"),
        (
            GOOD + "2e4,0.002,5e3\n2e4,0.001,6e3\n2e4,0.003,7e3\n",
            r"line 3, column shear_displacement_m \[m\]: the readings of a curve must not go back",
        ),
        (GOOD + _curves((20.0, 50.0)), r"column normal_stress_pa \[Pa\]: .* look like kPa"),
        (GOOD + _curves((20e3,)), "at least 2 different normal stresses"),
        (
            GOOD + "2e4,0.002,5e3\n2e4,0.004,6e3\n5e4,0.002,9e3\n5e4,0.004,9e3\n5e4,0.006,9e3\n"
            "2e4,0.006,7e3\n",
            "line 7: the curve normal_stress_pa = 20000 starts again",
        ),
        (GOOD + "2e4,0.002,5e3\n2e4,0.004,6e3\n" + _curves((5e4, 8e4)), "has 2 reading"),
    ],
)
def test_bad_shear_files_name_the_file_line_and_column(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        F.read_shear(path)
    assert "bad.csv" in str(info.value)


def test_bad_sinkage_files_and_missing_files(tmp_path):
    path = tmp_path / "plates.csv"
    path.write_text(
        "b_m,sinkage_m,pressure_pa\n" + "".join(f"0.1,{z},{1e5 * z}\n" for z in (0.01, 0.02, 0.03))
    )
    with pytest.raises(ConfigError, match=r"plates.csv: plate tests of 1 plate size.*b_m \[m\]"):
        F.read_sinkage(path)
    path.write_text(
        "b_m,sinkage_m,pressure_pa\n"
        + "".join(f"{b},{z},{10 * z}\n" for b in (0.1, 0.2) for z in (0.01, 0.02, 0.03))
    )
    with pytest.raises(ConfigError, match=r"column pressure_pa \[Pa\]: .* look like kPa"):
        F.read_sinkage(path)
    path.write_text("b_m,sinkage_m,pressure_pa\n100,0.01,1e5\n")
    with pytest.raises(ConfigError, match=r"line 2, column b_m \[m\] must be in \(0, 5\).*mm"):
        F.read_sinkage(path)
    with pytest.raises(ConfigError, match="missing.csv: file not found"):
        F.read_shear(tmp_path / "missing.csv")
