"""The kernel's own exp and sin/cos (tracked_env/physics/kernel.py ``_exp_neg``,
``_sincos_rows``): polynomials that LLVM vectorises, checked against libm (numpy) to a few
units in the last place over the arguments the patch integral (eq 22) meets and beyond."""

import math

import numba as nb
import numpy as np

import tracked_env as te
from tracked_env.physics import kernel as K
from tracked_env.physics import solver


@nb.njit(fastmath=K.EXACT_MATH, error_model="numpy")
def _exp_neg_all(t, out):
    for m in range(t.size):
        out[m] = K._exp_neg(t[m])


def _sincos(theta):
    work = np.empty((K.N_WORK_ROWS, theta.size))
    work[K.W_THETA] = theta
    K._sincos_rows(work, theta.size)
    return work[K.W_CT1], work[K.W_ST]


def test_exp_neg_within_2_ulp_of_libm():
    rng = np.random.default_rng(0)
    t = np.concatenate(
        [
            np.linspace(0.0, K.EXP_ARG_MAX, 400_001),
            rng.uniform(0.0, 1e-6, 10_000),
            [0.0, 5e-324, np.log(2.0) / 2, np.log(2.0) * 57.5],
        ]
    )
    out = np.empty_like(t)
    _exp_neg_all(t, out)
    ref = np.exp(-t)
    assert np.max(np.abs(out - ref) / np.spacing(ref)) <= 2.0
    assert out[t == 0.0][0] == 1.0


def test_one_minus_exp_neg_is_exact_beyond_the_clip():
    """Past EXP_ARG_MAX the polynomial is not evaluated; 1 - exp(-t) is 1 in double there."""
    t = np.array([K.EXP_ARG_MAX, 41.0, 100.0, 1e6, 1e300])
    out = np.empty_like(t)
    _exp_neg_all(t, out)
    assert np.all(1.0 - out == 1.0 - np.exp(-t))
    assert np.all(1.0 - out == 1.0)


def test_sincos_rows_within_2_ulp_of_libm():
    rng = np.random.default_rng(1)
    theta = np.concatenate(
        [
            np.linspace(-200.0, 200.0, 400_001),
            rng.normal(0.0, 1e-5, 10_000),
            rng.uniform(-1e5, 1e5, 10_000),
            10.0 ** rng.uniform(5, 10, 10_000),
            np.pi / 4 * np.arange(-64, 65),
        ]
    )
    ct1, st = _sincos(theta)
    sin_ref, cos_ref = np.sin(theta), np.cos(theta)
    # absolute error against values in [-1, 1] (cos - 1 in [-2, 0]): within 2 ulp of 1
    assert np.max(np.abs(st - sin_ref)) <= 2.0 * np.spacing(1.0)
    assert np.max(np.abs(ct1 - (cos_ref - 1.0))) <= 2.0 * np.spacing(1.0)
    small = np.abs(theta) < 1e-3  # near 0 sin keeps its relative accuracy
    assert np.max(np.abs(st[small] - sin_ref[small]) / np.spacing(np.abs(sin_ref[small]))) <= 2.0


def _moment(work, radius, slip, quadrature, inner=False, refine=1):
    """One track's M_r [N m] (kernel._track_moment, refined ``refine`` times) for kar on
    kar-dry-sand at 2 m/s."""
    vehicle = te.load_vehicle("kar")
    p = solver._params(vehicle, te.load_soil("kar-dry-sand"), "left")
    speed, tread = 2.0, vehicle.tread_m
    omega = speed / radius
    xc = radius + (-0.5 if inner else 0.5) * tread
    q = (1.0 - slip) / (omega * xc)
    sigma = 0.5 * vehicle.weight_n / (vehicle.track_width_m * vehicle.track_length_m)
    yn, yw, xn, xw = quadrature.nodes()
    return K._track_moment(xc, sigma, q, math.copysign(1.0, xc), 0.05, p, omega, yn, yw, xn, xw, refine, work)


def test_the_chunked_integral_does_not_depend_on_the_chunk_width():
    """_track_moment buffers its nodes and sums them in chunks of the scratch's width: any
    width (down to the fewest columns it allows, 2 refine xn.size, where it flushes most
    often; up to one chunk for everything) gives the same moment, to rounding. Covers the
    y-node and the (y, x)-node flushes: up to 6 x 64 x n_y y nodes (a track close to R = B/2
    winds in 64 sub-pieces), and PIVOT_REFINE times that where R < B/2."""
    tread = te.load_vehicle("kar").tread_m
    for quad in (solver.DEFAULT_QUADRATURE, solver.FINE_QUADRATURE, solver.Quadrature(n_y=40, n_x=7)):
        for radius, slip, inner, refine in (
            (30.0, 0.1, False, 1),
            (3.0, 0.3, False, 1),
            (3.0, 0.05, True, 1),
            (0.5 * tread + 0.02, 0.5, True, 1),
            (0.5 * tread - 0.02, 0.5, True, K.PIVOT_REFINE),
        ):
            n_x = 2 * refine * quad.nodes()[2].size
            moments = [
                _moment(np.full((K.N_WORK_ROWS, width), np.nan), radius, slip, quad, inner, refine)
                for width in (n_x, max(n_x, 128), 100_000)
            ]
            assert all(np.isfinite(moments)), moments
            assert abs(moments[0]) > 0.0
            np.testing.assert_allclose(moments, moments[0], rtol=1e-12, atol=0.0)
