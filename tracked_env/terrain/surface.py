"""The terrain world model: a heightfield and a soil map on one regular grid (SI units).

World frame: x, y horizontal [m], z up [m]; a heading psi [rad] is measured from +x,
counter-clockwise (as in ``tracked_env.physics.kinematics``). Node (row j, column i) of
every grid sits at ``(x0 + i * cell, y0 + j * cell)``: row 0 holds the smallest y. The map
covers the rectangle spanned by the node centres; every query outside it raises (check
:meth:`Terrain.inside` first).

- Heights: bilinear interpolation of ``heights_m``.
- Gradient: bilinear interpolation of the node gradients, central differences of
  ``heights_m`` inside and second-order one-sided differences at the edges
  (``numpy.gradient(..., edge_order=2)``). The gradient is thus continuous (the slope
  does not jump when the vehicle crosses a cell edge), exact on planes and quadratics, and
  differs from the derivative of the bilinear height by O(cell * |h''|).
- Inclination at a heading (docs/terrain.md, docs/model.md §9): tan(grade) = g.e,
  tan(side slope) = (g.n) / sqrt(1 + (g.e)^2), with g the gradient, e = (cos psi, sin psi)
  the heading and n = (-sin psi, cos psi) the vehicle's left.
- Soil: the palette index of the nearest node.

Every query samples the grids through one compiled function (``_sample``, numba: it runs
in every env sub-step and observation); arrays broadcast. The inclination's trigonometry
is ``inclination_from_gradient`` (``math`` for scalars, numpy for arrays).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np

from tracked_env.physics.kinematics import ARRAY, SCALAR
from tracked_env.physics.params import Soil, check_range

__all__ = ["Terrain", "Contact", "EgocentricGrid", "inclination_from_gradient", "MAX_CELL_SIZE_M"]

MAX_CELL_SIZE_M = 1e4
"""Largest accepted cell size [m]."""

_SCALARS = (int, float)  # numpy float64 is a float; other numpy scalars take the array path


def _inclination_formulas(xp):
    """The inclination's formulas over the elementary functions of ``xp`` (the only copy:
    ``inclination_from_gradient`` runs them over ``SCALAR`` or ``ARRAY``, ``under_compiled`` over
    ``math`` compiled by numba, which calls the same C library functions as ``math``)."""

    def inclination(gx, gy, heading):
        c, s = xp.cos(heading), xp.sin(heading)
        along = gx * c + gy * s  # g.e, dh per metre along the heading
        left = gy * c - gx * s  # g.n, dh per metre to the vehicle's left
        return xp.atan2(along, 1.0), xp.atan2(left, xp.sqrt(1.0 + along * along))

    return inclination


_INCLINATION = {id(SCALAR): _inclination_formulas(SCALAR), id(ARRAY): _inclination_formulas(ARRAY)}
_compiled_inclination = nb.njit(inline="always")(_inclination_formulas(math))


def inclination_from_gradient(gx, gy, heading, xp=SCALAR):
    """(grade theta [rad], side slope beta [rad]) of the surface with gradient (gx, gy) [-]
    for a vehicle heading ``heading`` [rad] (docs/model.md §9: theta > 0 nose uphill, beta > 0
    left side higher; pitch first, then roll). ``xp``: ``SCALAR`` for floats, ``ARRAY`` for
    arrays (``tracked_env.physics.kinematics``). Derivation: docs/terrain.md."""
    form = _INCLINATION.get(id(xp)) or _inclination_formulas(xp)
    return form(gx, gy, heading)


@nb.njit(cache=True, inline="always")
def _bilerp(h00, h10, h01, h11, tx, ty):
    """Bilinear blend of the four corners (h_ij at x offset i, y offset j) at fractions
    (tx, ty) in [0, 1] of the cell."""
    return (h00 * (1.0 - tx) + h10 * tx) * (1.0 - ty) + (h01 * (1.0 - tx) + h11 * tx) * ty


@nb.njit(cache=True, inline="always")
def _cell(soil_index, x0, y0, cell, x, y):
    """The cell of (x, y) [m]: its lower node (i, j), the fractions (tx, ty) in [0, 1] across
    it and the nearest node's palette index; index -1 when (x, y) lies off the map (the node
    centres' rectangle; NaN lies off it)."""
    ny, nx = soil_index.shape
    if not (x0 <= x <= x0 + (nx - 1) * cell and y0 <= y <= y0 + (ny - 1) * cell):
        return 0, 0, 0.0, 0.0, -1
    fx = min(max((x - x0) / cell, 0.0), nx - 1)
    fy = min(max((y - y0) / cell, 0.0), ny - 1)
    i, j = min(int(fx), nx - 2), min(int(fy), ny - 2)
    tx, ty = fx - i, fy - j
    return i, j, tx, ty, soil_index[j + (1 if ty >= 0.5 else 0), i + (1 if tx >= 0.5 else 0)]


@nb.njit(cache=True, inline="always")
def _blend(field, i, j, tx, ty):
    """``field`` (ny, nx) blended bilinearly in the cell at node (i, j), fractions (tx, ty)."""
    return _bilerp(field[j, i], field[j, i + 1], field[j + 1, i], field[j + 1, i + 1], tx, ty)


@nb.njit(cache=True, inline="always")  # inlined: no call (nor array reference counting) per point
def _sample(fields, soil_index, x0, y0, cell, x, y):
    """(height [m], dh/dx [-], dh/dy [-], palette index [-]) at (x, y) [m]: ``fields`` (3, ny, nx)
    holds the heights and the node gradients, each blended bilinearly in the cell; the soil
    is the nearest node's. Index -1 (and zeros) when (x, y) lies off the map (``_cell``)."""
    i, j, tx, ty, k = _cell(soil_index, x0, y0, cell, x, y)
    if k < 0:
        return 0.0, 0.0, 0.0, -1
    return (
        _blend(fields[0], i, j, tx, ty),
        _blend(fields[1], i, j, tx, ty),
        _blend(fields[2], i, j, tx, ty),
        k,
    )


@nb.njit(cache=True, nogil=True)
def under_compiled(fields, soil_index, x0, y0, cell, x, y, heading):
    """``_sample`` at (x, y) [m] with the inclination at ``heading`` [rad]: (height [m], grade
    [rad], side slope [rad], palette index [-]; -1 off the map). ``Terrain.under``'s, for
    numba callers (the grid arguments: ``Terrain.grid``)."""
    h, gx, gy, k = _sample(fields, soil_index, x0, y0, cell, x, y)
    grade, side = _compiled_inclination(gx, gy, heading)
    return h, grade, side, k


@nb.njit(cache=True, nogil=True)
def _sample_all(fields, soil_index, x0, y0, cell, xs, ys, values, index):
    """``_sample`` at every (xs[k], ys[k]) into values[:, k] (height, dh/dx, dh/dy) and index[k]."""
    for k in range(xs.size):
        values[0, k], values[1, k], values[2, k], index[k] = _sample(
            fields, soil_index, x0, y0, cell, xs[k], ys[k]
        )


@nb.njit(cache=True, nogil=True)
def _put(rel, soil, inside, a, b, height, index):
    """Point [a, b] of a view: its relative height [m] and palette index (off the map: 0 and
    -1), and whether it lies on the map."""
    rel[a, b] = height
    soil[a, b] = index
    inside[a, b] = index >= 0


@nb.njit(cache=True, nogil=True)
def _view(fields, soil_index, x0, y0, cell, x, y, heading, offsets, rel, soil, inside):
    """The egocentric grid around (x, y) [m] with heading ``heading`` [rad], (c, s) its cos
    and sin: point [a, b] at x + f c - l s, y + f s + l c (f = offsets[a] forward,
    l = offsets[b] left) into ``rel`` (height - the height at (x, y) [m], 0 off the map),
    ``soil`` (-1 off the map) and ``inside``. Returns the palette index at (x, y) (-1: off
    the map, and the grid is not written). Each point is ``_cell``'s and ``_blend``'s, with
    the same arithmetic, inlined: the map views sample thousands of points a step."""
    centre, _, _, k0 = _sample(fields, soil_index, x0, y0, cell, x, y)
    if k0 < 0:
        return k0
    c, s = math.cos(heading), math.sin(heading)
    heights = fields[0]
    ny, nx = soil_index.shape
    x_max, y_max = x0 + (nx - 1) * cell, y0 + (ny - 1) * cell
    for a in range(offsets.size):
        f = offsets[a]
        xa, ya = x + f * c, y + f * s
        for b in range(offsets.size):
            left = offsets[b]
            px, py = xa - left * s, ya + left * c
            if x0 <= px <= x_max and y0 <= py <= y_max:
                fx = min(max((px - x0) / cell, 0.0), nx - 1)
                fy = min(max((py - y0) / cell, 0.0), ny - 1)
                i, j = min(int(fx), nx - 2), min(int(fy), ny - 2)
                tx, ty = fx - i, fy - j
                _put(
                    rel,
                    soil,
                    inside,
                    a,
                    b,
                    _blend(heights, i, j, tx, ty) - centre,
                    soil_index[j + (1 if ty >= 0.5 else 0), i + (1 if tx >= 0.5 else 0)],
                )
            else:
                _put(rel, soil, inside, a, b, 0.0, -1)
    return k0


@nb.njit(cache=True, nogil=True)
def _window(fields, soil_index, x0, y0, cell, x, y, rel, soil, inside):
    """The map's nodes about the node nearest (x, y) [m], along the map's axes: window point
    [a, b] (G x G, G = rel's side, odd) is node (i + a - G // 2, j + b - G // 2), x along a
    and y along b, into ``rel`` (its height - the height at (x, y) [m], 0 off the map),
    ``soil`` (-1 off the map) and ``inside``. Returns the palette index at (x, y) (-1: off
    the map, and the window is not written). A copy of nodes, not a sampling: ``_view``'s
    grid with heading 0 at a node, when its offsets are multiples of the cell."""
    centre, _, _, k0 = _sample(fields, soil_index, x0, y0, cell, x, y)
    if k0 < 0:
        return k0
    heights = fields[0]
    ny, nx = soil_index.shape
    half = rel.shape[0] // 2
    i0 = int(math.floor((x - x0) / cell + 0.5)) - half
    j0 = int(math.floor((y - y0) / cell + 0.5)) - half
    for a in range(rel.shape[0]):
        i = i0 + a
        for b in range(rel.shape[1]):
            j = j0 + b
            if 0 <= i < nx and 0 <= j < ny:
                _put(rel, soil, inside, a, b, heights[j, i] - centre, soil_index[j, i])
            else:
                _put(rel, soil, inside, a, b, 0.0, -1)
    return k0


@nb.njit(cache=True, nogil=True)
def _node_gradient(h, cell, gx, gy):
    """``numpy.gradient(h, cell, edge_order=2)`` (h at least 3 x 3) into (gy along the rows,
    gx along the columns) [-], with numpy's arithmetic: central differences
    (f[k+1] - f[k-1]) / (2 cell) inside, (-1.5 f0 + 2 f1 - 0.5 f2) / cell at the first node and
    (0.5 f[-3] - 2 f[-2] + 1.5 f[-1]) / cell at the last, the coefficients divided first."""
    ny, nx = h.shape
    two = 2.0 * cell
    a0, b0, c0 = -1.5 / cell, 2.0 / cell, -0.5 / cell
    a1, b1, c1 = 0.5 / cell, -2.0 / cell, 1.5 / cell
    for j in range(ny):
        for i in range(nx):
            if i == 0:
                gx[j, i] = a0 * h[j, 0] + b0 * h[j, 1] + c0 * h[j, 2]
            elif i == nx - 1:
                gx[j, i] = a1 * h[j, nx - 3] + b1 * h[j, nx - 2] + c1 * h[j, nx - 1]
            else:
                gx[j, i] = (h[j, i + 1] - h[j, i - 1]) / two
            if j == 0:
                gy[j, i] = a0 * h[0, i] + b0 * h[1, i] + c0 * h[2, i]
            elif j == ny - 1:
                gy[j, i] = a1 * h[ny - 3, i] + b1 * h[ny - 2, i] + c1 * h[ny - 1, i]
            else:
                gy[j, i] = (h[j + 1, i] - h[j - 1, i]) / two


@nb.njit(cache=True, nogil=True)
def slope_magnitude(h, cell):
    """|grad h| [-] at every node of ``h`` (at least 3 x 3), ``cell`` [m] apart: the hypot of
    the node gradient (``_node_gradient``)."""
    gx, gy = np.empty(h.shape), np.empty(h.shape)
    _node_gradient(h, cell, gx, gy)
    out = np.empty(h.shape)
    for j in range(h.shape[0]):
        for i in range(h.shape[1]):
            out[j, i] = math.hypot(gx[j, i], gy[j, i])
    return out


class Contact(NamedTuple):
    """The terrain under the vehicle's CG (:meth:`Terrain.under`)."""

    height_m: float
    """Ground height [m]."""
    grade_rad: float
    """Grade theta at the heading [rad], > 0 nose uphill."""
    side_slope_rad: float
    """Side slope beta at the heading [rad], > 0 left side higher."""
    soil_index: int
    """Palette index of the soil [-]."""
    soil: Soil
    """The soil (name and parameters)."""


class EgocentricGrid(NamedTuple):
    """A vehicle-frame view of the terrain (:meth:`Terrain.egocentric_grid`).

    Element [a, b] lies ``forward_m[a]`` ahead of the CG and ``left_m[b]`` to its left.
    """

    forward_m: np.ndarray
    """Forward offsets of the rows [m], ascending, (n,)."""
    left_m: np.ndarray
    """Leftward offsets of the columns [m], ascending, (n,)."""
    relative_height_m: np.ndarray
    """Ground height minus the height under the CG [m], (n, n); 0 where outside."""
    soil_index: np.ndarray
    """Palette index of the nearest node [-], (n, n) int; -1 where outside."""
    inside: np.ndarray
    """True where the point lies on the map, (n, n) bool."""


def _check_grid(name, values, unit, dtype_kind, shape=None):
    arr = np.asarray(values)
    if arr.ndim != 2:
        raise ValueError(f"{name} [{unit}] must be a 2-D grid (ny, nx), got shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(
            f"{name} [{unit}] must have the shape of heights_m (ny, nx) = {shape}, got {arr.shape}"
        )
    if arr.dtype.kind not in dtype_kind:
        what = "integers" if dtype_kind == "iu" else "numbers"
        raise ValueError(f"{name} [{unit}] must hold {what}, got dtype {arr.dtype}")
    return arr


def _first_bad(mask) -> str:
    j, i = (int(v[0]) for v in np.nonzero(mask))
    return f"{int(mask.sum())} cell(s), the first at row {j}, column {i}"


@dataclass(frozen=True, eq=False)
class Terrain:
    """A heightfield and a soil map on one regular square grid.

    Attributes:
        heights_m: ground heights [m], (ny, nx) float64, ny, nx >= 2, finite; row j,
            column i at (x0 + i cell, y0 + j cell).
        soil_index: palette index of each node [-], (ny, nx) int, in [0, len(palette)).
        palette: the soils, a non-empty tuple of ``Soil``.
        cell_size_m: grid spacing [m], in (0, 1e4).
        origin_m: (x0, y0) [m], the centre of node [0, 0] (finite).

    The arrays are copied and made read-only. Every field is validated on construction
    (ValueError naming the field, its unit and the valid range).
    """

    heights_m: np.ndarray
    soil_index: np.ndarray
    palette: tuple
    cell_size_m: float = 1.0
    origin_m: tuple = (0.0, 0.0)
    _fields: np.ndarray = field(init=False, repr=False)  # (3, ny, nx): heights, dh/dx, dh/dy
    _extent: tuple = field(init=False, repr=False)  # extent_m, reckoned once

    def __post_init__(self) -> None:
        heights = _check_grid("heights_m", self.heights_m, "m", "iuf")
        if min(heights.shape) < 2:
            raise ValueError(f"heights_m [m] needs at least 2 x 2 nodes, got shape {heights.shape}")
        heights = heights.astype(np.float64)
        if not np.isfinite(heights).all():
            raise ValueError(
                f"heights_m [m] must be finite, got NaN or inf at {_first_bad(~np.isfinite(heights))}"
            )
        palette = tuple(self.palette) if isinstance(self.palette, (list, tuple)) else None
        if not palette or not all(isinstance(s, Soil) for s in palette):
            raise ValueError(f"palette must be a non-empty tuple of Soil, got {self.palette!r}")
        soil = _check_grid("soil_index", self.soil_index, "-", "iu", heights.shape).astype(np.int64)
        bad = (soil < 0) | (soil >= len(palette))
        if bad.any():
            raise ValueError(
                f"soil_index [-] must be in [0, {len(palette) - 1}] (the palette has "
                f"{len(palette)} entries), got {int(soil[bad][0])} at {_first_bad(bad)}"
            )
        cell = check_range("cell_size_m", self.cell_size_m, "m", 0.0, MAX_CELL_SIZE_M)
        origin = self.origin_m
        if (
            not isinstance(origin, (list, tuple, np.ndarray))
            or len(origin) != 2
            or not all(
                isinstance(v, (int, float, np.number)) and not isinstance(v, bool) and math.isfinite(v)
                for v in origin
            )
        ):
            raise ValueError(f"origin_m [m] must be a pair (x0, y0) of finite numbers, got {origin!r}")
        if min(heights.shape) > 2:
            fields = np.empty((3, *heights.shape))
            fields[0] = heights
            _node_gradient(heights, cell, fields[1], fields[2])
        else:
            gy, gx = np.gradient(heights, cell, edge_order=1)
            fields = np.stack((heights, gx, gy))
        for name, value in (("heights_m", fields[0]), ("soil_index", soil), ("_fields", fields)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "palette", palette)
        object.__setattr__(self, "cell_size_m", cell)
        object.__setattr__(self, "origin_m", (float(origin[0]), float(origin[1])))
        (ny, nx), (x0, y0) = heights.shape, self.origin_m
        object.__setattr__(self, "_extent", (x0, x0 + (nx - 1) * cell, y0, y0 + (ny - 1) * cell))

    # ---- geometry of the grid -------------------------------------------------------------
    @property
    def shape(self) -> tuple:
        """(ny, nx) [-]."""
        return self.heights_m.shape

    @property
    def extent_m(self) -> tuple:
        """(x_min, x_max, y_min, y_max) [m] of the map (the node centres' rectangle)."""
        return self._extent

    @property
    def grid(self) -> tuple:
        """(fields (3, ny, nx): heights [m], dh/dx and dh/dy [-] at the nodes; soil_index
        (ny, nx) [-]; x0, y0 [m]; cell [m]): the arguments of ``under_compiled``, read-only."""
        x0, y0 = self.origin_m
        return self._fields, self.soil_index, x0, y0, self.cell_size_m

    def inside(self, x, y):
        """True where (x, y) [m] lies on the map (bool, or a bool array for arrays)."""
        x_min, x_max, y_min, y_max = self._extent
        if isinstance(x, _SCALARS) and isinstance(y, _SCALARS):
            return x_min <= x <= x_max and y_min <= y <= y_max
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        return (x >= x_min) & (x <= x_max) & (y >= y_min) & (y <= y_max)

    def _outside_error(self, x, y) -> ValueError:
        x_min, x_max, y_min, y_max = self.extent_m
        return ValueError(
            f"point (x, y) = ({x!r}, {y!r}) [m] lies outside the map: x must be in "
            f"[{x_min:g}, {x_max:g}] and y in [{y_min:g}, {y_max:g}]"
        )

    def _sample(self, x, y):
        """Scalar (height, dh/dx, dh/dy, palette index) at (x, y) [m]; raises off the map."""
        x0, y0 = self.origin_m
        h, gx, gy, k = _sample(self._fields, self.soil_index, x0, y0, self.cell_size_m, float(x), float(y))
        if k < 0:
            raise self._outside_error(x, y)
        return h, gx, gy, k

    def _samples(self, x, y):
        """Array form of :meth:`_sample` over broadcast x, y: (values (3, *shape), index)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        xs, ys = np.ascontiguousarray(x.ravel()), np.ascontiguousarray(y.ravel())
        values, index = np.empty((3, xs.size)), np.empty(xs.size, dtype=np.int64)
        _sample_all(self._fields, self.soil_index, *self.origin_m, self.cell_size_m, xs, ys, values, index)
        if (index < 0).any():
            k = int(np.flatnonzero(index < 0)[0])
            raise self._outside_error(float(xs[k]), float(ys[k]))
        return values.reshape((3, *x.shape)), index.reshape(x.shape)

    def _query(self, x, y):
        """(height, dh/dx, dh/dy, index) as scalars for scalar x, y, else as arrays."""
        if isinstance(x, _SCALARS) and isinstance(y, _SCALARS):
            return self._sample(x, y)
        values, index = self._samples(x, y)
        return values[0], values[1], values[2], index

    # ---- queries --------------------------------------------------------------------------
    def height(self, x, y):
        """Ground height [m] at (x, y) [m], bilinear in the heights."""
        return self._query(x, y)[0]

    def gradient(self, x, y):
        """(dh/dx, dh/dy) [-] at (x, y) [m]: the node gradients interpolated bilinearly."""
        return self._query(x, y)[1:3]

    def inclination(self, x, y, heading):
        """(grade theta [rad], side slope beta [rad]) at (x, y) [m] for ``heading`` [rad]
        (docs/model.md §9 conventions; see :func:`inclination_from_gradient`)."""
        _, gx, gy, _ = self._query(x, y)
        if isinstance(gx, float) and isinstance(heading, _SCALARS):
            return inclination_from_gradient(gx, gy, heading)
        return inclination_from_gradient(gx, gy, np.asarray(heading, dtype=float), ARRAY)

    def soil_at(self, x, y):
        """Palette index [-] of the node nearest to (x, y) [m] (int, or an int array)."""
        return self._query(x, y)[3]

    def under(self, x: float, y: float, heading: float) -> Contact:
        """The terrain under a vehicle whose CG is at (x, y) [m], heading ``heading`` [rad]:
        height, grade and side slope (docs/model.md §9) and soil. Scalars only."""
        x0, y0 = self.origin_m
        h, grade, side, k = under_compiled(
            self._fields, self.soil_index, x0, y0, self.cell_size_m, float(x), float(y), float(heading)
        )
        if k < 0:
            raise self._outside_error(x, y)
        return Contact(h, grade, side, k, self.palette[k])

    def egocentric_grid(
        self, x: float, y: float, heading: float, radius_m: float, resolution_m: float
    ) -> EgocentricGrid:
        """The terrain around a vehicle at (x, y) [m] heading ``heading`` [rad], on a square
        vehicle-frame grid of offsets k * resolution_m, |k| <= floor(radius_m / resolution_m),
        forward and left (radius_m [m] in (0, 1e4), resolution_m [m] in (0, radius_m]).
        Heights are relative to the height under the CG, which must lie on the map; points
        off the map are flagged (``inside`` False, height 0, soil -1)."""
        radius = check_range("radius_m", radius_m, "m", 0.0, MAX_CELL_SIZE_M)
        res = check_range("resolution_m", resolution_m, "m", 0.0, radius, high_open=False)
        k = math.floor(radius / res * (1 + 1e-12))
        offsets = np.arange(-k, k + 1) * res
        n = offsets.size
        rel, soil, inside = np.empty((n, n)), np.empty((n, n), np.int64), np.empty((n, n), bool)
        self.egocentric_into(x, y, heading, offsets, rel, soil, inside)
        return EgocentricGrid(offsets, offsets.copy(), rel, soil, inside)

    def egocentric_into(
        self,
        x: float,
        y: float,
        heading: float,
        offsets: np.ndarray,
        rel: np.ndarray,
        soil: np.ndarray,
        inside: np.ndarray,
    ) -> None:
        """:meth:`egocentric_grid` at the forward and left ``offsets`` [m] (a float array,
        e.g. an earlier grid's ``forward_m``) into the caller's (n, n) arrays ``rel``
        (float64, relative heights [m]), ``soil`` (int64) and ``inside`` (bool): for a
        caller that views the same grid every step (the env). (x, y) must lie on the map."""
        x0, y0 = self.origin_m
        if (
            _view(
                self._fields,
                self.soil_index,
                x0,
                y0,
                self.cell_size_m,
                float(x),
                float(y),
                float(heading),
                offsets,
                rel,
                soil,
                inside,
            )
            < 0
        ):
            raise self._outside_error(x, y)
