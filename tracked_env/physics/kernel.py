"""Compiled steady-state turn kernel (docs/model.md §§3-5, slopes and acceleration §9). Internal.

``solve_into(p, speed, radius, grade, side_slope, acceleration, model, model_param,
yn, yw, xn, xw, tol, mu_guess, out)`` fills ``out`` (length ``N_OUT``) for one case;
``solve_many`` loops over a batch. ``mu_guess`` [-] warm-starts the general theory's mu_t
fixed point (e.g. from a neighbouring case's mu_t); NaN is a cold start.
Missing values are NaN here; the public layer (tracked_env.physics.solver) turns them
into None or masks, so no NaN leaves the package unannounced.

Parameter vector ``p`` (length ``N_PARAM``, see ``pack``), read through the named
slots ``P_*`` (module-level ints, compile-time constants to numba).
"""

from __future__ import annotations

import ctypes
import math
import os
import sys

import numba as nb
import numpy as np
from llvmlite import ir as llvm_ir
from numba.extending import intrinsic

from tracked_env.physics.params import G


def _choose_threading_layer() -> None:
    """numba's threading layer for the package's parallel batches (``solve_many``, the native
    vector env's step): TBB where it loads (the ``tbb`` dependency), else numba's own
    workqueue; never OpenMP, whose spinning threads beside torch's made PPO on the native
    env ~9x slower. TBB's work stealing keeps both cores busy when a worker wakes late: the
    native vector env at N = 256 steps 1.9x faster than on the workqueue, whose static
    halves waited for the slower thread (benchmarks/bench_vector.py). NUMBA_THREADING_LAYER,
    if set, decides instead. pip's tbb wheel puts libtbb in <prefix>/lib, off the dynamic
    loader's path, so it is loaded here by path for numba's TBB pool to find."""
    if "NUMBA_THREADING_LAYER" in os.environ:
        return
    for name in ("libtbb.so.12", "libtbb.12.dylib"):
        path = os.path.join(sys.prefix, "lib", name)
        if os.path.exists(path):
            try:
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
            except OSError:  # numba then falls back to the workqueue
                pass
            break
    nb.config.THREADING_LAYER_PRIORITY = ["tbb", "workqueue", "omp"]  # workqueue always loads
    nb.config.THREADING_LAYER = "default"


_choose_threading_layer()
# the threading layer is set before the package's other compiled functions load
from tracked_env.physics.terramechanics import (  # noqa: E402
    janosi,
    motion_resistance_at,
    motion_resistance_params,
    slip_from_thrust,
)

# reason codes, in the order of solver.REASONS (docs/model.md §9)
TRAVERSABLE, LATERAL_SKID, ROLLOVER, IMMOBILISED, LONGITUDINAL_SKID, INNER_TRACK_SKID = range(6)
# lateral-resistance models
GENERAL, CONSTANT, WONG = 0, 1, 2

# parameter slots (inputs)
P_WEIGHT = 0  # W [N]
P_CG_HEIGHT = 1  # h [m]
P_TREAD = 2  # B [m]
P_LENGTH = 3  # l, track contact length [m]
P_WIDTH = 4  # b, track width [m]
P_SPROCKET = 5  # r, sprocket radius [m]
P_CG_LATERAL = 6  # c_x [m], already mirrored for a right turn
P_CG_LONGITUDINAL = 7  # c_y [m]
P_COHESION = 8  # c [Pa]
P_TAN_PHI = 9  # tan(phi) [-]
P_SHEAR_K = 10  # K, shear deformation modulus [m]
P_MIRROR = 11  # +1 for a left turn, -1 for a right turn (beta_out = P_MIRROR * beta when turning)
P_BEKKER = 12  # 1: mu_r from Bekker's sinkage, 0: from the cone index (motion_resistance_at)
P_BEKKER_N = 13  # n [-] (NaN when unused)
P_BEKKER_K = 14  # k_c/b + k_phi [N/m^(n+2)] (NaN when unused)
P_CONE_INDEX = 15  # CI [Pa] (NaN when unused)
N_PARAM = 16

# output slots
(
    O_REASON,
    O_MU_T,
    O_MU_R,
    O_S0,
    O_FO,
    O_FI,
    O_FMAX_O,
    O_FMAX_I,
    O_U_O,
    O_U_I,
    O_MARGIN,
    O_I_O,
    O_I_I,
    O_W_O,
    O_W_I,
    O_T_O,
    O_T_I,
    O_N_O,
    O_N_I,
    O_EVALS,
    O_RESIDUAL,
) = range(21)
N_OUT = 21

_NAN = math.nan

# constants of the hand-written root finder (_fixed_point)
MACHINE_EPS = 2.2e-16
"""Double-precision machine epsilon (2^-52 = 2.22e-16, rounded down): the absolute floor of
Brent's step tolerance, as in Brent's zeroin (2 eps |b| + tol/2)."""
GUESS_SHARE_MAX = 0.9
"""The largest share of the soil's lateral strength in the first guess of mu_t (below)."""
GUESS_Z_HALF = 11.0
"""First guess of mu_t: |Q|/N (a/g on level ground) plus the share
GUESS_SHARE_MAX z / (z + GUESS_Z_HALF) of the soil's lateral strength tan(phi) + 2 b l c / N,
z = l^2 / (R K): the lateral shear displacement across the patch grows as l^2 / R, and the
strength it mobilises with it over K. On level ground the root lies between a/g and
a/g + strength; over the catalogue's vehicles and soils (R from 0.3 B to 100 B) this share
is within 10 % of the mobilised share in half the cases and within 34 % in 90 % (a constant
share of 0.7 was off by up to 100 times at large R/K). The map is flat near its fixed point,
so the fixed-point step that follows the guess lands close to the root. Tuned values (a
least-squares fit of the share against z), not derived ones."""
SAME_ROOT = 1e-2
"""Roots less than a factor 1 + max(SAME_ROOT, 100 tol) apart are one root (``_fixed_point``):
the descent for the largest root stops that factor above the first search's root, which the
search finds within tol by the secant's estimate; and just above R = B/2 the default rule's
map is noisy, its one root crossed several times 0.1-0.3 % apart (King's rig,
R = B/2 (1 + 1e-6))."""
DESCENT_SLOPE = 1.5
"""The descent for the largest root of eq 30 (``_descend``) steps down from mu, where
f = mu - map(mu) > 0, by f / (DESCENT_SLOPE max(1, r)), r the slope of f over its last
step (1 for the first): that skips no root where f rises by at most DESCENT_SLOPE max(1, r)
per unit of mu (the map falls by at most DESCENT_SLOPE - 1 per unit, or f is at most
DESCENT_SLOPE times as steep as over the last step), and the steps stop at the slip levels
(``_next_level``), where the map can be steep. A tuned value, with a margin: over the
12 152 fixed-point failures (immobilised, longitudinal or inner-track skid) among 53 000
random catalogue cases (slopes within +-45 deg, a_x within +-4 m/s^2), steps of f / 1.25,
f / 1.5 and f / 2 (without r) all took the largest root of a 2 000-point scan of the map, at
8.0, 8.8 and 10.3 map evaluations a failing solve on average (10.8 with the search from the
top of the bracket that the descent replaced, which missed 25 largest roots). Steps of
f / 1.5 jumped past a largest root with f rising 7-14 per unit of mu over the 2 % above it
(Chiang's vehicle, sandy-loam-23-michigan, level ground, V 3.53, R 1.566, a_x 1.8:
immobilised at 1.268, traversable at 1.292); steps that follow f's slope find it."""
SLIP_LEVELS = (0.25, 0.5, 0.75)
"""Levels of a track's speed ratio zeta, the slower of its ground speed and its belt speed
r omega over the faster (1 - i driving, 1/(1 - i) braking; 1 at zero slip, 0 spinning at
100 % slip or locked), at which the descent (``_descend``) stops, as it does where a
track's demand reaches its capacity (F(1) driving, F_max braking). Near its capacity a
track's slip runs through most of its range within about 1 % of the thrust, so the map is
steep in mu there, and it can rise above mu and fall back within that stretch (a
0.5 %-wide dip of f, a root 1.9 % above the first: Kar, north-gower-clayey-loam-46, V 3.6,
R 1.8, immobilised at the first root, traversable at the largest). Over the scan of
DESCENT_SLOPE, stopping at the capacities alone missed 2 largest roots, adding zeta = 1/2
missed 1, zeta = 1/4, 1/2 and 3/4 none."""
MAX_DESCENT_EVALS = 60
"""Map evaluations after which the descent for the largest root (``_descend``) gives up and
the first search's root stands."""
TOP_BISECTIONS = 60
"""Bisections for the bracket's top bound (``_bracket_top``), which keep it above every root
and bring it to within 2^-60 of the interval they start from."""
MAX_SECANT_EVALS = 8
"""Map evaluations (all so far, the guess's two included) after which the stretched secant
gives up and widening steps from the lower bound look for the bracket. Each evaluation costs
two patch integrals; over the catalogue a whole solve takes 4-7 evaluations in 95 % of cases."""


PIVOT_REFINE = 3
"""Where R < B/2 (the inner track running backwards, docs/model.md §4) every piece of the
patch is cut into PIVOT_REFINE parts across the track and PIVOT_REFINE times as many along it
(``_track_moment``), for PIVOT_REFINE^2 = 9 times the nodes: the default rule (5 x 3 nodes a
piece) was up to 2.1 % off the fine grid in a slip or the margin there, against 0.18 % after
(300 random traversable turns with R < B/2, tests/physics/test_pivot_accuracy.py); refining
by 2 left 0.54 %. Everywhere else the rule and its bits are unchanged."""

# _track_moment's scratch ``work`` (``new_work``): rows of WORK_WIDTH (or 2 refine xn.size, if more) columns
W_X, W_WX, W_VY = 0, 6, 12  # rows W_X + piece ...: a piece's x nodes [m], weights [m], lateral velocities
W_Y, W_THETA, W_WY, W_VX2, W_PIECE, W_CT1, W_ST = range(18, 25)  # per y node (a chunk of them)
W_JX, W_JY, W_WEIGHT, W_VN2, W_TERM = range(25, 30)  # per (y, x) node (a chunk of them)
W_NX = 30  # column piece: the piece's number of x nodes
N_WORK_ROWS = 31
WORK_WIDTH = 128
"""Columns of the scratch rows: nodes are buffered and integrated in chunks of this many, so the
transcendental part runs as SIMD loops (below)."""

EXACT_MATH = {"nnan", "ninf", "nsz", "arcp", "contract", "afn"}
"""LLVM fast-math flags of the SIMD loops that must keep their operation order: ``fastmath=True``
without ``reassoc``, which would fold the multi-part range reductions below into one product."""

# exp(-t) and sin/cos as polynomials (Cody-Waite range reduction, Taylor series to double
# precision), so that LLVM vectorises their loops: libm's exp and sincos are calls it cannot
# vectorise (numba has no SVML since 0.62). Within 2 ulp of libm (tests/physics/test_kernel_math.py).
LN2_HI, LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10  # ln 2 in two parts
LOG2E = 1.44269504088896338700e00
EXP_ARG_MAX = 40.0
"""exp(-t) is evaluated at min(t, EXP_ARG_MAX): 1 - exp(-40) = 1 in double precision."""
ROUND_SHIFT = 6755399441055744.0  # 1.5 x 2^52: x + ROUND_SHIFT rounds x to an integer, in its low bits
PIO2_1, PIO2_2, PIO2_3 = 1.57079632673412561417e00, 6.07710050630396597660e-11, 2.02226624879595063154e-21
"""pi/2 in three parts (fdlibm's pio2_1, pio2_2, pio2_2t): the first two of 33 bits, so m x each is
exact for |m| < 2^20."""
TWO_OVER_PI = 0.6366197723675814


@nb.njit(cache=True)
def new_work(xn, refine):
    """Scratch for ``_track_moment`` with the x rule ``xn`` and refinement ``refine``."""
    return np.empty((N_WORK_ROWS, max(WORK_WIDTH, 2 * refine * xn.size)))


@intrinsic
def _bits_of(typingctx, x):
    """The IEEE 754 bit pattern of a float64 as an int64 (an LLVM bitcast)."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], llvm_ir.IntType(64))

    return nb.types.int64(nb.types.float64), codegen


@intrinsic
def _float_of(typingctx, n):
    """The float64 whose IEEE 754 bit pattern is the int64 ``n`` (an LLVM bitcast)."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], llvm_ir.DoubleType())

    return nb.types.float64(nb.types.int64), codegen


@nb.njit(cache=True, fastmath=EXACT_MATH, error_model="numpy", inline="always")
def _exp_neg(t):
    """exp(-t) for t >= 0: exp(-r) 2^-n with t = n ln 2 + r, |r| <= ln 2 / 2. n is rounded by
    adding ROUND_SHIFT (its low bits then hold n), 2^-n is built from its exponent bits."""
    t = min(t, EXP_ARG_MAX)
    shifted = t * LOG2E + ROUND_SHIFT
    nf = shifted - ROUND_SHIFT
    r = (t - nf * LN2_HI) - nf * LN2_LO
    e = 1.0 / 479001600.0
    for c in (
        -1.0 / 39916800.0,
        1.0 / 3628800.0,
        -1.0 / 362880.0,
        1.0 / 40320.0,
        -1.0 / 5040.0,
        1.0 / 720.0,
        -1.0 / 120.0,
        1.0 / 24.0,
        -1.0 / 6.0,
        0.5,
        -1.0,
        1.0,
    ):
        e = e * r + c  # Horner: sum of (-r)^k / k!, k = 0 ... 12
    n = _bits_of(shifted) - _bits_of(ROUND_SHIFT)
    return e * _float_of((1023 - n) << 52)


@nb.njit(cache=True, fastmath=EXACT_MATH, error_model="numpy")
def _sincos_rows(work, n):
    """work[W_CT1, :n] = cos(theta) - 1 and work[W_ST, :n] = sin(theta), theta = work[W_THETA, :n]
    [rad]: r = theta - m pi/2, |r| <= pi/4, and the quadrant m mod 4."""
    for j in range(n):
        theta = work[W_THETA, j]
        mf = math.floor(theta * TWO_OVER_PI + 0.5)
        r = ((theta - mf * PIO2_1) - mf * PIO2_2) - mf * PIO2_3
        r2 = r * r
        s = 1.0 / 1307674368000.0
        for c in (
            -1.0 / 6227020800.0,
            1.0 / 39916800.0,
            -1.0 / 362880.0,
            1.0 / 5040.0,
            -1.0 / 120.0,
            1.0 / 6.0,
        ):
            s = s * r2 + c
        s = r - r * r2 * s  # sin r, to r^15
        c = 1.0 / 20922789888000.0
        for k in (
            -1.0 / 87178291200.0,
            1.0 / 479001600.0,
            -1.0 / 3628800.0,
            1.0 / 40320.0,
            -1.0 / 720.0,
            1.0 / 24.0,
            -0.5,
        ):
            c = c * r2 + k
        c = 1.0 + r2 * c  # cos r, to r^16
        quadrant = mf - 4.0 * math.floor(0.25 * mf)
        odd = quadrant == 1.0 or quadrant == 3.0
        sin_t = c if odd else s
        cos_t = s if odd else c
        work[W_ST, j] = -sin_t if quadrant >= 2.0 else sin_t
        work[W_CT1, j] = (-cos_t if quadrant == 1.0 or quadrant == 2.0 else cos_t) - 1.0


@nb.njit(cache=True, fastmath=EXACT_MATH, error_model="numpy")
def _node_terms(work, n, inv_k):
    """work[W_TERM, :n]: weight x tau cos(delta) / (tau_max vx) at the chunk's nodes (eq 22,
    tau / tau_max = 1 - exp(-j / K); the sliding direction's cosine over vx). 1 - exp rather
    than -expm1: the cancellation near j = 0 costs an absolute 1e-16 where tau -> 0."""
    for m in range(n):
        jx, jy, vn2 = work[W_JX, m], work[W_JY, m], work[W_VN2, m]
        shear = 1.0 - _exp_neg(math.sqrt(jx * jx + jy * jy) * inv_k)
        work[W_TERM, m] = work[W_WEIGHT, m] * shear / math.sqrt(vn2) if vn2 > 0.0 else 0.0


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def _chunk_sum(work, n, inv_k):
    """The sum of a chunk's node terms (``_node_terms``)."""
    _node_terms(work, n, inv_k)
    total = 0.0
    for m in range(n):
        total += work[W_TERM, m]
    return total


@nb.njit(cache=True, fastmath=True)
def _y_chunk_sum(work, n_y, y_entry, inv_k):
    """The integral's share of the n_y buffered y nodes: their displacements (eqs 18-19) at
    each x node of their piece, summed in node chunks."""
    _sincos_rows(work, n_y)
    width = work.shape[1]
    total = 0.0
    fill = 0
    for j in range(n_y):
        piece = int(work[W_PIECE, j])
        n_x = int(work[W_NX, piece])
        if fill + n_x > width:
            total += _chunk_sum(work, fill, inv_k)
            fill = 0
        y, ct1, st = work[W_Y, j], work[W_CT1, j], work[W_ST, j]
        ys, yc = y * st, y * (ct1 + 1.0) - y_entry
        wy, vx2 = work[W_WY, j], work[W_VX2, j]
        for ix in range(n_x):
            x, vy = work[W_X + piece, ix], work[W_VY + piece, ix]
            work[W_JX, fill] = x * ct1 - ys  # eq 18
            work[W_JY, fill] = x * st + yc  # eq 19
            work[W_WEIGHT, fill] = wy * work[W_WX + piece, ix]
            work[W_VN2, fill] = vx2 + vy * vy
            fill += 1
    return total + _chunk_sum(work, fill, inv_k)


@nb.njit(cache=True, fastmath=True)
def _track_moment(xc, sigma, q, sense, s0, p, omega, yn, yw, xn, xw, refine, work):
    """M_r of one track about its contact-patch origin [N m] (eqs 22, 27).

    Integrates -∬ y tau cos(delta) dA over the patch y in [-l/2 + c_y - s0,
    l/2 + c_y - s0], x in [-b/2, b/2] about the track centre line X = xc + x,
    with graded tensor Gauss-Legendre rules (see below), each piece cut into ``refine`` parts
    across the track and ``refine`` times as many along it (PIVOT_REFINE where R < B/2, else
    1). ``q`` = 1/(r omega) [s/m] (0 for a track spinning at 100 % slip), ``sense`` = sign of
    omega. ``work``: scratch (``new_work`` with the same ``refine``).
    The nodes are buffered in ``work`` and integrated in chunks (``_y_chunk_sum``), so that
    the exp, sin, cos and square roots run as SIMD loops.
    """
    length, width, cy = p[P_LENGTH], p[P_WIDTH], p[P_CG_LONGITUDINAL]
    tau_max = p[P_COHESION] + sigma * p[P_TAN_PHI]  # c + sigma tan(phi) [Pa]
    y_lo = -0.5 * length + cy - s0
    y_hi = 0.5 * length + cy - s0
    y_entry = y_hi if sense > 0.0 else y_lo  # elements enter at the front when omega > 0
    aq = abs(q)
    inv_k = 1.0 / p[P_SHEAR_K]
    inv_refine = 1.0 / refine
    # The integrand has two cone points: at y = 0 the sliding velocity vanishes
    # (at X = r omega / Omega), at y = -y_e the shear displacement does (at
    # X = y_e / tan(Omega y_e / (r omega))); and the stress builds up in a thin
    # layer behind the entry edge. Cut the patch at both y values, halve each
    # piece, and grade the nodes of every half towards its outer end, and in x
    # towards the X of the cone point there (``yn``, ``yw``, ``xn``, ``xw``:
    # graded rules on [0, 1] with 0 at the end graded towards).
    x_lo, x_hi = xc - 0.5 * width, xc + 0.5 * width
    x_vel = 1.0 / (omega * q) if q != 0.0 else x_hi
    half_turn = math.tan(omega * y_entry * q)
    x_disp = y_entry / half_turn if half_turn != 0.0 else x_hi
    y_vel = min(max(0.0, y_lo), y_hi)
    y_disp = min(max(-y_entry, y_lo), y_hi)
    y_low_cut, y_high_cut = min(y_disp, y_vel), max(y_disp, y_vel)
    total = 0.0
    n_y = 0
    for piece in range(6):
        if piece < 2:
            a, b = y_lo, y_low_cut
        elif piece < 4:
            a, b = y_low_cut, y_high_cut
        else:
            a, b = y_high_cut, y_hi
        y_from = a if piece % 2 == 0 else b
        y_span = 0.5 * (a + b) - y_from
        if y_span == 0.0:
            continue
        x_stop = x_disp if y_from == y_disp and y_from != y_vel else x_vel
        x_stop = min(max(x_stop, x_lo), x_hi)
        n_x = 0
        for x_end in (x_lo, x_hi):
            x_span = x_end - x_stop
            if x_span == 0.0:
                continue
            for part in range(refine):
                for ix in range(xn.size):
                    x = x_stop + x_span * ((part + xn[ix]) * inv_refine)
                    work[W_X + piece, n_x] = x
                    work[W_WX + piece, n_x] = abs(x_span) * (xw[ix] * inv_refine)
                    work[W_VY + piece, n_x] = x * omega * aq - sense  # (X Omega - r omega) |q|
                    n_x += 1
        work[W_NX, piece] = n_x
        # a nearly stationary track (R close to B/2) winds its elements many radians
        # round O: sub-pieces of at most ~1 rad of theta keep cos/sin resolved
        n_sub = refine * min(64, 1 + int(abs(omega * q * y_span)))
        sub_span = y_span / n_sub
        abs_sub = abs(sub_span)
        for sub in range(n_sub):
            for node in range(yn.size):
                if n_y == work.shape[1]:
                    total += _y_chunk_sum(work, n_y, y_entry, inv_k)
                    n_y = 0
                y = y_from + sub_span * (sub + yn[node])
                vx = -y * omega * aq  # sliding velocity scaled by |q| > 0 (direction only)
                work[W_Y, n_y] = y
                work[W_THETA, n_y] = omega * (y_entry - y) * q  # Omega t, t = (y_e - y)/(r omega)
                work[W_WY, n_y] = abs_sub * yw[node] * y * vx
                work[W_VX2, n_y] = vx * vx
                work[W_PIECE, n_y] = piece
                n_y += 1
    total += _y_chunk_sum(work, n_y, y_entry, inv_k)
    return -tau_max * total  # eq 27: M_r = -∬ y tau cos(delta) dA


@nb.njit(cache=True)
def _forces(mu, p, speed, radius, slope, loads):
    """Eqs 5-8 with the loads of docs/model.md §9 for a given mu_t: (s0 [m], M_r [N m], F_o [N],
    F_i [N]). ``slope`` = (Q g/W [m/s^2], N/W [-], L/2 [N], mu_r [-]), see ``solve_into``."""
    w, tread, length = p[P_WEIGHT], p[P_TREAD], p[P_LENGTH]
    q_acc, n_ratio, half_long, mu_r = slope
    acc = speed * speed / radius
    s0 = length * q_acc / (2.0 * mu * G * n_ratio)  # eq 7: l Q / (2 mu_t N), negative when Q < 0
    moment = mu * (w * n_ratio) * length / 4.0 * (1.0 - (q_acc / (G * mu * n_ratio)) ** 2)  # eq 8
    shift = w * acc * s0 / (2.0 * G * radius)
    f_o = loads[0] * mu_r + half_long + shift + moment / tread  # eq 5
    f_i = loads[1] * mu_r + half_long + shift - moment / tread  # eq 6
    return s0, moment, f_o, f_i


@nb.njit(cache=True)
def _track_state(thrust, fmax, v_track, p):
    """Slip, within-capacity flag and q = 1/(r omega) [s/m] of one track (eqs 11-13)."""
    sense = 1.0 if v_track >= 0.0 else -1.0
    slip, ok = slip_from_thrust(thrust, fmax, p[P_LENGTH], p[P_SHEAR_K], sense)
    v = v_track if abs(v_track) > 1e-12 else 1e-12 * sense
    return slip, ok, (1.0 - slip) / v, sense


@nb.njit(cache=True)
def _track_states(mu, p, speed, radius, slope, loads, fmax_o, fmax_i):
    """The tracks at a given mu_t (eqs 5-8, 11-13): (s0 [m], within capacity, q [s/m] and
    sense of the outer track, then of the inner track)."""
    tread = p[P_TREAD]
    omega = speed / radius
    s0, _, f_o, f_i = _forces(mu, p, speed, radius, slope, loads)
    _, ok_o, q_o, sense_o = _track_state(f_o, fmax_o, omega * (radius + 0.5 * tread), p)
    _, ok_i, q_i, sense_i = _track_state(f_i, fmax_i, omega * (radius - 0.5 * tread), p)
    return s0, ok_o, q_o, sense_o, ok_i, q_i, sense_i


@nb.njit(cache=True)
def _map(mu, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work):
    """The general-theory map mu_t -> mu_t' (eq 30, with N and Q of docs/model.md §9) with
    saturated slips."""
    w, tread, length, cx = p[P_WEIGHT], p[P_TREAD], p[P_LENGTH], p[P_CG_LATERAL]
    q_acc, n_ratio = slope[0], slope[1]
    omega = speed / radius
    s0, _, q_o, sense_o, _, q_i, sense_i = _track_states(mu, p, speed, radius, slope, loads, fmax_o, fmax_i)
    r2 = math.sqrt(max(radius * radius - s0 * s0, 0.0))  # R'' (either sign of s0)
    bl = p[P_WIDTH] * length
    refine = PIVOT_REFINE if radius < 0.5 * tread else 1
    m_o = _track_moment(
        r2 + 0.5 * tread + cx, loads[0] / bl, q_o, sense_o, s0, p, omega, yn, yw, xn, xw, refine, work
    )
    m_i = _track_moment(
        r2 - 0.5 * tread + cx, loads[1] / bl, q_i, sense_i, s0, p, omega, yn, yw, xn, xw, refine, work
    )
    m = 4.0 * (m_o + m_i) / ((w * n_ratio) * length)  # 4 (M_r,o + M_r,i) / (N l)
    qn = q_acc / (G * n_ratio)  # Q/N
    return 0.5 * (m + math.sqrt(m * m + 4.0 * qn * qn))  # eq 30


@nb.njit(cache=True)
def _fixed_point(p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol, mu_guess, out):
    """Root of f(mu) = mu - map(mu) (eq 30) on a bracket in (|Q|/N, mu_top]
    (|Q|/N = a/g on level ground), the largest one where there are several (docs/model.md §4).

    The search (``_search``) starts from ``mu_guess`` [-] when it is finite and above the lower
    bound lo of the bracket (a warm start, e.g. from a neighbouring case's mu_t), else from the
    cold guess |Q|/N + GUESS_SHARE_MAX z / (z + GUESS_Z_HALF) x strength, z = l^2 / (R K);
    either is floored at 1.01 lo. The rest and its tolerance are the same.
    More than one root comes with saturated slips (in a scan of 53 000 random catalogue cases,
    every root below a larger one had a track beyond its capacity; no traversable root, of
    2 292 checked, had a larger one above it): where a cold start's root has a track beyond
    capacity, ``_descend`` looks for a larger root, coming down from the top of the bracket,
    and the root it finds more than a factor 1 + max(SAME_ROOT, 100 tol) above the first
    replaces it. Elsewhere (every traversable root) the first root stands as found, bit for
    bit. A warm start's root with a track beyond capacity is a failure verdict, which
    ``solve_into`` solves again cold: so the warm start needs no descent, and its traversable
    answers are those of the guess-led search alone.
    Returns mu_t, or NaN when the root would need |s0| >= R (lateral skid).
    Stores the number of map evaluations (search and descent) and the final residual in ``out``.
    """
    q_acc, n_ratio = abs(slope[0]), slope[1]
    ag = q_acc / (G * n_ratio)  # |Q|/N
    length = p[P_LENGTH]
    # tan(phi) + 2 b l c / N
    strength = p[P_TAN_PHI] + 2.0 * p[P_WIDTH] * length * p[P_COHESION] / (p[P_WEIGHT] * n_ratio)
    s0_bound = length * q_acc / (2.0 * G * n_ratio * radius)  # mu at which |s0| = R
    lo = max(ag, s0_bound) * (1.0 + 1e-12) + 1e-15
    evals = 0
    if s0_bound > ag:
        # map(mu) >= |Q|/N always, so f < 0 just above |Q|/N; just above the |s0| = R
        # bound it must be checked. f >= 0 there means a root where |s0| >= R,
        # unless f turns negative further up: then the fixed point sought (f
        # rising through 0, as in the ordinary case) lies above that point.
        f_lo = lo - _map(lo, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
        evals += 1
        bound = lo
        step = 1e-3 * bound
        while f_lo >= 0.0 and evals <= 10:  # geometric steps up to ~ 1.5 x the bound
            lo = bound + step
            step *= 2.0
            f_lo = lo - _map(lo, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
            evals += 1
        if f_lo >= 0.0:
            out[O_EVALS] = evals
            return _NAN
    # The map is flat near its fixed point: two fixed-point steps from a guess
    # (the warm start, else one inside the soil's lateral strength), then secant steps
    # stretched by 1 % until the root is bracketed; widening steps from lo if that fails.
    warm = math.isfinite(mu_guess) and mu_guess > lo
    z = length * length / (radius * p[P_SHEAR_K])  # l^2 / (R K)
    start = max(mu_guess if warm else ag + GUESS_SHARE_MAX * z / (z + GUESS_Z_HALF) * strength, lo * 1.01)
    mu, f_mu, evals = _search(
        start, lo, strength, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol
    )
    _, ok_o, _, _, ok_i, _, _ = _track_states(mu, p, speed, radius, slope, loads, fmax_o, fmax_i)
    if not warm and not (ok_o and ok_i):
        mu, f_mu, evals = _descend(
            mu, f_mu, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol
        )
    out[O_EVALS] = evals
    out[O_RESIDUAL] = f_mu
    return mu


@nb.njit(cache=True)
def _descend(mu, f_mu, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol):
    """The largest root of f = mu - map(mu) more than a factor 1 + same above the root ``mu``
    (f(mu) = ``f_mu``), same = max(SAME_ROOT, 100 tol), if there is one, else ``mu``.
    Returns (root, f(root), evals + the map evaluations made).

    It comes down from the top of the bracket (``_bracket_top``, where f >= 0). From b with
    f(b) > 0 it steps to b - f(b) / (DESCENT_SLOPE max(1, r)), r the slope of f over the last
    step (1 for the first), which skips no root where f rises by at most DESCENT_SLOPE
    max(1, r) per unit of mu; but never past the next slip level below b
    (``_next_level``), where the map can be steep: the step then lands just below it. Where
    both tracks spin at 100 % slip the map is |Q|/N, f > 0 and there is no root: the step
    goes straight to the next level. The first point with f <= 0 closes a bracket for
    Brent's method (``_brent``). Near a root the steps shrink as f does: once the secant of
    the last two points puts the root less than a factor 1 + same below the last one, above
    the next level, a step 1 % past the secant's root (as ``_search``'s) is tried for the
    bracket. A step below mu (1 + same) ends the descent: mu stands. So the largest root is
    found also where the map, above it, falls far below it (both tracks spinning; both
    braking beyond capacity), where fixed-point steps down from the top jump past it."""
    same = max(SAME_ROOT, 100.0 * tol)
    floor = mu * (1.0 + same)
    b = _bracket_top(p, slope, fmax_o, fmax_i)
    if b <= floor:
        return mu, f_mu, evals
    fb = b - _map(b, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
    evals += 1
    limit = evals + MAX_DESCENT_EVALS
    rise = 1.0  # f's slope where the map is flat, until a step shows f's own
    while evals < limit:
        below_level = _next_level(b, p, speed, radius, slope, loads, fmax_o, fmax_i) * (1.0 - 1e-9)
        _, _, q_o, _, _, q_i, _ = _track_states(b, p, speed, radius, slope, loads, fmax_o, fmax_i)
        if q_o == 0.0 and q_i == 0.0:  # both tracks spinning at 100 % slip: map = |Q|/N
            a = below_level
        else:
            a = max(b - fb / (DESCENT_SLOPE * max(1.0, rise)), below_level)
        if a <= floor:
            break
        fa = a - _map(a, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
        evals += 1
        if fa <= 0.0:
            return _brent(
                a, fa, b, fb, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol
            )
        rise = (fb - fa) / (b - a)  # the secant's slope of f
        if rise > 0.0 and fa <= same * a * rise:  # its root less than a factor 1 + same below a
            c = a - 1.01 * fa / rise - tol * a  # 1 % past it
            if c > max(floor, below_level):
                fc = c - _map(c, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
                evals += 1
                if fc <= 0.0:
                    return _brent(
                        c,
                        fc,
                        a,
                        fa,
                        evals,
                        p,
                        speed,
                        radius,
                        slope,
                        loads,
                        fmax_o,
                        fmax_i,
                        yn,
                        yw,
                        xn,
                        xw,
                        work,
                        tol,
                    )
                rise = (fa - fc) / (a - c)
                a, fa = c, fc
        b, fb = a, fa
    return mu, f_mu, evals


@nb.njit(cache=True)
def _next_level(b, p, speed, radius, slope, loads, fmax_o, fmax_i):
    """The largest mu_t in (0, b) at which a track's demand reaches a slip level (0 if none):
    its capacity (F(1) driving, F_max braking) or a slip of speed ratio zeta in SLIP_LEVELS
    (slip 1 - zeta driving, 1 - 1/zeta braking). Eqs 5-8 make mu F_j a quadratic in mu:
    +-k mu^2 + A_j mu + sigma -+ k (Q/N)^2 (+ outer, - inner track), k = N l/(4 B),
    A_j = W_j mu_r + L/2, sigma = W a l (Q/N)/(4 g R); a level T of F_j is a root of
    +-k mu^2 + (A_j - T) mu + sigma -+ k (Q/N)^2."""
    w, tread, length = p[P_WEIGHT], p[P_TREAD], p[P_LENGTH]
    q_acc, n_ratio, half_long, mu_r = slope
    qn = q_acc / (G * n_ratio)  # Q/N
    k = w * n_ratio * length / (4.0 * tread)
    sigma = w * (speed * speed / radius) * length * qn / (4.0 * G * radius)
    lk = length / p[P_SHEAR_K]
    omega = speed / radius
    best = 0.0
    for track in range(2):
        side = 1.0 if track == 0 else -1.0  # outer, inner
        fmax = fmax_o if track == 0 else fmax_i
        sense = 1.0 if omega * (radius + side * 0.5 * tread) >= 0.0 else -1.0
        a2 = side * k
        a0 = sigma - side * k * qn * qn
        base = loads[track] * mu_r + half_long
        for level in range(2 + 2 * len(SLIP_LEVELS)):
            if level == 0:
                thrust = sense * fmax * janosi(lk)  # F(1), driving
            elif level == 1:
                thrust = -sense * fmax  # -F_max, braking
            else:
                zeta = SLIP_LEVELS[(level - 2) // 2]
                if level % 2 == 0:
                    thrust = sense * fmax * janosi((1.0 - zeta) * lk)  # slip 1 - zeta
                else:
                    thrust = -sense * fmax * janosi((1.0 / zeta - 1.0) * lk)  # slip 1 - 1/zeta
            a1 = base - thrust
            disc = a1 * a1 - 4.0 * a2 * a0
            if disc < 0.0:
                continue
            half = -0.5 * (a1 + math.copysign(math.sqrt(disc), a1))  # the roots half/a2, a0/half
            for root in (half / a2, a0 / half if half != 0.0 else 0.0):
                if best < root < b:
                    best = root
    return best


@nb.njit(cache=True)
def _bracket_top(p, slope, fmax_o, fmax_i):
    """mu_top [-], above every root of eq 30. Each element's share of M_r,track,
    -y tau cos(delta) = y^2 Omega tau / |v|, lies in [0, |y| tau_max], so
    0 <= M_r,track <= tau_max b ∫|y| dy = F_max,track I / l over the patch y in
    [d - l/2, d + l/2], d = c_y - s0, where I = ∫|y| dy = l^2/4 + d^2 (l |d| if |d| > l/2)
    grows with |d| <= D = |c_y| + l |Q| / (2 mu N). So
    m <= m_max(mu) = 4 (F_max,o + F_max,i) I(D) / (N l^2), which falls as mu grows, and the
    map never exceeds [m_max + sqrt(m_max^2 + 4 (Q/N)^2)]/2: f >= 0 wherever
    h(mu) = mu - (Q/N)^2/mu - m_max(mu) >= 0. h rises with mu; mu_top is its root, by
    bisection from the bound of the constant D = |c_y| + l/2 (where h >= 0 already)."""
    length, n_ratio = p[P_LENGTH], slope[1]
    qn = abs(slope[0]) / (G * n_ratio)  # |Q|/N
    cy = abs(p[P_CG_LONGITUDINAL])
    scale = 4.0 * (fmax_o + fmax_i) / (p[P_WEIGHT] * n_ratio * length * length)
    m_max = scale * length * (0.5 * length + cy)  # I <= l (l/2 + |c_y|)
    hi = 0.5 * (m_max + math.sqrt(m_max * m_max + 4.0 * qn * qn))
    lo = qn
    for _ in range(TOP_BISECTIONS):
        mid = 0.5 * (lo + hi)
        d = cy + 0.5 * length * qn / mid
        i_abs = 0.25 * length * length + d * d if d <= 0.5 * length else length * d
        if mid - qn * qn / mid - scale * i_abs >= 0.0:
            hi = mid
        else:
            lo = mid
    return hi


@nb.njit(cache=True)
def _search(
    a, lo, strength, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol
):
    """A root of f(mu) = mu - map(mu) from the start ``a`` (> lo, the bracket's lower bound):
    a fixed-point step, then secant steps stretched by 1 % until the root is bracketed
    (widening steps from lo, of 1.5 ``strength`` + 0.05 and doubling, if that fails), then
    Brent's method. ``evals``: map evaluations counted before (the secant gives up at
    MAX_SECANT_EVALS of them). Returns (mu, f(mu), evals)."""
    fa = a - _map(a, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
    b = max(a - fa, lo)
    fb = b - _map(b, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
    evals += 2
    while (fa > 0.0) == (fb > 0.0) and fb != 0.0 and evals < MAX_SECANT_EVALS:
        step = -fb * (b - a) / (fb - fa) if fb != fa else -fb
        if abs(step) <= tol * b:  # the secant puts the root within tol of b: done
            return b, fb, evals
        a, fa = b, fb
        b = max(a + 1.01 * step + (tol * a if step > 0.0 else -tol * a), lo)
        fb = b - _map(b, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
        evals += 1
    if (fa > 0.0) == (fb > 0.0) and fb != 0.0:
        a = lo
        fa = a - _map(a, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
        span = 1.5 * strength + 0.05
        b = lo + span
        fb = b - _map(b, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
        evals += 2
        while fb < 0.0 and evals < 60:
            a, fa = b, fb
            span *= 2.0
            b = a + span
            fb = b - _map(b, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
            evals += 1
    return _brent(
        a, fa, b, fb, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol
    )


@nb.njit(cache=True)
def _brent(a, fa, b, fb, evals, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol):
    """Brent's method (zeroin) for f(mu) = mu - map(mu) on the bracket [a, b] (fa = f(a) and
    fb = f(b) of opposite signs, or one of them 0) to ``tol``. Returns (mu, f(mu), evals + the
    map evaluations made)."""
    c, fc = a, fa
    d = e = b - a
    for _ in range(100):
        if (fb > 0.0) == (fc > 0.0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol1 = 2.0 * MACHINE_EPS * abs(b) + 0.5 * tol * abs(b)
        xm = 0.5 * (c - b)
        if abs(xm) <= tol1 or fb == 0.0:
            break
        if fa != fb and abs(fb * (b - a) / (fb - fa)) <= 0.1 * tol1:
            break  # the secant through the last two points puts the root within tol/20 of b
        if abs(e) >= tol1 and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                pp = 2.0 * xm * s
                qq = 1.0 - s
            else:
                qq = fa / fc
                rr = fb / fc
                pp = s * (2.0 * xm * qq * (qq - rr) - (b - a) * (rr - 1.0))
                qq = (qq - 1.0) * (rr - 1.0) * (s - 1.0)
            if pp > 0.0:
                qq = -qq
            pp = abs(pp)
            if 2.0 * pp < min(3.0 * xm * qq - abs(tol1 * qq), abs(e * qq)):
                e = d
                d = pp / qq
            else:
                d = xm
                e = d
        else:
            d = xm
            e = d
        a, fa = b, fb
        b += d if abs(d) > tol1 else (tol1 if xm > 0.0 else -tol1)
        fb = b - _map(b, p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work)
        evals += 1
    return b, fb, evals


@nb.njit(cache=True, nogil=True)
def solve_into(
    p, speed, radius, grade, side_slope, acceleration, model, model_param, yn, yw, xn, xw, tol, mu_guess, out
):
    """Solve one steady-state turn (or straight run, radius = inf) into ``out``.

    ``grade`` theta [rad] (> 0 nose up), ``side_slope`` beta [rad] (> 0 left side higher),
    ``acceleration`` a_x [m/s^2] (> 0 speeding up): docs/model.md §9; all zero is §§2-5.
    ``mu_guess`` [-]: first guess of the general theory's mu_t fixed point (NaN: cold start;
    see ``_fixed_point``). Where a track's demand exceeds its capacity the saturated slips
    can give the map more than one fixed point, the solution being the largest
    (docs/model.md §4), and a warm start may then land on another one than the cold start:
    a warm-started solve whose verdict is a failure is solved again cold (O_EVALS counts
    both), so every failure verdict is the cold start's.
    """
    _solve(
        p,
        speed,
        radius,
        grade,
        side_slope,
        acceleration,
        model,
        model_param,
        yn,
        yw,
        xn,
        xw,
        tol,
        mu_guess,
        out,
    )
    if (
        out[O_REASON] != TRAVERSABLE
        and math.isfinite(mu_guess)
        and model == GENERAL
        and not math.isinf(radius)
    ):
        evals = out[O_EVALS]
        _solve(
            p,
            speed,
            radius,
            grade,
            side_slope,
            acceleration,
            model,
            model_param,
            yn,
            yw,
            xn,
            xw,
            tol,
            _NAN,
            out,
        )
        out[O_EVALS] += evals


@nb.njit(cache=True)
def _solve(
    p, speed, radius, grade, side_slope, acceleration, model, model_param, yn, yw, xn, xw, tol, mu_guess, out
):
    """``solve_into`` without the cold re-solve of a failing warm start."""
    for k in range(N_OUT):
        out[k] = _NAN
    w, h, tread, length, width, r = (
        p[P_WEIGHT],
        p[P_CG_HEIGHT],
        p[P_TREAD],
        p[P_LENGTH],
        p[P_WIDTH],
        p[P_SPROCKET],
    )
    tan_phi = p[P_TAN_PHI]
    out[O_EVALS] = 0.0
    out[O_RESIDUAL] = 0.0
    straight = math.isinf(radius)
    # Loads (docs/model.md §9). beta_out > 0: the outer side is lower; straight running
    # takes the left-turn convention (outer = right track) whatever the turn direction.
    beta_out = side_slope if straight else p[P_MIRROR] * side_slope
    cos_grade = math.cos(grade)
    n_ratio = cos_grade * math.cos(beta_out)  # N / W
    normal = w * n_ratio  # N [N]
    acc = 0.0 if straight else speed * speed / radius  # centripetal a [m/s^2]
    q_acc = acc + G * cos_grade * math.sin(beta_out)  # Q g / W [m/s^2], Q outward [N]
    longitudinal = w * math.sin(grade) + w * acceleration / G  # L [N]
    transfer = h * w * q_acc / (tread * G)  # h Q / B [N]
    w_o, w_i = 0.5 * normal + transfer, 0.5 * normal - transfer  # W_o, W_i
    mu_r = motion_resistance_at(
        0.5 * normal, width, length, p[P_BEKKER] != 0.0, p[P_BEKKER_N], p[P_BEKKER_K], p[P_CONE_INDEX]
    )  # from the mean track load N/2
    slope = (q_acc, n_ratio, 0.5 * longitudinal, mu_r)
    out[O_MU_R] = mu_r
    out[O_N_O], out[O_N_I] = w_o, w_i
    loads = np.empty(2)
    loads[0], loads[1] = max(w_o, 0.0), max(w_i, 0.0)
    cohesive = width * length * p[P_COHESION]  # b l c [N]
    fmax_o = cohesive + loads[0] * tan_phi  # eq 2
    fmax_i = cohesive + loads[1] * tan_phi
    out[O_FMAX_O], out[O_FMAX_I] = fmax_o, fmax_i
    # rule 1: |Q| > N tan(phi) + 2 b l c, the soil's whole lateral shear strength
    if abs(q_acc) / G > n_ratio * tan_phi + 2.0 * cohesive / w:
        out[O_REASON] = LATERAL_SKID
        return
    # rule 2: sideways (a track unloaded) or pitch-over (h |L| >= N l / 2)
    rollover = min(w_o, w_i) <= 0.0 or h * abs(longitudinal) >= 0.5 * normal * length
    if straight:
        if rollover:
            out[O_REASON] = ROLLOVER
            return
        mu, s0 = 0.0, 0.0  # mu_t reported as 0
        f_o = w_o * mu_r + slope[2]  # F_j = W_j mu_r + L/2
        f_i = w_i * mu_r + slope[2]
        v_o = v_i = speed
    else:
        if model == GENERAL:
            work = new_work(xn, PIVOT_REFINE if radius < 0.5 * tread else 1)  # _track_moment's scratch
            mu = _fixed_point(
                p, speed, radius, slope, loads, fmax_o, fmax_i, yn, yw, xn, xw, work, tol, mu_guess, out
            )
        elif model == CONSTANT:
            mu = model_param
        else:  # WONG: mu_t = mu_max / (0.925 + 0.15 R/B)
            mu = model_param / (0.925 + 0.15 * radius / tread)
        q_abs = abs(q_acc)
        if (
            math.isnan(mu)
            or mu <= q_abs / (G * n_ratio)
            or length * q_abs / (2.0 * mu * G * n_ratio) >= radius
        ):
            out[O_REASON] = LATERAL_SKID  # rule 1: |s0| >= R (or no lateral capacity left)
            return
        if rollover:
            out[O_REASON] = ROLLOVER
            return
        loads[0], loads[1] = w_o, w_i
        s0, _, f_o, f_i = _forces(mu, p, speed, radius, slope, loads)
        omega = speed / radius
        v_o, v_i = omega * (radius + 0.5 * tread), omega * (radius - 0.5 * tread)  # eqs 11-12
    slip_o, ok_o, _, sense_o = _track_state(f_o, fmax_o, v_o, p)
    slip_i, ok_i, _, sense_i = _track_state(f_i, fmax_i, v_i, p)
    out[O_MU_T], out[O_S0] = mu, s0
    out[O_FO], out[O_FI] = f_o, f_i
    u_o, u_i = abs(f_o) / fmax_o, abs(f_i) / fmax_i
    out[O_U_O], out[O_U_I] = u_o, u_i
    out[O_T_O], out[O_T_I] = f_o * r, f_i * r
    if ok_o:
        out[O_I_O], out[O_W_O] = slip_o, v_o / (r * (1.0 - slip_o))
    if ok_i:
        out[O_I_I], out[O_W_I] = slip_i, v_i / (r * (1.0 - slip_i))
    drive_o, drive_i = f_o * sense_o > 0.0, f_i * sense_i > 0.0
    if (drive_o and not ok_o) or (drive_i and not ok_i):
        out[O_REASON] = IMMOBILISED  # rule 3
    elif not ok_o or (straight and not ok_i):
        out[O_REASON] = LONGITUDINAL_SKID  # rule 4: the outer track (straight: either) skids braking
    elif not ok_i:
        out[O_REASON] = INNER_TRACK_SKID  # rule 5
    else:
        out[O_REASON] = TRAVERSABLE
        out[O_MARGIN] = 1.0 - max(u_o, u_i)


@nb.njit(cache=True, parallel=True)
def solve_many(
    p,
    speeds,
    radii,
    grades,
    side_slopes,
    accelerations,
    model,
    model_param,
    yn,
    yw,
    xn,
    xw,
    tol,
    mu_guesses,
    out,
):
    """``solve_into`` for each case k (speeds[k], radii[k], grades[k], side_slopes[k],
    accelerations[k], mu_guesses[k]) into out[k], in parallel threads. ``mu_guesses``: an
    array of the same length (NaN entries: cold start)."""
    for k in nb.prange(speeds.size):
        solve_into(
            p,
            speeds[k],
            radii[k],
            grades[k],
            side_slopes[k],
            accelerations[k],
            model,
            model_param,
            yn,
            yw,
            xn,
            xw,
            tol,
            mu_guesses[k],
            out[k],
        )


def pack(vehicle, soil, turn: str) -> np.ndarray:
    """The kernel's parameter vector; a right turn mirrors the lateral CG offset."""
    mirror = 1.0 if turn == "left" else -1.0
    p = np.empty(N_PARAM)
    p[P_WEIGHT], p[P_CG_HEIGHT], p[P_TREAD] = vehicle.weight_n, vehicle.cg_height_m, vehicle.tread_m
    p[P_LENGTH], p[P_WIDTH] = vehicle.track_length_m, vehicle.track_width_m
    p[P_SPROCKET], p[P_CG_LATERAL] = vehicle.sprocket_radius_m, mirror * vehicle.cg_offset_lateral_m
    p[P_CG_LONGITUDINAL] = vehicle.cg_offset_longitudinal_m
    p[P_COHESION], p[P_TAN_PHI] = soil.cohesion_pa, soil.tan_phi
    p[P_SHEAR_K], p[P_MIRROR] = soil.shear_deformation_modulus_m, mirror
    bekker, n, k_eq, cone_index = motion_resistance_params(vehicle, soil)
    p[P_BEKKER], p[P_BEKKER_N], p[P_BEKKER_K], p[P_CONE_INDEX] = float(bekker), n, k_eq, cone_index
    return p
