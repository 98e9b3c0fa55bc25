"""Warm start of the mu_t fixed point (``mu_guess``, docs/model.md §4): the answer is the cold
start's to the fixed point's tolerance, the verdict and its reason are the same, and a good
guess saves map evaluations."""

import itertools
import math

import numpy as np
import pytest

import tracked_env as te
from tracked_env.physics import kernel as K
from tracked_env.physics import solver as S

TOL = te.DEFAULT_QUADRATURE.tol
TIGHT = te.Quadrature(tol=1e-13)  # the default rules, converged to the root
SPEEDS = (0.5, 2.0, 4.5)
RADII = (1.0, 3.0, 30.0)
GRADES = (-0.2, 0.0, 0.15)
SIDES = (-0.15, 0.1)
ACCELERATIONS = (-0.5, 0.0, 0.8)
FULL_GRID = (SPEEDS, RADII, GRADES, SIDES, ACCELERATIONS)
QUICK_GRID = ((0.5, 4.5), (1.0, 30.0), (-0.2, 0.15), SIDES, (-0.5, 0.8))
"""speeds [m/s], radii [m], grades [rad], side slopes [rad], accelerations [m/s^2]; the full
grid (162 cases per vehicle, soil and turn) runs with -m slow."""
FACTORS = (1e-3, 0.5, 0.9, 0.999, 1.001, 1.1, 2.0, 10.0)
"""Guesses as multiples of the cold start's mu_t: from far below to far above the root."""


def _grid(axes=FULL_GRID):
    cases = np.array(list(itertools.product(*axes)))
    return {
        "speeds": cases[:, 0],
        "radii": cases[:, 1],
        "grade": cases[:, 2],
        "side_slope": cases[:, 3],
        "acceleration": cases[:, 4],
    }


def _solve(vehicle, soil, turn, grid, **kw):
    return te.solve_turns(
        vehicle,
        soil,
        grid["speeds"],
        grid["radii"],
        turn=turn,
        grade=grid["grade"],
        side_slope=grid["side_slope"],
        acceleration=grid["acceleration"],
        **kw,
    )


def _check_catalogue(vehicle_name, grid):
    """Every catalogue soil, both turns, ``grid``; guesses from 1e-3 to 10 x the root and
    the neighbouring case's mu_t. Returns the number of traversable cases checked."""
    vehicle = te.load_vehicle(vehicle_name)
    checked = 0
    for soil_name, turn in itertools.product(te.soil_names(), S.TURNS):
        soil = te.load_soil(soil_name)
        cold = _solve(vehicle, soil, turn, grid)
        root = _solve(vehicle, soil, turn, grid, quadrature=TIGHT)
        mu = cold.mu_t.filled(np.nan)
        ok = cold.traversable & root.traversable
        # The fixed point stops when its secant (or Brent's bracket) puts the root within
        # TOL of its answer; the secant's estimate is an estimate, so an answer may lie a
        # little further off (cold and warm starts alike): measured worst on this grid
        # 0.98 TOL cold, 1.49 TOL warm; warm against cold 1.6 TOL.
        assert np.all(abs(mu - root.mu_t)[ok] <= 2 * TOL * root.mu_t[ok])
        neighbour = np.concatenate(([np.nan], mu[:-1]))
        neighbour[~(neighbour > 0)] = np.nan  # straight running reports mu_t = 0
        for guess in [neighbour] + [np.where(mu > 0, f * mu, np.nan) for f in FACTORS]:
            warm = _solve(vehicle, soil, turn, grid, mu_guess=guess)
            assert np.array_equal(warm.reason, cold.reason), (soil_name, turn)
            fail = ~cold.traversable
            for key in te.OUTPUT_KEYS[2:]:  # failures: the cold start's, bit for bit
                assert np.array_equal(
                    warm.values[key].filled(np.nan)[fail],
                    cold.values[key].filled(np.nan)[fail],
                    equal_nan=True,
                )
            w = warm.mu_t.filled(np.nan)
            assert np.all(abs(w - root.mu_t)[ok] <= 2 * TOL * root.mu_t[ok]), (soil_name, turn)
            assert np.all(abs(w - mu)[ok] <= 2 * TOL * mu[ok]), (soil_name, turn)
            checked += int(ok.sum())
    return checked


@pytest.mark.parametrize("vehicle_name", te.vehicle_names())
def test_warm_start_keeps_the_answer_over_the_catalogue(vehicle_name):
    assert _check_catalogue(vehicle_name, _grid(QUICK_GRID)) > 2_000


@pytest.mark.slow
@pytest.mark.parametrize("vehicle_name", te.vehicle_names())
def test_warm_start_keeps_the_answer_over_the_catalogue_full_grid(vehicle_name):
    assert _check_catalogue(vehicle_name, _grid()) > 30_000


def test_a_failing_warm_start_is_solved_again_cold():
    """Chiang on clayey-soil-55, braking on a grade and a side slope: the saturated slips give
    the map two stable fixed points, the largest (the solution, docs/model.md §4; the cold
    start's) with the inner track skidding, a smaller one with the outer track skidding
    too; a warm start from half the cold mu_t finds the smaller, so a failing warm verdict
    is solved again cold, whose descent from the top of the bracket keeps the largest."""
    vehicle, soil = te.load_vehicle("chiang"), te.load_soil("clayey-soil-55")
    args = (2.0, 8.0, -0.2, 0.1, -0.5)
    cold = te.solve_turn(vehicle, soil, 2.0, 8.0, turn="right", grade=-0.2, side_slope=0.1, acceleration=-0.5)
    assert cold.reason == "inner_track_skid"
    yn, yw, xn, xw = te.DEFAULT_QUADRATURE.nodes()
    p = S._params(vehicle, soil, "right")
    other, out = np.empty(K.N_OUT), np.empty(K.N_OUT)
    K._solve(p, *args, K.GENERAL, 0.0, yn, yw, xn, xw, TOL, 0.5 * cold.mu_t, other)
    assert int(other[K.O_REASON]) == K.LONGITUDINAL_SKID
    assert other[K.O_MU_T] < 0.7 * cold.mu_t  # a second fixed point, well apart
    K.solve_into(p, *args, K.GENERAL, 0.0, yn, yw, xn, xw, TOL, 0.5 * cold.mu_t, out)
    assert int(out[K.O_REASON]) == K.INNER_TRACK_SKID
    assert out[K.O_MU_T] == cold.mu_t
    assert out[K.O_EVALS] == other[K.O_EVALS] + cold.evaluations


def test_a_good_guess_saves_evaluations():
    cases = list(
        itertools.product(
            ("kar", "chiang"), ("kar-dry-sand", "ehlert-sandy-loam", "snow-us"), SPEEDS, (3.0, 10.0, 50.0)
        )
    )
    cold_evals, warm_evals = [], []
    for v, s, speed, radius in cases:
        vehicle, soil = te.load_vehicle(v), te.load_soil(s)
        cold = te.solve_turn(vehicle, soil, speed, radius)
        if not cold.traversable:
            continue
        root = te.solve_turn(vehicle, soil, speed, radius, quadrature=TIGHT)
        exact = te.solve_turn(vehicle, soil, speed, radius, mu_guess=root.mu_t)
        assert exact.evaluations == 2  # the guess and its fixed-point step
        assert exact.mu_t == pytest.approx(root.mu_t, rel=TOL)
        near = te.solve_turn(vehicle, soil, speed, radius, mu_guess=cold.mu_t * (1 + 1e-3))
        cold_evals.append(cold.evaluations)
        warm_evals.append(near.evaluations)
    assert len(cold_evals) > 20
    # the cold guess (kernel.GUESS_SHARE_MAX, GUESS_Z_HALF) already lands within ~10 % of the
    # root, so a guess within 0.1 % saves about one evaluation of its ~4.3
    assert np.mean(warm_evals) < np.mean(cold_evals) - 0.5


def test_guess_ignored_where_there_is_no_fixed_point(kar, kar_soil):
    straight = te.solve_turn(kar, kar_soil, 2.0, math.inf, grade=0.1, acceleration=0.5)
    assert te.solve_turn(kar, kar_soil, 2.0, math.inf, grade=0.1, acceleration=0.5, mu_guess=0.4) == straight
    constant = te.solve_turn(kar, kar_soil, 2.0, 10.0, lateral=te.ConstantMuT(0.5))
    assert te.solve_turn(kar, kar_soil, 2.0, 10.0, lateral=te.ConstantMuT(0.5), mu_guess=0.9) == constant
    # a guess at or below the lower bound |Q|/N is a cold start
    cold = te.solve_turn(kar, kar_soil, 2.0, 10.0)
    below = te.solve_turn(kar, kar_soil, 2.0, 10.0, mu_guess=0.5 * 2.0**2 / 10.0 / 9.81)
    assert below == cold


@pytest.mark.parametrize("bad", [0.0, -0.1, math.nan, math.inf, True, "0.3", [0.3]])
def test_bad_mu_guess(kar, kar_soil, bad):
    with pytest.raises(ValueError, match=r"mu_guess \[-\]"):
        te.solve_turn(kar, kar_soil, 2.0, 10.0, mu_guess=bad)


def test_bad_batch_mu_guess(kar, kar_soil):
    for bad in ([0.3, -1.0], [0.3, math.inf], [0.0, 0.3]):
        with pytest.raises(ValueError, match=r"mu_guess \[-\]"):
            te.solve_turns(kar, kar_soil, [2.0, 3.0], [10.0, 20.0], mu_guess=bad)
    with pytest.raises(ValueError):
        te.solve_turns(kar, kar_soil, [2.0, 3.0], [10.0, 20.0], mu_guess=[0.3, 0.3, 0.3])
    # NaN entries: no guess for that case
    both = te.solve_turns(kar, kar_soil, [2.0, 3.0], [10.0, 20.0], mu_guess=[math.nan, 0.4])
    cold = te.solve_turns(kar, kar_soil, [2.0, 3.0], [10.0, 20.0])
    assert float(both.mu_t[0]) == float(cold.mu_t[0])
    assert float(both.mu_t[1]) == pytest.approx(float(cold.mu_t[1]), rel=2 * TOL)
