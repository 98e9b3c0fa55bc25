"""Design studies (tracked_env.design) and the `map` / `figures` commands.

The go/no-go grid must agree with solve_turn point by point; the CSV must hold
one row per grid point with unit-named columns and empty cells for no value;
the paper's qualitative claims (docs/model.md §8) are checked as numbers.
"""

import csv
import math

import matplotlib
import numpy as np
import pytest

import tracked_env as te
from tracked_env import cli, design
from tracked_env.physics.params import G

KAR, KAR_SOIL = te.load_vehicle("kar"), te.load_soil("kar-dry-sand")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _dense(values):
    """Masked array -> float array with NaN where masked."""
    return np.ma.filled(np.ma.asarray(values, dtype=float), np.nan)


# ------------------------------------------------------------------ grid axes


def test_grid_axes_defaults_scale_with_tread():
    speeds, radii = design.grid_axes(KAR)
    tread = KAR.tread_m
    assert speeds[-1] == pytest.approx(1.6 * math.sqrt(G * tread))  # 7.68 m/s
    assert 7.0 < speeds[-1] < 8.5
    assert speeds[0] == pytest.approx(speeds[-1] / 50)
    assert np.allclose(np.diff(speeds), np.diff(speeds)[0])  # evenly spaced
    assert radii[0] == pytest.approx(0.4 * tread) and radii[-1] == pytest.approx(100 * tread)
    assert np.allclose(np.diff(np.log(radii)), np.log(radii[1] / radii[0]))  # log-spaced
    assert (speeds.size, radii.size) == (100, 120)
    kings_speeds, kings_radii = design.grid_axes(te.load_vehicle("kings"))
    assert kings_speeds[-1] == pytest.approx(2.40, abs=0.01)  # Froude scaling, B = 0.2286 m
    assert kings_radii[-1] == pytest.approx(22.86)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(speed_min=5.0, speed_max=2.0), "speed_min"),
        (dict(radius_min=0.0), "radius_min"),
        (dict(radius_max=math.inf), "radius_max"),
        (dict(speed_max=-1.0), "speed_max"),
        (dict(n_speed=1), "n_speed"),
        (dict(n_radius=2.5), "n_radius"),
    ],
)
def test_grid_axes_rejects_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=name):
        design.grid_axes(KAR, **kwargs)


# ----------------------------------------------------------------- the grid


@pytest.mark.parametrize(
    "soil_name, turn, expected",
    [
        ("kar-dry-sand", "left", {None, "lateral_skid", "inner_track_skid"}),
        ("heavy-clay-25", "right", {None, "lateral_skid", "rollover"}),
    ],
)
def test_grid_reasons_agree_with_solve_turn(soil_name, turn, expected):
    soil = te.load_soil(soil_name)
    speeds = np.linspace(0.5, 7.5, 9)
    radii = np.geomspace(1.0, 60.0, 11)
    grid = design.solve_grid(KAR, soil, speeds, radii, turn=turn)
    assert grid.shape == (9, 11)
    assert expected <= set(grid.reason.ravel())  # the sample reaches these verdicts
    codes = design.category_codes(grid)
    for i, speed in enumerate(speeds):
        for j, radius in enumerate(radii):
            one = te.solve_turn(KAR, soil, speed, radius, turn=turn)
            assert grid.speed_m_s[i, j] == speed and grid.radius_m[i, j] == radius
            assert grid.reason[i, j] == one.reason
            assert grid.traversable[i, j] == one.traversable
            assert design.CATEGORIES[codes[i, j]] == (one.reason or "traversable")
            for key in ("thrust_outer_n", "thrust_inner_n", "mu_t", "margin"):
                expected_value = getattr(one, key)
                value = grid.values[key][i, j]
                if expected_value is None:
                    assert value is np.ma.masked
                else:
                    assert float(value) == pytest.approx(expected_value, rel=1e-12, abs=1e-9)


def test_grid_on_a_slope_agrees_with_solve_turn_and_colours_every_reason(tmp_path):
    assert len(design.CATEGORY_COLOURS) == len(design.CATEGORIES) == len(te.REASONS) + 1
    speeds, radii = np.linspace(0.5, 3.0, 4), np.geomspace(5.0, 100.0, 5)
    downhill = dict(grade=-math.radians(33), side_slope=math.radians(4), acceleration=-0.2)
    grid = design.solve_grid(KAR, KAR_SOIL, speeds, radii, turn="right", **downhill)
    assert {"longitudinal_skid", "inner_track_skid"} <= set(grid.reason.ravel())
    assert np.all(grid.grade_rad == downhill["grade"]) and grid.side_slope_rad.shape == grid.shape
    codes = design.category_codes(grid)
    for i, speed in enumerate(speeds):
        for j, radius in enumerate(radii):
            one = te.solve_turn(KAR, KAR_SOIL, speed, radius, turn="right", **downhill)
            assert grid.reason[i, j] == one.reason
            assert design.CATEGORIES[codes[i, j]] == (one.reason or "traversable")
            assert float(grid.normal_load_outer_n[i, j]) == one.normal_load_outer_n
    png = design.plot_gonogo_map(grid, KAR, KAR_SOIL, tmp_path / "slope.png")
    assert png.read_bytes().startswith(PNG_MAGIC)
    assert (
        design.gonogo._slope_words(grid)
        == " On grade -33°, side slope 4°, longitudinal acceleration -0.2 m/s²."
    )
    level = design.solve_grid(KAR, KAR_SOIL, speeds[:2], radii[:2])
    assert design.gonogo._slope_words(level) == ""


def test_max_utilisation_only_where_traversable():
    grid = design.solve_grid(KAR, KAR_SOIL, np.linspace(0.5, 7.5, 9), np.geomspace(1.0, 60.0, 11))
    util = design.max_utilisation(grid)
    assert np.array_equal(~np.ma.getmaskarray(util), grid.traversable)
    expected = 1.0 - _dense(grid.margin)
    assert np.allclose(_dense(util)[grid.traversable], expected[grid.traversable], rtol=1e-12)
    assert np.all(_dense(util)[grid.traversable] <= 1.0)


def test_csv_has_one_row_per_point_and_unit_named_columns(tmp_path):
    speeds, radii = np.linspace(1.0, 7.0, 4), np.geomspace(1.0, 50.0, 6)
    grid = design.solve_grid(KAR, KAR_SOIL, speeds, radii)
    path = design.write_grid_csv(grid, tmp_path / "grid.csv")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * 6
    assert tuple(rows[0]) == design.CSV_COLUMNS
    dimensionless = {
        "turn",
        "traversable",
        "reason",
        "mu_t",
        "mu_r",
        "utilisation_outer",
        "utilisation_inner",
        "margin",
        "slip_outer",
        "slip_inner",
    }
    units = ("_m", "_m_s", "_n", "_nm", "_rad_s")
    for column in design.CSV_COLUMNS:
        assert column in dimensionless or column.endswith(units), column
    seen = set()
    for k, row in enumerate(rows):
        i, j = divmod(k, 6)  # speed-major order
        assert float(row["speed_m_s"]) == speeds[i] and float(row["radius_m"]) == radii[j]
        assert row["turn"] == "left"
        reason = grid.reason[i, j]
        assert row["reason"] == (reason or "")
        assert row["traversable"] == str(bool(grid.traversable[i, j]))
        for key in te.OUTPUT_KEYS[2:]:
            value = grid.values[key][i, j]
            if value is np.ma.masked:
                assert row[key] == ""
            else:
                assert float(row[key]) == float(value)  # full precision
        seen.add(reason)
    assert None in seen and "lateral_skid" in seen  # both kinds of row were checked
    failed = next(r for r in rows if r["reason"] == "lateral_skid")
    assert failed["thrust_outer_n"] == "" and failed["margin"] == "" and failed["mu_r"] != ""


def test_parameter_sweep_varies_one_field():
    radii = np.geomspace(2.0, 100.0, 7)
    chiang, soil = te.load_vehicle("chiang"), te.load_soil("ehlert-sandy-loam")
    sweep = design.parameter_sweep(chiang, soil, "track_length_m", (2.5, 5.5), 2.0, radii)
    assert [v.track_length_m for v, _ in sweep] == [2.5, 5.5]
    assert all(v.tread_m == chiang.tread_m and v.mass_kg == chiang.mass_kg for v, _ in sweep)
    direct = te.solve_turns(chiang.replace(track_length_m=5.5), soil, 2.0, radii)
    assert np.array_equal(_dense(sweep[1][1].thrust_outer_n), _dense(direct.thrust_outer_n), equal_nan=True)
    # a longer track resists turning more: larger outer thrust at every radius (Fig 12a)
    assert np.all(_dense(sweep[1][1].thrust_outer_n) > _dense(sweep[0][1].thrust_outer_n))


def test_plotted_curves_have_gaps_where_the_verdict_failed():
    grid = design.solve_grid(KAR, KAR_SOIL, [4.47], np.geomspace(3.0, 6.0, 12))
    row = design.figures._row(grid, 0)
    assert "inner_track_skid" in set(row.reason)  # the solver reports thrusts there ...
    assert row.thrust_inner_n.count() > row.traversable.sum()
    shown = design.figures._shown(row, "thrust_inner_n", 1e3)  # ... but the figures leave a gap
    assert np.array_equal(~np.ma.getmaskarray(shown), row.traversable)


# ------------------------------------------------ the paper's qualitative claims

RADII = np.geomspace(1.0, 200.0, 41)


def test_constant_mu_t_gap_does_not_fall_with_radius():
    """Fig 2: with mu_t = 0.45 the difference F_o - F_i grows with R (at speed) or stays flat."""
    grid = design.solve_grid(
        KAR, KAR_SOIL, design.PAPER_SPEEDS, RADII, lateral=te.ConstantMuT(design.KAR_MU_T)
    )
    gap = _dense(grid.thrust_outer_n - grid.thrust_inner_n)
    w, l, b = KAR.weight_n, KAR.track_length_m, KAR.tread_m
    # crawling: no lateral acceleration, so F_o - F_i = 2 M_r / B = mu_t W l / (2 B) = 58.88 kN
    assert np.all(np.isfinite(gap[0]))
    assert np.allclose(gap[0], design.KAR_MU_T * w * l / (2 * b), rtol=1e-4)
    assert gap[0, -1] >= gap[0, 0] * (1 - 1e-4)
    for i in (1, 2):
        ok = np.isfinite(gap[i])
        assert ok[-1] and not ok[0]  # lateral skid at the tightest radii
        tight = ok & (RADII <= 15.0)
        assert np.all(np.diff(gap[i][tight]) > 0)  # strictly growing with R
        first = gap[i][ok][0]
        assert gap[i, -1] - first > 20e3  # by more than 20 kN over the range
        assert gap[i, -1] == pytest.approx(gap[0, -1], rel=0.01)  # towards the crawl value


def test_general_theory_gap_falls_with_radius():
    """The contrast: with mu_t from the general theory F_o - F_i falls as R grows."""
    radii = RADII[RADII >= 10.0]
    grid = design.solve_grid(KAR, KAR_SOIL, design.PAPER_SPEEDS, radii)
    gap = _dense(grid.thrust_outer_n - grid.thrust_inner_n)
    assert np.all(np.isfinite(gap))
    assert np.all(np.diff(gap, axis=1) < 0)
    assert np.all(gap[:, -1] < 0.3 * gap[:, 0])


def test_general_theory_mu_t_falls_with_radius():
    grid = design.solve_grid(KAR, KAR_SOIL, design.PAPER_SPEEDS, RADII)
    mu = _dense(grid.mu_t)
    half_tread = KAR.tread_m / 2
    # not monotone below and just above the pivot radius B/2 (1.17 m), where mu_t peaks
    for i, r_from in ((0, half_tread), (1, 2.0), (2, 0.0)):
        ok = grid.traversable[i] & (RADII >= r_from)
        assert ok.sum() >= 25
        assert np.all(np.diff(mu[i][ok]) < 0), design.PAPER_SPEEDS[i]
    assert mu[0, 0] == pytest.approx(0.534, abs=0.005) and mu[0, -1] < 0.11


def test_general_theory_mu_t_depends_on_speed_at_tight_radii():
    grid = design.solve_grid(KAR, KAR_SOIL, design.PAPER_SPEEDS, [5.0, 200.0])
    mu = _dense(grid.mu_t)
    assert np.all(np.isfinite(mu))
    assert mu[2, 0] > 1.3 * mu[0, 0]  # R = 5 m: 0.79 at 4.47 m/s vs 0.50 crawling
    assert mu[1, 0] > 1.03 * mu[0, 0]
    assert np.ptp(mu[:, 1]) < 0.03 * mu[0, 1]  # R = 200 m: the speeds agree


# ------------------------------------------------------------------ commands


def test_map_command_writes_png_and_csv(tmp_path, capsys):
    out = tmp_path / "maps" / "kar.png"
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
            "12",
            "--n-radius",
            "15",
            "--turn",
            "right",
        ]
    )
    assert code == 0
    data = out.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 20_000
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 500 and image.shape[1] > 900
    with out.with_suffix(".csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12 * 15
    assert {r["turn"] for r in rows} == {"right"}
    assert float(rows[-1]["speed_m_s"]) == pytest.approx(1.6 * math.sqrt(G * KAR.tread_m))
    assert "wrote" in capsys.readouterr().out


def test_map_command_rejects_bad_arguments(tmp_path, capsys):
    base = ["map", "--vehicle", "kar", "--soil", "kar-dry-sand"]
    assert cli.main(base + ["--out", str(tmp_path / "m.jpg")]) == 2
    assert "--out" in capsys.readouterr().err
    assert cli.main(base + ["--out", str(tmp_path / "m.png"), "--radius-min", "-1"]) == 2
    assert "radius_min [m]" in capsys.readouterr().err
    assert not (tmp_path / "m.png").exists()


def test_figures_command_writes_every_figure(tmp_path):
    assert cli.main(["figures", "--out", str(tmp_path / "figs")]) == 0
    for name in design.FIGURES:
        path = tmp_path / "figs" / name
        data = path.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 30_000, name
        image = matplotlib.image.imread(path)
        assert image.shape[0] > 500 and image.shape[1] > 800, name


def test_figure_footer_gives_the_parameters_in_their_units():
    from tracked_env.design.plotting import describe
    from tracked_env.physics.catalogue import load_soil, load_vehicle

    line = describe(load_vehicle("kar"), load_soil("kar-dry-sand"), 0.1)
    soil = load_soil("kar-dry-sand")
    assert f"$K$ = {soil.shear_deformation_modulus_m * 1e3:.3g} mm" in line
    assert f"$c$ = {soil.cohesion_pa / 1e3:g} kPa" in line and "cm" not in line
