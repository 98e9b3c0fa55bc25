"""Checks of the independent reference model (tests/reference_model.py).

The reference is the oracle for the production solver, so it is checked here against
MODEL.md's own numbers (section 7 worked examples, the mu_r = 0.0765 check), closed
forms, an adaptive quadrature and the model's symmetries.
"""

import math

import pytest
from scipy.integrate import nquad

from reference_model import (CHIANG, EHLERT_LOAM, KAR, KAR_SAND, KING, KING_SAND,
                             BRAKING_SATURATED_SLIP, RESULT_KEYS, driving_capacity,
                             motion_resistance_coefficient, reference_solve, shear_capacity,
                             slip_from_demand, thrust_from_slip, track_turning_moment, wong_soil)
from tracked_env.physics.params import G, Soil

# MODEL.md section 7. Columns: mu_t, s0 [m], F_o [N], F_i [N], i_o, i_i,
# omega_o [rad/s], omega_i [rad/s].
SECTION_7 = {
    "kar_R10": ((KAR, KAR_SAND, 2.235, 10.0),
                (0.46699, 0.18833, 37459.2, -23671.3, 0.02576, -0.01197, 10.0929, 7.6737)),
    "chiang_R20": ((CHIANG, EHLERT_LOAM, 2.0, 20.0),
                   (0.34995, 0.11069, 43553.8, -22153.2, 0.02385, -0.00709, 6.8093, 5.8119)),
    "kar_straight": ((KAR, KAR_SAND, 2.0, math.inf),
                     (0.0, 0.0, 6808.6, 6808.6, 0.002226, 0.002226, 7.8916, 7.8916)),
}
COLUMNS = ("mu_t", "turn_centre_shift_m", "thrust_outer_n", "thrust_inner_n", "slip_outer",
           "slip_inner", "sprocket_speed_outer_rad_s", "sprocket_speed_inner_rad_s")


def test_kar_motion_resistance_from_cone_index():
    # MODEL.md section 2: C_n = CI b l/(W/2) = 14.285, mu_r = 0.45/C_n + 0.045 = 0.0765.
    mu_r = motion_resistance_coefficient(KAR, KAR_SAND)
    assert mu_r == pytest.approx(0.0765, abs=5e-5)
    assert mu_r == pytest.approx(0.076, rel=0.01)          # the paper's value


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
        0.45 / (5e5 * b * l / (CHIANG.weight_n / 2)) + 0.045, rel=1e-12)


@pytest.mark.parametrize("case", sorted(SECTION_7))
def test_section_7_worked_examples(case):
    args, expected = SECTION_7[case]
    result = reference_solve(*args)
    assert set(result) == set(RESULT_KEYS)
    assert result["traversable"] is True and result["reason"] is None
    for key, value in zip(COLUMNS, expected):
        # MODEL.md asks for 0.5 %; the table is printed to 5-6 digits and we match it to
        # 1e-4 relative (half a unit of the last printed digit for the slips).
        assert result[key] == pytest.approx(value, rel=1e-4, abs=5e-6), key


def test_section_7_lateral_skid_example():
    result = reference_solve(KAR, KAR_SAND, 6.0, 2.0)
    assert result["traversable"] is False and result["reason"] == "lateral_skid"
    given = {k for k, v in result.items() if v is not None}
    assert given == {"traversable", "reason", "mu_r", "fmax_outer_n", "fmax_inner_n"}
    w, a = KAR.weight_n, 36.0 / 2.0
    w_i = w / 2 - KAR.cg_height_m * w * a / (KAR.tread_m * G)
    assert w_i < 0        # would also roll over: lateral skid is checked first
    assert result["fmax_inner_n"] == pytest.approx(
        KAR.track_width_m * KAR.track_length_m * KAR_SAND.cohesion_pa, rel=1e-12)


def test_thrust_slip_relation():
    fmax, k, l = 5e4, 0.025, 3.8
    # odd, continuous through the series branch, saturating at F_max
    assert thrust_from_slip(-0.01, fmax, k, l) == -thrust_from_slip(0.01, fmax, k, l)
    x = 1e-4                                              # series/closed-form switch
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
            assert thrust_from_slip(slip, fmax, k, l) == pytest.approx(abs(demand) * math.copysign(
                1, slip), rel=1e-10)
        assert slip_from_demand(1.001 * f1 * v_track, v_track, fmax, k, l) == (1.0, False)
        assert slip_from_demand(-1.001 * fmax * v_track, v_track, fmax, k, l) == (
            BRAKING_SATURATED_SLIP, False)
        slip, ok = slip_from_demand(0.999999 * f1 * v_track, v_track, fmax, k, l)
        assert ok and 0.99 < slip < 1


def test_turning_moment_quadrature_against_adaptive_quadrature():
    # Kar's inner track at the section 7 fixed point: the line where the sliding velocity
    # changes sign crosses the patch, the hardest case for the tensor rule.
    w, l, b, big_b, big_r, v, k = 178e3, 3.4544, 0.4445, 2.3495, 10.0, 2.235, 0.025
    a_g = v * v / big_r / G
    s0 = l * a_g / (2 * 0.46699)
    om = v / big_r
    tau = 1040 + (w / 2 - 1.27 * w * a_g / big_b) / (b * l) * math.tan(math.radians(28))
    inv_r_omega = (1 + 0.01197) / (om * (big_r - big_b / 2))
    x_c = math.sqrt(big_r ** 2 - s0 ** 2) - big_b / 2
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
    adaptive, _ = nquad(integrand, [[-b / 2, b / 2], [y_lo, y_hi]],
                        opts=[{"points": [x_star], "epsabs": 1e-6, "epsrel": 1e-10, "limit": 200},
                              {"points": [0.0], "epsabs": 1e-4, "epsrel": 1e-10, "limit": 200}])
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
    assert straight["thrust_outer_n"] == pytest.approx(motion_resistance_coefficient(
        CHIANG, EHLERT_LOAM) * CHIANG.weight_n / 2, rel=1e-12)
    wide = reference_solve(CHIANG, EHLERT_LOAM, 2.0, 1e7)
    wider = reference_solve(CHIANG, EHLERT_LOAM, 2.0, 1e8)
    assert wide["mu_t"] * 1e7 == pytest.approx(wider["mu_t"] * 1e8, rel=1e-4)
    for key in ("thrust_outer_n", "thrust_inner_n", "slip_outer", "slip_inner",
                "sprocket_speed_outer_rad_s", "sprocket_speed_inner_rad_s"):
        assert wide[key] == pytest.approx(straight[key], rel=1e-4), key


def test_kinematics_and_signs_when_the_inner_track_runs_backwards():
    # R < B/2: the inner track's ground speed is negative; it drives backwards.
    v, big_r = 0.3, 0.5
    soil = wong_soil("heavy_clay_25_wes", 0.006)
    res = reference_solve(CHIANG, soil, v, big_r)
    assert res["traversable"] is True
    om, r, half_b = v / big_r, CHIANG.sprocket_radius_m, CHIANG.tread_m / 2
    assert res["sprocket_speed_inner_rad_s"] < 0 < res["sprocket_speed_outer_rad_s"]
    assert res["thrust_inner_n"] < 0 and res["slip_inner"] > 0       # driving backwards
    for side, track_speed in (("outer", om * (big_r + half_b)), ("inner", om * (big_r - half_b))):
        omega, slip = res[f"sprocket_speed_{side}_rad_s"], res[f"slip_{side}"]
        assert r * omega * (1 - slip) == pytest.approx(track_speed, rel=1e-12)  # eqs 11-12
        assert res[f"torque_{side}_nm"] == pytest.approx(res[f"thrust_{side}_n"] * r, rel=1e-12)
    assert res["mu_t"] > 1              # light vehicle on heavy clay (MODEL.md section 4)
    # the fixed point satisfies eqs 5-8 with its own mu_t
    w, a_g = CHIANG.weight_n, v * v / big_r / G
    mu, l, s0 = res["mu_t"], CHIANG.track_length_m, res["turn_centre_shift_m"]
    assert s0 == pytest.approx(l * a_g / (2 * mu), rel=1e-12)
    m_r = mu * w * l / 4 * (1 - (a_g / mu) ** 2)
    assert res["thrust_outer_n"] - res["thrust_inner_n"] == pytest.approx(
        2 * CHIANG.cg_height_m * w * a_g / CHIANG.tread_m * res["mu_r"] + 2 * m_r / CHIANG.tread_m,
        rel=1e-12)


def test_rollover():
    soil = wong_soil("heavy_clay_25_wes", 0.006)
    v, big_r = 4.0, 1.5
    a_g = v * v / big_r / G
    assert CHIANG.tread_m / (2 * CHIANG.cg_height_m) < a_g < soil.tan_phi + 2 * (
        CHIANG.track_width_m * CHIANG.track_length_m * soil.cohesion_pa / CHIANG.weight_n)
    res = reference_solve(CHIANG, soil, v, big_r)
    assert res["reason"] == "rollover" and res["traversable"] is False
    assert {k for k, v in res.items() if v is not None} == {
        "traversable", "reason", "mu_r", "fmax_outer_n", "fmax_inner_n"}
    assert res["fmax_inner_n"] == pytest.approx(shear_capacity(CHIANG, soil, 0.0), rel=1e-12)


def _check_failed(res, failing, reason):
    assert res["traversable"] is False and res["reason"] == reason
    assert res["margin"] is None
    assert res[f"slip_{failing}"] is None and res[f"sprocket_speed_{failing}_rad_s"] is None
    for key in ("mu_t", "turn_centre_shift_m", "thrust_outer_n", "thrust_inner_n",
                "utilisation_outer", "utilisation_inner", "torque_outer_nm", "torque_inner_nm"):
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
    assert res["thrust_inner_n"] < -res["fmax_inner_n"]                    # braking, beyond F_max
    assert res["utilisation_inner"] > 1 > res["utilisation_outer"]
    assert res["slip_outer"] > 0


def test_lateral_skid_when_the_turn_centre_shift_would_reach_the_radius():
    # a/g = 0.085 is far below tan(phi), but the root of eq 30 would need s0 >= R.
    res = reference_solve(CHIANG, EHLERT_LOAM, 0.5, 0.3)
    assert 0.5 ** 2 / 0.3 / G < EHLERT_LOAM.tan_phi
    assert res["reason"] == "lateral_skid" and res["mu_t"] is None


def test_turning_moment_converges_when_the_track_hardly_moves():
    # R just above B/2: the inner track's elements stay in contact for theta_max = 80 rad
    # of yaw and the shear displacement winds round the turn centre; the automatic
    # refinement along y must still give the converged moment.
    l, b, om = 0.19, 0.0508, 0.09
    inv_r_omega = 80.0 / (om * l)                    # theta_max = Omega l/(r omega) = 80 rad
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
    bound = vehicle.track_length_m * a_g / (2 * 1.55)          # mu_t where s0 = R
    assert 1.1 * bound < results[1]["mu_t"]
