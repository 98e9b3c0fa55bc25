"""Soil relations for one track (docs/model.md §2), SI units.

Motion resistance (eqs 1, 9, 10), shear strength (eq 2) and the Janosi-Hanamoto
thrust-slip relation (eq 13) with its inverse. The scalar kernels are compiled
with numba because the turn solver calls them inside its fixed-point loop; the
public functions below are thin, validated wrappers.
"""

from __future__ import annotations

import math

import numba as nb

from tracked_env.physics.params import Soil, Vehicle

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


def motion_resistance_coefficient(vehicle: Vehicle, soil: Soil) -> float:
    """Motion resistance coefficient mu_r [-] of one track carrying W/2.

    Bekker (eqs 1, 9; docs/model.md §2): p = (W/2)/(b l), sinkage
    z0 = (p / (k_c/b + k_phi))^(1/n), compaction resistance
    R_c = b (k_c/b + k_phi) z0^(n+1) / (n+1), mu_r = R_c / (W/2).
    Cone index (eq 10): C_n = CI b l / (W/2), mu_r = 0.45 / C_n + 0.045.
    Bekker is used when the soil has it, unless ``soil.motion_resistance`` says
    ``"cone_index"``.
    """
    half_w = vehicle.weight_n / 2.0
    b, l = vehicle.track_width_m, vehicle.track_length_m
    use_bekker = soil.has_bekker and soil.motion_resistance != "cone_index"
    if use_bekker:
        n = soil.bekker_n
        k_eq = soil.bekker_kc / b + soil.bekker_kphi  # [N/m^(n+2)]
        z0 = (half_w / (b * l) / k_eq) ** (1.0 / n)  # sinkage [m]
        compaction = b * k_eq * z0 ** (n + 1.0) / (n + 1.0)  # R_c [N], eq 1
        return compaction / half_w  # eq 9
    numeric = soil.cone_index_pa * b * l / half_w  # C_n [-]
    return 0.45 / numeric + 0.045  # eq 10


def shear_strength(vehicle: Vehicle, soil: Soil, normal_load_n: float) -> float:
    """Maximum thrust F_max = b l c + N tan(phi) [N] of a track carrying N [N] (eq 2)."""
    return (vehicle.track_width_m * vehicle.track_length_m * soil.cohesion_pa
            + max(normal_load_n, 0.0) * soil.tan_phi)


def thrust_at_full_slip(fmax: float, vehicle: Vehicle, soil: Soil) -> float:
    """F(1) = F_max [1 - (K/l)(1 - e^(-l/K))] [N]: the most a driving track can give."""
    return fmax * janosi(vehicle.track_length_m / soil.shear_deformation_modulus_m)
