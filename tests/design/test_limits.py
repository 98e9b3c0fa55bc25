"""The slope tools (docs/model.md §9): straight-running limits (tracked_env.slope_limits,
`tracked-env limits`), the slope flags of `predict` and `map`, the slope map and figure.

The limits are checked against docs/model.md §9's numbers and against the independent
reference model's closed forms (tests/physics/reference_model.py, straight_limits): each
reported limit must be traversable and lie within one bisection step below the exact
limit, with the reason the reference gives just past it. The command-line flags must reach
the solver as radians.
"""

import csv
import json
import math

import numpy as np
import pytest
from reference_model import straight_limits

import tracked_env as te
from tracked_env import cli, design
from tracked_env.design.limits import ACCEL_STEP_M_S2, ANGLE_STEP_DEG, LIMIT_KEYS

KAR, CHIANG = te.load_vehicle("kar"), te.load_vehicle("chiang")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
BRIEF_KEYS = [
    "max_grade_up_deg",
    "up_reason",
    "max_grade_down_deg",
    "down_reason",
    "max_side_slope_deg",
    "side_reason",
    "max_acceleration_m_s2",
    "accel_reason",
    "max_braking_m_s2",
    "braking_reason",
]


def test_kar_on_kar_sand_matches_section_9():
    # docs/model.md §9 (V = 1 m/s, straight): climbs 24 deg not 26 (immobilised), skids down
    # 33 deg, slides on a 30 deg side slope, accelerates at 3 and brakes at 5.5 but not 6.5 m/s^2
    limits = te.slope_limits(KAR, te.load_soil("kar-dry-sand"), 1.0)
    assert 24 <= limits.max_grade_up_deg < 26 and limits.up_reason == "immobilised"
    assert limits.max_grade_down_deg < 33 and limits.down_reason == "longitudinal_skid"
    assert limits.max_side_slope_deg < 30 and limits.side_reason == "lateral_skid"
    assert limits.max_acceleration_m_s2 >= 3 and limits.accel_reason == "immobilised"
    assert 5.5 <= limits.max_braking_m_s2 < 6.5 and limits.braking_reason == "longitudinal_skid"


def test_heavy_clay_tips_over_sideways():
    # docs/model.md §9: tan(beta) = B/(2h), 42.8 deg (rollover) on heavy clay (WES 25 %)
    limits = te.slope_limits(KAR, te.load_soil("heavy-clay-25"))
    tip = math.degrees(math.atan(KAR.tread_m / (2 * KAR.cg_height_m)))
    assert tip - ANGLE_STEP_DEG < limits.max_side_slope_deg <= tip
    assert limits.max_side_slope_deg == pytest.approx(42.8, abs=ANGLE_STEP_DEG)
    assert limits.side_reason == "rollover"


@pytest.mark.parametrize(
    "vehicle, soil_name",
    [
        (KAR, "kar-dry-sand"),
        (KAR, "heavy-clay-25"),
        (CHIANG, "ehlert-sandy-loam"),
        (CHIANG, "heavy-clay-25"),
        (CHIANG, "snow-us"),
    ],
)
def test_limits_match_the_reference_closed_forms(vehicle, soil_name):
    soil = te.load_soil(soil_name)
    got = te.slope_limits(vehicle, soil, 2.0)
    want = straight_limits(vehicle, soil)
    checks = (
        ("grade_up", got.max_grade_up_deg, got.up_reason, math.degrees, ANGLE_STEP_DEG),
        ("grade_down", got.max_grade_down_deg, got.down_reason, lambda x: -math.degrees(x), ANGLE_STEP_DEG),
        ("side", got.max_side_slope_deg, got.side_reason, math.degrees, ANGLE_STEP_DEG),
        ("accel", got.max_acceleration_m_s2, got.accel_reason, float, ACCEL_STEP_M_S2),
        ("braking", got.max_braking_m_s2, got.braking_reason, lambda x: -x, ACCEL_STEP_M_S2),
    )
    for name, value, reason, convert, step in checks:
        exact, exact_reason = want[name]
        exact = convert(exact)
        # the largest traversable multiple of the step: within one step below the exact limit
        # (1e-6 relative slack for the solver's own tolerance at the boundary)
        assert exact - step * (1 + 1e-6) < value <= exact * (1 + 1e-6), name
        assert reason == exact_reason, name


def test_limits_that_cannot_run_on_level_ground():
    # sandy loam 22 % (n = 0.2): mu_r = 1.66 > tan(phi), the vehicle is immobilised on the flat
    limits = te.slope_limits(CHIANG, te.load_soil("sandy-loam-22"))
    data = limits.to_dict()
    assert all(data[key] is None for key in BRIEF_KEYS if not key.endswith("_reason"))
    assert all(data[key] == "immobilised" for key in BRIEF_KEYS if key.endswith("_reason"))


def test_to_dict_keys_and_bad_input():
    limits = te.slope_limits(KAR, te.load_soil("kar-dry-sand"))
    assert list(limits.to_dict()) == BRIEF_KEYS == list(LIMIT_KEYS)
    with pytest.raises(ValueError, match=r"speed \[m/s\]"):
        te.slope_limits(KAR, te.load_soil("kar-dry-sand"), -1.0)
    with pytest.raises(ValueError, match="soil must be a Soil"):
        te.slope_limits(KAR, "kar-dry-sand")


def test_limits_command_json_and_table(capsys):
    args = ["limits", "--vehicle", "kar", "--soil", "kar-dry-sand"]
    assert cli.main(args + ["--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data) == BRIEF_KEYS
    assert data == te.slope_limits(KAR, te.load_soil("kar-dry-sand"), 1.0).to_dict()
    assert cli.main(args + ["--speed", "3.0"]) == 0
    table = capsys.readouterr().out
    assert "V = 3 m/s" in table and "longitudinal skid" in table and "deg" in table
    assert cli.main(args + ["--speed", "0"]) == 2
    assert "speed [m/s]" in capsys.readouterr().err


# ------------------------------------------------------------------ slope flags and slope map


def test_predict_slope_flags_reach_the_solver(capsys):
    # degrees on the command line, radians in solve_turn: the JSON is the solver's to_dict()
    args = [
        "predict",
        "--vehicle",
        "kar",
        "--soil",
        "kar-dry-sand",
        "--speed",
        "2.235",
        "--radius",
        "10",
        "--turn",
        "right",
        "--grade-deg",
        "5",
        "--side-slope-deg",
        "-10",
        "--acceleration",
        "0.4",
        "--json",
    ]
    assert cli.main(args) == 0
    got = json.loads(capsys.readouterr().out)
    want = te.solve_turn(
        KAR,
        te.load_soil("kar-dry-sand"),
        2.235,
        10.0,
        turn="right",
        grade=math.radians(5.0),
        side_slope=math.radians(-10.0),
        acceleration=0.4,
    ).to_dict()
    assert got == want and got["traversable"] is True
    level = te.solve_turn(KAR, te.load_soil("kar-dry-sand"), 2.235, 10.0, turn="right").to_dict()
    assert got["normal_load_outer_n"] != level["normal_load_outer_n"]
    assert cli.main(args[:-1]) == 0
    assert "grade 5 deg, side slope -10 deg, acceleration 0.4 m/s^2" in capsys.readouterr().out
    assert cli.main(args[:11] + ["--grade-deg", "90"]) == 2
    assert "--grade-deg [deg] must be in (-90, 90)" in capsys.readouterr().err


def test_map_slope_flags_reach_the_grid(tmp_path, capsys):
    out = tmp_path / "uphill.png"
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
                "--n-speed",
                "5",
                "--n-radius",
                "6",
                "--grade-deg",
                "12",
                "--acceleration",
                "-0.5",
            ]
        )
        == 0
    )
    with out.with_suffix(".csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    speeds, radii = design.grid_axes(KAR, n_speed=5, n_radius=6)
    grid = design.solve_grid(
        KAR, te.load_soil("kar-dry-sand"), speeds, radii, grade=math.radians(12.0), acceleration=-0.5
    )
    assert [r["reason"] for r in rows] == [r or "" for r in grid.reason.ravel()]
    assert [r["thrust_outer_n"] for r in rows] == [
        "" if np.ma.is_masked(v) else repr(float(v)) for v in grid.thrust_outer_n.ravel()
    ]
    assert "traversable" in capsys.readouterr().out


def test_slope_map_command_and_grid(tmp_path, capsys):
    out = tmp_path / "slopes.png"
    code = cli.main(
        [
            "map",
            "--vehicle",
            "kar",
            "--soil",
            "kar-dry-sand",
            "--out",
            str(out),
            "--kind",
            "slope",
            "--speed",
            "1",
            "--radius",
            "inf",
            "--n-grade",
            "13",
            "--n-side",
            "9",
            "--grade-max-deg",
            "36",
            "--side-slope-max-deg",
            "40",
        ]
    )
    assert code == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    with out.with_suffix(".csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 13 * 9 and tuple(rows[0]) == design.SLOPE_CSV_COLUMNS
    grades, sides = design.slope_axes(grade_max_deg=36.0, side_slope_max_deg=40.0, n_grade=13, n_side=9)
    assert grades[6] == 0.0 and sides[4] == 0.0 and math.degrees(grades[-1]) == pytest.approx(36.0)
    for k, row in enumerate(rows):  # grade-major order; each cell is the single solve
        i, j = divmod(k, 9)
        assert float(row["grade_rad"]) == grades[i] and float(row["side_slope_rad"]) == sides[j]
        single = te.solve_turn(
            KAR,
            te.load_soil("kar-dry-sand"),
            1.0,
            math.inf,
            grade=float(grades[i]),
            side_slope=float(sides[j]),
        )
        assert row["reason"] == (single.reason or "")
    reasons = {row["reason"] for row in rows}
    # Kar on its sand (§9): 36 deg up is immobilised, 36 deg down skids, 40 deg sideways slides
    assert {"", "immobilised", "longitudinal_skid", "lateral_skid"} <= reasons
    assert "traversable" in capsys.readouterr().out
    base = ["map", "--vehicle", "kar", "--soil", "kar-dry-sand", "--out", str(out)]
    assert cli.main(base + ["--kind", "slope", "--speed", "1"]) == 2
    assert "--radius" in capsys.readouterr().err
    assert cli.main(base + ["--kind", "slope", "--speed", "1", "--radius", "10", "--grade-deg", "3"]) == 2
    assert "--grade-max-deg" in capsys.readouterr().err
    assert (
        cli.main(base + ["--kind", "slope", "--speed", "1", "--radius", "10", "--grade-max-deg", "95"]) == 2
    )
    assert "grade_max_deg [deg]" in capsys.readouterr().err
    assert cli.main(base + ["--speed", "1"]) == 2
    assert "--kind slope" in capsys.readouterr().err


def test_slope_limits_figure_is_registered_and_drawn(tmp_path):
    assert design.FIGURES["slope_limits_kar.png"] is design.figure_slope_limits
    path = design.figure_slope_limits(tmp_path / "chiang.png", "chiang", 2.0)
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 30_000
