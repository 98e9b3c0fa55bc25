"""Compiled steady-state turn kernel (docs/model.md §§3-5). Internal.

``solve_into(p, speed, radius, model, model_param, yn, yw, xn, xw, tol, out)``
fills ``out`` (length ``N_OUT``) for one case; ``solve_many`` loops over a batch.
Missing values are NaN here; the public layer (tracked_env.physics.solver) turns them
into None or masks, so no NaN leaves the package unannounced.

Parameter vector ``p`` (length ``N_PARAM``, see ``pack``), read through the named
slots ``P_*`` (module-level ints, compile-time constants to numba).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tracked_env.physics.params import G
from tracked_env.physics.terramechanics import slip_from_thrust

# reason codes
TRAVERSABLE, LATERAL_SKID, ROLLOVER, IMMOBILISED, INNER_TRACK_SKID = 0, 1, 2, 3, 4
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
P_MU_R = 11  # mu_r, motion resistance coefficient [-]
N_PARAM = 12

# output slots
(O_REASON, O_MU_T, O_MU_R, O_S0, O_FO, O_FI, O_FMAX_O, O_FMAX_I, O_U_O, O_U_I,
 O_MARGIN, O_I_O, O_I_I, O_W_O, O_W_I, O_T_O, O_T_I, O_EVALS, O_RESIDUAL) = range(19)
N_OUT = 19

_NAN = math.nan

# constants of the hand-written root finder (_fixed_point)
MACHINE_EPS = 2.2e-16
"""Double-precision machine epsilon (2^-52 = 2.22e-16, rounded down): the absolute floor of
Brent's step tolerance, as in Brent's zeroin (2 eps |b| + tol/2)."""
GUESS_STRENGTH_SHARE = 0.7
"""First guess of mu_t: a/g plus this share of the soil's lateral strength tan(phi) + 2 b l c / W.
The root lies between a/g and a/g + strength (over the catalogue's vehicles and soils at
0-0.98 of the strength above a/g, median 0.34); the map is flat near its fixed point, so the
fixed-point step that follows the guess lands close to the root from anywhere in that range.
A tuned value, not a derived one."""
MAX_SECANT_EVALS = 8
"""Map evaluations (all so far, the guess's two included) after which the stretched secant
gives up and widening steps from the lower bound look for the bracket. Each evaluation costs
two patch integrals; over the catalogue a whole solve takes 4-7 evaluations in 95 % of cases."""


@nb.njit(cache=True, fastmath=True)
def _track_moment(xc, sigma, q, sense, s0, p, omega, yn, yw, xn, xw):
    """M_r of one track about its contact-patch origin [N m] (eqs 22, 27).

    Integrates -∬ y tau cos(delta) dA over the patch y in [-l/2 + c_y - s0,
    l/2 + c_y - s0], x in [-b/2, b/2] about the track centre line X = xc + x,
    with graded tensor Gauss-Legendre rules (see below). ``q`` = 1/(r omega) [s/m] (0 for a track
    spinning at 100 % slip), ``sense`` = sign of omega.
    """
    length, width, cy = p[P_LENGTH], p[P_WIDTH], p[P_CG_LONGITUDINAL]
    tau_max = p[P_COHESION] + sigma * p[P_TAN_PHI]  # c + sigma tan(phi) [Pa]
    k = p[P_SHEAR_K]
    y_lo = -0.5 * length + cy - s0
    y_hi = 0.5 * length + cy - s0
    y_entry = y_hi if sense > 0.0 else y_lo  # elements enter at the front when omega > 0
    aq = abs(q)
    inv_k = 1.0 / k
    xs, wxs, vys = np.empty(2 * xn.size), np.empty(2 * xn.size), np.empty(2 * xn.size)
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
            for ix in range(xn.size):
                xs[n_x] = x_stop + x_span * xn[ix]
                wxs[n_x] = abs(x_span) * xw[ix]
                vys[n_x] = xs[n_x] * omega * aq - sense  # (X Omega - r omega) |q|
                n_x += 1
        # a nearly stationary track (R close to B/2) winds its elements many radians
        # round O: sub-pieces of at most ~1 rad of theta keep cos/sin resolved
        n_sub = min(64, 1 + int(abs(omega * q * y_span)))
        sub_span = y_span / n_sub
        for iy in range(n_sub * yn.size):
            y = y_from + sub_span * (iy // yn.size + yn[iy % yn.size])
            wy = abs(sub_span) * yw[iy % yn.size]
            theta = omega * (y_entry - y) * q  # Omega t, t = (y_e - y)/(r omega)
            ct1, st = math.cos(theta) - 1.0, math.sin(theta)
            ys, yc = y * st, y * (ct1 + 1.0) - y_entry
            vx = -y * omega * aq  # sliding velocity scaled by |q| > 0 (direction only)
            vx2 = vx * vx
            acc = 0.0
            for ix in range(n_x):
                jx = xs[ix] * ct1 - ys  # eq 18
                jy = xs[ix] * st + yc  # eq 19
                shear = -math.expm1(-math.sqrt(jx * jx + jy * jy) * inv_k)  # eq 22: tau / tau_max
                vn2 = vx2 + vys[ix] * vys[ix]
                if vn2 > 0.0:
                    acc += wxs[ix] * shear / math.sqrt(vn2)  # tau cos(delta) / (tau_max vx)
            total += wy * y * vx * acc
    total *= tau_max
    return -total  # eq 27: M_r = -∬ y tau cos(delta) dA


@nb.njit(cache=True)
def _forces(mu, p, speed, radius, loads):
    """Eqs 5-8 for a given mu_t: (s0 [m], M_r [N m], F_o [N], F_i [N])."""
    w, tread, length, mu_r = p[P_WEIGHT], p[P_TREAD], p[P_LENGTH], p[P_MU_R]
    acc = speed * speed / radius
    s0 = length * acc / (2.0 * mu * G)  # eq 7
    moment = mu * w * length / 4.0 * (1.0 - (acc / (G * mu)) ** 2)  # eq 8
    shift = w * acc * s0 / (2.0 * G * radius)
    f_o = loads[0] * mu_r + shift + moment / tread  # eq 5
    f_i = loads[1] * mu_r + shift - moment / tread  # eq 6
    return s0, moment, f_o, f_i


@nb.njit(cache=True)
def _track_state(thrust, fmax, v_track, p):
    """Slip, within-capacity flag and q = 1/(r omega) [s/m] of one track (eqs 11-13)."""
    sense = 1.0 if v_track >= 0.0 else -1.0
    slip, ok = slip_from_thrust(thrust, fmax, p[P_LENGTH], p[P_SHEAR_K], sense)
    v = v_track if abs(v_track) > 1e-12 else 1e-12 * sense
    return slip, ok, (1.0 - slip) / v, sense


@nb.njit(cache=True)
def _map(mu, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw):
    """The general-theory map mu_t -> mu_t' (eq 30) with saturated slips."""
    w, tread, length, cx = p[P_WEIGHT], p[P_TREAD], p[P_LENGTH], p[P_CG_LATERAL]
    acc = speed * speed / radius
    omega = speed / radius
    s0, _, f_o, f_i = _forces(mu, p, speed, radius, loads)
    _, _, q_o, sense_o = _track_state(f_o, fmax_o, omega * (radius + 0.5 * tread), p)
    _, _, q_i, sense_i = _track_state(f_i, fmax_i, omega * (radius - 0.5 * tread), p)
    r2 = math.sqrt(max(radius * radius - s0 * s0, 0.0))  # R''
    bl = p[P_WIDTH] * length
    m_o = _track_moment(r2 + 0.5 * tread + cx, loads[0] / bl, q_o, sense_o, s0, p, omega, yn, yw, xn, xw)
    m_i = _track_moment(r2 - 0.5 * tread + cx, loads[1] / bl, q_i, sense_i, s0, p, omega, yn, yw, xn, xw)
    m = 4.0 * (m_o + m_i) / (w * length)
    ag = acc / G
    return 0.5 * (m + math.sqrt(m * m + 4.0 * ag * ag))  # eq 30


@nb.njit(cache=True)
def _fixed_point(p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw, tol, out):
    """Root of f(mu) = mu - map(mu) by Brent's method on a bracket in (a/g, mu_hi].

    Returns mu_t, or NaN when the root would need s0 >= R (lateral skid).
    Stores the number of map evaluations and the final residual in ``out``.
    """
    acc = speed * speed / radius
    ag = acc / G
    length = p[P_LENGTH]
    strength = p[P_TAN_PHI] + 2.0 * p[P_WIDTH] * length * p[P_COHESION] / p[P_WEIGHT]  # tan(phi) + 2 b l c / W
    s0_bound = length * acc / (2.0 * G * radius)  # mu at which s0 = R
    lo = max(ag, s0_bound) * (1.0 + 1e-12) + 1e-15
    evals = 0
    if s0_bound > ag:
        # map(mu) >= a/g always, so f < 0 just above a/g; just above the s0 = R
        # bound it must be checked. f >= 0 there means a root where s0 >= R,
        # unless f turns negative further up: then the fixed point sought (f
        # rising through 0, as in the ordinary case) lies above that point.
        f_lo = lo - _map(lo, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
        evals += 1
        bound = lo
        step = 1e-3 * bound
        while f_lo >= 0.0 and evals <= 10:  # geometric steps up to ~ 1.5 x the bound
            lo = bound + step
            step *= 2.0
            f_lo = lo - _map(lo, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
            evals += 1
        if f_lo >= 0.0:
            out[O_EVALS] = evals
            return _NAN
    # The map is flat near its fixed point: two fixed-point steps from a guess
    # inside the soil's lateral strength, then secant steps stretched by 1 %
    # until the root is bracketed; widening steps from lo if that fails.
    a = max(ag + GUESS_STRENGTH_SHARE * strength, lo * 1.01)
    fa = a - _map(a, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
    b = max(a - fa, lo)
    fb = b - _map(b, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
    evals += 2
    while (fa > 0.0) == (fb > 0.0) and fb != 0.0 and evals < MAX_SECANT_EVALS:
        step = -fb * (b - a) / (fb - fa) if fb != fa else -fb
        if abs(step) <= tol * b:  # the secant puts the root within tol of b: done
            out[O_EVALS] = evals
            out[O_RESIDUAL] = fb
            return b
        a, fa = b, fb
        b = max(a + 1.01 * step + (tol * a if step > 0.0 else -tol * a), lo)
        fb = b - _map(b, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
        evals += 1
    if (fa > 0.0) == (fb > 0.0) and fb != 0.0:
        a = lo
        fa = a - _map(a, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
        span = 1.5 * strength + 0.05
        b = lo + span
        fb = b - _map(b, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
        evals += 2
        while fb < 0.0 and evals < 60:
            a, fa = b, fb
            span *= 2.0
            b = a + span
            fb = b - _map(b, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
            evals += 1
    # Brent's method (zeroin) on the bracket [a, b]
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
        fb = b - _map(b, p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw)
        evals += 1
    out[O_EVALS] = evals
    out[O_RESIDUAL] = fb
    return b


@nb.njit(cache=True)
def solve_into(p, speed, radius, model, model_param, yn, yw, xn, xw, tol, out):
    """Solve one steady-state turn (or straight run, radius = inf) into ``out``."""
    for k in range(N_OUT):
        out[k] = _NAN
    w, h, tread, length, width, r = (p[P_WEIGHT], p[P_CG_HEIGHT], p[P_TREAD], p[P_LENGTH],
                                      p[P_WIDTH], p[P_SPROCKET])
    mu_r = p[P_MU_R]
    out[O_MU_R] = mu_r
    out[O_EVALS] = 0.0
    out[O_RESIDUAL] = 0.0
    cohesive = width * length * p[P_COHESION]  # b l c [N]
    if math.isinf(radius):
        # straight running (docs/model.md §5): F_o = F_i = mu_r W/2, only rule 3 can fail
        fmax = cohesive + 0.5 * w * p[P_TAN_PHI]
        thrust = 0.5 * w * mu_r
        slip, ok, _, _ = _track_state(thrust, fmax, speed, p)
        out[O_MU_T] = 0.0
        out[O_S0] = 0.0
        out[O_FO] = out[O_FI] = thrust
        out[O_FMAX_O] = out[O_FMAX_I] = fmax
        out[O_U_O] = out[O_U_I] = thrust / fmax
        out[O_T_O] = out[O_T_I] = thrust * r
        if not ok:
            out[O_REASON] = IMMOBILISED
            return
        out[O_REASON] = TRAVERSABLE
        out[O_I_O] = out[O_I_I] = slip
        out[O_W_O] = out[O_W_I] = speed / (r * (1.0 - slip))
        out[O_MARGIN] = 1.0 - thrust / fmax
        return
    acc = speed * speed / radius
    transfer = h * w * acc / (tread * G)
    w_o, w_i = 0.5 * w + transfer, 0.5 * w - transfer  # load transfer (docs/model.md §2)
    loads = np.empty(2)
    loads[0], loads[1] = w_o, max(w_i, 0.0)
    fmax_o = cohesive + loads[0] * p[P_TAN_PHI]  # eq 2
    fmax_i = cohesive + loads[1] * p[P_TAN_PHI]
    out[O_FMAX_O], out[O_FMAX_I] = fmax_o, fmax_i
    if acc / G > p[P_TAN_PHI] + 2.0 * cohesive / w:  # rule 1: lateral shear strength exceeded
        out[O_REASON] = LATERAL_SKID
        return
    if model == GENERAL:
        mu = _fixed_point(p, speed, radius, loads, fmax_o, fmax_i, yn, yw, xn, xw, tol, out)
    elif model == CONSTANT:
        mu = model_param
    else:  # WONG: mu_t = mu_max / (0.925 + 0.15 R/B)
        mu = model_param / (0.925 + 0.15 * radius / tread)
    if math.isnan(mu) or mu <= acc / G or length * acc / (2.0 * mu * G) >= radius:
        out[O_REASON] = LATERAL_SKID  # rule 1: s0 >= R (or no lateral capacity left)
        return
    if w_i <= 0.0:  # rule 2
        out[O_REASON] = ROLLOVER
        return
    loads[1] = w_i
    s0, _, f_o, f_i = _forces(mu, p, speed, radius, loads)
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
    elif not (ok_o and ok_i):
        out[O_REASON] = INNER_TRACK_SKID  # rule 4
    else:
        out[O_REASON] = TRAVERSABLE
        out[O_MARGIN] = 1.0 - max(u_o, u_i)


@nb.njit(cache=True, parallel=True)
def solve_many(p, speeds, radii, model, model_param, yn, yw, xn, xw, tol, out):
    """``solve_into`` for each (speeds[k], radii[k]) into out[k], in parallel threads."""
    for k in nb.prange(speeds.size):
        solve_into(p, speeds[k], radii[k], model, model_param, yn, yw, xn, xw, tol, out[k])


def pack(vehicle, soil, mu_r: float, turn: str) -> np.ndarray:
    """The kernel's parameter vector; a right turn mirrors the lateral CG offset."""
    cx = vehicle.cg_offset_lateral_m if turn == "left" else -vehicle.cg_offset_lateral_m
    p = np.empty(N_PARAM)
    p[P_WEIGHT], p[P_CG_HEIGHT], p[P_TREAD] = vehicle.weight_n, vehicle.cg_height_m, vehicle.tread_m
    p[P_LENGTH], p[P_WIDTH] = vehicle.track_length_m, vehicle.track_width_m
    p[P_SPROCKET], p[P_CG_LATERAL] = vehicle.sprocket_radius_m, cx
    p[P_CG_LONGITUDINAL] = vehicle.cg_offset_longitudinal_m
    p[P_COHESION], p[P_TAN_PHI] = soil.cohesion_pa, soil.tan_phi
    p[P_SHEAR_K], p[P_MU_R] = soil.shear_deformation_modulus_m, mu_r
    return p
