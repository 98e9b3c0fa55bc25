"""Soil relations for one track (docs/model.md §2), SI units.

Motion resistance (eqs 1, 9, 10), shear strength (eq 2) and the Janosi-Hanamoto
thrust-slip relation (eq 13) with its inverse. The scalar kernels are compiled
with numba because the turn solver calls them inside its fixed-point loop; the
public functions below are thin, validated wrappers.
"""

from __future__ import annotations

import math

import numba as nb

from tracked_env.physics.params import Soil, Vehicle, check_range

SKID_SLIP = -100.0
"""Slip [-] used for a braking track whose demand exceeds F_max while the
mu_t fixed point is iterated (docs/model.md §4: 'a large negative skid')."""


@nb.njit(cache=True)
def janosi(u: float) -> float:
    """g(u) = 1 - (1 - e^-u)/u for u = |i| l / K >= 0: the thrust fraction F/F_max (eq 13).

    Uses a series below u = 1e-3, where the closed form cancels (docs/model.md §2).
    """
    if u < 1e-3:
        return u * (0.5 - u * (1.0 / 6.0 - u * (1.0 / 24.0 - u / 120.0)))
    return 1.0 + math.expm1(-u) / u


@nb.njit(cache=True)
def janosi_inverse(phi: float) -> float:
    """The u >= 0 with g(u) = phi, for 0 <= phi < 1 (Newton from below; g is concave).

    Both 2 phi and phi/(1 - phi) lie below the root, so Newton's iterates rise
    monotonically to it.
    """
    if phi <= 0.0:
        return 0.0
    u = max(2.0 * phi, phi / (1.0 - phi))
    for _ in range(100):
        if u < 1e-3:
            dg = 0.5 - u / 3.0 + u * u / 8.0
        else:
            dg = (-math.expm1(-u) - u * math.exp(-u)) / (u * u)
        du = (phi - janosi(u)) / dg
        u += du
        if abs(du) <= 1e-14 * u:
            break
    return u


@nb.njit(cache=True)
def thrust_from_slip(slip: float, fmax: float, length: float, k: float) -> float:
    """Thrust F [N] at slip i [-] (eq 13), odd in i: F = sign(i) F_max g(|i| l / K)."""
    f = fmax * janosi(abs(slip) * length / k)
    return f if slip >= 0.0 else -f


@nb.njit(cache=True)
def slip_from_thrust(thrust: float, fmax: float, length: float, k: float, sense: float):
    """Invert eq 13 for a track whose ground speed has sign ``sense`` (+1 forward).

    Returns ``(slip, within_capacity)``. A driving demand (thrust * sense > 0)
    beyond F(1) saturates at slip 1 and a braking demand beyond F_max at
    ``SKID_SLIP``; both then return ``within_capacity = False``.
    """
    driving = thrust * sense > 0.0
    if fmax <= 0.0:
        return (1.0, thrust == 0.0) if driving or thrust == 0.0 else (SKID_SLIP, False)
    phi = abs(thrust) / fmax
    if driving:
        if phi > janosi(length / k):
            return 1.0, False
        return min(janosi_inverse(phi) * k / length, 1.0), True
    if phi >= 1.0:
        return SKID_SLIP, False
    return -janosi_inverse(phi) * k / length, True


@nb.njit(cache=True)
def motion_resistance_at(
    track_load: float, width: float, length: float, bekker: bool, n: float, k_eq: float, cone_index: float
) -> float:
    """Motion resistance coefficient mu_r [-] of one track carrying ``track_load`` [N].

    Bekker (eqs 1, 9): p = load/(b l), sinkage z0 = (p / k_eq)^(1/n) with
    k_eq = k_c/b + k_phi [N/m^(n+2)], compaction resistance R_c = b k_eq z0^(n+1) / (n+1),
    mu_r = R_c / load. Cone index CI [Pa] (eq 10): C_n = CI b l / load,
    mu_r = 0.45 / C_n + 0.045. ``width`` b and ``length`` l [m].
    """
    if bekker:
        z0 = (track_load / (width * length) / k_eq) ** (1.0 / n)  # sinkage [m]
        compaction = width * k_eq * z0 ** (n + 1.0) / (n + 1.0)  # R_c [N], eq 1
        return compaction / track_load  # eq 9
    numeric = cone_index * width * length / track_load  # C_n [-]
    return 0.45 / numeric + 0.045  # eq 10


def motion_resistance_params(vehicle: Vehicle, soil: Soil) -> tuple[bool, float, float, float]:
    """(bekker, n [-], k_eq = k_c/b + k_phi [N/m^(n+2)], CI [Pa]) for ``motion_resistance_at``.

    Bekker is used when the soil has it, unless ``soil.motion_resistance`` says
    ``"cone_index"``; the values the chosen relation does not use are NaN.
    """
    if soil.has_bekker and soil.motion_resistance != "cone_index":
        return True, soil.bekker_n, soil.bekker_kc / vehicle.track_width_m + soil.bekker_kphi, math.nan
    return False, math.nan, math.nan, soil.cone_index_pa


def motion_resistance_coefficient(vehicle: Vehicle, soil: Soil, track_load_n: float | None = None) -> float:
    """Motion resistance coefficient mu_r [-] of one track carrying ``track_load_n`` [N], in
    (0, inf); by default W/2 (level ground, docs/model.md §2; on a slope the mean track load
    N/2, §9).

    Bekker (eqs 1, 9): p = load/(b l), sinkage z0 = (p / (k_c/b + k_phi))^(1/n),
    compaction resistance R_c = b (k_c/b + k_phi) z0^(n+1) / (n+1), mu_r = R_c / load.
    Cone index (eq 10): C_n = CI b l / load, mu_r = 0.45 / C_n + 0.045.
    Bekker is used when the soil has it, unless ``soil.motion_resistance`` says
    ``"cone_index"``.
    """
    if track_load_n is None:
        load = vehicle.weight_n / 2.0
    else:
        load = check_range("track_load_n", track_load_n, "N", 0.0, math.inf)
    return motion_resistance_at(
        load, vehicle.track_width_m, vehicle.track_length_m, *motion_resistance_params(vehicle, soil)
    )


def shear_strength(vehicle: Vehicle, soil: Soil, normal_load_n: float) -> float:
    """Maximum thrust F_max = b l c + N tan(phi) [N] of a track carrying N [N] (eq 2)."""
    return (
        vehicle.track_width_m * vehicle.track_length_m * soil.cohesion_pa
        + max(normal_load_n, 0.0) * soil.tan_phi
    )


def thrust_at_full_slip(fmax: float, vehicle: Vehicle, soil: Soil) -> float:
    """F(1) = F_max [1 - (K/l)(1 - e^(-l/K))] [N]: the most a driving track can give."""
    return fmax * janosi(vehicle.track_length_m / soil.shear_deformation_modulus_m)
