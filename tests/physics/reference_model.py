"""Independent reference implementation of docs/model.md §§2-5 and §9 (test oracle).

Written for clarity and accuracy, not speed: composite tensor Gauss-Legendre
quadrature over each track's contact patch (split at every line where the sliding
velocity changes sign), ``scipy.optimize.brentq`` for every root. It shares nothing
with the production solver except the parameter records of ``tracked_env.physics.params``.

Conventions (docs/model.md plus the lead's choices, see the module's tests):
- mu_r: Bekker (eqs 1, 9) when the soil has the Bekker set and
  ``motion_resistance`` is "auto" or "bekker"; cone index (eq 10) otherwise.
- A track is *driving* when its thrust has the sign of its ground speed
  V_track = Omega (R +- B/2); its slip is then positive. For R < B/2 the inner
  track runs backwards (V_track < 0, omega < 0).
- While iterating for mu_t a demand beyond capacity uses a saturated slip
  (driving: i = 1, i.e. 1/(r omega) = 0; braking: i = -100); the verdict is taken
  at the fixed point.
- A right turn is the mirror image of a left turn: c_x -> -c_x, and (§9) the
  side slope beta -> -beta (beta_out = beta for a left turn, -beta for a right one;
  straight running takes the left-turn convention, the outer track is the right one).
- Section 9: grade theta > 0 nose up, side slope beta > 0 left side up [rad],
  acceleration a_x > 0 speeding up [m/s^2]. The loads N, Q, L replace W, W a/g, 0 of
  §§2-3; a track is *braking* when its thrust opposes its ground speed; a braking
  outer track beyond F_max (running straight: either track) is a longitudinal skid, a
  braking inner track beyond F_max an inner-track skid. The normal loads W_o, W_i are
  reported as computed (W_j <= 0 is the sideways rollover); F_max and tau_max use
  max(W_j, 0).

All quantities SI (N, m, s, rad, Pa).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from tracked_env.physics.params import G, Soil, Vehicle

BRAKING_SATURATED_SLIP = -100.0
"""Slip [-] used for a braking track whose demand exceeds F_max (lead's convention)."""

RESULT_KEYS = (
    "traversable",
    "reason",
    "mu_t",
    "mu_r",
    "turn_centre_shift_m",
    "thrust_outer_n",
    "thrust_inner_n",
    "fmax_outer_n",
    "fmax_inner_n",
    "utilisation_outer",
    "utilisation_inner",
    "margin",
    "slip_outer",
    "slip_inner",
    "sprocket_speed_outer_rad_s",
    "sprocket_speed_inner_rad_s",
    "torque_outer_nm",
    "torque_inner_nm",
    "normal_load_outer_n",
    "normal_load_inner_n",
)
REASONS = ("lateral_skid", "rollover", "immobilised", "longitudinal_skid", "inner_track_skid")
"""Failure reasons in the order they are checked (docs/model.md §9)."""


# ----------------------------------------------------------------------------------
# Section 2: soil relations for one track
# ----------------------------------------------------------------------------------


def motion_resistance_coefficient(vehicle: Vehicle, soil: Soil, track_load_n: float | None = None) -> float:
    """Motion resistance coefficient mu_r [-] (eq 9 with eq 1, or eq 10).

    ``track_load_n`` [N] is the mean track load: W/2 on level ground (the default), N/2
    on a slope (§9).
    """
    half_w = vehicle.weight_n / 2 if track_load_n is None else track_load_n
    b, l = vehicle.track_width_m, vehicle.track_length_m
    if soil.has_bekker and soil.motion_resistance in ("auto", "bekker"):
        n = soil.bekker_n
        k_eq = soil.bekker_kc / b + soil.bekker_kphi  # [N/m^(n+2)]
        p = half_w / (b * l)  # ground pressure [Pa]
        z0 = (p / k_eq) ** (1 / n)  # sinkage [m]
        r_c = b * k_eq * z0 ** (n + 1) / (n + 1)  # compaction resistance [N] (eq 1)
        return r_c / half_w  # eq 9
    c_n = soil.cone_index_pa * b * l / half_w  # track numeric (eq 10)
    return 0.45 / c_n + 0.045


def shear_capacity(vehicle: Vehicle, soil: Soil, normal_load_n: float) -> float:
    """F_max = b l c + N tan(phi) [N] (eq 2) for a track carrying ``normal_load_n``."""
    return vehicle.track_width_m * vehicle.track_length_m * soil.cohesion_pa + normal_load_n * soil.tan_phi


def _shear_fraction(x: float) -> float:
    """phi(x) = 1 - (1 - exp(-x))/x for x = |i| l / K >= 0 (series near 0)."""
    if x < 1e-4:
        return x / 2 - x * x / 6 + x**3 / 24
    return 1.0 + math.expm1(-x) / x


def thrust_from_slip(slip: float, fmax_n: float, k_m: float, l_m: float) -> float:
    """Janosi-Hanamoto thrust F(i) [N] (eq 13), odd in the slip i [-]."""
    return math.copysign(fmax_n * _shear_fraction(abs(slip) * l_m / k_m), slip)


def driving_capacity(fmax_n: float, k_m: float, l_m: float) -> float:
    """F(1) = F_max [1 - (K/l)(1 - exp(-l/K))] [N]: the most a driving track can give."""
    return thrust_from_slip(1.0, fmax_n, k_m, l_m)


def slip_from_demand(
    demand_n: float, v_track_m_s: float, fmax_n: float, k_m: float, l_m: float
) -> tuple[float, bool]:
    """Slip i [-] that gives the thrust ``demand_n`` [N]; and whether it is feasible.

    Driving (demand with the sign of the track's ground speed): i in (0, 1]; a demand
    above F(1) is infeasible and returns the saturated i = 1. Braking: i < 0; a demand
    of F_max or more is infeasible and returns i = BRAKING_SATURATED_SLIP.
    """
    if demand_n == 0.0:
        return 0.0, True
    target = abs(demand_n) / fmax_n  # wanted phi(x), phi in [0, 1)
    driving = demand_n * v_track_m_s > 0
    if driving:
        x_max = l_m / k_m  # i = 1
        if target > _shear_fraction(x_max):
            return 1.0, False
        x = brentq(lambda s: _shear_fraction(s) - target, 0.0, x_max, xtol=1e-15, rtol=1e-14)
        return x * k_m / l_m, True
    if target >= 1.0:
        return BRAKING_SATURATED_SLIP, False
    x_max = 1.0
    while _shear_fraction(x_max) < target:
        x_max *= 2.0
    x = brentq(lambda s: _shear_fraction(s) - target, 0.0, x_max, xtol=1e-15, rtol=1e-14)
    return -x * k_m / l_m, True


# ----------------------------------------------------------------------------------
# Section 4: moment of turning resistance of one track (eqs 14-29)
# ----------------------------------------------------------------------------------


def _gauss_panels(breaks, n_nodes: int, n_sub: int):
    """Composite Gauss-Legendre nodes and weights on the intervals between ``breaks``."""
    t, w = np.polynomial.legendre.leggauss(n_nodes)
    nodes, weights = [], []
    for a, b in zip(breaks[:-1], breaks[1:]):
        edges = np.linspace(a, b, n_sub + 1)
        for lo, hi in zip(edges[:-1], edges[1:]):
            half = (hi - lo) / 2
            nodes.append(lo + half * (t + 1))
            weights.append(half * w)
    return np.concatenate(nodes), np.concatenate(weights)


def track_turning_moment(
    x_centre_m: float,
    y_lo_m: float,
    y_hi_m: float,
    b_m: float,
    yaw_rate_rad_s: float,
    inv_r_omega_s_m: float,
    omega_sign: float,
    tau_max_pa: float,
    k_m: float,
    n_nodes: int = 40,
    n_sub: int = 4,
) -> float:
    """M_r,track = -iint y tau cos(delta) dA [N m] (eq 27) for one track.

    Args:
        x_centre_m: X_c, the track centre line's distance from the turn centre [m].
        y_lo_m, y_hi_m: the patch's rear and front y [m].
        b_m: track width [m].
        yaw_rate_rad_s: Omega [rad/s] (> 0).
        inv_r_omega_s_m: 1/(r omega) [s/m], 0 for a track at 100 % slip.
        omega_sign: sign of omega (+1 or -1), needed when 1/(r omega) = 0.
        tau_max_pa: c + sigma tan(phi) [Pa] (eq 22).
        k_m: shear deformation modulus K [m].
    """
    om, u = yaw_rate_rad_s, inv_r_omega_s_m
    y_entry = y_hi_m if omega_sign > 0 else y_lo_m
    y_breaks = [y_lo_m, y_hi_m]
    if y_lo_m < 0.0 < y_hi_m:  # cos(delta) changes sign at y = 0
        y_breaks = [y_lo_m, 0.0, y_hi_m]
    x_breaks = [-b_m / 2, b_m / 2]
    if u != 0.0:  # sin(delta) changes sign at X Omega = r omega
        x_star = 1.0 / (om * u) - x_centre_m
        if -b_m / 2 < x_star < b_m / 2:
            x_breaks = [-b_m / 2, x_star, b_m / 2]
    # An element stays in contact for theta_max = Omega l / |r omega| rad of yaw: near
    # R = B/2 the inner track hardly moves, theta_max is tens of rad and the integrand
    # oscillates along y, so the y panels are refined to <= 6 rad of theta each.
    theta_max = om * abs(u) * (y_hi_m - y_lo_m)
    ys, wy = _gauss_panels(y_breaks, n_nodes, max(n_sub, math.ceil(theta_max / 6)))
    xs, wx = _gauss_panels(x_breaks, n_nodes, n_sub)
    big_x = x_centre_m + xs[None, :]
    total = 0.0
    for rows in np.array_split(np.arange(ys.size), max(1, ys.size // 1000)):  # bounded memory
        y = ys[rows, None]
        theta = om * (y_entry - y) * u  # Omega t, t = (y_e - y)/(r omega)
        jx = big_x * (np.cos(theta) - 1) - y * np.sin(theta)  # eq 14 / 17
        jy = big_x * np.sin(theta) + y * np.cos(theta) - y_entry  # eq 15 / 18
        j = np.hypot(jx, jy)  # eq 16 / 19
        tau = tau_max_pa * -np.expm1(-j / k_m)  # eq 22
        # sliding velocity v = (-y Omega, X Omega - r omega) = r omega * (wx_, wy_)
        wx_ = -y * om * u
        wy_ = big_x * om * u - 1.0
        cos_delta = omega_sign * wx_ / np.hypot(wx_, wy_)  # eq 29
        total += float(wy[rows] @ (-y * tau * cos_delta) @ wx)  # eq 27
    return total


# ----------------------------------------------------------------------------------
# Sections 3-5: the steady-state turn and the verdict
# ----------------------------------------------------------------------------------


def _empty_result() -> dict:
    return {key: None for key in RESULT_KEYS}


def _state_for_mu_t(mu_t: float, ctx: dict) -> dict:
    """Everything of §3 (§9 form) for one mu_t, plus the map mu_t -> mu_t'."""
    q, n_load, l = ctx["q"], ctx["N"], ctx["l"]  # q = Q/N
    big_r, big_b = ctx["R"], ctx["B"]
    s0 = l * q / (2 * mu_t)  # eq 7; §9
    m_r = mu_t * n_load * l / 4 * (1 - (q / mu_t) ** 2)  # eq 8; §9
    centrifugal_part = ctx["w"] * ctx["a_g"] * s0 / (2 * big_r)
    f_o = ctx["w_o"] * ctx["mu_r"] + ctx["L"] / 2 + centrifugal_part + m_r / big_b  # eq 5
    f_i = ctx["w_i"] * ctx["mu_r"] + ctx["L"] / 2 + centrifugal_part - m_r / big_b  # eq 6
    r2 = math.sqrt(max(big_r**2 - s0**2, 0.0))  # R''
    y_lo = -l / 2 + ctx["c_y"] - s0
    y_hi = l / 2 + ctx["c_y"] - s0
    state = {"s0": s0, "F_o": f_o, "F_i": f_i}
    m_sum = 0.0
    for key, force, sign in (("o", f_o, +1.0), ("i", f_i, -1.0)):
        v_track = ctx["Omega"] * (big_r + sign * big_b / 2)
        slip, ok = slip_from_demand(force, v_track, ctx["fmax_" + key], ctx["K"], l)
        inv_r_omega = (1 - slip) / v_track  # r omega (1 - i) = V_track
        x_centre = r2 + sign * big_b / 2 + ctx["c_x"]
        m_sum += track_turning_moment(
            x_centre,
            y_lo,
            y_hi,
            ctx["b"],
            ctx["Omega"],
            inv_r_omega,
            math.copysign(1.0, v_track),
            ctx["tau_max_" + key],
            ctx["K"],
            ctx["n_nodes"],
            ctx["n_sub"],
        )
        state.update(
            {
                "slip_" + key: slip,
                "ok_" + key: ok,
                "v_track_" + key: v_track,
                "driving_" + key: force * v_track > 0,
            }
        )
    m = 4 * m_sum / (n_load * l)
    state["mu_t_next"] = (m + math.sqrt(m * m + 4 * q * q)) / 2  # eq 30; §9
    return state


def slope_loads(
    vehicle: Vehicle,
    speed: float,
    radius: float,
    turn: str = "left",
    grade: float = 0.0,
    side_slope: float = 0.0,
    acceleration: float = 0.0,
) -> dict:
    """The loads of §9 [N]: N, Q, L and the track loads W_o, W_i (keys of those names).

    ``grade`` theta and ``side_slope`` beta [rad], ``acceleration`` a_x [m/s^2]; radius
    math.inf is straight running (a = 0, and the left-turn convention whatever ``turn``).
    """
    w, h, big_b = vehicle.weight_n, vehicle.cg_height_m, vehicle.tread_m
    straight = math.isinf(radius)
    a_g = 0.0 if straight else speed**2 / radius / G
    beta_out = side_slope if turn == "left" or straight else -side_slope
    n_load = w * math.cos(grade) * math.cos(beta_out)  # normal load
    q_load = w * a_g + w * math.cos(grade) * math.sin(beta_out)  # outward lateral load
    l_load = w * math.sin(grade) + w * acceleration / G  # longitudinal load
    return {
        "N": n_load,
        "Q": q_load,
        "L": l_load,
        "W_o": n_load / 2 + h * q_load / big_b,
        "W_i": n_load / 2 - h * q_load / big_b,
    }


def _braking_failure_reason(failed: list[str], straight: bool) -> str:
    """Section 9 rules 4-5 for tracks whose braking demand exceeds F_max ("o", "i")."""
    if straight or "o" in failed:
        return "longitudinal_skid"
    return "inner_track_skid"


def reference_solve(
    vehicle: Vehicle,
    soil: Soil,
    speed: float,
    radius: float,
    turn: str = "left",
    *,
    grade: float = 0.0,
    side_slope: float = 0.0,
    acceleration: float = 0.0,
    n_nodes: int = 40,
    n_sub: int = 4,
    mu_xtol: float = 1e-12,
    n_scan: int = 40,
) -> dict:
    """Steady-state turn of docs/model.md §§2-5 and §9; returns the result dict (SI).

    Args:
        vehicle, soil: parameter records.
        speed: CG speed V [m/s], > 0.
        radius: turning radius R (turn centre to CG) [m], > 0; math.inf = straight.
        turn: "left" or "right".
        grade: theta [rad] in (-pi/2, pi/2), > 0 nose uphill (§9).
        side_slope: beta [rad] in (-pi/2, pi/2), > 0 left side higher (§9).
        acceleration: a_x [m/s^2] of the CG along the heading, > 0 speeding up.
        n_nodes, n_sub: Gauss-Legendre nodes per sub-panel and sub-panels per split
            interval, in each direction of each track's contact patch.
        mu_xtol: absolute tolerance on mu_t of the fixed point [-].
        n_scan: cells of the downward scan of (max(|Q|/N, l |Q|/(2 N R)), mu_hi] for the
            largest root of eq 30.
    """
    if turn not in ("left", "right"):
        raise ValueError(f"turn must be 'left' or 'right', got {turn!r}")
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed [m/s] must be in (0, inf), got {speed!r}")
    if not radius > 0:
        raise ValueError(f"radius [m] must be in (0, inf], got {radius!r}")
    if radius == vehicle.tread_m / 2:
        # the inner track's ground speed is 0: its slip i = 1 - V_track/(r omega) is undefined
        raise ValueError(f"radius [m] must differ from tread_m/2 = {radius!r}")
    for name, angle in (("grade", grade), ("side_slope", side_slope)):
        if not abs(angle) < math.pi / 2:
            raise ValueError(f"{name} [rad] must be in (-pi/2, pi/2), got {angle!r}")
    if not math.isfinite(acceleration):
        raise ValueError(f"acceleration [m/s^2] must be finite, got {acceleration!r}")
    w, h, big_b = vehicle.weight_n, vehicle.cg_height_m, vehicle.tread_m
    l, b, r = vehicle.track_length_m, vehicle.track_width_m, vehicle.sprocket_radius_m
    c, tan_phi, k = soil.cohesion_pa, soil.tan_phi, soil.shear_deformation_modulus_m
    loads = slope_loads(vehicle, speed, radius, turn, grade, side_slope, acceleration)
    n_load, q_load, l_load, w_o, w_i = (loads[key] for key in ("N", "Q", "L", "W_o", "W_i"))
    mu_r = motion_resistance_coefficient(vehicle, soil, n_load / 2)
    fmax_o = shear_capacity(vehicle, soil, max(w_o, 0.0))
    fmax_i = shear_capacity(vehicle, soil, max(w_i, 0.0))
    out = _empty_result()
    out.update(
        mu_r=mu_r, fmax_outer_n=fmax_o, fmax_inner_n=fmax_i, normal_load_outer_n=w_o, normal_load_inner_n=w_i
    )
    # rule 1 (closed form) and rule 2 as far as they need no fixed point
    lateral_skid = abs(q_load) > n_load * tan_phi + 2 * b * l * c
    rollover = min(w_o, w_i) <= 0 or h * abs(l_load) >= n_load * l / 2

    if math.isinf(radius):  # straight running
        if lateral_skid or rollover:
            out.update(traversable=False, reason="lateral_skid" if lateral_skid else "rollover")
            return out
        f_o, f_i = w_o * mu_r + l_load / 2, w_i * mu_r + l_load / 2
        out.update(
            mu_t=0.0,
            turn_centre_shift_m=0.0,
            thrust_outer_n=f_o,
            thrust_inner_n=f_i,
            utilisation_outer=abs(f_o) / fmax_o,
            utilisation_inner=abs(f_i) / fmax_i,
            torque_outer_nm=f_o * r,
            torque_inner_nm=f_i * r,
        )
        failed, immobilised = [], False
        for key, name, force, fmax in (("o", "outer", f_o, fmax_o), ("i", "inner", f_i, fmax_i)):
            slip, ok = slip_from_demand(force, speed, fmax, k, l)
            if ok:
                out["slip_" + name] = slip
                out[f"sprocket_speed_{name}_rad_s"] = speed / (r * (1 - slip))
            else:
                failed.append(key)
                immobilised |= force > 0
        if immobilised:  # §9, rule 3
            out.update(traversable=False, reason="immobilised")
        elif failed:  # §9, rule 4
            out.update(traversable=False, reason=_braking_failure_reason(failed, True))
        else:
            out.update(traversable=True, margin=1 - max(out["utilisation_outer"], out["utilisation_inner"]))
        return out

    if lateral_skid:  # §9, rule 1
        out.update(traversable=False, reason="lateral_skid")
        return out
    a_g = speed**2 / radius / G
    q = q_load / n_load
    c_x = vehicle.cg_offset_lateral_m if turn == "left" else -vehicle.cg_offset_lateral_m
    ctx = {
        "a_g": a_g,
        "q": q,
        "N": n_load,
        "L": l_load,
        "w": w,
        "l": l,
        "b": b,
        "R": radius,
        "B": big_b,
        "K": k,
        "Omega": speed / radius,
        "mu_r": mu_r,
        "w_o": max(w_o, 0.0),
        "w_i": max(w_i, 0.0),
        "fmax_o": fmax_o,
        "fmax_i": fmax_i,
        "c_x": c_x,
        "c_y": vehicle.cg_offset_longitudinal_m,
        "tau_max_o": c + max(w_o, 0.0) / (b * l) * tan_phi,
        "tau_max_i": c + max(w_i, 0.0) / (b * l) * tan_phi,
        "n_nodes": n_nodes,
        "n_sub": n_sub,
    }

    def residual(mu_t: float) -> float:
        return _state_for_mu_t(mu_t, ctx)["mu_t_next"] - mu_t

    # Bracket (sections 4, 9): mu_t > |Q|/N (|s0| < l/2) and mu_t >= l |Q|/(2 N R) (|s0| <= R).
    mu_floor = max(abs(q), l * abs(q) / (2 * radius))
    # |M_r,track| <= tau_max b int|y| dy <= F_max,track (l/2 + |c_y|) since the patch's
    # centre is at c_y - s0 with |s0| < l/2; so eq 30 maps every mu_t to at most mu_hi
    # and the residual is <= 0 there. mu_hi grows with cohesion.
    m_max = 4 * (fmax_o + fmax_i) * (l / 2 + abs(ctx["c_y"])) / (n_load * l)
    mu_hi = (m_max + math.sqrt(m_max**2 + 4 * q**2)) / 2
    # Q = 0 (the slope exactly balancing the centrifugal load) makes the floor 0, where
    # s0 = l q/(2 mu_t) is 0/0: start the scan just above it.
    mu_lo = max(mu_floor, 1e-12 * mu_hi)
    # The residual can change sign more than once (e.g. a track saturating at tight radii
    # makes it dip below 0 just above the |s0| = R bound): take the LARGEST root, the stable
    # one of the iteration mu_t <- mu_t', found by scanning down from mu_hi.
    grid = np.linspace(mu_lo, mu_hi, n_scan + 1)
    mu_t = None
    for below, above in zip(grid[-2::-1], grid[:0:-1]):
        if residual(below) > 0:
            mu_t = brentq(residual, below, above, xtol=mu_xtol, rtol=4 * np.finfo(float).eps, maxiter=200)
            break
    if mu_t is None:
        if mu_floor > abs(q):  # the root would need |s0| >= R
            out.update(traversable=False, reason="lateral_skid")
            return out
        # Eq 30 maps mu_t into [|Q|/N, inf) with equality only when M_r,o + M_r,i = 0, i.e.
        # both tracks slide purely longitudinally (both saturated at 100 % slip): then
        # mu_t = |Q|/N (|s0| = l/2) is the fixed point.
        mu_t = mu_lo
    # Rule 1 (|s0| >= R at the fixed point) comes before rule 2, so the fixed point is
    # sought even when a track is unloaded (its load taken as 0 there).
    if rollover:  # §9, rule 2
        out.update(traversable=False, reason="rollover")
        return out
    st = _state_for_mu_t(mu_t, ctx)

    f_o, f_i = st["F_o"], st["F_i"]
    out.update(
        mu_t=mu_t,
        turn_centre_shift_m=st["s0"],
        thrust_outer_n=f_o,
        thrust_inner_n=f_i,
        utilisation_outer=abs(f_o) / fmax_o,
        utilisation_inner=abs(f_i) / fmax_i,
        torque_outer_nm=f_o * r,
        torque_inner_nm=f_i * r,
    )
    for key, name in (("o", "outer"), ("i", "inner")):
        if st["ok_" + key]:
            out["slip_" + name] = st["slip_" + key]
            out[f"sprocket_speed_{name}_rad_s"] = st["v_track_" + key] / (r * (1 - st["slip_" + key]))
    failed = [key for key in ("o", "i") if not st["ok_" + key]]
    if any(st["driving_" + key] for key in failed):  # §9, rule 3
        out.update(traversable=False, reason="immobilised")
    elif failed:  # §9, rules 4-5
        out.update(traversable=False, reason=_braking_failure_reason(failed, False))
    else:
        out.update(traversable=True, margin=1 - max(out["utilisation_outer"], out["utilisation_inner"]))
    return out


# ----------------------------------------------------------------------------------
# docs/model.md §6: reference vehicles and soils, typed in from the spec
# ----------------------------------------------------------------------------------

KAR = Vehicle(
    "kar",
    mass_kg=178e3 / G,
    cg_height_m=1.270,
    tread_m=2.3495,
    track_length_m=3.4544,
    track_width_m=0.4445,
    sprocket_radius_m=0.254,
)
CHIANG = Vehicle(
    "chiang",
    mass_kg=25_500.0,
    cg_height_m=1.3,
    tread_m=2.54,
    track_length_m=3.8,
    track_width_m=0.45,
    sprocket_radius_m=0.32,
)
KING = Vehicle(
    "king",
    mass_kg=2.5,
    cg_height_m=0.0762,
    tread_m=0.2286,
    track_length_m=0.19,
    track_width_m=0.0508,
    sprocket_radius_m=0.0349,
    cg_offset_lateral_m=0.0,
    cg_offset_longitudinal_m=0.02,
)

KAR_SAND = Soil(
    "kar_dry_sand",
    cohesion_pa=1040.0,
    friction_angle_deg=28.0,
    shear_deformation_modulus_m=0.025,
    cone_index_pa=828e3,
)
EHLERT_LOAM = Soil(
    "ehlert_dry_sandy_loam",
    cohesion_pa=0.0,
    friction_angle_deg=25.0,
    shear_deformation_modulus_m=0.025,
    cone_index_pa=814e3,
)
KING_SAND = Soil(
    "king_sand",
    cohesion_pa=0.0,
    friction_angle_deg=25.0,
    shear_deformation_modulus_m=0.0175,
    bekker_n=0.6397,
    bekker_kc=6033.43,
    bekker_kphi=441627.05,
)

WONG_TABLE = {  # name: (n, k_c [kN/m^(n+1)], k_phi [kN/m^(n+2)], c [kPa], phi [deg])
    "dry_sand_lll": (1.1, 0.99, 1528.43, 1.04, 28.0),
    "sandy_loam_15_lll": (0.7, 5.27, 1515.04, 1.72, 29.0),
    "sandy_loam_22_lll": (0.2, 2.56, 43.12, 1.38, 38.0),
    "sandy_loam_11_michigan": (0.9, 52.53, 1127.97, 4.83, 20.0),
    "sandy_loam_23_michigan": (0.4, 11.42, 808.96, 9.65, 35.0),
    "clayey_soil_38_thailand": (0.5, 13.19, 692.15, 4.14, 13.0),
    "clayey_soil_55_thailand": (0.7, 16.03, 1262.53, 2.07, 10.0),
    "heavy_clay_25_wes": (0.13, 12.70, 1555.95, 68.95, 34.0),
    "heavy_clay_40_wes": (0.11, 1.84, 103.27, 20.69, 6.0),
    "lean_clay_22_wes": (0.2, 16.43, 1724.69, 68.95, 20.0),
    "lean_clay_32_wes": (0.15, 1.52, 119.61, 13.79, 11.0),
    "lete_sand": (0.79, 102.0, 5301.0, 1.3, 31.1),
    "upland_sandy_loam_51": (1.10, 74.6, 2080.0, 3.3, 33.7),
    "rubicon_sandy_loam_43": (0.66, 6.9, 752.0, 3.7, 29.8),
    "north_gower_clayey_loam_46": (0.73, 41.6, 2471.0, 6.1, 26.6),
    "grenville_loam_24": (1.01, 0.06, 5880.0, 3.1, 29.8),
    "snow_us": (1.6, 4.37, 196.72, 1.03, 19.7),
    "snow_sweden": (1.44, 10.55, 66.08, 6.0, 20.7),
}


def wong_soil(name: str, k_m: float) -> Soil:
    """A soil of Wong's Table 2.3 (docs/model.md §6) with shear modulus ``k_m`` [m]."""
    n, k_c, k_phi, c, phi = WONG_TABLE[name]
    return Soil(
        name,
        cohesion_pa=c * 1e3,
        friction_angle_deg=phi,
        shear_deformation_modulus_m=k_m,
        bekker_n=n,
        bekker_kc=k_c * 1e3,
        bekker_kphi=k_phi * 1e3,
    )


# ----------------------------------------------------------------------------------
# §9 straight-running limits in closed form (the track balances written out by hand)
# ----------------------------------------------------------------------------------


def straight_limits(vehicle: Vehicle, soil: Soil, max_angle: float = 1.5) -> dict:
    """The limits of straight running with one §9 input varied, from closed forms.

    On a grade theta each track carries N/2 = W cos(theta)/2 and pulls
    F = (N/2) mu_r(N/2) + L/2, L = W sin(theta) + W a_x/g: immobilised when F exceeds
    F(1) = (b l c + (N/2) tan phi)(1 - (K/l)(1 - e^(-l/K))), a longitudinal skid when -F
    exceeds F_max = b l c + (N/2) tan phi, pitch-over when h |L| >= N l/2. On a side slope
    beta the soil holds W sin(beta) <= W cos(beta) tan(phi) + 2 b l c, the vehicle tips at
    tan(beta) = B/(2h), and the lower track (W_o = N/2 + h W sin(beta)/B) may run out of
    thrust. The first limit reached wins; a limit beyond ``max_angle`` [rad] is not sought.

    Returns name -> (limit, reason) for "grade_up" [rad] (> 0), "grade_down" [rad] (< 0),
    "side" [rad] (> 0; the same for -beta), "accel" [m/s^2] (> 0) and "braking" [m/s^2]
    (< 0); (None, None) when no angle below ``max_angle`` fails. Assumes the vehicle runs
    straight on level ground (check that first).
    """
    w, h, big_b = vehicle.weight_n, vehicle.cg_height_m, vehicle.tread_m
    b, l = vehicle.track_width_m, vehicle.track_length_m
    c, tan_phi, k = soil.cohesion_pa, soil.tan_phi, soil.shear_deformation_modulus_m
    shape = 1 - k / l * -math.expm1(-l / k)  # F(1)/F_max

    def mu_r(half_n):
        return motion_resistance_coefficient(vehicle, soil, half_n)

    def grade_balance(theta, sign):
        """Thrust demand minus capacity of each track, sign +1 driving, -1 braking [N]."""
        half_n = w * math.cos(theta) / 2
        demand = half_n * mu_r(half_n) + w * math.sin(theta) / 2
        fmax = b * l * c + half_n * tan_phi
        return demand - fmax * shape if sign > 0 else -demand - fmax

    def lower_track(beta):
        half_n = w * math.cos(beta) / 2
        load = half_n + h * w * math.sin(beta) / big_b
        return load * mu_r(half_n) - (b * l * c + load * tan_phi) * shape

    def root(f, lo, hi):
        """The first crossing of f from < 0 to >= 0 going away from 0 (scan, then brentq)."""
        grid = np.linspace(0.0, lo if abs(lo) > abs(hi) else hi, 1501)
        values = [f(x) for x in grid]
        for k in range(1, grid.size):
            if values[k - 1] < 0 <= values[k]:
                return brentq(f, grid[k - 1], grid[k], xtol=1e-15)
        return None

    def first(*candidates):
        """The candidate (limit, reason) of smallest |limit| (None limits ignored)."""
        given = [cand for cand in candidates if cand[0] is not None]
        return min(given, key=lambda cand: abs(cand[0])) if given else (None, None)

    pitch = math.atan(l / (2 * h)) if h > 0 else None
    half_w = w / 2
    fmax0 = b * l * c + half_w * tan_phi
    resist0 = half_w * mu_r(half_w)
    return {
        "grade_up": first(
            (root(lambda t: grade_balance(t, +1), 0.0, max_angle), "immobilised"),
            (pitch if pitch is not None and pitch < max_angle else None, "rollover"),
        ),
        "grade_down": first(
            (root(lambda t: grade_balance(t, -1), -max_angle, 0.0), "longitudinal_skid"),
            (-pitch if pitch is not None and pitch < max_angle else None, "rollover"),
        ),
        "side": first(
            (
                root(
                    lambda beta: math.sin(beta) - math.cos(beta) * tan_phi - 2 * b * l * c / w, 0.0, max_angle
                ),
                "lateral_skid",
            ),
            (math.atan(big_b / (2 * h)) if h > 0 else None, "rollover"),
            (root(lower_track, 0.0, max_angle), "immobilised"),
        ),
        "accel": first(
            (2 * G * (fmax0 * shape - resist0) / w, "immobilised"),
            (G * l / (2 * h) if h > 0 else None, "rollover"),
        ),
        "braking": first(
            (-2 * G * (fmax0 + resist0) / w, "longitudinal_skid"),
            (-G * l / (2 * h) if h > 0 else None, "rollover"),
        ),
    }
