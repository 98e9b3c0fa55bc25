"""``tracked-env fit-soil`` and the chain fit -> uncertainty -> map (docs/soil_fitting.md)."""

from __future__ import annotations

import csv
import math

import numpy as np
import yaml

import tracked_env as te
from tracked_env import cli
from tracked_env.design import uncertainty as U
from tracked_env.physics import soil_fit as F
from tracked_env.physics.catalogue import CATALOGUE_DIR

GROUP = CATALOGUE_DIR / "measured" / "b68-ds-fc-5b.csv"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_fit_soil_writes_the_soil_its_uncertainty_figures_and_report(tmp_path, capsys):
    out = tmp_path / "site"
    plates = tmp_path / "plates.csv"
    plates.write_text(
        "b_m,sinkage_m,pressure_pa,record\n"
        + "".join(
            f"{b},{z},{F.plate_pressure(z, b, 0.8, 2e4, 9e5)},plate {b}\n"
            for b in (0.05, 0.1)
            for z in np.linspace(0.005, 0.05, 8)
        )
    )
    assert cli.main(["fit-soil", "--shear", str(GROUP), "--sinkage", str(plates), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "report.md",
        "residuals.csv",
        "shear.png",
        "sinkage.png",
        "soil.yaml",
        "uncertainty.yaml",
    ]
    soil = te.load_soil(out / "soil.yaml")
    fit = F.fit_soil(GROUP, [plates], name="site")
    assert soil == fit.soil
    assert soil.bekker_n == fit.sinkage.value("bekker_n")
    spec = yaml.safe_load((out / "uncertainty.yaml").read_text())
    assert spec == fit.uncertainty()
    (mvn,) = U.parse_uncertainty(str(out / "uncertainty.yaml"), soil)
    np.testing.assert_array_equal(mvn.covariance[:3, :3], fit.shear.covariance)
    for png in ("shear.png", "sinkage.png"):
        assert (out / png).read_bytes().startswith(PNG_MAGIC)
    with (out / "residuals.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == fit.shear.curves.x.size + fit.sinkage.curves.x.size
    shear_rows = [r for r in rows if r["test"] == "shear"]
    np.testing.assert_allclose([float(r["residual"]) for r in shear_rows], fit.shear.residuals)
    report = (out / "report.md").read_text()
    assert f"tracked-env fit-soil --shear {GROUP} --sinkage {plates} --out {out}" in report
    assert "| peak (highest reading) |" in report and "RMS reading bound" in report
    assert "wrote" in capsys.readouterr().out


def test_fit_then_map_gives_p_go_from_the_fit(tmp_path):
    out = tmp_path / "site"
    assert (
        cli.main(["fit-soil", "--shear", str(GROUP), "--base", "ehlert-sandy-loam", "--out", str(out)]) == 0
    )
    png = tmp_path / "pgo.png"
    assert (
        cli.main(
            [
                "map",
                "--vehicle",
                "chiang",
                "--soil",
                str(out / "soil.yaml"),
                "--uncertainty",
                str(out / "uncertainty.yaml"),
                "--samples",
                "12",
                "--n-speed",
                "6",
                "--n-radius",
                "5",
                "--out",
                str(png),
            ]
        )
        == 0
    )
    with png.with_suffix(".csv").open(newline="") as fh:
        p = np.array([float(r["p_go"]) for r in csv.DictReader(fh)])
    soil = te.load_soil(out / "soil.yaml")
    vehicle = te.load_vehicle("chiang")
    from tracked_env import design

    speeds, radii = design.grid_axes(vehicle, n_speed=6, n_radius=5)
    again = te.go_probability(
        vehicle, soil, speeds, radii, uncertainty=str(out / "uncertainty.yaml"), samples=12, seed=0
    )
    np.testing.assert_array_equal(p, again.p_go.ravel())
    assert 0.0 < p.mean() < 1.0
    # the soils drawn vary c, phi and K together, about the fit
    soils = U.sample_soils(soil, again.distributions, 12, np.random.default_rng(0))
    assert len({(s.friction_angle_deg, s.shear_deformation_modulus_m) for s in soils}) == 12
    assert all(math.isclose(s.cone_index_pa, soil.cone_index_pa) for s in soils)


def test_bad_input_writes_nothing_and_names_the_file(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text(GROUP.read_text().replace("shear_stress_pa,", "tau_kpa,", 1))
    out = tmp_path / "site"
    assert cli.main(["fit-soil", "--shear", str(bad), "--base", "kar-dry-sand", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv, line 1: unknown column(s) 'tau_kpa'" in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [bad]  # no scratch folder left behind
    assert cli.main(["fit-soil", "--shear", str(GROUP), "--out", str(out)]) == 2
    assert "motion resistance model" in capsys.readouterr().err and not out.exists()
