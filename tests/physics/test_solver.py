"""Tests of the steady-state turn solver against closed forms, limits and docs/model.md §7."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import tracked_env as te
from tracked_env.physics.params import G
from tracked_env.physics.terramechanics import (
    janosi,
    motion_resistance_coefficient,
    shear_strength,
    slip_from_thrust,
    thrust_at_full_slip,
    thrust_from_slip,
)


def rel(a, b):
    return abs(a - b) / abs(b)


# ---- soil relations (docs/model.md §2) -------------------------------------------------


def test_mu_r_kar_cone_index(kar, kar_soil):
    # docs/model.md §2: Kar's vehicle on Kar's soil (CI 828 kPa) gives mu_r = 0.0765
    assert motion_resistance_coefficient(kar, kar_soil) == pytest.approx(0.0765, abs=5e-5)


def test_mu_r_bekker_closed_form(kar):
    soil = te.load_soil("dry-sand")
    n, kc, kphi = soil.bekker_n, soil.bekker_kc, soil.bekker_kphi
    b, l, half_w = kar.track_width_m, kar.track_length_m, kar.weight_n / 2
    z0 = ((half_w / (b * l)) / (kc / b + kphi)) ** (1 / n)
    expected = b * (kc / b + kphi) * z0 ** (n + 1) / (n + 1) / half_w
    assert motion_resistance_coefficient(kar, soil) == pytest.approx(expected, rel=1e-12)
    # a soil with both: Bekker wins unless the user chooses the cone index
    both = soil.replace(cone_index_pa=828e3)
    assert motion_resistance_coefficient(kar, both) == pytest.approx(expected, rel=1e-12)
    ci = both.replace(motion_resistance="cone_index")
    assert motion_resistance_coefficient(kar, ci) == pytest.approx(
        0.45 / (828e3 * b * l / half_w) + 0.045, rel=1e-12
    )


def test_fmax_and_full_slip_thrust(kar, kar_soil):
    n = 60000.0
    fmax = shear_strength(kar, kar_soil, n)
    assert fmax == pytest.approx(0.4445 * 3.4544 * 1040 + n * math.tan(math.radians(28)), rel=1e-12)
    k, l = kar_soil.shear_deformation_modulus_m, kar.track_length_m
    assert thrust_at_full_slip(fmax, kar, kar_soil) == pytest.approx(
        fmax * (1 - k / l * (1 - math.exp(-l / k))), rel=1e-12
    )
    assert thrust_from_slip(1.0, fmax, l, k) == pytest.approx(thrust_at_full_slip(fmax, kar, kar_soil))


@pytest.mark.parametrize("slip", [1e-9, 1e-6, 1e-4, 3e-3, 0.05, 0.4, 0.999, 1.0])
def test_thrust_slip_round_trip_driving(slip):
    fmax, l, k = 5e4, 3.4544, 0.025
    f = thrust_from_slip(slip, fmax, l, k)
    back, ok = slip_from_thrust(f, fmax, l, k, 1.0)
    assert ok and back == pytest.approx(slip, rel=1e-9)


@pytest.mark.parametrize("slip", [-1e-7, -1e-3, -0.05, -1.0, -20.0])
def test_thrust_slip_round_trip_braking(slip):
    fmax, l, k = 5e4, 3.4544, 0.025
    f = thrust_from_slip(slip, fmax, l, k)
    assert f < 0
    back, ok = slip_from_thrust(f, fmax, l, k, 1.0)
    assert ok and back == pytest.approx(slip, rel=1e-8)
    # a backward-running track (sense -1) braking with a forward force mirrors it
    back_rev, ok_rev = slip_from_thrust(-f, fmax, l, k, -1.0)
    assert ok_rev and back_rev == pytest.approx(slip, rel=1e-8)


def test_thrust_slip_small_slip_limit():
    # i -> 0: F/F_max -> u/2 - u^2/6 with u = i l / K, and the series joins the closed form
    l, k = 3.4544, 0.025
    for i in (1e-12, 1e-9, 1e-7):
        u = i * l / k
        assert thrust_from_slip(i, 1.0, l, k) == pytest.approx(u / 2 - u * u / 6, rel=1e-9)
    u = 1e-3
    closed = 1 - (1 - math.exp(-u)) / u
    assert janosi(u * (1 - 1e-12)) == pytest.approx(closed, rel=1e-9)
    assert janosi(u * (1 + 1e-12)) == pytest.approx(closed, rel=1e-9)
    assert thrust_from_slip(0.0, 1.0, l, k) == 0.0


def test_capacity_limits():
    fmax, l, k = 1000.0, 3.0, 0.03
    f1 = thrust_from_slip(1.0, fmax, l, k)
    assert slip_from_thrust(f1 * 1.0001, fmax, l, k, 1.0)[1] is False  # beyond F(1): immobilised
    assert slip_from_thrust(-fmax * 1.0001, fmax, l, k, 1.0)[1] is False  # beyond F_max braking
    assert slip_from_thrust(-fmax * 0.9999, fmax, l, k, 1.0)[1] is True


# ---- worked examples (docs/model.md §7) ------------------------------------------------

WORKED = [
    (
        "kar",
        "kar-dry-sand",
        2.235,
        10.0,
        dict(
            mu_t=0.46699,
            turn_centre_shift_m=0.18833,
            thrust_outer_n=37459.2,
            thrust_inner_n=-23671.3,
            slip_outer=0.02576,
            slip_inner=-0.01197,
            sprocket_speed_outer_rad_s=10.0929,
            sprocket_speed_inner_rad_s=7.6737,
        ),
    ),
    (
        "chiang",
        "ehlert-sandy-loam",
        2.0,
        20.0,
        dict(
            mu_t=0.34995,
            turn_centre_shift_m=0.11069,
            thrust_outer_n=43553.8,
            thrust_inner_n=-22153.2,
            slip_outer=0.02385,
            slip_inner=-0.00709,
            sprocket_speed_outer_rad_s=6.8093,
            sprocket_speed_inner_rad_s=5.8119,
        ),
    ),
    (
        "kar",
        "kar-dry-sand",
        2.0,
        math.inf,
        dict(
            mu_t=0.0,
            turn_centre_shift_m=0.0,
            thrust_outer_n=6808.6,
            thrust_inner_n=6808.6,
            slip_outer=0.002226,
            slip_inner=0.002226,
            sprocket_speed_outer_rad_s=7.8916,
            sprocket_speed_inner_rad_s=7.8916,
        ),
    ),
]


@pytest.mark.parametrize("quadrature", [te.DEFAULT_QUADRATURE, te.FINE_QUADRATURE], ids=["default", "fine"])
@pytest.mark.parametrize(
    "vehicle,soil,speed,radius,expected", WORKED, ids=["kar-R10", "chiang-R20", "kar-straight"]
)
def test_worked_examples(vehicle, soil, speed, radius, expected, quadrature):
    r = te.solve_turn(te.load_vehicle(vehicle), te.load_soil(soil), speed, radius, quadrature=quadrature)
    assert r.traversable and r.reason is None
    tol = 5e-3 if quadrature is te.DEFAULT_QUADRATURE else 5e-4  # docs/model.md §7 gives 4-6 digits
    for key, value in expected.items():
        got = getattr(r, key)
        if value == 0.0:
            assert got == 0.0
        else:
            assert rel(got, value) < tol, (key, got, value)


def test_worked_example_lateral_skid(kar, kar_soil):
    r = te.solve_turn(kar, kar_soil, 6.0, 2.0)
    assert not r.traversable and r.reason == "lateral_skid"
    assert r.mu_t is None and r.thrust_outer_n is None and r.margin is None


# ---- limits, symmetry, convergence -------------------------------------------------------


def test_straight_running_closed_form(kar, kar_soil):
    r = te.solve_turn(kar, kar_soil, 2.0, math.inf)
    mu_r = motion_resistance_coefficient(kar, kar_soil)
    f = mu_r * kar.weight_n / 2
    assert r.thrust_outer_n == pytest.approx(f) and r.thrust_inner_n == pytest.approx(f)
    fmax = shear_strength(kar, kar_soil, kar.weight_n / 2)
    assert r.fmax_outer_n == pytest.approx(fmax)
    i = r.slip_outer
    assert thrust_from_slip(
        i, fmax, kar.track_length_m, kar_soil.shear_deformation_modulus_m
    ) == pytest.approx(f)
    assert r.sprocket_speed_outer_rad_s == pytest.approx(2.0 / (kar.sprocket_radius_m * (1 - i)))
    assert r.torque_outer_nm == pytest.approx(f * kar.sprocket_radius_m)
    assert r.margin == pytest.approx(1 - f / fmax)


def test_turn_approaches_straight_running(kar, kar_soil):
    straight = te.solve_turn(kar, kar_soil, 2.0, math.inf)
    gaps, shifts = [], []
    for radius in (1e2, 1e3, 1e4, 1e5):
        r = te.solve_turn(kar, kar_soil, 2.0, radius)
        gaps.append(abs(r.thrust_outer_n - r.thrust_inner_n))
        shifts.append(r.turn_centre_shift_m)
        a = 2.0**2 / radius
        assert r.turn_centre_shift_m == pytest.approx(kar.track_length_m * a / (2 * r.mu_t * G))  # eq 7
    assert gaps == sorted(gaps, reverse=True)
    # mu_t falls like 1/R (lateral sliding fades against the longitudinal slip), so s0
    # settles to a small constant instead of vanishing
    assert shifts == sorted(shifts, reverse=True) and shifts[-1] < 0.1 * kar.track_length_m
    far = te.solve_turn(kar, kar_soil, 2.0, 1e6)
    # thrusts and sprocket speeds approach straight running; M_r/B stays ~ mu_t W l / (4 B)
    mean = 0.5 * (far.thrust_outer_n + far.thrust_inner_n)
    assert mean == pytest.approx(straight.thrust_outer_n, rel=1e-3)
    assert far.sprocket_speed_outer_rad_s == pytest.approx(straight.sprocket_speed_outer_rad_s, rel=1e-2)
    assert far.sprocket_speed_inner_rad_s == pytest.approx(straight.sprocket_speed_inner_rad_s, rel=1e-2)


def test_left_right_mirror_symmetry(kar, kar_soil):
    left = te.solve_turn(kar, kar_soil, 2.235, 10.0, turn="left").to_dict()
    right = te.solve_turn(kar, kar_soil, 2.235, 10.0, turn="right").to_dict()
    assert left == right  # c_x = 0: a mirror image, same numbers
    # with a lateral CG offset, a right turn equals the left turn of the mirrored vehicle
    offset = kar.replace(cg_offset_lateral_m=0.2)
    mirrored = kar.replace(cg_offset_lateral_m=-0.2)
    a = te.solve_turn(offset, kar_soil, 2.235, 10.0, turn="right").to_dict()
    b = te.solve_turn(mirrored, kar_soil, 2.235, 10.0, turn="left").to_dict()
    assert a == b
    c = te.solve_turn(offset, kar_soil, 2.235, 10.0, turn="left").to_dict()
    assert c["mu_t"] != pytest.approx(a["mu_t"], rel=1e-6)  # the offset matters


def test_fixed_point_residual(kar, kar_soil):
    for quadrature, tol in ((te.DEFAULT_QUADRATURE, 1e-5), (te.FINE_QUADRATURE, 1e-10)):
        r = te.solve_turn(kar, kar_soil, 2.235, 10.0, quadrature=quadrature)
        assert r.residual < tol * r.mu_t
        assert 0 < r.evaluations < 20
    # the fixed point satisfies eq 30: mu^2 - m mu - (a/g)^2 = 0 with m from the map itself
    r = te.solve_turn(kar, kar_soil, 2.235, 10.0, quadrature=te.FINE_QUADRATURE)
    a = 2.235**2 / 10.0
    m = r.mu_t - (a / G) ** 2 / r.mu_t
    assert m > 0
    # eq 8 / eq 30 consistency: M_r = mu W l / 4 (1 - (a/(g mu))^2) = m W l / 4
    moment = r.mu_t * kar.weight_n * kar.track_length_m / 4 * (1 - (a / (G * r.mu_t)) ** 2)
    assert moment == pytest.approx(m * kar.weight_n * kar.track_length_m / 4, rel=1e-12)
    # and eqs 5-6: F_o - F_i = (W_o - W_i) mu_r + 2 M_r / B
    transfer = 2 * kar.cg_height_m * kar.weight_n * a / (kar.tread_m * G)
    mu_r = motion_resistance_coefficient(kar, kar_soil)
    assert r.thrust_outer_n - r.thrust_inner_n == pytest.approx(
        transfer * mu_r + 2 * moment / kar.tread_m, rel=1e-9
    )


def test_fixed_point_within_its_tolerance_over_a_spread():
    """The default fixed point's mu_t lies within its relative tolerance (1e-5) of the tightly
    converged one (tol 1e-12) on the same nodes: level and sloped turns, tight radii included
    (guards the stopping rules of kernel._fixed_point; a looser acceptance fails here)."""
    rng = np.random.default_rng(3)
    tight = te.Quadrature(tol=1e-12)
    for v, s in (
        ("kar", "kar-dry-sand"),
        ("chiang", "ehlert-sandy-loam"),
        ("kings", "kings-sand"),
        ("kar", "lete-sand"),
    ):
        vehicle, soil = te.load_vehicle(v), te.load_soil(s)
        n, scale = 1000, vehicle.tread_m
        speeds = rng.uniform(0.2, 5.0, n) * math.sqrt(scale / 2.35)
        radii = scale * np.exp(rng.uniform(math.log(0.3), math.log(80.0), n))
        tilt = {
            key: np.where(np.arange(n) % 2 == 1, rng.uniform(-limit, limit, n), 0.0)
            for key, limit in (("grade", 0.15), ("side_slope", 0.15), ("acceleration", 0.5))
        }
        a = te.solve_turns(vehicle, soil, speeds, radii, **tilt)
        b = te.solve_turns(vehicle, soil, speeds, radii, quadrature=tight, **tilt)
        ok = a.traversable & b.traversable
        assert ok.sum() > n // 3
        errors = np.asarray(abs(a.mu_t - b.mu_t)[ok] / b.mu_t[ok])
        assert errors.max() <= te.DEFAULT_QUADRATURE.tol, (v, s, errors.max())


def test_quadrature_converges(kar, kar_soil):
    chiang, clay = te.load_vehicle("chiang"), te.load_soil("clayey-soil-38")
    for vehicle, soil, speed, radius in (
        (kar, kar_soil, 1.0, 4.7),
        (chiang, clay, 2.235, 10.16),
        (chiang, te.load_soil("ehlert-sandy-loam"), 1.0, 3.05),
    ):
        fine = te.solve_turn(vehicle, soil, speed, radius, quadrature=te.FINE_QUADRATURE).mu_t
        errors = [
            rel(te.solve_turn(vehicle, soil, speed, radius, quadrature=te.Quadrature(n, n, 1e-12)).mu_t, fine)
            for n in (2, 4, 8, 16)
        ]
        assert errors[-1] < 1e-5
        assert errors[2] < errors[0] and errors[3] < errors[1]
        default = te.solve_turn(vehicle, soil, speed, radius).mu_t
        assert rel(default, fine) < 5e-3


def test_default_accuracy_over_a_spread(kar, kar_soil):
    """Default accuracy within 0.5 % of the fine grid on thrusts, mu_t, s0 and sprocket speeds."""
    chiang = te.load_vehicle("chiang")
    cases = [
        (v, s, V, R)
        for v, s in ((kar, kar_soil), (chiang, te.load_soil("ehlert-sandy-loam")))
        for V in (0.5, 2.0, 3.5)
        for R in (3.0, 8.0, 30.0)
    ]
    for v, s, V, R in cases:
        a = te.solve_turn(v, s, V, R)
        b = te.solve_turn(v, s, V, R, quadrature=te.FINE_QUADRATURE)
        assert a.reason == b.reason
        if not b.traversable:
            continue
        scale = max(abs(b.thrust_outer_n), abs(b.thrust_inner_n))
        assert abs(a.thrust_outer_n - b.thrust_outer_n) < 5e-3 * scale
        assert abs(a.thrust_inner_n - b.thrust_inner_n) < 5e-3 * scale
        for key in (
            "mu_t",
            "turn_centre_shift_m",
            "sprocket_speed_outer_rad_s",
            "sprocket_speed_inner_rad_s",
        ):
            assert rel(getattr(a, key), getattr(b, key)) < 5e-3, key


def test_mu_t_falls_with_radius(kar, kar_soil):
    mus = [te.solve_turn(kar, kar_soil, 2.235, R).mu_t for R in (5.0, 10.0, 20.0, 40.0, 80.0)]
    assert all(x > y for x, y in zip(mus, mus[1:]))


def test_pivot_region_inner_track_backwards(kar):
    r = te.solve_turn(kar, te.load_soil("dry-sand"), 1.0, 1.0)  # R < B/2
    assert r.traversable
    assert r.sprocket_speed_inner_rad_s < 0 < r.sprocket_speed_outer_rad_s
    assert r.thrust_inner_n < 0 and r.slip_inner > 0  # driving backwards


# ---- verdicts (docs/model.md §5) -------------------------------------------------------


def test_lateral_skid_closed_form_threshold(kar, kar_soil):
    strength = (
        kar_soil.tan_phi + 2 * kar.track_width_m * kar.track_length_m * kar_soil.cohesion_pa / kar.weight_n
    )
    radius = 20.0
    v_crit = math.sqrt(strength * G * radius)
    assert te.solve_turn(kar, kar_soil, v_crit * 1.001, radius).reason == "lateral_skid"
    below = te.solve_turn(kar, kar_soil, v_crit * 0.9, radius)
    assert below.reason in (None, "inner_track_skid", "immobilised")


def test_rollover(kar):
    soil = te.load_soil("heavy-clay-25")
    r = te.solve_turn(kar, soil, 3.0, 0.9)
    assert r.reason == "rollover" and not r.traversable
    a = 3.0**2 / 0.9
    assert a >= G * kar.tread_m / (2 * kar.cg_height_m)  # W_i <= 0
    assert r.mu_t is None and r.fmax_outer_n > 0


def test_immobilised_straight(kar):
    soil = te.load_soil("sandy-loam-22")
    # a heavier vehicle sinks further: straight running demands more than F(1)
    heavy = kar.replace(mass_kg=kar.mass_kg * 3)
    r = te.solve_turn(heavy, soil, 1.0, math.inf)
    assert r.reason == "immobilised"
    f1 = thrust_at_full_slip(r.fmax_outer_n, heavy, soil)
    assert r.thrust_outer_n > f1
    assert r.slip_outer is None and r.sprocket_speed_outer_rad_s is None and r.margin is None
    assert r.utilisation_outer == pytest.approx(r.thrust_outer_n / r.fmax_outer_n)


def test_immobilised_turn(kar):
    r = te.solve_turn(kar, te.load_soil("sandy-loam-22"), 0.2, 0.6)
    assert r.reason == "immobilised"
    assert r.mu_t is not None and r.thrust_outer_n is not None


def test_inner_track_skid(kar):
    r = te.solve_turn(kar, te.load_soil("dry-sand"), 3.6, 2.754)
    assert r.reason == "inner_track_skid"
    assert r.thrust_inner_n < 0 and abs(r.thrust_inner_n) > r.fmax_inner_n
    assert r.slip_inner is None and r.slip_outer is not None


def test_no_nan_over_a_grid(kar):
    for soil in ("kar-dry-sand", "sandy-loam-22", "heavy-clay-25", "snow-us"):
        b = te.solve_turns(
            kar, te.load_soil(soil), np.linspace(0.05, 12, 25)[:, None], np.geomspace(0.2, 500, 30)[None, :]
        )
        for key, arr in b.values.items():
            assert np.all(np.isfinite(arr.compressed())), key
        # traversable cases have every value
        assert not np.ma.getmaskarray(b.margin)[b.traversable].any()


def test_batch_matches_single(kar, kar_soil):
    speeds = np.array([0.5, 2.235, 4.0, 6.0, 2.0])
    radii = np.array([3.0, 10.0, 50.0, 2.0, math.inf])
    b = te.solve_turns(kar, kar_soil, speeds, radii, turn="right")
    for k in range(speeds.size):
        single = te.solve_turn(kar, kar_soil, speeds[k], radii[k], turn="right").to_dict()
        assert b.reason[k] == single["reason"]
        for key in te.OUTPUT_KEYS[2:]:
            value = b.values[key][k]
            if single[key] is None:
                assert value is np.ma.masked
            else:
                assert float(value) == pytest.approx(single[key], rel=1e-12)


def test_alternative_lateral_models(kar, kar_soil):
    r = te.solve_turn(kar, kar_soil, 2.235, 10.0, lateral=te.ConstantMuT(0.45))
    assert r.mu_t == 0.45
    a = 2.235**2 / 10.0
    s0 = kar.track_length_m * a / (2 * 0.45 * G)  # eq 7
    assert r.turn_centre_shift_m == pytest.approx(s0)
    wong = te.solve_turn(kar, kar_soil, 2.235, 10.0, lateral=te.WongEmpirical(0.6))
    assert wong.mu_t == pytest.approx(0.6 / (0.925 + 0.15 * 10.0 / kar.tread_m))


# ---- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "speed,radius,match",
    [
        (0.0, 10.0, r"speed \[m/s\] must be in \(0, 1000\]"),
        (-1.0, 10.0, r"speed \[m/s\]"),
        (math.nan, 10.0, r"speed \[m/s\]"),
        (math.inf, 10.0, r"speed \[m/s\]"),
        (1.0, 0.0, r"radius \[m\] must be in \(0, inf\]"),
        (1.0, -5.0, r"radius \[m\]"),
        (1.0, math.nan, r"radius \[m\]"),
        (1.0, -math.inf, r"radius \[m\]"),
    ],
)
def test_bad_manoeuvre(kar, kar_soil, speed, radius, match):
    with pytest.raises(ValueError, match=match):
        te.solve_turn(kar, kar_soil, speed, radius)


def test_bad_batch(kar, kar_soil):
    with pytest.raises(ValueError, match=r"radii \[m\]"):
        te.solve_turns(kar, kar_soil, [1.0, 2.0], [1.0, np.nan])
    with pytest.raises(ValueError, match=r"speeds \[m/s\]"):
        te.solve_turns(kar, kar_soil, [1.0, -2.0], 5.0)


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("mass_kg", 0.0, r"mass_kg \[kg\] must be in \(0"),
        ("mass_kg", -10.0, r"mass_kg \[kg\]"),
        ("mass_kg", math.nan, r"mass_kg \[kg\]"),
        ("tread_m", 0.0, r"tread_m \[m\]"),
    ],
)
def test_bad_vehicle(kar, field, value, match):
    with pytest.raises(ValueError, match=match):
        kar.replace(**{field: value})


@pytest.mark.parametrize("phi", [0.0, 90.0, -5.0, 120.0, math.nan])
def test_bad_friction_angle(kar_soil, phi):
    with pytest.raises(ValueError, match=r"friction_angle_deg \[deg\] must be in \(0, 90\)"):
        kar_soil.replace(friction_angle_deg=phi)


def test_bad_turn_and_model(kar, kar_soil):
    with pytest.raises(ValueError, match="turn must be 'left' or 'right'"):
        te.solve_turn(kar, kar_soil, 1.0, 10.0, turn="up")
    with pytest.raises(ValueError, match=r"mu_t \[-\]"):
        te.ConstantMuT(-0.1)


def test_unknown_yaml_key(tmp_path):
    path = tmp_path / "v.yaml"
    path.write_text(
        "mass_kg: 1000\ncg_height_m: 1\ntread_m: 2\ntrack_length_m: 3\n"
        "track_width_m: 0.4\nsprocket_radius_m: 0.3\nwheels: 4\n"
    )
    with pytest.raises(ValueError, match="wheels"):
        te.load_vehicle(str(path))


# ---- CLI and packaging -------------------------------------------------------------------


def test_cli_predict_json_schema():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "tracked_env.cli",
            "predict",
            "--vehicle",
            "kar",
            "--soil",
            "kar-dry-sand",
            "--speed",
            "2.235",
            "--radius",
            "10",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    data = json.loads(out)
    assert list(data) == list(te.OUTPUT_KEYS)
    assert len(data) == 20  # the 18 keys of docs/model.md §§2-5 and the two normal loads of §9
    assert data["traversable"] is True and data["reason"] is None
    kar = te.load_vehicle("kar")
    transfer = kar.cg_height_m * kar.weight_n * 2.235**2 / 10 / (kar.tread_m * 9.81)  # h W a / (B g)
    assert data["normal_load_outer_n"] == pytest.approx(kar.weight_n / 2 + transfer, rel=1e-12)
    assert data["normal_load_inner_n"] == pytest.approx(kar.weight_n / 2 - transfer, rel=1e-12)
    assert rel(data["mu_t"], 0.46699) < 5e-3 and rel(data["thrust_outer_n"], 37459.2) < 5e-3
    failed = subprocess.run(
        [
            sys.executable,
            "-m",
            "tracked_env.cli",
            "predict",
            "--vehicle",
            "kar",
            "--soil",
            "kar-dry-sand",
            "--speed",
            "6",
            "--radius",
            "2",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "NaN" not in failed
    data = json.loads(failed)
    assert data["reason"] == "lateral_skid" and data["mu_t"] is None
    straight = json.loads(
        subprocess.run(
            [
                sys.executable,
                "-m",
                "tracked_env.cli",
                "predict",
                "--vehicle",
                "kar",
                "--soil",
                "kar-dry-sand",
                "--speed",
                "2",
                "--radius",
                "inf",
                "--json",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    )
    assert straight["mu_t"] == 0 and rel(straight["thrust_outer_n"], 6808.6) < 1e-3


def test_cli_bad_input_message():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "tracked_env.cli",
            "predict",
            "--vehicle",
            "kar",
            "--soil",
            "kar-dry-sand",
            "--speed",
            "-1",
            "--radius",
            "10",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "speed [m/s] must be in (0, 1000]" in proc.stderr


def test_physics_imports_without_gymnasium():
    code = (
        "import sys; sys.modules['gymnasium'] = None; sys.modules['torch'] = None\n"
        "import tracked_env as te\n"
        "r = te.solve_turn(te.load_vehicle('kar'), te.load_soil('kar-dry-sand'), 2.235, 10)\n"
        "assert r.traversable\n"
        "print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_fixed_point_found_above_a_positive_residual_at_the_shift_bound():
    # Chiang with narrow tracks at R < l/2: mu - map(mu) is positive just above the s0 = R
    # bound, dips below 0 and rises through 0 again at the fixed point; the verdict must
    # follow its neighbours (immobilised), not report a spurious lateral skid.
    vehicle = te.load_vehicle("chiang").replace(track_width_m=0.1)
    soil = te.load_soil("ehlert-sandy-loam")
    mus = []
    for radius in (1.45, 1.55, 1.64):
        r = te.solve_turn(vehicle, soil, 2.0, radius)
        assert r.reason == "immobilised"
        assert r.turn_centre_shift_m < radius
        mus.append(r.mu_t)
    assert mus == sorted(mus, reverse=True)
    fine = te.solve_turn(vehicle, soil, 2.0, 1.55, quadrature=te.FINE_QUADRATURE)
    assert rel(mus[1], fine.mu_t) < 1e-3


def test_turn_result_fields_are_in_the_order_solve_turn_fills_them():
    # solve_turn builds TurnResult positionally: traversable, reason, the float outputs in
    # OUTPUT_KEYS order, then the inputs and the fixed point's diagnostics
    from dataclasses import fields

    names = tuple(f.name for f in fields(te.TurnResult))
    assert names[:20] == te.OUTPUT_KEYS
    assert names[20:] == (
        "speed_m_s",
        "radius_m",
        "turn",
        "grade_rad",
        "side_slope_rad",
        "acceleration_m_s2",
        "evaluations",
        "residual",
    )
    r = te.solve_turn(
        te.load_vehicle("kar"),
        te.load_soil("kar-dry-sand"),
        2.235,
        10.0,
        turn="right",
        grade=0.01,
        side_slope=-0.02,
        acceleration=0.1,
    )
    assert (r.speed_m_s, r.radius_m, r.turn, r.grade_rad, r.side_slope_rad, r.acceleration_m_s2) == (
        2.235,
        10.0,
        "right",
        0.01,
        -0.02,
        0.1,
    )
    assert r.evaluations > 0 and 0.0 <= r.residual < 1e-3
    assert r.to_dict() == {key: getattr(r, key) for key in te.OUTPUT_KEYS}
