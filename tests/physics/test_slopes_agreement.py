"""Agreement of the production solver with the independent reference on slopes (docs/model.md §9).

``tracked_env.solve_turn`` with ``grade``, ``side_slope`` and ``acceleration`` is compared
with ``reference_model.reference_solve`` on cases of every verdict: traversable (uphill,
downhill, on a side slope either way, turn centre shifted inwards, the slope balancing the
centrifugal load, R < B/2, King's rig with c_y and a CG offset), lateral skid (closed form,
straight and turning, and |s0| >= R with s0 < 0), rollover sideways and pitch-over, an
immobilised track (uphill, the lower track on a side slope, an inward right turn),
longitudinal skid (downhill and braking, straight and turning) and inner-track skid. The
tolerances are those of test_agreement.py (1 % at the default quadrature, 1e-4 at the
solver's FINE_QUADRATURE: with both tracks braking at the saturated slip i = -100 the
elements wind round the turn centre and the 20 x 12 rule of test_agreement.py is 3e-4 off
while FINE_QUADRATURE agrees to 2e-6), with the normal loads W_o, W_i compared too; the
solvers must also agree across ``solve_turns`` broadcasting the slope inputs.

Two cases pin down the rules of docs/model.md §4 that the slopes brought up:
- ``chiang_inward_shift``: R < B/2 with a slope pulling the turn centre inwards to
  |s0| = 0.98 R; the default rule without the refinement of R < B/2 (kernel.PIVOT_REFINE)
  was 1.4 % off in slip and margin against FINE_QUADRATURE.
- ``inner_track_skid_downhill_turn``: eq 30 has three roots here, mu_t = 0.0394 and 0.1288
  (both stable) and 0.1005; the solution is the largest (the reference scans for it), where
  the inner track brakes beyond F_max. The solver's guess-led search lands on 0.0394, where
  both tracks do (longitudinal_skid), and its descent from the top of the bracket, run
  because a track is beyond capacity there, finds 0.1288 (tests/physics/test_largest_root.py
  checks many more such cases).
"""

import functools
import math

import numpy as np
import pytest
from reference_model import (
    CHIANG,
    EHLERT_LOAM,
    KAR,
    KAR_SAND,
    KING,
    KING_SAND,
    RESULT_KEYS,
    reference_solve,
    wong_soil,
)
from test_agreement import _compare, _floors

from tracked_env import FINE_QUADRATURE, REASONS, Soil, solve_turn, solve_turns

DEG = math.pi / 180
HEAVY_CLAY = wong_soil("heavy_clay_25_wes", 0.006)
KING_OFFSET = KING.replace(cg_offset_lateral_m=0.01)
# mu_r = 0.34 > tan(5 deg): on a side slope the lower track runs out of thrust first
WEAK_COHESIVE = Soil(
    "weak_cohesive",
    cohesion_pa=20e3,
    friction_angle_deg=5.0,
    shear_deformation_modulus_m=0.02,
    cone_index_pa=120e3,
)
BALANCING = -math.asin(2.0**2 / 10.0 / 9.81)  # sin(beta_out) = -a/g: Q = 0 at V 2, R 10

CASES = {  # name: (vehicle, soil, V [m/s], R [m], turn, grade, side slope [rad], a_x [m/s^2], reason)
    "kar_worked_side_slope": (KAR, KAR_SAND, 2.235, 10.0, "left", 0.0, 10 * DEG, 0.0, None),
    "kar_right_turn_side_slope_inward": (KAR, KAR_SAND, 2.235, 10.0, "right", 0.0, 10 * DEG, 0.0, None),
    "kar_uphill_turn": (KAR, KAR_SAND, 2.0, 10.0, "left", 15 * DEG, 0.0, 0.0, None),
    "kar_downhill_turn_braking": (KAR, KAR_SAND, 2.0, 20.0, "left", -10 * DEG, 0.0, -1.0, None),
    "chiang_inward_shift": (CHIANG, EHLERT_LOAM, 0.5, 0.5, "left", 0.0, -10 * DEG, 0.0, None),
    "chiang_slope_balances_centrifugal": (CHIANG, EHLERT_LOAM, 2.0, 10.0, "left", 0.0, BALANCING, 0.0, None),
    "chiang_straight_all_three": (CHIANG, EHLERT_LOAM, 2.0, math.inf, "left", 8 * DEG, -6 * DEG, 0.7, None),
    "chiang_straight_right_is_left": (
        CHIANG,
        EHLERT_LOAM,
        2.0,
        math.inf,
        "right",
        8 * DEG,
        -6 * DEG,
        0.7,
        None,
    ),
    "chiang_heavy_clay_R_below_half_tread": (
        CHIANG,
        HEAVY_CLAY,
        0.3,
        0.5,
        "left",
        5 * DEG,
        -5 * DEG,
        0.3,
        None,
    ),
    "king_all_three": (KING, KING_SAND, 0.1, 0.3, "left", 5 * DEG, 5 * DEG, 0.2, None),
    "king_offset_right_all_three": (
        KING_OFFSET,
        KING_SAND,
        0.15,
        0.4,
        "right",
        -4 * DEG,
        6 * DEG,
        -0.3,
        None,
    ),
    "lateral_skid_straight": (KAR, KAR_SAND, 1.0, math.inf, "left", 0.0, 30 * DEG, 0.0, "lateral_skid"),
    "lateral_skid_turn": (CHIANG, EHLERT_LOAM, 2.0, 10.0, "left", 0.0, 26 * DEG, 0.0, "lateral_skid"),
    "lateral_skid_negative_shift_reaches_radius": (
        CHIANG,
        EHLERT_LOAM,
        0.5,
        0.5,
        "left",
        0.0,
        -14 * DEG,
        0.0,
        "lateral_skid",
    ),
    "rollover_sideways_straight": (KAR, HEAVY_CLAY, 1.0, math.inf, "left", 0.0, -43 * DEG, 0.0, "rollover"),
    "rollover_sideways_turn": (CHIANG, HEAVY_CLAY, 1.0, 10.0, "left", 0.0, 45 * DEG, 0.0, "rollover"),
    "rollover_pitch_over_climbing": (
        CHIANG,
        HEAVY_CLAY,
        1.0,
        math.inf,
        "left",
        56 * DEG,
        0.0,
        0.0,
        "rollover",
    ),
    "rollover_pitch_over_braking_turn": (CHIANG, HEAVY_CLAY, 1.0, 10.0, "left", 0.0, 0.0, -14.5, "rollover"),
    "immobilised_climbing": (KAR, KAR_SAND, 1.0, math.inf, "left", 26 * DEG, 0.0, 0.0, "immobilised"),
    "immobilised_accelerating": (KAR, KAR_SAND, 1.0, math.inf, "left", 0.0, 0.0, 4.7, "immobilised"),
    "immobilised_uphill_turn": (KAR, KAR_SAND, 2.0, 10.0, "left", 20 * DEG, 0.0, 0.0, "immobilised"),
    "immobilised_lower_track_side_slope": (
        CHIANG,
        WEAK_COHESIVE,
        1.0,
        math.inf,
        "left",
        0.0,
        15 * DEG,
        0.0,
        "immobilised",
    ),
    "immobilised_inward_right_turn": (
        CHIANG,
        EHLERT_LOAM,
        2.0,
        10.0,
        "right",
        0.0,
        26 * DEG,
        0.0,
        "immobilised",
    ),
    "longitudinal_skid_downhill": (
        KAR,
        KAR_SAND,
        1.0,
        math.inf,
        "left",
        -33 * DEG,
        0.0,
        0.0,
        "longitudinal_skid",
    ),
    "longitudinal_skid_braking": (KAR, KAR_SAND, 1.0, math.inf, "left", 0.0, 0.0, -6.5, "longitudinal_skid"),
    "longitudinal_skid_downhill_turn": (
        KAR,
        KAR_SAND,
        2.0,
        30.0,
        "left",
        -38 * DEG,
        0.0,
        0.0,
        "longitudinal_skid",
    ),
    "longitudinal_skid_braking_turn": (KAR, KAR_SAND, 2.0, 30.0, "left", 0.0, 0.0, -7.5, "longitudinal_skid"),
    "inner_track_skid_downhill_turn": (
        KAR,
        KAR_SAND,
        2.0,
        30.0,
        "left",
        -34 * DEG,
        0.0,
        0.0,
        "inner_track_skid",
    ),
    "inner_track_skid_side_slope": (
        CHIANG,
        EHLERT_LOAM,
        2.0,
        10.0,
        "left",
        0.0,
        22 * DEG,
        0.0,
        "inner_track_skid",
    ),
}


def _slope_floors(vehicle, speed):
    force = 1e-5 * vehicle.weight_n
    return {**_floors(vehicle, speed), "normal_load_outer_n": force, "normal_load_inner_n": force}


def _inputs(name):
    vehicle, soil, speed, radius, turn, grade, side, accel, _ = CASES[name]
    return (vehicle, soil, speed, radius), {
        "turn": turn,
        "grade": grade,
        "side_slope": side,
        "acceleration": accel,
    }


@functools.lru_cache(maxsize=None)
def _reference(name):
    args, kwargs = _inputs(name)
    return reference_solve(*args, **kwargs)


def test_every_reason_is_covered():
    assert {CASES[name][-1] for name in CASES} == {None, *REASONS}


@pytest.mark.parametrize("name", list(CASES))
def test_solver_agrees_with_reference_on_slopes(name):
    args, kwargs = _inputs(name)
    want = _reference(name)
    got = solve_turn(*args, **kwargs).to_dict()
    assert want["reason"] == CASES[name][-1]  # the case tests what it says
    assert set(got) == set(RESULT_KEYS)
    bad = _compare(got, want, 0.01, _slope_floors(args[0], args[2]))
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("name", list(CASES))
def test_solver_with_fine_quadrature_matches_reference_closely_on_slopes(name):
    args, kwargs = _inputs(name)
    want = _reference(name)
    got = solve_turn(*args, **kwargs, quadrature=FINE_QUADRATURE).to_dict()
    floors = {key: tol * 1e-1 for key, tol in _slope_floors(args[0], args[2]).items()}
    bad = _compare(got, want, 1e-4, floors)
    assert not bad, "; ".join(bad)


def test_batched_slopes_agree_with_single_solves():
    # solve_turns broadcasts grade, side slope and acceleration with speeds and radii: every
    # element is the single solve's number (the batched path is the same kernel)
    grades = np.array([-20.0, 0.0, 15.0])[:, None] * DEG
    sides = np.array([-12.0, 0.0, 10.0, 30.0])[None, :] * DEG
    batch = solve_turns(KAR, KAR_SAND, 2.235, 10.0, grade=grades, side_slope=sides, acceleration=0.5)
    assert batch.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            single = solve_turn(
                KAR,
                KAR_SAND,
                2.235,
                10.0,
                grade=float(grades[i, 0]),
                side_slope=float(sides[0, j]),
                acceleration=0.5,
            ).to_dict()
            assert batch.reason[i, j] == single["reason"]
            for key in ("mu_t", "thrust_outer_n", "normal_load_inner_n"):
                value = batch.values[key][i, j]
                assert (single[key] is None) == bool(np.ma.is_masked(value)), key
                if single[key] is not None:
                    assert float(value) == single[key], key
