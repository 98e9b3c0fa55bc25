"""Motion along one steady segment: straight running, or a steady turn about the turn centre O.

In a steady turn (docs/model.md §3-4) the vehicle rotates rigidly about the turn centre O
with yaw rate Omega = V / R. O lies s0 (the turn-centre shift, §3 eq 7) ahead of the CG along the
hull and R'' = sqrt(R^2 - s0^2) to the inside of the turn, so the CG runs on its circle of
radius R about O. ``sigma`` is +1 for a left (counter-clockwise) turn, -1 for a right one.
Poses are (x [m], y [m], heading [rad]) in the world frame, heading from +x,
counter-clockwise.

The one owner of this geometry, used by the env's step, the renderer (arcs) and the
oracle (one segment ahead of every candidate manoeuvre). Every function takes the
namespace of elementary functions it computes with: ``SCALAR`` (``math``, the default, for
Python floats: fast and what the env steps with) or ``ARRAY`` (``numpy``, for arrays that
broadcast). Either way the same arithmetic runs in the same order.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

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


SCALAR = SimpleNamespace(cos=math.cos, sin=math.sin, sqrt=math.sqrt, hypot=math.hypot,
                         atan2=math.atan2, maximum=_maximum, minimum=_minimum, clip=_clip,
                         where=_where)
"""Elementary functions for Python floats (``math``)."""

ARRAY = SimpleNamespace(cos=np.cos, sin=np.sin, sqrt=np.sqrt, hypot=np.hypot,
                        atan2=np.arctan2, maximum=np.maximum, minimum=np.minimum, clip=np.clip,
                        where=np.where)
"""Elementary functions for numpy arrays (elementwise, broadcasting)."""


def turn_centre(x, y, heading, radius, s0, sigma, xp=SCALAR):
    """Turn centre O (ox, oy) [m] of a steady turn on the CG radius ``radius`` [m] from the
    pose (x, y, heading): s0 [m] ahead of the CG along the hull and R'' = sqrt(R^2 - s0^2)
    (0 if |s0| >= R) to the inside of the turn (left for sigma = +1, right for -1)."""
    r2 = xp.sqrt(xp.maximum(radius * radius - s0 * s0, 0.0))
    c, s = xp.cos(heading), xp.sin(heading)
    return x + s0 * c - sigma * r2 * s, y + s0 * s + sigma * r2 * c


def turn_angle(speed, radius, sigma, dt):
    """Heading change [rad] of a turn at ``speed`` [m/s] on the CG radius ``radius`` [m]
    held for ``dt`` [s]: sigma V / R dt (positive to the left)."""
    return sigma * speed / radius * dt


def rotate_about(px, py, ox, oy, angle, xp=SCALAR):
    """The point (px, py) [m] rotated about (ox, oy) [m] by ``angle`` [rad] (counter-clockwise)."""
    c, s = xp.cos(angle), xp.sin(angle)
    rx, ry = px - ox, py - oy
    return ox + c * rx - s * ry, oy + s * rx + c * ry


def straight_end(x, y, heading, length, xp=SCALAR):
    """CG position (x, y) [m] after running ``length`` [m] straight along ``heading``."""
    return x + length * xp.cos(heading), y + length * xp.sin(heading)


def closest_on_straight(x, y, heading, length, gx, gy, xp=SCALAR):
    """Least distance [m] from the point (gx, gy) to the straight CG path of ``length`` [m]
    from (x, y) along ``heading``."""
    c, s = xp.cos(heading), xp.sin(heading)
    t = xp.clip((gx - x) * c + (gy - y) * s, 0.0, length)
    return xp.hypot(gx - x - t * c, gy - y - t * s)


def closest_on_arc(x, y, ex, ey, ox, oy, radius, sigma, angle, gx, gy, xp=SCALAR):
    """Least distance [m] from the point (gx, gy) to the arc the CG sweeps from (x, y) to
    (ex, ey) on its circle of radius ``radius`` [m] about O = (ox, oy), turning by ``angle``
    [rad] (sign sigma): ||OG| - R| where G's direction from O lies within the sweep, else
    the distance to the nearer end."""
    qx, qy = gx - ox, gy - oy
    rx, ry = x - ox, y - oy
    swept = sigma * (xp.atan2(qy, qx) - xp.atan2(ry, rx)) % math.tau
    ends = xp.minimum(xp.hypot(gx - x, gy - y), xp.hypot(gx - ex, gy - ey))
    return xp.where(swept <= abs(angle), abs(xp.hypot(qx, qy) - radius), ends)


def steady_segment(x, y, heading, speed, radius, s0, sigma, dt, gx, gy):
    """One steady segment from (x, y, heading) in Python floats: ``speed`` [m/s] for ``dt``
    [s] on the CG radius ``radius`` [m] (``math.inf``: straight) with turn-centre shift
    ``s0`` [m] and direction ``sigma``; (gx, gy) [m] is the point whose closest approach is
    wanted. Returns ``((x', y', heading'), (ox, oy), turn angle [rad], closest approach [m])``;
    the heading is wrapped to [-pi, pi], and a straight segment reports O = (x, y), angle 0.
    """
    if radius == math.inf:
        length = speed * dt
        nx, ny = straight_end(x, y, heading, length)
        return (nx, ny, heading), (x, y), 0.0, closest_on_straight(x, y, heading, length, gx, gy)
    ox, oy = turn_centre(x, y, heading, radius, s0, sigma)
    angle = turn_angle(speed, radius, sigma, dt)
    nx, ny = rotate_about(x, y, ox, oy, angle)
    closest = closest_on_arc(x, y, nx, ny, ox, oy, radius, sigma, angle, gx, gy)
    return (nx, ny, math.remainder(heading + angle, math.tau)), (ox, oy), angle, closest
