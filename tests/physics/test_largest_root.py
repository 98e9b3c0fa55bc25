"""The largest root of eq 30 (docs/model.md §4): where the fixed-point map has several roots,
the solver's mu_t is the largest, checked against a brute-force scan of the map.

The scan evaluates f(mu) = mu - map(mu) with the kernel's own map (``kernel._map``, the
default quadrature: the roots are the solver's to find, not a finer rule's) on SCAN_POINTS
points spaced evenly in log mu over the whole bracket, from max(|Q|/N, l |Q|/(2 N R)) up to
the bound mu_hi of m = 4 (F_max,o + F_max,i)(l/2 + |c_y|)/(N l) (each element's share of
M_r,track lies in [0, |y| tau_max], so the map never exceeds mu_hi; the scan asserts
f(mu_hi) >= 0), with the loads, mu_r and F_max of the independent reference model. Every
point where f rises through 0 is refined by ``brentq``; where both tracks spin at 100 % slip
down to |Q|/N the map is |Q|/N there, and that end of the bracket counts as a root too.
Every root found must lie below the solver's own, tighter top of the bracket
(``kernel._bracket_top``), where f >= 0 too.

The solver takes roots less than a factor 1 + same apart (same = max(SAME_ROOT, 100 tol)) for
one (``kernel.SAME_ROOT``), so the check is: its mu_t is one of the scanned roots (to 1e-4),
and no scanned root lies more than that factor above it.
"""

import math

import numpy as np
import pytest
from reference_model import motion_resistance_coefficient, reference_solve, shear_capacity, slope_loads
from scipy.optimize import brentq

import tracked_env as te
from tracked_env.physics import kernel as K
from tracked_env.physics import solver as S
from tracked_env.physics.params import G
from tracked_env.physics.terramechanics import janosi

DEG = math.pi / 180
SCAN_POINTS = 3000
SAME = max(K.SAME_ROOT, 100 * te.DEFAULT_QUADRATURE.tol)
FIXED_POINT_FAILURES = ("immobilised", "longitudinal_skid", "inner_track_skid")
"""Failure verdicts taken at the fixed point (lateral_skid and rollover can come before it)."""


def scan_roots(vehicle, soil, speed, radius, turn, grade, side_slope, acceleration):
    """The roots of f = mu - map(mu) in the bracket, in increasing order (module doc)."""
    loads = slope_loads(vehicle, speed, radius, turn, grade, side_slope, acceleration)
    n_load, w = loads["N"], vehicle.weight_n
    track_loads = np.array([max(loads["W_o"], 0.0), max(loads["W_i"], 0.0)])
    fmax_o, fmax_i = (shear_capacity(vehicle, soil, load) for load in track_loads)
    mu_r = motion_resistance_coefficient(vehicle, soil, n_load / 2)
    slope = (loads["Q"] * G / w, n_load / w, loads["L"] / 2, mu_r)
    params = S._params(vehicle, soil, turn)
    yn, yw, xn, xw = te.DEFAULT_QUADRATURE.nodes()
    work = K.new_work(xn, K.PIVOT_REFINE if radius < vehicle.tread_m / 2 else 1)

    def f(mu):
        return mu - K._map(
            mu, params, speed, radius, slope, track_loads, fmax_o, fmax_i, yn, yw, xn, xw, work
        )

    length, c_y = vehicle.track_length_m, vehicle.cg_offset_longitudinal_m
    qn = abs(loads["Q"]) / n_load
    m_max = 4 * (fmax_o + fmax_i) * (length / 2 + abs(c_y)) / (n_load * length)
    grid = np.geomspace(
        max(qn, length * qn / (2 * radius)) * (1 + 1e-9),
        (m_max + math.sqrt(m_max**2 + 4 * qn**2)) / 2,
        SCAN_POINTS,
    )
    values = np.array([f(mu) for mu in grid])
    assert values[-1] >= 0.0
    roots = [grid[0]] if abs(values[0]) <= 1e-6 * grid[0] else []
    for k in np.flatnonzero((values[:-1] <= 0.0) & (values[1:] > 0.0)):
        roots.append(brentq(f, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-12))
    top = K._bracket_top(params, slope, fmax_o, fmax_i)  # the solver's tighter bound
    assert f(top) >= 0.0 and all(root <= top for root in roots)
    return roots


def check_largest(vehicle, soil, speed, radius, turn, grade, side_slope, acceleration):
    """Assert that the cold solve's mu_t is the largest scanned root (module doc); returns the
    roots."""
    got = te.solve_turn(
        vehicle, soil, speed, radius, turn=turn, grade=grade, side_slope=side_slope, acceleration=acceleration
    )
    roots = scan_roots(vehicle, soil, speed, radius, turn, grade, side_slope, acceleration)
    where = (
        f"{vehicle.name} on {soil.name}, V {speed}, R {radius}, {turn}, grade "
        f"{grade / DEG:.2f} deg, side slope {side_slope / DEG:.2f} deg, a_x {acceleration}"
    )
    assert roots, where
    assert got.mu_t is not None, where
    assert min(abs(got.mu_t / root - 1) for root in roots) <= 1e-4, (where, got.mu_t, roots)
    assert roots[-1] <= got.mu_t * (1 + SAME) * (1 + 1e-9), (where, got.reason, got.mu_t, roots)
    return roots


# (vehicle, soil, V [m/s], R [m], turn, grade [deg], side slope [deg], a_x [m/s^2]): the two
# cases of docs/model.md §4, then the cases of a scan of 53 000 random catalogue cases
# (draw_cases' ranges, but R from 0.51 B in 35 000 of them) whose largest root the solver
# missed when its second search came down from the top of the bracket by fixed-point steps
# (25, before kernel._descend), rounded; two lost their second root to the rounding and
# are left out
MULTI_ROOT = (
    ("kar", "lete-sand", 1.5, 3.524, "right", -30.0, 30.0, 0.0),
    ("kar", "snow-us", 1.5, 2.3495, "right", 10.0, 0.0, 2.0),
    ("kar", "snow-sweden", 3.46, 1.673, "right", -11.0, 36.7, 0.47),
    ("chiang", "lean-clay-32", 1.08, 3.214, "left", -31.6, -16.7, 0.0),
    ("kar", "sandy-loam-11-michigan", 4.06, 2.094, "left", -4.1, -33.0, 0.0),
    ("chiang", "ehlert-sandy-loam", 3.86, 3.798, "left", -20.0, -42.2, 0.0),
    ("kar", "kar-dry-sand", 0.81, 5.856, "left", -38.8, -18.3, 1.34),
    ("kar", "sandy-loam-15", 4.37, 6.684, "left", -12.0, -35.9, -2.35),
    ("chiang", "sandy-loam-22", 4.35, 2.542, "left", -16.0, -22.3, 0.0),
    ("chiang", "lean-clay-32", 4.47, 20.358, "right", 3.0, -2.3, 3.73),
    ("kar", "ehlert-sandy-loam", 1.79, 3.949, "left", 20.1, 11.5, 0.0),
    ("chiang", "kings-sand", 3.04, 2.765, "left", -25.1, -42.1, 1.22),
    ("kar", "sandy-loam-22", 2.81, 28.301, "right", 26.7, -10.9, 0.0),
    ("kar", "kar-dry-sand", 2.75, 2.465, "right", 9.5, 2.8, 1.81),
    ("kar", "lete-sand", 3.89, 1.834, "right", 5.0, 44.8, 0.0),
    ("kar", "ehlert-sandy-loam", 2.85, 1.878, "left", 8.2, -11.6, 0.0),
    ("chiang", "sandy-loam-22", 2.65, 4.925, "right", -17.3, -27.6, 3.83),
    ("kar", "sandy-loam-23-michigan", 4.91, 3.569, "right", 18.3, -5.4, 2.76),
    ("kar", "north-gower-clayey-loam-46", 3.6, 1.799, "right", 7.3, 13.7, -0.4),
    ("chiang", "snow-us", 3.6, 4.124, "right", 35.8, 13.4, -3.5),
    ("chiang", "lete-sand", 1.19, 2.854, "left", -32.7, -30.9, 0.0),
    ("chiang", "kings-sand", 3.56, 9.133, "left", 12.1, 6.1, 2.25),
    ("kar", "snow-sweden", 2.21, 2.187, "left", -28.5, -36.2, 0.0),
    ("chiang", "upland-sandy-loam-51", 1.11, 3.406, "left", -28.1, -31.2, -1.41),
    ("kar", "sandy-loam-22", 3.66, 22.376, "left", 7.2, 13.6, 2.2),
    # level ground, speeding up: roots 1.268 (immobilised) and 1.292 (traversable), with f
    # rising 7-14 per unit of mu over the 2 % above the largest, where steps of
    # f / DESCENT_SLOPE from the slip level above it jumped past it (the descent's steps now
    # follow f's slope)
    ("chiang", "sandy-loam-23-michigan", 3.53, 1.566, "left", 0.0, 0.0, 1.8),
)


@pytest.mark.parametrize("case", MULTI_ROOT, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}-{c[3]}")
def test_multi_root_cases_take_the_largest_root(case):
    vehicle_name, soil_name, speed, radius, turn, grade, side, accel = case
    roots = check_largest(
        te.load_vehicle(vehicle_name),
        te.load_soil(soil_name),
        speed,
        radius,
        turn,
        grade * DEG,
        side * DEG,
        accel,
    )
    assert roots[-1] > roots[0] * (1 + SAME)  # the case has distinct roots


# Kar's vehicle (catalogue), right turns (docs/model.md §4): (soil, V [m/s], R [m], grade,
# side slope [rad], a_x [m/s^2], mu_t of the largest root, its verdict)
ABOVE_FALLS_BELOW = {
    # roots 0.785 (both tracks braking beyond F_max), 0.854 (the inner track braking beyond
    # F_max); the map falls to 0.75 at the top of the bracket
    "lete_sand_downhill_side_slope": (
        "lete-sand",
        1.5,
        3.524,
        -30 * DEG,
        30 * DEG,
        0.0,
        0.8544,
        "inner_track_skid",
    ),
    # roots |Q|/N = 0.0991 (both tracks spinning at 100 % slip), 0.229 (the outer track spinning)
    "snow_us_uphill_accelerating": ("snow-us", 1.5, 2.3495, 10 * DEG, 0.0, 2.0, 0.2288, "immobilised"),
}


@pytest.mark.parametrize("name", list(ABOVE_FALLS_BELOW))
def test_largest_root_against_the_reference_model(name):
    # the independent reference model's scan of its own map (300 cells; 12 x 2 nodes per
    # split interval, enough for the verdict and 0.2 %) finds the same largest root and verdict
    soil, speed, radius, grade, side, accel, mu_t, reason = ABOVE_FALLS_BELOW[name]
    args = (te.load_vehicle("kar"), te.load_soil(soil), speed, radius)
    kwargs = {"turn": "right", "grade": grade, "side_slope": side, "acceleration": accel}
    want = reference_solve(*args, **kwargs, n_nodes=12, n_sub=2, n_scan=300)
    got = te.solve_turn(*args, **kwargs)
    assert want["reason"] == got.reason == reason
    assert want["mu_t"] == pytest.approx(mu_t, rel=1e-3)
    assert got.mu_t == pytest.approx(want["mu_t"], rel=2e-3)
    assert got.turn_centre_shift_m == pytest.approx(want["turn_centre_shift_m"], rel=2e-3)


@pytest.mark.parametrize("case", MULTI_ROOT[:4], ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}-{c[3]}")
def test_slip_levels_are_where_a_thrust_reaches_them(case):
    # kernel._next_level, walked down the bracket from its top: at every level one track's
    # thrust (eqs 5-8, kernel._forces) is at its capacity or at the slip of a SLIP_LEVELS
    # speed ratio; across a capacity that track's state changes
    vehicle_name, soil_name, speed, radius, turn, grade, side, accel = case
    vehicle, soil = te.load_vehicle(vehicle_name), te.load_soil(soil_name)
    loads = slope_loads(vehicle, speed, radius, turn, grade * DEG, side * DEG, accel)
    w, length, k = vehicle.weight_n, vehicle.track_length_m, soil.shear_deformation_modulus_m
    track_loads = np.array([max(loads["W_o"], 0.0), max(loads["W_i"], 0.0)])
    fmax = [shear_capacity(vehicle, soil, load) for load in track_loads]
    slope = (
        loads["Q"] * G / w,
        loads["N"] / w,
        loads["L"] / 2,
        motion_resistance_coefficient(vehicle, soil, loads["N"] / 2),
    )
    params = S._params(vehicle, soil, turn)
    lk = length / k
    ratios = [janosi(lk), -1.0]  # thrust / F_max, signed by the track's sense: capacities,
    for zeta in K.SLIP_LEVELS:  # then the slips 1 - zeta (driving) and 1 - 1/zeta (braking)
        ratios += [janosi((1 - zeta) * lk), -janosi((1 / zeta - 1) * lk)]
    senses = [1.0 if radius + s * vehicle.tread_m / 2 >= 0 else -1.0 for s in (1, -1)]
    mu = K._bracket_top(params, slope, *fmax)
    levels = capacities = 0
    while True:  # down to the bracket's lower end, |Q|/N
        mu = K._next_level(mu, params, speed, radius, slope, track_loads, *fmax)
        if mu <= abs(loads["Q"]) / loads["N"]:
            break
        thrusts = K._forces(mu, params, speed, radius, slope, track_loads)[2:]
        hits = [(j, r) for j in range(2) for r in ratios if abs(thrusts[j] * senses[j] / fmax[j] - r) <= 1e-9]
        assert hits, (mu, thrusts)
        levels += 1
        if any(r in ratios[:2] for _, r in hits):
            capacities += 1
            states = [
                K._track_states(x, params, speed, radius, slope, track_loads, *fmax)
                for x in (mu * (1 + 1e-7), mu * (1 - 1e-7))
            ]
            assert any(states[0][1 + 3 * j] != states[1][1 + 3 * j] for j, _ in hits)
    assert levels >= 2 and capacities >= 1


def draw_cases(rng, n):
    """n random catalogue cases: (vehicle, soil, V [m/s], R [m], turn, grade, side slope [rad],
    a_x [m/s^2]); R from B/10 to 50 B, slopes within +-45 deg, a_x 0 or within +-4 m/s^2."""
    soils = te.soil_names()
    cases = []
    for _ in range(n):
        vehicle = te.load_vehicle(("kar", "chiang", "kings")[rng.integers(3)])
        soil = te.load_soil(soils[rng.integers(len(soils))])
        speed = float(rng.uniform(0.2, 5.0)) * (0.3 if vehicle.name == "kings" else 1.0)
        radius = float(0.5 * vehicle.tread_m * math.exp(rng.uniform(math.log(0.2), math.log(100))))
        grade, side = (float(x) * DEG for x in rng.uniform(-45, 45, 2))
        accel = float(rng.choice([0.0, rng.uniform(-4, 4)]))
        turn = "left" if rng.random() < 0.5 else "right"
        cases.append((vehicle, soil, speed, radius, turn, grade, side, accel))
    return cases


@pytest.mark.slow
def test_random_catalogue_cases_take_the_largest_root():
    # check_largest on every fixed-point failure among 3 000 random cases and on a tenth of
    # the traversable ones: 672 cases, 45 of them with distinct roots; 80 s
    rng = np.random.default_rng(1)
    checked = multi = 0
    for case in draw_cases(rng, 3000):
        got = te.solve_turn(*case[:4], turn=case[4], grade=case[5], side_slope=case[6], acceleration=case[7])
        if got.reason in FIXED_POINT_FAILURES or (got.traversable and rng.random() < 0.1):
            roots = check_largest(*case)
            checked += 1
            multi += roots[-1] > roots[0] * (1 + SAME)
    assert checked >= 600
    assert multi >= 30
