"""Checks of the independent reference model (tests/physics/reference_model.py).

The reference is the oracle for the production solver, so it is checked here against
docs/model.md's own numbers (§7 worked examples, the mu_r = 0.0765 check, the §9
limits and worked case), closed forms, an adaptive quadrature, the level-ground reference
it extends and the model's symmetries.
"""

import functools
import math
import pathlib
import subprocess
import types

import pytest
from reference_model import (
    BRAKING_SATURATED_SLIP,
    CHIANG,
    EHLERT_LOAM,
    KAR,
    KAR_SAND,
    KING,
    KING_SAND,
    REASONS,
    RESULT_KEYS,
    driving_capacity,
    motion_resistance_coefficient,
    reference_solve,
    shear_capacity,
    slip_from_demand,
    slope_loads,
    straight_limits,
    thrust_from_slip,
    track_turning_moment,
    wong_soil,
)
from scipy.integrate import nquad

from tracked_env.physics.params import G, Soil

# docs/model.md §7. Columns: mu_t, s0 [m], F_o [N], F_i [N], i_o, i_i,
# omega_o [rad/s], omega_i [rad/s].
SECTION_7 = {
    "kar_R10": (
        (KAR, KAR_SAND, 2.235, 10.0),
        (0.46699, 0.18833, 37459.2, -23671.3, 0.02576, -0.01197, 10.0929, 7.6737),
    ),
    "chiang_R20": (
        (CHIANG, EHLERT_LOAM, 2.0, 20.0),
        (0.34995, 0.11069, 43553.8, -22153.2, 0.02385, -0.00709, 6.8093, 5.8119),
    ),
    "kar_straight": (
        (KAR, KAR_SAND, 2.0, math.inf),
        (0.0, 0.0, 6808.6, 6808.6, 0.002226, 0.002226, 7.8916, 7.8916),
    ),
}
COLUMNS = (
    "mu_t",
    "turn_centre_shift_m",
    "thrust_outer_n",
    "thrust_inner_n",
    "slip_outer",
    "slip_inner",
    "sprocket_speed_outer_rad_s",
    "sprocket_speed_inner_rad_s",
)


def test_kar_motion_resistance_from_cone_index():
    # docs/model.md §2: C_n = CI b l/(W/2) = 14.285, mu_r = 0.45/C_n + 0.045 = 0.0765.
    mu_r = motion_resistance_coefficient(KAR, KAR_SAND)
    assert mu_r == pytest.approx(0.0765, abs=5e-5)
    assert mu_r == pytest.approx(0.076, rel=0.01)  # the paper's value


def test_bekker_motion_resistance_closed_form_for_n_equal_1():
    # n = 1: z0 = p/k, R_c = b k z0^2/2, so mu_r = R_c/(W/2) = p/(2 k l), k = k_c/b + k_phi.
    soil = Soil("linear", 1000.0, 30.0, 0.02, bekker_n=1.0, bekker_kc=2e4, bekker_kphi=8e5)
    b, l = CHIANG.track_width_m, CHIANG.track_length_m
    p = CHIANG.weight_n / 2 / (b * l)
    k = 2e4 / b + 8e5
    assert motion_resistance_coefficient(CHIANG, soil) == pytest.approx(p / (2 * k * l), rel=1e-12)
    # the cone-index choice is honoured when both sets are given
    both = soil.replace(cone_index_pa=5e5, motion_resistance="cone_index")
    assert motion_resistance_coefficient(CHIANG, both) == pytest.approx(
        0.45 / (5e5 * b * l / (CHIANG.weight_n / 2)) + 0.045, rel=1e-12
    )


@pytest.mark.parametrize("case", sorted(SECTION_7))
def test_section_7_worked_examples(case):
    args, expected = SECTION_7[case]
    result = reference_solve(*args)
    assert set(result) == set(RESULT_KEYS)
    assert result["traversable"] is True and result["reason"] is None
    for key, value in zip(COLUMNS, expected):
        # docs/model.md asks for 0.5 %; the table is printed to 5-6 digits and we match it to
        # 1e-4 relative (half a unit of the last printed digit for the slips).
        assert result[key] == pytest.approx(value, rel=1e-4, abs=5e-6), key


def test_section_7_lateral_skid_example():
    result = reference_solve(KAR, KAR_SAND, 6.0, 2.0)
    assert result["traversable"] is False and result["reason"] == "lateral_skid"
    given = {k for k, v in result.items() if v is not None}
    assert given == {
        "traversable",
        "reason",
        "mu_r",
        "fmax_outer_n",
        "fmax_inner_n",
        "normal_load_outer_n",
        "normal_load_inner_n",
    }
    w, a = KAR.weight_n, 36.0 / 2.0
    w_i = w / 2 - KAR.cg_height_m * w * a / (KAR.tread_m * G)
    assert w_i < 0  # would also roll over: lateral skid is checked first
    assert result["fmax_inner_n"] == pytest.approx(
        KAR.track_width_m * KAR.track_length_m * KAR_SAND.cohesion_pa, rel=1e-12
    )


def test_thrust_slip_relation():
    fmax, k, l = 5e4, 0.025, 3.8
    # odd, continuous through the series branch, saturating at F_max
    assert thrust_from_slip(-0.01, fmax, k, l) == -thrust_from_slip(0.01, fmax, k, l)
    x = 1e-4  # series/closed-form switch
    below = thrust_from_slip(x * (1 - 1e-9) * k / l, fmax, k, l)
    above = thrust_from_slip(x * (1 + 1e-9) * k / l, fmax, k, l)
    assert below == pytest.approx(above, rel=1e-8)
    assert below == pytest.approx(fmax * x / 2, rel=1e-4)  # F ~ F_max |i| l/(2K) at small slip
    assert thrust_from_slip(-1e6, fmax, k, l) == pytest.approx(-fmax, rel=1e-8)
    f1 = driving_capacity(fmax, k, l)
    assert f1 == pytest.approx(fmax * (1 - k / l * (1 - math.exp(-l / k))), rel=1e-14)
    # inversion: driving, braking (for either direction of track travel), saturation
    for v_track in (+1.0, -1.0):
        for demand, want in ((0.3 * fmax, 0.0123), (-0.3 * fmax, -0.0123)):
            slip, ok = slip_from_demand(demand * v_track, v_track, fmax, k, l)
            assert ok and slip * want > 0
            assert thrust_from_slip(slip, fmax, k, l) == pytest.approx(
                abs(demand) * math.copysign(1, slip), rel=1e-10
            )
        assert slip_from_demand(1.001 * f1 * v_track, v_track, fmax, k, l) == (1.0, False)
        assert slip_from_demand(-1.001 * fmax * v_track, v_track, fmax, k, l) == (
            BRAKING_SATURATED_SLIP,
            False,
        )
        slip, ok = slip_from_demand(0.999999 * f1 * v_track, v_track, fmax, k, l)
        assert ok and 0.99 < slip < 1


def test_turning_moment_quadrature_against_adaptive_quadrature():
    # Kar's inner track at the §7 fixed point: the line where the sliding velocity
    # changes sign crosses the patch, the hardest case for the tensor rule.
    w, l, b, big_b, big_r, v, k = 178e3, 3.4544, 0.4445, 2.3495, 10.0, 2.235, 0.025
    a_g = v * v / big_r / G
    s0 = l * a_g / (2 * 0.46699)
    om = v / big_r
    tau = 1040 + (w / 2 - 1.27 * w * a_g / big_b) / (b * l) * math.tan(math.radians(28))
    inv_r_omega = (1 + 0.01197) / (om * (big_r - big_b / 2))
    x_c = math.sqrt(big_r**2 - s0**2) - big_b / 2
    y_lo, y_hi = -l / 2 - s0, l / 2 - s0
    gauss = track_turning_moment(x_c, y_lo, y_hi, b, om, inv_r_omega, 1.0, tau, k)

    def integrand(x, y):
        big_x, theta = x_c + x, om * (y_hi - y) * inv_r_omega
        jx = big_x * (math.cos(theta) - 1) - y * math.sin(theta)
        jy = big_x * math.sin(theta) + y * math.cos(theta) - y_hi
        vx, vy = -y * om, big_x * om - 1 / inv_r_omega
        return -y * tau * (1 - math.exp(-math.hypot(jx, jy) / k)) * vx / math.hypot(vx, vy)

    x_star = 1 / (om * inv_r_omega) - x_c
    assert abs(x_star) < b / 2
    adaptive, _ = nquad(
        integrand,
        [[-b / 2, b / 2], [y_lo, y_hi]],
        opts=[
            {"points": [x_star], "epsabs": 1e-6, "epsrel": 1e-10, "limit": 200},
            {"points": [0.0], "epsabs": 1e-4, "epsrel": 1e-10, "limit": 200},
        ],
    )
    assert gauss == pytest.approx(adaptive, rel=1e-6)
    assert gauss > 0


def test_default_accuracy_against_fine_grid():
    coarse = reference_solve(KING, KING_SAND, 0.15, 0.4)
    fine = reference_solve(KING, KING_SAND, 0.15, 0.4, n_nodes=60, n_sub=5, mu_xtol=1e-14)
    for key in COLUMNS:
        assert coarse[key] == pytest.approx(fine[key], rel=1e-5), key


def test_left_and_right_turns_are_mirror_images():
    offset = KING.replace(cg_offset_lateral_m=0.01)
    mirrored = KING.replace(cg_offset_lateral_m=-0.01)
    right = reference_solve(offset, KING_SAND, 0.1, 0.3, turn="right")
    left = reference_solve(mirrored, KING_SAND, 0.1, 0.3, turn="left")
    assert right == left
    # and the offset really matters (the outer track moves outwards for a left turn)
    other = reference_solve(offset, KING_SAND, 0.1, 0.3, turn="left")
    assert abs(other["mu_t"] - right["mu_t"]) > 1e-3 * right["mu_t"]


def test_wide_turn_tends_to_straight_running():
    # mu_t falls like 1/R (the slips, hence the sliding directions, scale with it), so
    # M_r -> 0 and a very wide turn approaches straight running.
    straight = reference_solve(CHIANG, EHLERT_LOAM, 2.0, math.inf)
    assert straight["thrust_outer_n"] == pytest.approx(
        motion_resistance_coefficient(CHIANG, EHLERT_LOAM) * CHIANG.weight_n / 2, rel=1e-12
    )
    wide = reference_solve(CHIANG, EHLERT_LOAM, 2.0, 1e7)
    wider = reference_solve(CHIANG, EHLERT_LOAM, 2.0, 1e8)
    assert wide["mu_t"] * 1e7 == pytest.approx(wider["mu_t"] * 1e8, rel=1e-4)
    for key in (
        "thrust_outer_n",
        "thrust_inner_n",
        "slip_outer",
        "slip_inner",
        "sprocket_speed_outer_rad_s",
        "sprocket_speed_inner_rad_s",
    ):
        assert wide[key] == pytest.approx(straight[key], rel=1e-4), key


def test_kinematics_and_signs_when_the_inner_track_runs_backwards():
    # R < B/2: the inner track's ground speed is negative; it drives backwards.
    v, big_r = 0.3, 0.5
    soil = wong_soil("heavy_clay_25_wes", 0.006)
    res = reference_solve(CHIANG, soil, v, big_r)
    assert res["traversable"] is True
    om, r, half_b = v / big_r, CHIANG.sprocket_radius_m, CHIANG.tread_m / 2
    assert res["sprocket_speed_inner_rad_s"] < 0 < res["sprocket_speed_outer_rad_s"]
    assert res["thrust_inner_n"] < 0 and res["slip_inner"] > 0  # driving backwards
    for side, track_speed in (("outer", om * (big_r + half_b)), ("inner", om * (big_r - half_b))):
        omega, slip = res[f"sprocket_speed_{side}_rad_s"], res[f"slip_{side}"]
        assert r * omega * (1 - slip) == pytest.approx(track_speed, rel=1e-12)  # eqs 11-12
        assert res[f"torque_{side}_nm"] == pytest.approx(res[f"thrust_{side}_n"] * r, rel=1e-12)
    assert res["mu_t"] > 1  # light vehicle on heavy clay (docs/model.md §4)
    # the fixed point satisfies eqs 5-8 with its own mu_t
    w, a_g = CHIANG.weight_n, v * v / big_r / G
    mu, l, s0 = res["mu_t"], CHIANG.track_length_m, res["turn_centre_shift_m"]
    assert s0 == pytest.approx(l * a_g / (2 * mu), rel=1e-12)
    m_r = mu * w * l / 4 * (1 - (a_g / mu) ** 2)
    assert res["thrust_outer_n"] - res["thrust_inner_n"] == pytest.approx(
        2 * CHIANG.cg_height_m * w * a_g / CHIANG.tread_m * res["mu_r"] + 2 * m_r / CHIANG.tread_m, rel=1e-12
    )


def test_rollover():
    soil = wong_soil("heavy_clay_25_wes", 0.006)
    v, big_r = 4.0, 1.5
    a_g = v * v / big_r / G
    assert (
        CHIANG.tread_m / (2 * CHIANG.cg_height_m)
        < a_g
        < soil.tan_phi
        + 2 * (CHIANG.track_width_m * CHIANG.track_length_m * soil.cohesion_pa / CHIANG.weight_n)
    )
    res = reference_solve(CHIANG, soil, v, big_r)
    assert res["reason"] == "rollover" and res["traversable"] is False
    assert {k for k, v in res.items() if v is not None} == {
        "traversable",
        "reason",
        "mu_r",
        "fmax_outer_n",
        "fmax_inner_n",
        "normal_load_outer_n",
        "normal_load_inner_n",
    }
    assert res["normal_load_inner_n"] < 0
    assert res["fmax_inner_n"] == pytest.approx(shear_capacity(CHIANG, soil, 0.0), rel=1e-12)


def _check_failed(res, failing, reason):
    assert res["traversable"] is False and res["reason"] == reason
    assert res["margin"] is None
    assert res[f"slip_{failing}"] is None and res[f"sprocket_speed_{failing}_rad_s"] is None
    for key in (
        "mu_t",
        "turn_centre_shift_m",
        "thrust_outer_n",
        "thrust_inner_n",
        "utilisation_outer",
        "utilisation_inner",
        "torque_outer_nm",
        "torque_inner_nm",
    ):
        assert res[key] is not None, key


def test_immobilised_in_a_turn():
    soil = wong_soil("clayey_soil_38_thailand", 0.025)
    res = reference_solve(CHIANG, soil, 2.0, 1.5)
    _check_failed(res, "outer", "immobilised")
    k, l = soil.shear_deformation_modulus_m, CHIANG.track_length_m
    assert res["thrust_outer_n"] > driving_capacity(res["fmax_outer_n"], k, l)
    assert res["slip_inner"] is not None and res["sprocket_speed_inner_rad_s"] > 0


def test_immobilised_straight_on_a_soil_with_huge_sinkage():
    # LLL sandy loam 22 %: n = 0.2 gives ~7.5 m sinkage and mu_r = 1.66 > tan(phi).
    soil = wong_soil("sandy_loam_22_lll", 0.025)
    res = reference_solve(CHIANG, soil, 2.0, math.inf)
    assert res["reason"] == "immobilised" and res["mu_r"] == pytest.approx(1.6575, rel=1e-4)
    assert res["slip_outer"] is None and res["slip_inner"] is None and res["margin"] is None
    assert res["utilisation_outer"] > 1
    # in a turn both tracks saturate, the turning moment vanishes and mu_t = a/g
    turn = reference_solve(CHIANG, soil, 1.0, 6.0)
    assert turn["reason"] == "immobilised"
    assert turn["mu_t"] == pytest.approx(1.0 / 6.0 / G, rel=1e-12)


def test_inner_track_skid():
    soil = wong_soil("dry_sand_lll", 0.025)
    res = reference_solve(CHIANG, soil, 4.0, 3.0)
    _check_failed(res, "inner", "inner_track_skid")
    assert res["thrust_inner_n"] < -res["fmax_inner_n"]  # braking, beyond F_max
    assert res["utilisation_inner"] > 1 > res["utilisation_outer"]
    assert res["slip_outer"] > 0


def test_lateral_skid_when_the_turn_centre_shift_would_reach_the_radius():
    # a/g = 0.085 is far below tan(phi), but the root of eq 30 would need s0 >= R.
    res = reference_solve(CHIANG, EHLERT_LOAM, 0.5, 0.3)
    assert 0.5**2 / 0.3 / G < EHLERT_LOAM.tan_phi
    assert res["reason"] == "lateral_skid" and res["mu_t"] is None


def test_turning_moment_converges_when_the_track_hardly_moves():
    # R just above B/2: the inner track's elements stay in contact for theta_max = 80 rad
    # of yaw and the shear displacement winds round the turn centre; the automatic
    # refinement along y must still give the converged moment.
    l, b, om = 0.19, 0.0508, 0.09
    inv_r_omega = 80.0 / (om * l)  # theta_max = Omega l/(r omega) = 80 rad
    args = (0.003, -l / 2, l / 2, b, om, inv_r_omega, 1.0, 2000.0, 0.03)
    default = track_turning_moment(*args)
    fine = track_turning_moment(*args, n_nodes=64, n_sub=8)
    assert default == pytest.approx(fine, rel=1e-6)
    assert default > 0


def test_largest_root_of_eq_30_is_taken():
    # Chiang with 0.1 m tracks on Ehlert's loam at R < l/2: the residual mu_t' - mu_t is
    # negative at the s0 = R bound, positive above it and crosses 0 again at the fixed
    # point; the verdict must follow its single-root neighbour (R = 1.45), not report a
    # lateral skid.
    vehicle = CHIANG.replace(track_width_m=0.1)
    results = [reference_solve(vehicle, EHLERT_LOAM, 2.0, radius) for radius in (1.45, 1.55)]
    assert [r["reason"] for r in results] == ["immobilised", "immobilised"]
    assert results[1]["turn_centre_shift_m"] < 1.55
    assert results[1]["mu_t"] == pytest.approx(results[0]["mu_t"], rel=0.05)
    assert results[1]["mu_t"] < results[0]["mu_t"]
    a_g = 4.0 / 1.55 / G
    bound = vehicle.track_length_m * a_g / (2 * 1.55)  # mu_t where s0 = R
    assert 1.1 * bound < results[1]["mu_t"]


# ----------------------------------------------------------------------------------
# docs/model.md §9: slopes and longitudinal acceleration
# ----------------------------------------------------------------------------------

HEAVY_CLAY_25 = wong_soil("heavy_clay_25_wes", 0.006)  # K as in the catalogue's heavy-clay-25
DEG = math.pi / 180


def _straight(vehicle=KAR, soil=KAR_SAND, speed=1.0, **slopes):
    return reference_solve(vehicle, soil, speed, math.inf, **slopes)


def test_section_9_limits_of_kar_on_kar_sand():
    # docs/model.md §9: V = 1 m/s, straight, a_x = 0 unless varied.
    assert _straight(grade=24 * DEG)["traversable"] is True
    assert _straight(grade=26 * DEG)["reason"] == "immobilised"
    assert _straight(grade=-33 * DEG)["reason"] == "longitudinal_skid"
    assert _straight(side_slope=30 * DEG)["reason"] == "lateral_skid"
    assert _straight(side_slope=-30 * DEG)["reason"] == "lateral_skid"
    assert _straight(acceleration=3.0)["traversable"] is True
    assert _straight(acceleration=-5.5)["traversable"] is True
    assert _straight(acceleration=-6.5)["reason"] == "longitudinal_skid"


def test_section_9_rollover_on_heavy_clay():
    # docs/model.md §9: tan(beta) = B/(2h), 42.8 deg; the lateral strength is far higher.
    limit = math.atan(KAR.tread_m / (2 * KAR.cg_height_m))
    assert math.degrees(limit) == pytest.approx(42.8, abs=0.05)
    for sign in (+1, -1):
        assert _straight(soil=HEAVY_CLAY_25, side_slope=sign * (limit - 1e-9))["traversable"] is True
        res = _straight(soil=HEAVY_CLAY_25, side_slope=sign * (limit + 1e-9))
        assert res["reason"] == "rollover"
        # the upper track is unloaded: the right one for beta > 0 (left side higher)
        upper = "inner" if sign > 0 else "outer"
        assert res[f"normal_load_{upper}_n"] < 0


# a vehicle, soil pair for each kind of limit: traction and skid (Kar's sand), cohesionless
# loam, tipping and pitch-over before the strong clay gives (heavy clay), and a soft
# cohesive soil (mu_r 0.34 > tan phi) where the lower track runs out of thrust on a side
# slope before the soil gives laterally
LIMIT_PAIRS = {
    "kar-kar_sand": (KAR, KAR_SAND),
    "chiang-ehlert": (CHIANG, EHLERT_LOAM),
    "kar-heavy_clay": (KAR, HEAVY_CLAY_25),
    "chiang-heavy_clay": (CHIANG, HEAVY_CLAY_25),
    "chiang-snow_sweden": (CHIANG, wong_soil("snow_sweden", 0.03)),
    "chiang-weak_cohesive": (
        CHIANG,
        Soil(
            "weak_cohesive",
            cohesion_pa=20e3,
            friction_angle_deg=5.0,
            shear_deformation_modulus_m=0.02,
            cone_index_pa=120e3,
        ),
    ),
}
LIMIT_INPUTS = {
    "grade_up": "grade",
    "grade_down": "grade",
    "side": "side_slope",
    "accel": "acceleration",
    "braking": "acceleration",
}


@pytest.mark.parametrize("pair", list(LIMIT_PAIRS))
def test_straight_limits_match_the_closed_forms(pair):
    vehicle, soil = LIMIT_PAIRS[pair]
    assert _straight(vehicle, soil)["traversable"] is True
    for name, (limit, reason) in straight_limits(vehicle, soil).items():
        key = LIMIT_INPUTS[name]
        for sign in (+1, -1) if name == "side" else (+1,):
            inside = _straight(vehicle, soil, **{key: sign * limit * (1 - 1e-9)})
            beyond = _straight(vehicle, soil, **{key: sign * limit * (1 + 1e-9)})
            assert inside["traversable"] is True, (name, sign, limit)
            assert beyond["reason"] == reason, (name, sign, limit)


def test_kar_section_9_limits_in_degrees():
    # the closed forms against docs/model.md §9's brackets (24 < up < 26, down < 33, side < 30)
    limits = straight_limits(KAR, KAR_SAND)
    assert 24 < math.degrees(limits["grade_up"][0]) < 26
    assert -33 < math.degrees(limits["grade_down"][0]) < -30
    assert 25 < math.degrees(limits["side"][0]) < 30
    assert 3.0 < limits["accel"][0] and -6.5 < limits["braking"][0] < -5.5
    assert [reason for _, reason in limits.values()] == [
        "immobilised",
        "longitudinal_skid",
        "lateral_skid",
        "immobilised",
        "longitudinal_skid",
    ]
    clay = straight_limits(KAR, HEAVY_CLAY_25)["side"]
    assert clay == (math.atan(KAR.tread_m / (2 * KAR.cg_height_m)), "rollover")


def test_pitch_over_before_immobilised_and_skid():
    # Chiang on heavy clay: h |L| >= N l/2 at tan(theta) = l/(2h) (55.6 deg) and at a braking
    # deceleration of g l/(2h) (14.3 m/s^2), both below the traction and skid limits.
    pitch = math.atan(CHIANG.track_length_m / (2 * CHIANG.cg_height_m))
    limits = straight_limits(CHIANG, HEAVY_CLAY_25)
    assert limits["grade_up"] == (pitch, "rollover") and limits["grade_down"] == (-pitch, "rollover")
    decel = G * CHIANG.track_length_m / (2 * CHIANG.cg_height_m)
    assert limits["braking"] == (-decel, "rollover")
    assert _straight(CHIANG, HEAVY_CLAY_25, grade=-pitch - 1e-9)["reason"] == "rollover"
    # in a turn too, where the fixed point is sought first (rule 1 before rule 2)
    res = reference_solve(CHIANG, HEAVY_CLAY_25, 1.0, 10.0, grade=pitch + 1e-6)
    assert res["reason"] == "rollover" and res["mu_t"] is None


def test_verdict_order_rollover_before_immobilised():
    # Kar's sand at 55 deg: the pitch-over rule holds (h sin > l cos/2) and the tracks could
    # not climb either; rollover is reported.
    theta = 55 * DEG
    assert theta > straight_limits(KAR, KAR_SAND)["grade_up"][0]
    assert KAR.cg_height_m * math.sin(theta) >= math.cos(theta) * KAR.track_length_m / 2
    assert _straight(grade=theta)["reason"] == "rollover"
    assert REASONS == ("lateral_skid", "rollover", "immobilised", "longitudinal_skid", "inner_track_skid")


def test_section_9_worked_example():
    # docs/model.md §9: Kar, Kar's sand, V 2.235, R 10 left, beta = +10 deg (outer side lower).
    res = reference_solve(KAR, KAR_SAND, 2.235, 10.0, side_slope=10 * DEG)
    assert res["traversable"] is True
    assert res["mu_t"] == pytest.approx(0.6159, abs=5e-5)
    assert res["turn_centre_shift_m"] == pytest.approx(0.6395, abs=5e-5)
    assert res["thrust_outer_n"] == pytest.approx(42_839, abs=0.5)
    assert res["thrust_inner_n"] == pytest.approx(-28_933, abs=0.5)
    # the fixed point satisfies §9's s0 and eq 30 with Q/N in place of a/g
    loads = slope_loads(KAR, 2.235, 10.0, side_slope=10 * DEG)
    q = loads["Q"] / loads["N"]
    assert res["turn_centre_shift_m"] == pytest.approx(KAR.track_length_m * q / (2 * res["mu_t"]), rel=1e-12)
    assert (res["normal_load_outer_n"], res["normal_load_inner_n"]) == (loads["W_o"], loads["W_i"])


def test_section_9_loads():
    # N, Q, L and the track loads for a left and a right turn and straight running.
    theta, beta, a_x, v, big_r = 0.2, 0.15, -1.5, 3.0, 12.0
    w, h, big_b = CHIANG.weight_n, CHIANG.cg_height_m, CHIANG.tread_m
    a_g = v * v / big_r / G
    for turn, beta_out in (("left", beta), ("right", -beta)):
        loads = slope_loads(CHIANG, v, big_r, turn, theta, beta, a_x)
        assert loads["N"] == pytest.approx(w * math.cos(theta) * math.cos(beta), rel=1e-15)
        assert loads["Q"] == pytest.approx(w * a_g + w * math.cos(theta) * math.sin(beta_out), rel=1e-15)
        assert loads["L"] == pytest.approx(w * math.sin(theta) + w * a_x / G, rel=1e-15)
        assert loads["W_o"] + loads["W_i"] == pytest.approx(loads["N"], rel=1e-15)
        assert loads["W_o"] - loads["W_i"] == pytest.approx(2 * h * loads["Q"] / big_b, rel=1e-14)
    straight = slope_loads(CHIANG, v, math.inf, "right", theta, beta, a_x)
    assert straight == slope_loads(CHIANG, v, math.inf, "left", theta, beta, a_x)
    assert straight["Q"] == w * math.cos(theta) * math.sin(beta)  # left-turn convention
    # level ground at constant speed: §2's loads
    level = slope_loads(CHIANG, v, big_r)
    transfer = h * w * v * v / big_r / (big_b * G)
    assert (level["N"], level["L"]) == (w, 0.0)
    assert level["W_o"] == pytest.approx(w / 2 + transfer, rel=1e-15)
    assert level["W_i"] == pytest.approx(w / 2 - transfer, rel=1e-15)


def test_straight_running_on_a_slope_closed_form():
    # F_j = W_j mu_r + L/2, mu_r from N/2; the slips invert eq 13 with each track's F_max.
    theta, beta, a_x = 8 * DEG, -6 * DEG, 0.7
    res = _straight(CHIANG, EHLERT_LOAM, 2.0, grade=theta, side_slope=beta, acceleration=a_x)
    loads = slope_loads(CHIANG, 2.0, math.inf, "left", theta, beta, a_x)
    mu_r = motion_resistance_coefficient(CHIANG, EHLERT_LOAM, loads["N"] / 2)
    assert res["mu_r"] == mu_r and mu_r < motion_resistance_coefficient(CHIANG, EHLERT_LOAM)
    assert res["traversable"] is True and res["mu_t"] == 0 and res["turn_centre_shift_m"] == 0
    k, l, r = EHLERT_LOAM.shear_deformation_modulus_m, CHIANG.track_length_m, CHIANG.sprocket_radius_m
    for side, load in (("outer", loads["W_o"]), ("inner", loads["W_i"])):
        force = load * mu_r + loads["L"] / 2
        fmax = shear_capacity(CHIANG, EHLERT_LOAM, load)
        assert res[f"thrust_{side}_n"] == pytest.approx(force, rel=1e-15)
        assert res[f"fmax_{side}_n"] == pytest.approx(fmax, rel=1e-15)
        assert thrust_from_slip(res[f"slip_{side}"], fmax, k, l) == pytest.approx(force, rel=1e-10)
        assert r * res[f"sprocket_speed_{side}_rad_s"] * (1 - res[f"slip_{side}"]) == pytest.approx(
            2.0, rel=1e-14
        )
    # beta < 0: the left (inner) side is lower and carries more
    assert res["normal_load_inner_n"] > res["normal_load_outer_n"]
    assert res["margin"] == pytest.approx(1 - max(res["utilisation_outer"], res["utilisation_inner"]))


def test_turns_on_slopes_reach_the_braking_reasons():
    # Downhill in a turn the inner track (F_i = F_o - 2 M_r/B) skids first (rule 5); steeper,
    # the outer one too and rule 4 (longitudinal_skid) comes first.
    inner = reference_solve(KAR, KAR_SAND, 2.0, 30.0, grade=-34 * DEG)
    assert inner["reason"] == "inner_track_skid"
    assert inner["thrust_inner_n"] < -inner["fmax_inner_n"]
    assert -inner["fmax_outer_n"] < inner["thrust_outer_n"] < 0 and inner["slip_outer"] < 0
    both = reference_solve(KAR, KAR_SAND, 2.0, 30.0, grade=-38 * DEG)
    assert both["reason"] == "longitudinal_skid"
    assert both["thrust_outer_n"] < -both["fmax_outer_n"]
    assert both["slip_outer"] is None and both["sprocket_speed_outer_rad_s"] is None
    # uphill the outer track runs out of thrust
    up = reference_solve(KAR, KAR_SAND, 2.0, 10.0, grade=20 * DEG)
    assert up["reason"] == "immobilised"
    assert up["thrust_outer_n"] > driving_capacity(
        up["fmax_outer_n"], KAR_SAND.shear_deformation_modulus_m, KAR.track_length_m
    )


def test_slope_pulling_inward_gives_a_negative_shift():
    # beta_out < 0 (the inner side lower): Q < 0 and s0 = l Q/(2 mu_t N) < 0; |s0| >= R is a
    # lateral skid like s0 >= R on level ground.
    res = reference_solve(CHIANG, EHLERT_LOAM, 0.5, 0.5, side_slope=-10 * DEG)
    loads = slope_loads(CHIANG, 0.5, 0.5, "left", 0.0, -10 * DEG)
    assert loads["Q"] < 0 and loads["W_i"] > loads["W_o"]
    assert res["traversable"] is True and -0.5 < res["turn_centre_shift_m"] < 0
    assert res["turn_centre_shift_m"] == pytest.approx(
        CHIANG.track_length_m * loads["Q"] / (2 * res["mu_t"] * loads["N"]), rel=1e-12
    )
    assert res["mu_t"] > abs(loads["Q"]) / loads["N"]
    steeper = reference_solve(CHIANG, EHLERT_LOAM, 0.5, 0.5, side_slope=-14 * DEG)
    assert steeper["reason"] == "lateral_skid" and steeper["mu_t"] is None
    assert abs(slope_loads(CHIANG, 0.5, 0.5, "left", 0.0, -14 * DEG)["Q"]) < (
        CHIANG.weight_n * math.cos(14 * DEG) * EHLERT_LOAM.tan_phi
    )  # not the closed form


def test_slope_balancing_the_centrifugal_load():
    # sin(beta_out) = -a/(g cos theta): Q = 0, no lateral demand, s0 = 0, and eq 30 gives
    # mu_t = m, i.e. mu_t = 4 (M_r,o + M_r,i)/(N l) with M_r = mu_t N l/4.
    v, big_r = 2.0, 10.0
    beta = -math.asin(v * v / big_r / G)
    loads = slope_loads(CHIANG, v, big_r, "left", 0.0, beta)
    assert abs(loads["Q"]) < 1e-9 * CHIANG.weight_n
    res = reference_solve(CHIANG, EHLERT_LOAM, v, big_r, side_slope=beta)
    assert res["traversable"] is True
    assert abs(res["turn_centre_shift_m"]) < 1e-9
    assert res["thrust_outer_n"] - res["thrust_inner_n"] == pytest.approx(
        2 * res["mu_t"] * loads["N"] * CHIANG.track_length_m / 4 / CHIANG.tread_m, rel=1e-9
    )


def test_slopes_mirror_symmetry():
    # a right turn with -beta and -c_x is the left turn with beta and c_x, number for number
    offset = KING.replace(cg_offset_lateral_m=0.01)
    mirrored = KING.replace(cg_offset_lateral_m=-0.01)
    slopes = {"grade": 6 * DEG, "acceleration": 0.3}
    right = reference_solve(offset, KING_SAND, 0.1, 0.3, turn="right", side_slope=-7 * DEG, **slopes)
    left = reference_solve(mirrored, KING_SAND, 0.1, 0.3, turn="left", side_slope=7 * DEG, **slopes)
    assert right == left and right["traversable"] is True
    # straight running: beta -> -beta swaps the right (outer) and left (inner) tracks
    plus = _straight(CHIANG, EHLERT_LOAM, 2.0, side_slope=9 * DEG, **slopes)
    minus = _straight(CHIANG, EHLERT_LOAM, 2.0, side_slope=-9 * DEG, **slopes)
    assert plus["normal_load_outer_n"] > plus["normal_load_inner_n"]
    for key in RESULT_KEYS:
        swapped = key.replace("outer", "@").replace("inner", "outer").replace("@", "inner")
        if isinstance(plus[key], float):
            assert plus[key] == pytest.approx(minus[swapped], rel=1e-14), key
        else:
            assert plus[key] == minus[swapped], key


def test_slope_inputs_are_checked():
    for bad in (
        {"grade": math.pi / 2},
        {"side_slope": -2.0},
        {"grade": math.nan},
        {"acceleration": math.inf},
    ):
        with pytest.raises(ValueError, match=next(iter(bad))):
            reference_solve(KAR, KAR_SAND, 1.0, 10.0, **bad)


# The level-ground reference this module extends, as it was before §9 (commit
# 5fb867b): with zero grade, side slope and acceleration the extended reference must give
# its numbers to round-off (docs/model.md §9).
LEVEL_REFERENCE_COMMIT = "5fb867b2e5eb3f5911e88a826659cd8d40babdf0"
LEVEL_CASES = {
    "kar_R10": (KAR, KAR_SAND, 2.235, 10.0, "left"),
    "chiang_R20_right": (CHIANG, EHLERT_LOAM, 2.0, 20.0, "right"),
    "kar_straight": (KAR, KAR_SAND, 2.0, math.inf, "left"),
    "king_offset_R_below_half_tread": (KING.replace(cg_offset_lateral_m=0.01), KING_SAND, 0.1, 0.05, "right"),
    "lateral_skid": (KAR, KAR_SAND, 6.0, 2.0, "left"),
    "lateral_skid_shift": (CHIANG, EHLERT_LOAM, 0.5, 0.3, "left"),
    "rollover": (CHIANG, HEAVY_CLAY_25, 4.0, 1.5, "left"),
    "immobilised": (CHIANG, wong_soil("clayey_soil_38_thailand", 0.025), 2.0, 1.5, "left"),
    "immobilised_straight": (CHIANG, wong_soil("sandy_loam_22_lll", 0.025), 2.0, math.inf, "left"),
    "inner_track_skid": (CHIANG, wong_soil("dry_sand_lll", 0.025), 4.0, 3.0, "left"),
}


@functools.lru_cache(maxsize=None)
def _level_reference():
    """The pre-section-9 reference module, read from the git history (skip without it)."""
    root = pathlib.Path(__file__).resolve().parents[2]
    try:
        source = subprocess.run(
            ["git", "-C", str(root), "show", f"{LEVEL_REFERENCE_COMMIT}:tests/physics/reference_model.py"],
            capture_output=True,
            text=True,
            check=True,
            timeout=30,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        pytest.skip("the git history holding the level-ground reference is not available")
    module = types.ModuleType("level_reference_model")
    exec(compile(source, "level_reference_model.py", "exec"), module.__dict__)
    return module


@pytest.mark.parametrize("name", list(LEVEL_CASES))
def test_zero_slopes_reduce_to_the_level_ground_reference(name):
    vehicle, soil, speed, radius, turn = LEVEL_CASES[name]
    quadrature = {"n_nodes": 16, "n_sub": 2}  # the same (coarse) rule for both: speed
    old = _level_reference().reference_solve(vehicle, soil, speed, radius, turn=turn, **quadrature)
    new = reference_solve(
        vehicle, soil, speed, radius, turn=turn, grade=0.0, side_slope=0.0, acceleration=0.0, **quadrature
    )
    assert set(new) == set(old) | {"normal_load_outer_n", "normal_load_inner_n"}
    for key, value in old.items():
        if isinstance(value, float):
            assert new[key] == pytest.approx(value, rel=1e-10, abs=1e-12), key
        else:
            assert new[key] == value, key
    loads = slope_loads(vehicle, speed, radius, turn)
    assert (new["normal_load_outer_n"], new["normal_load_inner_n"]) == (loads["W_o"], loads["W_i"])
