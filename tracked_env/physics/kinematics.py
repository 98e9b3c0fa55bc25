"""Motion along one steady segment: straight running, or a steady turn about the turn centre O.

In a steady turn (docs/model.md §3-4) the vehicle rotates rigidly about the turn centre O
with yaw rate Omega = V / R. O lies s0 (the turn-centre shift, §3 eq 7) ahead of the CG along the
hull and R'' = sqrt(R^2 - s0^2) to the inside of the turn, so the CG runs on its circle of
radius R about O. ``sigma`` is +1 for a left (counter-clockwise) turn, -1 for a right one.
Poses are (x [m], y [m], heading [rad]) in the world frame, heading from +x,
counter-clockwise.

The one owner of this geometry, used by the env's step, the renderer (arcs) and the
oracle (one segment ahead of every candidate manoeuvre). The formulas are written once
(``_geometry``) over a namespace of elementary functions and built three times:

- ``SCALAR`` (``math``, the default of every public function, for Python floats);
- ``ARRAY`` (``numpy``, for arrays that broadcast);
- ``COMPILED``: the same functions compiled by numba for scalars (``COMPILED.segment``,
  ``COMPILED.turn_centre``, ...), callable from other numba code such as the env's
  compiled step (tracked_env.envs.vector_step). They give the same bits as ``SCALAR``:
  their ``hypot`` is CPython's ``math.hypot`` algorithm (not the C library's hypot, which
  numba and numpy call) and their ``remainder`` the exact IEEE remainder of
  ``math.remainder``; both are numba functions of this module, for other numba code too.

Either way the same arithmetic runs in the same order.
"""

from __future__ import annotations

import math
from types import ModuleType, SimpleNamespace

import numba as nb
import numpy as np


# the scalar counterparts of np.maximum, np.minimum, np.clip and np.where (a NaN first
# argument propagates, as with numpy; faster than the builtins max and min for two floats)
def _maximum(a, b):
    return b if b > a else a


def _minimum(a, b):
    return b if b < a else a


def _clip(v, lo, hi):
    return lo if v < lo else hi if v > hi else v


def _where(condition, if_true, if_false):
    return if_true if condition else if_false


_DBL_MIN = 2.2250738585072014e-308
_SPLIT = 134217729.0  # 2^27 + 1, Veltkamp's splitter


@nb.njit(cache=True)
def _exact_square(x):
    """(hi, lo) with hi + lo = x * x exactly (Dekker's product by Veltkamp splitting; the
    same bits as CPython's dl_mul with or without an fma)."""
    z = x * x
    t = _SPLIT * x
    hi = t - (t - x)
    lo = x - hi
    return z, (((hi * hi - z) + hi * lo) + lo * hi) + lo * lo


@nb.njit(cache=True)
def hypot(x, y):
    """sqrt(x^2 + y^2) for floats exactly as CPython's ``math.hypot`` computes it (its
    ``vector_norm``, Python >= 3.10: correctly rounded in nearly every case; the C library's
    hypot, which numba and numpy call, differs in the last bit for ~0.5 % of inputs)."""
    ax, ay = abs(x), abs(y)
    if math.isnan(ax) or math.isnan(ay):
        return math.inf if math.isinf(ax) or math.isinf(ay) else math.nan
    big = ax if ax > ay else ay
    if math.isinf(big) or big == 0.0:
        return big
    tiny = 1.0
    if math.frexp(big)[1] < -1022:  # subnormal: scale up first (as CPython does)
        ax, ay, big, tiny = ax / _DBL_MIN, ay / _DBL_MIN, big / _DBL_MIN, _DBL_MIN
    scale = math.ldexp(1.0, -math.frexp(big)[1])
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (ax, ay):
        hi, lo = _exact_square(v * scale)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _exact_square(h)
    s = csum - hi
    frac2 += (csum - s) - hi
    csum = s
    frac1 -= lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return tiny * (h / scale)


@nb.njit(cache=True)
def remainder(x, y):
    """The IEEE 754 remainder x - n y, n the integer nearest x / y (ties to even), as
    ``math.remainder`` (exact, so any correct algorithm gives the same bits; this is
    CPython's, for finite x and y != 0)."""
    ax, ay = abs(x), abs(y)
    m = np.fmod(ax, ay)
    c = ay - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * np.fmod(0.5 * (ax - m), ay)
    return math.copysign(1.0, x) * r


SCALAR = SimpleNamespace(
    cos=math.cos,
    sin=math.sin,
    sqrt=math.sqrt,
    hypot=math.hypot,
    atan2=math.atan2,
    maximum=_maximum,
    minimum=_minimum,
    clip=_clip,
    where=_where,
    remainder=math.remainder,
)
"""Elementary functions for Python floats (``math``)."""

ARRAY = SimpleNamespace(
    cos=np.cos,
    sin=np.sin,
    sqrt=np.sqrt,
    hypot=np.hypot,
    atan2=np.arctan2,
    maximum=np.maximum,
    minimum=np.minimum,
    clip=np.clip,
    where=np.where,
)
"""Elementary functions for numpy arrays (elementwise, broadcasting)."""

_NUMBA = ModuleType("tracked_env.physics.kinematics.numba_scalars")
"""Elementary functions inside numba code: ``math``'s, CPython's hypot, the IEEE remainder
and numba builds of the scalar helpers (a module, which numba resolves at compile time)."""
for _name, _fn in (
    ("cos", math.cos),
    ("sin", math.sin),
    ("sqrt", math.sqrt),
    ("hypot", hypot),
    ("atan2", math.atan2),
    ("maximum", nb.njit(_maximum)),
    ("minimum", nb.njit(_minimum)),
    ("clip", nb.njit(_clip)),
    ("where", nb.njit(_where)),
    ("remainder", remainder),
):
    setattr(_NUMBA, _name, _fn)


def _geometry(xp, jit=None):
    """The segment geometry over the elementary functions of ``xp``, each function compiled
    by ``jit`` when given (the only copy of the formulas; see the module doc). A module, so
    that numba resolves its functions at compile time."""
    g = ModuleType(f"{__name__}.geometry")

    def turn_centre(x, y, heading, radius, s0, sigma):
        r2 = xp.sqrt(xp.maximum(radius * radius - s0 * s0, 0.0))
        c, s = xp.cos(heading), xp.sin(heading)
        return x + s0 * c - sigma * r2 * s, y + s0 * s + sigma * r2 * c

    def turn_angle(speed, radius, sigma, dt):
        return sigma * speed / radius * dt

    def rotate_about(px, py, ox, oy, angle):
        c, s = xp.cos(angle), xp.sin(angle)
        rx, ry = px - ox, py - oy
        return ox + c * rx - s * ry, oy + s * rx + c * ry

    def straight_end(x, y, heading, length):
        return x + length * xp.cos(heading), y + length * xp.sin(heading)

    def closest_on_straight(x, y, heading, length, gx, gy):
        c, s = xp.cos(heading), xp.sin(heading)
        t = xp.clip((gx - x) * c + (gy - y) * s, 0.0, length)
        return xp.hypot(gx - x - t * c, gy - y - t * s)

    def closest_on_arc(x, y, ex, ey, ox, oy, radius, sigma, angle, gx, gy):
        qx, qy = gx - ox, gy - oy
        rx, ry = x - ox, y - oy
        swept = sigma * (xp.atan2(qy, qx) - xp.atan2(ry, rx)) % math.tau
        ends = xp.minimum(xp.hypot(gx - x, gy - y), xp.hypot(gx - ex, gy - ey))
        return xp.where(swept <= abs(angle), abs(xp.hypot(qx, qy) - radius), ends)

    def segment(x, y, heading, speed, radius, s0, sigma, dt, gx, gy):
        # scalars only; flat results (x', y', heading', ox, oy, angle, closest)
        if radius == math.inf:
            length = speed * dt
            nx, ny = g.straight_end(x, y, heading, length)
            return (nx, ny, heading, x, y, 0.0, g.closest_on_straight(x, y, heading, length, gx, gy))
        ox, oy = g.turn_centre(x, y, heading, radius, s0, sigma)
        angle = g.turn_angle(speed, radius, sigma, dt)
        nx, ny = g.rotate_about(x, y, ox, oy, angle)
        closest = g.closest_on_arc(x, y, nx, ny, ox, oy, radius, sigma, angle, gx, gy)
        return nx, ny, xp.remainder(heading + angle, math.tau), ox, oy, angle, closest

    for fn in (
        turn_centre,
        turn_angle,
        rotate_about,
        straight_end,
        closest_on_straight,
        closest_on_arc,
        segment,
    ):
        setattr(g, fn.__name__, fn if jit is None else jit(fn))
    return g


_FORMS = {id(SCALAR): _geometry(SCALAR), id(ARRAY): _geometry(ARRAY)}
_SCALAR_G = _FORMS[id(SCALAR)]

COMPILED = _geometry(_NUMBA, nb.njit)
"""The geometry compiled by numba for scalars (``COMPILED.segment``, ``COMPILED.turn_centre``,
...), to call from numba code; the same bits as the ``SCALAR`` functions."""


def _forms(xp):
    forms = _FORMS.get(id(xp))
    if forms is None:  # another namespace with the same functions (e.g. a test's)
        forms = _FORMS[id(xp)] = _geometry(xp)
    return forms


def turn_centre(x, y, heading, radius, s0, sigma, xp=SCALAR):
    """Turn centre O (ox, oy) [m] of a steady turn on the CG radius ``radius`` [m] from the
    pose (x, y, heading): s0 [m] ahead of the CG along the hull and R'' = sqrt(R^2 - s0^2)
    (0 if |s0| >= R) to the inside of the turn (left for sigma = +1, right for -1)."""
    return _forms(xp).turn_centre(x, y, heading, radius, s0, sigma)


def turn_angle(speed, radius, sigma, dt):
    """Heading change [rad] of a turn at ``speed`` [m/s] on the CG radius ``radius`` [m]
    held for ``dt`` [s]: sigma V / R dt (positive to the left)."""
    return _SCALAR_G.turn_angle(speed, radius, sigma, dt)


def rotate_about(px, py, ox, oy, angle, xp=SCALAR):
    """The point (px, py) [m] rotated about (ox, oy) [m] by ``angle`` [rad] (counter-clockwise)."""
    return _forms(xp).rotate_about(px, py, ox, oy, angle)


def straight_end(x, y, heading, length, xp=SCALAR):
    """CG position (x, y) [m] after running ``length`` [m] straight along ``heading``."""
    return _forms(xp).straight_end(x, y, heading, length)


def closest_on_straight(x, y, heading, length, gx, gy, xp=SCALAR):
    """Least distance [m] from the point (gx, gy) to the straight CG path of ``length`` [m]
    from (x, y) along ``heading``."""
    return _forms(xp).closest_on_straight(x, y, heading, length, gx, gy)


def closest_on_arc(x, y, ex, ey, ox, oy, radius, sigma, angle, gx, gy, xp=SCALAR):
    """Least distance [m] from the point (gx, gy) to the arc the CG sweeps from (x, y) to
    (ex, ey) on its circle of radius ``radius`` [m] about O = (ox, oy), turning by ``angle``
    [rad] (sign sigma): ||OG| - R| where G's direction from O lies within the sweep, else
    the distance to the nearer end."""
    return _forms(xp).closest_on_arc(x, y, ex, ey, ox, oy, radius, sigma, angle, gx, gy)


def steady_segment(x, y, heading, speed, radius, s0, sigma, dt, gx, gy):
    """One steady segment from (x, y, heading) in Python floats: ``speed`` [m/s] for ``dt``
    [s] on the CG radius ``radius`` [m] (``math.inf``: straight) with turn-centre shift
    ``s0`` [m] and direction ``sigma``; (gx, gy) [m] is the point whose closest approach is
    wanted. Returns ``((x', y', heading'), (ox, oy), turn angle [rad], closest approach [m])``;
    the heading is wrapped to [-pi, pi], and a straight segment reports O = (x, y), angle 0.
    In numba code: ``COMPILED.segment``, which returns the seven numbers flat.
    """
    nx, ny, nh, ox, oy, angle, closest = _SCALAR_G.segment(
        x, y, heading, speed, radius, s0, sigma, dt, gx, gy
    )
    return (nx, ny, nh), (ox, oy), angle, closest
