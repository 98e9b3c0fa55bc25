"""The solver on slopes and under longitudinal acceleration (docs/model.md §9).

Level ground at constant speed must give exactly the results of §§2-5; the §9 limits
are checked against their closed forms (thresholds solved with scipy, the solver's
verdict flipping across them), the §9 worked slope case, the force and moment balances
as identities over the returned fields, mirror symmetry, continuity, and bad input.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import tracked_env as te
from tracked_env.physics.params import G
from tracked_env.physics.terramechanics import janosi, motion_resistance_coefficient

KAR, KAR_SAND = te.load_vehicle("kar"), te.load_soil("kar-dry-sand")
HEAVY_CLAY = te.load_soil("heavy-clay-25")
STRAIGHT = math.inf
DEG = math.pi / 180
MID = te.Quadrature(n_y=16, n_x=8, tol=1e-10)  # well converged, fast enough for sweeps


def _floats(result):
    """The float fields of a TurnResult's JSON form (None kept)."""
    return {k: v for k, v in result.to_dict().items() if k not in ("traversable", "reason")}


# ---- level ground at constant speed is sections 2-5, to the bit ---------------------------

LEVEL_CASES = [
    (v, s, turn)
    for v in ("kar", "chiang", "kings")
    for s in ("kar-dry-sand", "ehlert-sandy-loam", "kings-sand", "heavy-clay-25", "snow-us")
    for turn in ("left", "right")
]


@pytest.mark.parametrize("vehicle,soil,turn", LEVEL_CASES)
def test_zero_slopes_equal_the_level_solver_exactly(vehicle, soil, turn):
    vehicle, soil = te.load_vehicle(vehicle), te.load_soil(soil)
    rng = np.random.default_rng(len(vehicle.name) * 31 + len(soil.name))
    scale = math.sqrt(vehicle.tread_m / 2.35)
    speeds = rng.uniform(0.05, 8.0, 24) * scale
    radii = np.exp(rng.uniform(math.log(0.3 * vehicle.tread_m), math.log(150 * vehicle.tread_m), 24))
    radii[:3] = STRAIGHT
    level = te.solve_turns(vehicle, soil, speeds, radii, turn=turn)
    zeros = te.solve_turns(
        vehicle, soil, speeds, radii, turn=turn, grade=0.0, side_slope=-0.0, acceleration=np.zeros(24)
    )
    assert np.array_equal(level.reason, zeros.reason)
    assert len(set(level.reason.tolist())) >= 2  # the sample reaches more than one verdict
    for key in te.OUTPUT_KEYS[2:]:
        a, b = np.ma.filled(level.values[key], np.nan), np.ma.filled(zeros.values[key], np.nan)
        assert np.array_equal(a, b, equal_nan=True), key
    for k in range(0, 24, 6):  # and the scalar entry point agrees with the batch
        one = te.solve_turn(
            vehicle,
            soil,
            float(speeds[k]),
            float(radii[k]),
            turn=turn,
            grade=0.0,
            side_slope=0.0,
            acceleration=0.0,
        )
        assert _floats(one) == _floats(
            te.solve_turn(vehicle, soil, float(speeds[k]), float(radii[k]), turn=turn)
        )


def test_level_normal_loads_are_the_section_2_load_transfer():
    r = te.solve_turn(KAR, KAR_SAND, 2.235, 10.0)
    transfer = KAR.cg_height_m * KAR.weight_n * 2.235**2 / 10.0 / (KAR.tread_m * G)
    assert r.normal_load_outer_n == pytest.approx(KAR.weight_n / 2 + transfer, rel=1e-14)
    assert r.normal_load_inner_n == pytest.approx(KAR.weight_n / 2 - transfer, rel=1e-14)
    assert r.to_dict()["normal_load_outer_n"] == r.normal_load_outer_n


# ---- the section 9 limits (Kar's vehicle, V = 1 m/s, straight) ----------------------------


def _straight_track(theta, beta=0.0, accel=0.0, vehicle=KAR, soil=KAR_SAND):
    """Closed form of one straight-running track (outer = right, the lower one for beta > 0):
    (W_o [N], mu_r [-], F_o [N], F_max,o [N], F(1) [N], N [N], Q [N])."""
    w, b, l = vehicle.weight_n, vehicle.track_width_m, vehicle.track_length_m
    normal = w * math.cos(theta) * math.cos(beta)
    lateral = w * math.cos(theta) * math.sin(beta)
    w_o = normal / 2 + vehicle.cg_height_m * lateral / vehicle.tread_m
    mu_r = motion_resistance_coefficient(vehicle, soil, normal / 2)
    force = w_o * mu_r + (w * math.sin(theta) + w * accel / G) / 2
    fmax = b * l * soil.cohesion_pa + w_o * soil.tan_phi
    return w_o, mu_r, force, fmax, fmax * janosi(l / soil.shear_deformation_modulus_m), normal, lateral


def _verdict(**kwargs):
    soil = kwargs.pop("soil", KAR_SAND)
    return te.solve_turn(KAR, soil, 1.0, STRAIGHT, **kwargs).reason


def test_kar_climbs_24_but_not_26_degrees():
    assert _verdict(grade=24 * DEG) is None
    assert _verdict(grade=26 * DEG) == "immobilised"
    # the threshold is the closed form F_j = W_j mu_r(N/2) + W sin(theta)/2 = F_j(1)
    limit = brentq(lambda t: _straight_track(t)[2] - _straight_track(t)[4], 20 * DEG, 30 * DEG, xtol=1e-14)
    assert 24 * DEG < limit < 26 * DEG
    assert _verdict(grade=limit - 1e-7) is None and _verdict(grade=limit + 1e-7) == "immobilised"


def test_kar_skids_down_33_degrees():
    assert _verdict(grade=-33 * DEG) == "longitudinal_skid"
    # threshold: both tracks must brake harder than F_max
    limit = brentq(lambda t: _straight_track(t)[2] + _straight_track(t)[3], -40 * DEG, -20 * DEG, xtol=1e-14)
    assert -33 * DEG < limit
    assert _verdict(grade=limit + 1e-7) is None
    assert _verdict(grade=limit - 1e-7) == "longitudinal_skid"


def test_kar_slides_sideways_on_a_30_degree_side_slope():
    for sign in (1, -1):
        assert _verdict(side_slope=sign * 30 * DEG) == "lateral_skid"
    b, l, c = KAR.track_width_m, KAR.track_length_m, KAR_SAND.cohesion_pa

    def excess(beta):  # |Q| - (N tan(phi) + 2 b l c)
        _, _, _, _, _, normal, lateral = _straight_track(0.0, beta)
        return abs(lateral) - (normal * KAR_SAND.tan_phi + 2 * b * l * c)

    limit = brentq(excess, 20 * DEG, 40 * DEG, xtol=1e-14)
    assert limit < 30 * DEG
    assert _verdict(side_slope=limit - 1e-7) is None
    assert _verdict(side_slope=limit + 1e-7) == "lateral_skid"


def test_kar_tips_over_sideways_on_heavy_clay_at_atan_b_over_2h():
    limit = math.atan(KAR.tread_m / (2 * KAR.cg_height_m))  # W_i = N/2 - h Q/B = 0
    assert limit / DEG == pytest.approx(42.8, abs=0.05)
    for sign in (1, -1):
        assert _verdict(soil=HEAVY_CLAY, side_slope=sign * (limit - 1e-6)) is None
        assert _verdict(soil=HEAVY_CLAY, side_slope=sign * (limit + 1e-6)) == "rollover"


def test_pitch_over_is_rollover_at_h_l_equal_n_l_over_2():
    l, h = KAR.track_length_m, KAR.cg_height_m
    # on a grade: h W sin(theta) = W cos(theta) l/2, tan(theta) = l/(2h) (53.7 deg), ahead of rule 3
    limit = math.atan(l / (2 * h))
    assert _verdict(grade=limit - 1e-6) == "immobilised" and _verdict(grade=limit + 1e-6) == "rollover"
    assert _verdict(grade=-(limit + 1e-6)) == "rollover"
    # under acceleration on level ground: h W |a_x|/g = W l/2
    a_limit = G * l / (2 * h)
    assert _verdict(acceleration=a_limit * (1 - 1e-9)) == "immobilised"
    assert _verdict(acceleration=a_limit * (1 + 1e-9)) == "rollover"
    assert _verdict(acceleration=-a_limit * (1 + 1e-9)) == "rollover"


def test_kar_accelerates_at_3_and_brakes_at_5_5_but_not_6_5():
    assert _verdict(acceleration=3.0) is None
    assert _verdict(acceleration=-5.5) is None
    assert _verdict(acceleration=-6.5) == "longitudinal_skid"
    limit = brentq(
        lambda a: _straight_track(0.0, 0.0, a)[2] + _straight_track(0.0)[3], -8.0, -4.0, xtol=1e-13
    )
    assert -6.5 < limit < -5.5
    assert _verdict(acceleration=limit + 1e-6) is None
    assert _verdict(acceleration=limit - 1e-6) == "longitudinal_skid"


def test_straight_running_takes_the_left_turn_convention():
    for turn in ("left", "right"):
        r = te.solve_turn(KAR, KAR_SAND, 1.0, STRAIGHT, turn=turn, side_slope=10 * DEG, grade=5 * DEG)
        w_o, mu_r, force, fmax, _, _, _ = _straight_track(5 * DEG, 10 * DEG)
        assert r.traversable and r.mu_t == 0 and r.turn_centre_shift_m == 0
        assert r.normal_load_outer_n == pytest.approx(w_o, rel=1e-13)  # right track, the lower one
        assert r.normal_load_outer_n > r.normal_load_inner_n
        assert r.mu_r == pytest.approx(mu_r, rel=1e-13)
        assert r.thrust_outer_n == pytest.approx(force, rel=1e-13)
        assert r.fmax_outer_n == pytest.approx(fmax, rel=1e-13)
        assert r.margin == pytest.approx(1 - max(r.utilisation_outer, r.utilisation_inner), rel=1e-13)


def test_braking_beyond_f_max_is_longitudinal_skid_for_the_outer_track_inner_skid_for_the_inner():
    # turning down a steep grade the outer track too must brake beyond its F_max: rule 4
    r = te.solve_turn(KAR, KAR_SAND, 1.0, 50.0, grade=-33 * DEG)
    assert r.reason == "longitudinal_skid" and r.thrust_outer_n < -r.fmax_outer_n
    assert r.slip_outer is None and r.margin is None
    # on level ground only the inner track can: rule 5, as in docs/model.md §5
    level = te.solve_turns(KAR, KAR_SAND, 4.47, np.geomspace(3.0, 6.0, 12))
    skid = level.reason == "inner_track_skid"
    assert skid.any() and "longitudinal_skid" not in set(level.reason)
    assert np.all(level.thrust_inner_n[skid] < -level.fmax_inner_n[skid])
    assert np.all(np.abs(level.thrust_outer_n[skid]) < level.fmax_outer_n[skid])


# ---- acceleration in the longitudinal balance -----------------------------------------------


@pytest.mark.parametrize("accel", [-2.0, 0.5, 1.5])
def test_acceleration_adds_w_a_over_g_half_on_each_track(accel):
    base = te.solve_turn(KAR, KAR_SAND, 2.0, STRAIGHT)
    r = te.solve_turn(KAR, KAR_SAND, 2.0, STRAIGHT, acceleration=accel)
    inertial = KAR.weight_n * accel / G
    assert r.traversable
    assert r.thrust_outer_n + r.thrust_inner_n - (base.thrust_outer_n + base.thrust_inner_n) == pytest.approx(
        inertial, rel=1e-12
    )
    assert r.thrust_outer_n - base.thrust_outer_n == pytest.approx(inertial / 2, rel=1e-12)
    assert r.thrust_inner_n - base.thrust_inner_n == pytest.approx(inertial / 2, rel=1e-12)
    assert r.mu_r == base.mu_r and r.fmax_outer_n == base.fmax_outer_n  # no pitch load transfer


# ---- the section 9 worked slope case --------------------------------------------------------


@pytest.mark.parametrize(
    "quadrature, tol", [(te.FINE_QUADRATURE, 1e-4), (te.DEFAULT_QUADRATURE, 5e-4)], ids=["fine", "default"]
)
def test_worked_slope_case(quadrature, tol):
    # Kar, Kar's sand, V 2.235, R 10 left, beta +10 deg: mu_t 0.6159, s0 0.6395 m, F_o 42 839 N,
    # F_i -28 933 N (docs/model.md §9). The default accuracy is within 2.2e-4 of these.
    r = te.solve_turn(KAR, KAR_SAND, 2.235, 10.0, side_slope=10 * DEG, quadrature=quadrature)
    assert r.traversable
    expected = {
        "mu_t": 0.6159,
        "turn_centre_shift_m": 0.6395,
        "thrust_outer_n": 42839.0,
        "thrust_inner_n": -28933.0,
    }
    for key, value in expected.items():
        assert getattr(r, key) == pytest.approx(value, rel=tol), key


# ---- identities of section 9 over the returned fields ---------------------------------------

SLOPE_CASES = [  # (speed, radius, turn, grade, side slope, acceleration)
    (2.235, 10.0, "left", 0.0, 10 * DEG, 0.0),
    (2.235, 10.0, "right", 4 * DEG, -6 * DEG, 0.4),
    (2.0, 10.0, "left", -5 * DEG, -15 * DEG, -0.5),  # the slope pulls inward: s0 < 0
    (1.0, 1.5, "left", 3 * DEG, 8 * DEG, 0.0),  # near the pivot radius B/2
    (3.0, 25.0, "right", -8 * DEG, 12 * DEG, 1.0),
]


@pytest.mark.parametrize("speed,radius,turn,grade,side,accel", SLOPE_CASES)
def test_loads_and_balances_are_those_of_section_9(speed, radius, turn, grade, side, accel):
    r = te.solve_turn(
        KAR,
        KAR_SAND,
        speed,
        radius,
        turn=turn,
        grade=grade,
        side_slope=side,
        acceleration=accel,
        quadrature=MID,
    )
    assert r.traversable, r.reason
    w, h, tread, l = KAR.weight_n, KAR.cg_height_m, KAR.tread_m, KAR.track_length_m
    a = speed**2 / radius
    beta_out = side if turn == "left" else -side
    normal = w * math.cos(grade) * math.cos(beta_out)
    lateral = w * a / G + w * math.cos(grade) * math.sin(beta_out)
    longitudinal = w * math.sin(grade) + w * accel / G
    assert r.normal_load_outer_n + r.normal_load_inner_n == pytest.approx(normal, rel=1e-13)
    assert r.normal_load_outer_n - r.normal_load_inner_n == pytest.approx(2 * h * lateral / tread, rel=1e-12)
    assert r.mu_r == pytest.approx(motion_resistance_coefficient(KAR, KAR_SAND, normal / 2), rel=1e-14)
    mu, s0 = r.mu_t, r.turn_centre_shift_m
    assert mu > abs(lateral) / normal
    assert s0 == pytest.approx(l * lateral / (2 * mu * normal), rel=1e-12)  # of either sign
    moment = mu * normal * l / 4 * (1 - (lateral / (mu * normal)) ** 2)
    shift = w * a * s0 / (2 * G * radius)
    assert r.thrust_outer_n + r.thrust_inner_n == pytest.approx(
        normal * r.mu_r + longitudinal + 2 * shift, rel=1e-12
    )
    assert r.thrust_outer_n - r.thrust_inner_n == pytest.approx(
        (r.normal_load_outer_n - r.normal_load_inner_n) * r.mu_r + 2 * moment / tread, rel=1e-12
    )
    fmax = KAR.track_width_m * l * KAR_SAND.cohesion_pa + r.normal_load_outer_n * KAR_SAND.tan_phi
    assert r.fmax_outer_n == pytest.approx(fmax, rel=1e-13)
    assert (r.grade_rad, r.side_slope_rad, r.acceleration_m_s2) == (grade, side, accel)


def test_inward_slope_gives_a_negative_turn_centre_shift():
    r = te.solve_turn(KAR, KAR_SAND, 2.0, 10.0, side_slope=-15 * DEG)
    assert r.traversable and r.turn_centre_shift_m < 0
    assert r.normal_load_inner_n > r.normal_load_outer_n  # the inner side is the lower one


# ---- mirror symmetry and continuity ---------------------------------------------------------


@pytest.mark.parametrize(
    "vehicle",
    [KAR, te.load_vehicle("kings"), KAR.replace(cg_offset_lateral_m=0.2, cg_offset_longitudinal_m=-0.3)],
    ids=["kar", "kings", "kar-offset-cg"],
)
def test_left_turn_with_beta_is_the_right_turn_with_minus_beta(vehicle):
    soil = te.load_soil("kings-sand") if vehicle.name == "kings" else KAR_SAND
    mirrored = vehicle.replace(cg_offset_lateral_m=-vehicle.cg_offset_lateral_m)  # the mirror image
    scale = math.sqrt(vehicle.tread_m / KAR.tread_m)
    speeds, radii = np.array([0.5, 1.5, 2.5]) * scale, np.array([1.0, 4.0, 20.0]) * vehicle.tread_m / 2.35
    for grade, beta in ((0.0, 8 * DEG), (-6 * DEG, -12 * DEG), (5 * DEG, 20 * DEG)):
        left = te.solve_turns(
            vehicle,
            soil,
            speeds[:, None],
            radii[None, :],
            turn="left",
            grade=grade,
            side_slope=beta,
            acceleration=0.3,
        )
        right = te.solve_turns(
            mirrored,
            soil,
            speeds[:, None],
            radii[None, :],
            turn="right",
            grade=grade,
            side_slope=-beta,
            acceleration=0.3,
        )
        assert np.array_equal(left.reason, right.reason)
        for key in te.OUTPUT_KEYS[2:]:  # outer/inner: the right track of the left turn is the
            a = np.ma.filled(left.values[key], np.nan)  # left track of the right turn
            b = np.ma.filled(right.values[key], np.nan)
            assert np.array_equal(a, b, equal_nan=True), key


@pytest.mark.parametrize("name", ["grade", "side_slope"])
def test_results_are_continuous_in_the_slope_angles(name):
    """Away from verdict boundaries the steps between neighbouring angles halve with the
    spacing (a jump would not shrink), and midpoints sit on the chords to O(h^2)."""
    coarse, fine = (np.linspace(-6 * DEG, 6 * DEG, n) for n in (25, 49))
    a = te.solve_turns(KAR, KAR_SAND, 2.235, 10.0, **{name: coarse}, quadrature=MID)
    b = te.solve_turns(KAR, KAR_SAND, 2.235, 10.0, **{name: fine}, quadrature=MID)
    assert a.traversable.all() and b.traversable.all()
    for key in (
        "mu_t",
        "turn_centre_shift_m",
        "thrust_outer_n",
        "thrust_inner_n",
        "slip_outer",
        "sprocket_speed_inner_rad_s",
    ):
        y_a, y_b = (np.asarray(x.values[key], dtype=float) for x in (a, b))
        assert np.array_equal(y_a, y_b[::2]), key  # the same angles give the same numbers
        step_a, step_b = np.abs(np.diff(y_a)).max(), np.abs(np.diff(y_b)).max()
        assert 0 < step_b < 0.6 * step_a, key
        chord = 0.5 * (y_b[:-2:2] + y_b[2::2])
        assert np.abs(y_b[1::2] - chord).max() < 0.1 * step_a, key


# ---- bad input --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["grade", "side_slope"])
@pytest.mark.parametrize("value", [math.pi / 2, -math.pi / 2, 2.0, math.nan, math.inf, "0.1", True, None])
def test_bad_angles_are_rejected_with_unit_and_range(name, value):
    pattern = rf"{name} \[rad\] must be finite and in \(-pi/2, pi/2\), got"
    with pytest.raises(ValueError, match=pattern):
        te.solve_turn(KAR, KAR_SAND, 1.0, 10.0, **{name: value})
    if isinstance(value, float):
        with pytest.raises(ValueError, match=pattern):
            te.solve_turns(KAR, KAR_SAND, [1.0, 2.0], 10.0, **{name: [0.1, value]})


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "1", False])
def test_bad_acceleration_is_rejected(value):
    with pytest.raises(ValueError, match=r"acceleration \[m/s\^2\] must be finite, got"):
        te.solve_turn(KAR, KAR_SAND, 1.0, 10.0, acceleration=value)
    if isinstance(value, float):
        with pytest.raises(ValueError, match=r"acceleration \[m/s\^2\] must be finite, got"):
            te.solve_turns(KAR, KAR_SAND, 1.0, [10.0, 20.0], acceleration=value)


def test_mu_r_of_a_track_load():
    # the default load is W/2 exactly; the cone-index numeric falls with the load, so mu_r rises
    half = KAR.weight_n / 2
    assert motion_resistance_coefficient(KAR, KAR_SAND, half) == motion_resistance_coefficient(KAR, KAR_SAND)
    ci, b, l = KAR_SAND.cone_index_pa, KAR.track_width_m, KAR.track_length_m
    load = half * math.cos(20 * DEG)
    assert motion_resistance_coefficient(KAR, KAR_SAND, load) == pytest.approx(
        0.45 / (ci * b * l / load) + 0.045, rel=1e-14
    )
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"track_load_n \[N\] must be in"):
            motion_resistance_coefficient(KAR, KAR_SAND, bad)


def test_slopes_broadcast_with_speeds_and_radii():
    grades = np.array([-4, 0, 4]) * DEG
    batch = te.solve_turns(KAR, KAR_SAND, [[1.0], [2.0]], 10.0, grade=grades[None, :], side_slope=0.05)
    assert batch.shape == (2, 3)
    assert batch.grade_rad.shape == batch.side_slope_rad.shape == batch.acceleration_m_s2.shape == (2, 3)
    assert batch.normal_load_outer_n.shape == (2, 3)
    one = te.solve_turn(KAR, KAR_SAND, 2.0, 10.0, grade=float(grades[2]), side_slope=0.05)
    assert float(batch.thrust_outer_n[1, 2]) == one.thrust_outer_n
    assert float(batch.normal_load_inner_n[1, 2]) == one.normal_load_inner_n
