"""The default accuracy where R < B/2 (the inner track running backwards, docs/model.md §4):
within 0.5 % of FINE_QUADRATURE, as everywhere else, over random traversable turns on the
catalogue's vehicles and soils on slopes within +-15 deg (kernel.PIVOT_REFINE).

Compared as in test_agreement.py (relative, with its small absolute floors near 0), every
quantity of the result; a sprocket speed only where its track's slip is more than 0.02 short
of 100 %: omega = V_track / (r (1 - i)) grows without bound as i -> 1 (the track at its
driving capacity F(1)), so there a 1e-5 relative error in the thrust moves omega by percents
(measured: the default rule 9 % off at i = 0.9956, u = 0.9934; its slip 0.04 % off)."""

import math

import numpy as np
import pytest
from test_agreement import _compare, _floors

import tracked_env as te

SPEED_KEYS = {"sprocket_speed_outer_rad_s": "slip_outer", "sprocket_speed_inner_rad_s": "slip_inner"}
SLIP_SHORT_OF_FULL = 0.02


def _random_pivot_turns(n, seed=27):
    """n random traversable turns with R < B/2 (both quadratures traversable): vehicle, soil,
    speed [m/s], radius [m], keywords. R uniform in (0.02, 0.99) B/2, V^2/R up to 0.6 g,
    grade and side slope uniform within +-15 deg."""
    rng = np.random.default_rng(seed)
    vehicles = [te.load_vehicle(v) for v in te.vehicle_names()]
    soils = [te.load_soil(s) for s in te.soil_names()]
    turns = []
    while len(turns) < n:
        vehicle, soil = vehicles[rng.integers(len(vehicles))], soils[rng.integers(len(soils))]
        radius = float(rng.uniform(0.02, 0.99) * vehicle.tread_m / 2)
        speed = float(math.sqrt(rng.uniform(0.002, 0.6) * 9.81 * radius))
        kw = {
            "turn": ("left", "right")[rng.integers(2)],
            "grade": float(np.radians(rng.uniform(-15, 15))),
            "side_slope": float(np.radians(rng.uniform(-15, 15))),
        }
        default = te.solve_turn(vehicle, soil, speed, radius, **kw)
        if not default.traversable:
            continue
        fine = te.solve_turn(vehicle, soil, speed, radius, quadrature=te.FINE_QUADRATURE, **kw)
        if fine.traversable:
            turns.append((vehicle, soil, speed, radius, kw, default.to_dict(), fine.to_dict()))
    return turns


def _check(n):
    worst = 0.0
    for vehicle, soil, speed, radius, kw, got, want in _random_pivot_turns(n):
        floors = _floors(vehicle, speed)
        for key, slip in SPEED_KEYS.items():
            if 1.0 - want[slip] < SLIP_SHORT_OF_FULL:
                del floors[key]
        bad = _compare(got, want, 5e-3, floors)
        assert not bad, (vehicle.name, soil.name, speed, radius, kw, bad)
        for key in ("slip_outer", "slip_inner", "margin"):
            worst = max(worst, abs(got[key] - want[key]) / max(abs(want[key]), 200 * floors[key]))
    return worst


def test_default_accuracy_below_half_tread():
    assert _check(40) < 5e-3


@pytest.mark.slow
def test_default_accuracy_below_half_tread_300_turns():
    # measured 0.18 % (2.1 % without kernel.PIVOT_REFINE, 0.54 % refining by 2)
    assert _check(300) < 5e-3
