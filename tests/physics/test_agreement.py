"""Agreement of the production solver with the independent reference model.

``tracked_env.solve_turn`` is compared with ``reference_model.reference_solve`` on
cases that are *not* docs/model.md §7's examples: King's rig (c_y = 0.02 m) on
King's sand (Bekker), the Chiang vehicle on Wong-table soils, right turns and CG
offsets, R < B/2 (inner track running backwards), the cone-index choice, and a case
for every verdict reason. Floats must agree to 1 % (relative, with a small absolute
floor per quantity for values near 0); None must match None; reasons must match.
"""

import functools
import math

import pytest
from reference_model import CHIANG, EHLERT_LOAM, KING, KING_SAND, RESULT_KEYS, reference_solve, wong_soil

from tracked_env import Quadrature, solve_turn

KING_OFFSET = KING.replace(cg_offset_lateral_m=0.01)
CHIANG_OFFSET = CHIANG.replace(cg_offset_lateral_m=0.15, cg_offset_longitudinal_m=-0.2)
# K from docs/model.md §6's typical values: 1 cm firm sand, 2-2.5 cm loose sand and
# loams, 0.6 cm compact clay, 2.5-3 cm wet clay and snow.
DRY_SAND = wong_soil("dry_sand_lll", 0.025)
HEAVY_CLAY = wong_soil("heavy_clay_25_wes", 0.006)
SANDY_LOAM_22 = wong_soil("sandy_loam_22_lll", 0.025)  # n = 0.2: mu_r = 1.66
CONE_INDEX_CHOICE = wong_soil("rubicon_sandy_loam_43", 0.02).replace(
    cone_index_pa=6e5, motion_resistance="cone_index"
)

CASES = {  # name: (vehicle, soil, speed [m/s], radius [m], turn, expected reason)
    "king_left": (KING, KING_SAND, 0.1, 0.3, "left", None),
    "king_offset_right": (KING_OFFSET, KING_SAND, 0.15, 0.4, "right", None),
    "king_offset_left": (KING_OFFSET, KING_SAND, 0.15, 0.4, "left", None),
    "king_R_below_half_tread": (KING, KING_SAND, 0.1, 0.05, "left", None),
    "king_offset_R_below_half_tread_right": (KING_OFFSET, KING_SAND, 0.1, 0.05, "right", None),
    "king_straight": (KING, KING_SAND, 0.2, math.inf, "left", None),
    # R 2.3 mm above B/2: the inner track hardly moves and its elements wind ~80 rad
    # round the turn centre (the solver's default quadrature was 1.9 % off here once)
    "king_R_just_above_half_tread": (KING, wong_soil("snow_us", 0.03), 0.0104, 0.1166, "left", None),
    "chiang_dry_sand": (CHIANG, DRY_SAND, 2.0, 10.0, "left", None),
    "chiang_sandy_loam_23_michigan": (
        CHIANG,
        wong_soil("sandy_loam_23_michigan", 0.02),
        3.0,
        15.0,
        "left",
        None,
    ),
    "chiang_snow_us_right": (CHIANG, wong_soil("snow_us", 0.03), 1.0, 5.0, "right", None),
    "chiang_lete_sand": (CHIANG, wong_soil("lete_sand", 0.01), 2.0, 8.0, "left", None),
    "chiang_offset_north_gower_right": (
        CHIANG_OFFSET,
        wong_soil("north_gower_clayey_loam_46", 0.02),
        2.0,
        6.0,
        "right",
        None,
    ),
    "chiang_cone_index_choice": (CHIANG, CONE_INDEX_CHOICE, 1.5, 12.0, "left", None),
    "chiang_heavy_clay_R_below_half_tread": (CHIANG, HEAVY_CLAY, 0.3, 0.5, "left", None),
    "immobilised_above_a_second_root": (
        CHIANG.replace(track_width_m=0.1),
        EHLERT_LOAM,
        2.0,
        1.6,
        "left",
        "immobilised",
    ),
    "immobilised_outer_track": (
        CHIANG,
        wong_soil("clayey_soil_38_thailand", 0.025),
        2.0,
        1.5,
        "left",
        "immobilised",
    ),
    "immobilised_both_tracks": (CHIANG, SANDY_LOAM_22, 1.0, 6.0, "left", "immobilised"),
    "immobilised_straight": (CHIANG, SANDY_LOAM_22, 2.0, math.inf, "left", "immobilised"),
    "inner_track_skid": (CHIANG, DRY_SAND, 4.0, 3.0, "left", "inner_track_skid"),
    "rollover": (CHIANG, HEAVY_CLAY, 4.0, 1.5, "left", "rollover"),
    "lateral_skid_closed_form": (CHIANG, wong_soil("snow_sweden", 0.03), 5.0, 3.0, "left", "lateral_skid"),
    "lateral_skid_shift_reaches_radius": (CHIANG, EHLERT_LOAM, 0.5, 0.3, "left", "lateral_skid"),
    # W_i < 0 (a/g = 1.1 >= B/(2h) = 0.977) but the fixed point needs s0 >= R: docs/model.md
    # §5 puts that under rule 1, ahead of rollover
    "lateral_skid_before_rollover": (
        CHIANG,
        HEAVY_CLAY,
        math.sqrt(1.1 * 9.81 * 0.5),
        0.5,
        "left",
        "lateral_skid",
    ),
}


def _floors(vehicle, speed):
    """Absolute tolerance per key for values near 0 (SI)."""
    w, r = vehicle.weight_n, vehicle.sprocket_radius_m
    force = 1e-5 * w
    return {
        "mu_t": 1e-5,
        "mu_r": 1e-6,
        "turn_centre_shift_m": 1e-6 * vehicle.track_length_m,
        "thrust_outer_n": force,
        "thrust_inner_n": force,
        "fmax_outer_n": force,
        "fmax_inner_n": force,
        "utilisation_outer": 1e-5,
        "utilisation_inner": 1e-5,
        "margin": 1e-5,
        "slip_outer": 1e-6,
        "slip_inner": 1e-6,
        "sprocket_speed_outer_rad_s": 1e-5 * speed / r,
        "sprocket_speed_inner_rad_s": 1e-5 * speed / r,
        "torque_outer_nm": force * r,
        "torque_inner_nm": force * r,
    }


def _compare(got, want, rel, floors):
    """List of disagreements between two result dicts (empty when they agree)."""
    bad = []
    if got["reason"] != want["reason"] or got["traversable"] is not want["traversable"]:
        bad.append(f"verdict: solver {got['reason']!r}, reference {want['reason']!r}")
    for key, abs_tol in floors.items():
        if want[key] is None or got[key] is None:
            if want[key] is not got[key]:
                bad.append(f"{key}: solver {got[key]!r}, reference {want[key]!r}")
        elif got[key] != pytest.approx(want[key], rel=rel, abs=abs_tol):
            bad.append(f"{key}: solver {got[key]!r}, reference {want[key]!r}")
    return bad


@functools.lru_cache(maxsize=None)
def _reference(name):
    vehicle, soil, speed, radius, turn, _ = CASES[name]
    return reference_solve(vehicle, soil, speed, radius, turn=turn)


@pytest.mark.parametrize("name", list(CASES))
def test_solver_agrees_with_reference(name):
    vehicle, soil, speed, radius, turn, reason = CASES[name]
    want = _reference(name)
    got = solve_turn(vehicle, soil, speed, radius, turn=turn).to_dict()
    assert want["reason"] == reason  # the case tests what it says
    assert set(got) == set(RESULT_KEYS)
    bad = _compare(got, want, 0.01, _floors(vehicle, speed))
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("name", list(CASES))
def test_solver_with_fine_quadrature_matches_reference_closely(name):
    # With a fine quadrature the two implementations agree to ~1e-6 (1e-4 where a braking
    # track saturates at i = -100 and its elements wind hundreds of rad round the turn
    # centre): a difference at the default settings is quadrature error, not another model.
    vehicle, soil, speed, radius, turn, _ = CASES[name]
    want = _reference(name)
    got = solve_turn(
        vehicle, soil, speed, radius, turn=turn, quadrature=Quadrature(n_y=20, n_x=12, tol=1e-9)
    ).to_dict()
    floors = {key: tol * 1e-1 for key, tol in _floors(vehicle, speed).items()}
    bad = _compare(got, want, 1e-4, floors)
    assert not bad, "; ".join(bad)
