"""Cached go/no-go tables: the solver's verdict by soil and inclination bins, for fast look-ups.

A :class:`GoNoGoTable` holds, for one vehicle and one soil, ``tracked_env.solve_turns`` over
the grid grade bin x side-slope bin x speed x curvature (>= 0, 0 = straight) x longitudinal
acceleration: the reason code (0 traversable, k: ``REASONS[k - 1]``), the margin
1 - max utilisation [-] (-1 where not traversable) and the turn-centre shift s0 [m] (0 where
not traversable). A look-up takes the nearest bin on every axis (values beyond the grid take
the edge bin), or, in a *bracketing* table, on the grade, side-slope and speed axes the
worse of the two bin centres on either side of the value (the table then holds, at bin
k, the worst verdict over the centres k and k + 1 of those axes: a query between centres
is never judged better than either of them, where the nearest bin can be up to half a bin
optimistic; below the first centre a value counts with the first two, above the last with
the last); a right turn (curvature < 0) is the mirror image of a left turn on the
opposite side slope (docs/model.md §9: beta > 0 left side higher), so only left turns are
solved.

:class:`GoNoGoCache` builds the tables on first use and keeps them keyed by the vehicle,
the soil's parameters (its name excluded, so a renamed copy reuses the table) and the
grid, so they survive across episodes of the same palette; its :meth:`GoNoGoCache.judge`
is a ``judge`` for ``tracked_env.terrain.drive.drive_segment`` (the segment logic keeps one
owner), and :meth:`GoNoGoCache.margins` looks up arrays at once.

    cache = GoNoGoCache(vehicle, speeds=np.linspace(0.5, 4.5, 5),
                        curvatures=(0.0, 1 / 6, 1 / 3), accelerations=(-1.0, 0.0, 1.0))
    judge = cache.judge_with_margin(0.1)       # traversable only with margin >= 0.1
    seg = drive_segment(vehicle, terrain, pose, 2.5, 3.5, 1 / 6, 1.0,
                        straight_curvature=1e-4, judge=judge)
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import NamedTuple

import numpy as np

from tracked_env.physics.solver import REASONS, solve_turns

__all__ = [
    "GoNoGoTable",
    "GoNoGoCache",
    "CachedVerdict",
    "LOW_MARGIN",
    "DEFAULT_GRADE_BINS_RAD",
    "with_margin",
]

LOW_MARGIN = "low_margin"
"""The reason a judge with a required margin gives for a traversable verdict below it."""

DEFAULT_GRADE_BINS_RAD = np.radians(np.arange(-45.0, 45.0 + 1e-9, 3.0))
"""Default bin centres of both the grade and the side slope [rad]: -45 to 45 deg by 3 deg."""

_REASON = (None,) + REASONS


class CachedVerdict(NamedTuple):
    """A table look-up in the shape of ``drive_segment``'s judge verdicts."""

    traversable: bool
    reason: str | None
    turn_centre_shift_m: float | None
    """s0 [m]; None when not traversable."""
    margin: float | None
    """1 - max utilisation [-]; None when the solver's verdict is not traversable."""


def _soil_key(soil) -> tuple:
    return tuple(getattr(soil, f.name) for f in dataclasses.fields(soil) if f.name != "name")


def _nearest(axis: np.ndarray, value):
    """Index of the nearest bin centre of the evenly spaced ``axis`` (clipped to its ends)."""
    if axis.size == 1:
        return 0 if np.isscalar(value) else np.zeros(np.shape(value), np.intp)
    step = axis[1] - axis[0]
    if np.isscalar(value):
        k = int(round((value - axis[0]) / step))
        return 0 if k < 0 else axis.size - 1 if k >= axis.size else k
    return np.clip(np.rint((np.asarray(value) - axis[0]) / step), 0, axis.size - 1).astype(np.intp)


def _nearest_sorted(axis: np.ndarray, value):
    """Index of the nearest value of the sorted (not necessarily even) ``axis``."""
    if np.isscalar(value):
        k = int(np.searchsorted(axis, value))
        if k == 0:
            return 0
        if k == axis.size:
            return k - 1
        return k if axis[k] - value < value - axis[k - 1] else k - 1
    value = np.asarray(value, dtype=float)
    k = np.clip(np.searchsorted(axis, value), 1, axis.size - 1)
    return np.where(axis[k] - value < value - axis[k - 1], k, k - 1)


def _floor(axis: np.ndarray, value):
    """Index of the last bin centre of the sorted ``axis`` at or below ``value`` (clipped to
    its ends): the lower end of the bracket around ``value``."""
    if np.isscalar(value):
        k = int(np.searchsorted(axis, value, side="right")) - 1
        return 0 if k < 0 else axis.size - 1 if k >= axis.size else k
    return np.clip(np.searchsorted(axis, np.asarray(value, dtype=float), side="right") - 1, 0, axis.size - 1)


BRACKETED_AXES = (0, 1, 2)
"""The axes (grade, side slope, speed) a bracketing table takes the worse of two centres on:
the ones a query falls between (the planner's curvatures and accelerations are its moves')."""


def _worst_of_brackets(key: np.ndarray) -> np.ndarray:
    """``key`` with, at index k of each bracketed axis, the minimum over k and k + 1 (the last
    index keeps its own value)."""
    out = key.copy()
    for axis in BRACKETED_AXES:
        lower = [slice(None)] * out.ndim
        upper = [slice(None)] * out.ndim
        lower[axis], upper[axis] = slice(0, -1), slice(1, None)
        out[tuple(lower)] = np.minimum(out[tuple(lower)], out[tuple(upper)])
    return out


def _even_params(axis: np.ndarray):
    """(first value, 1 / step, last index) of an evenly spaced axis, (v, 0, 0) for one
    value, None if it is not evenly spaced."""
    if axis.size == 1:
        return float(axis[0]), 0.0, 0
    step = np.diff(axis)
    if np.ptp(step) > 1e-9 * abs(step[0]):
        return None
    return float(axis[0]), 1.0 / float(step.mean()), axis.size - 1


def _even(name, values, unit) -> np.ndarray:
    axis = np.asarray(values, dtype=float).ravel()
    if axis.size == 0 or not np.isfinite(axis).all():
        raise ValueError(f"{name} [{unit}] must be a non-empty array of finite values, got {values!r}")
    if axis.size > 1:
        step = np.diff(axis)
        if not (step > 0).all() or np.ptp(step) > 1e-9 * max(abs(step[0]), 1.0):
            raise ValueError(f"{name} [{unit}] must be evenly spaced and increasing, got {values!r}")
    return axis


def _sorted(name, values, unit, low=-math.inf) -> np.ndarray:
    axis = np.asarray(values, dtype=float).ravel()
    if axis.size == 0 or not np.isfinite(axis).all() or (axis < low).any():
        raise ValueError(
            f"{name} [{unit}] must be a non-empty array of finite values >= {low:g}, got {values!r}"
        )
    if axis.size > 1 and not (np.diff(axis) > 0).all():
        raise ValueError(f"{name} [{unit}] must be strictly increasing, got {values!r}")
    return axis


class GoNoGoTable:
    """The solver's verdicts of one vehicle on one soil over the bin grid (module doc).

    Attributes:
        grades, sides: bin centres [rad] (evenly spaced); speeds [m/s], curvatures [1/m]
            (>= 0, 0 straight) and accelerations [m/s^2]: increasing.
        code: reason codes, shape (grades, sides, speeds, curvatures, accelerations).
        margin: 1 - max utilisation [-], -1 where not traversable.
        s0: turn-centre shift [m], 0 where not traversable.
        bracket: a bracketing table (module doc): ``code`` and ``margin`` at bin k hold the
            worst verdict over the centres k and k + 1 of the grade, side-slope and speed
            axes (the largest failing reason code, else the smallest margin); ``s0`` is
            centre k's.
        build_s: wall time of the build [s].
    """

    def __init__(self, vehicle, soil, grades, sides, speeds, curvatures, accelerations, bracket=False):
        self.grades = _even("grades", grades, "rad")
        self.sides = _even("sides", sides, "rad")
        self.speeds = _sorted("speeds", speeds, "m/s", 0.0)
        self.curvatures = _sorted("curvatures", curvatures, "1/m", 0.0)
        self.accelerations = _sorted("accelerations", accelerations, "m/s^2")
        t0 = time.perf_counter()
        radii = np.where(
            self.curvatures > 0, 1.0 / np.where(self.curvatures > 0, self.curvatures, 1.0), np.inf
        )
        batch = solve_turns(
            vehicle,
            soil,
            self.speeds[None, None, :, None, None],
            radii[None, None, None, :, None],
            grade=self.grades[:, None, None, None, None],
            side_slope=self.sides[None, :, None, None, None],
            acceleration=self.accelerations[None, None, None, None, :],
        )
        self.code = np.zeros(batch.shape, np.int8)
        for k, reason in enumerate(REASONS, start=1):
            self.code[batch.reason == reason] = k
        ok = batch.traversable
        self.margin = np.where(ok, batch.margin.filled(-1.0), -1.0)
        self.s0 = np.where(ok, batch.turn_centre_shift_m.filled(0.0), 0.0)
        self.bracket = bool(bracket)
        if self.bracket:  # one key orders every verdict: margins >= 0, failures -1 - code
            key = _worst_of_brackets(np.where(self.code == 0, self.margin, -1.0 - self.code))
            self.code = np.where(key >= 0.0, 0, -1.0 - key).astype(np.int8)
            self.margin = np.where(key >= 0.0, key, -1.0)
        self.build_s = time.perf_counter() - t0
        # the scalar path: (first centre, 1 / step, last index) of every evenly spaced axis
        # (None: searchsorted), and flat Python lists of the tables
        axes = (self.grades, self.sides, self.speeds, self.curvatures, self.accelerations)
        self._even = tuple(_even_params(a) for a in axes)
        self._floors = tuple(self.bracket and k in BRACKETED_AXES for k in range(len(axes)))
        """Per axis: look up the bracket's lower end (else the nearest centre)."""
        self._strides = tuple(int(s) // self.margin.itemsize for s in self.margin.strides)
        self._flat = (self.code.ravel().tolist(), self.margin.ravel().tolist(), self.s0.ravel().tolist())

    def lookup(self, speed, curvature, grade, side_slope, acceleration):
        """(code, margin [-], s0 [m]) at the bins of a scalar query (SI units; the nearest,
        or the bracket's lower end on a bracketed axis), in Python numbers (the fast path of
        ``index``)."""
        if curvature < 0.0:
            curvature, side_slope = -curvature, -side_slope
        flat = 0
        for value, axis, even, stride, floor in zip(
            (grade, side_slope, speed, curvature, acceleration),
            (self.grades, self.sides, self.speeds, self.curvatures, self.accelerations),
            self._even,
            self._strides,
            self._floors,
        ):
            if even is None:
                k = _floor(axis, value) if floor else _nearest_sorted(axis, value)
            else:
                lo, inv, last = even
                k = int((value - lo) * inv + (0.0 if floor else 0.5)) if value >= lo else 0
                if k > last:
                    k = last
            flat += k * stride
        code, margin, s0 = self._flat
        return code[flat], margin[flat], s0[flat]

    def index(self, speed, curvature, grade, side_slope, acceleration):
        """Bin indices (scalars or broadcast arrays; the nearest, or the bracket's lower end
        on a bracketed axis) of a query in SI units; a right turn (curvature < 0) looks up
        the left turn on the side slope -side_slope."""
        if np.isscalar(curvature):
            side = -side_slope if curvature < 0 else side_slope
            kappa = abs(curvature)
        else:
            curvature = np.asarray(curvature, dtype=float)
            side = np.where(curvature < 0, -np.asarray(side_slope), side_slope)
            kappa = np.abs(curvature)
        if self.bracket:
            bins = (_floor(self.grades, grade), _floor(self.sides, side), _floor(self.speeds, speed))
        else:
            bins = (
                _nearest(self.grades, grade),
                _nearest(self.sides, side),
                _nearest_sorted(self.speeds, speed),
            )
        return (
            *bins,
            _nearest_sorted(self.curvatures, kappa),
            _nearest_sorted(self.accelerations, acceleration),
        )


def with_margin(judge, required: float):
    """``judge`` (a ``drive_segment`` judge: a table's, or ``drive.SolverJudge``) failing, in
    addition, a traversable verdict whose margin is below ``required`` [-] (reason
    ``LOW_MARGIN``); keyword arguments (``mu_guess``) pass through."""

    def judged(soil, soil_index, speed, curvature, grade, side_slope, acceleration, **kwargs):
        verdict = judge(soil, soil_index, speed, curvature, grade, side_slope, acceleration, **kwargs)
        if verdict.traversable and verdict.margin < required:
            return CachedVerdict(False, LOW_MARGIN, None, verdict.margin)
        return verdict

    return judged


MAX_STACKS = 64
"""Stacked margin tables (one per palette) a ``GoNoGoCache`` keeps (then it starts afresh)."""


class GoNoGoCache:
    """Tables by soil for one vehicle and one bin grid (module doc).

    Args:
        vehicle: the ``Vehicle``.
        speeds [m/s], curvatures [1/m] (>= 0; include 0 for straight running),
            accelerations [m/s^2]: the manoeuvre axes (sorted increasing).
        grades, sides: evenly spaced bin centres [rad]; default ``DEFAULT_GRADE_BINS_RAD``.
        bracket: bracketing tables (module doc) instead of nearest-bin ones.
    """

    _tables: dict = {}
    """Built tables shared by every cache of the process: (vehicle, soil parameters, axes)."""
    _stacks: dict = {}
    """Stacked margin arrays shared by every cache of the process: by the tables' ids."""

    def __init__(
        self,
        vehicle,
        speeds,
        curvatures,
        accelerations,
        grades=DEFAULT_GRADE_BINS_RAD,
        sides=DEFAULT_GRADE_BINS_RAD,
        bracket=False,
    ):
        self.vehicle = vehicle
        self.axes = tuple(
            np.asarray(a, dtype=float) for a in (grades, sides, speeds, curvatures, accelerations)
        )
        self.bracket = bool(bracket)
        self._axes_key = (tuple(tuple(a.tolist()) for a in self.axes), self.bracket)
        self._by_soil = {}

    @property
    def shape(self) -> tuple:
        """Bins per axis: (grades, sides, speeds, curvatures, accelerations)."""
        return tuple(a.size for a in self.axes)

    def built(self) -> tuple:
        """Every table of this vehicle and grid built in the process (any cache's)."""
        return tuple(
            t
            for (vehicle, _, axes), t in self._tables.items()
            if vehicle == self.vehicle and axes == self._axes_key
        )

    def table(self, soil) -> GoNoGoTable:
        """The table of ``soil`` (built with ``solve_turns`` on first use)."""
        found = self._by_soil.get(soil)
        if found is not None:
            return found
        key = (self.vehicle, _soil_key(soil), self._axes_key)
        found = self._tables.get(key)
        if found is None:
            found = self._tables[key] = GoNoGoTable(self.vehicle, soil, *self.axes, bracket=self.bracket)
        self._by_soil[soil] = found
        return found

    def tables(self, palette) -> tuple:
        """The tables of every soil of ``palette`` (a sequence of ``Soil``), in order."""
        return tuple(self.table(soil) for soil in palette)

    def lookup(self, soil, speed, curvature, grade, side_slope, acceleration):
        """(code, margin [-], s0 [m]) at the nearest bins of a scalar query (SI units);
        s0 carries the sign of a left turn's shift (it does not change sign for a right turn)."""
        return self.table(soil).lookup(speed, curvature, grade, side_slope, acceleration)

    def judge(self, soil, soil_index, speed, curvature, grade, side_slope, acceleration):
        """``drive_segment``'s judge: the cached verdict at the nearest bins."""
        code, margin, s0 = self.lookup(soil, speed, curvature, grade, side_slope, acceleration)
        if code:
            return CachedVerdict(False, _REASON[code], None, None)
        return CachedVerdict(True, None, s0, margin)

    def judge_with_margin(self, required: float):
        """A judge that also fails a traversable verdict whose margin is below ``required``
        [-] (reason ``LOW_MARGIN``): the planner's safety margin on every sub-step."""
        return with_margin(self.judge, required)

    def margins(self, palette, soil_index, speed, curvature, grade, side_slope, acceleration):
        """Margins [-] (-1 where not traversable) of broadcast array queries on the soils
        ``palette[soil_index]``."""
        tables = self.tables(palette)
        soil_index, speed, curvature, grade, side_slope, acceleration = np.broadcast_arrays(
            soil_index, speed, curvature, grade, side_slope, acceleration
        )
        # every table of the cache has its axes, so one lookup serves all soils
        bins = tables[0].index(speed, curvature, grade, side_slope, acceleration)
        return self._margin_stack(tables)[(soil_index, *bins)]

    def _margin_stack(self, tables) -> np.ndarray:
        """The ``margin`` arrays of ``tables`` stacked (len(tables), *shape), kept per tuple
        of tables (at most ``MAX_STACKS`` in the process)."""
        key = tuple(id(t) for t in tables)
        entry = self._stacks.get(key)
        if entry is None or any(a is not b for a, b in zip(entry[0], tables)):
            if len(self._stacks) >= MAX_STACKS:
                self._stacks.clear()
            entry = self._stacks[key] = (tables, np.stack([t.margin for t in tables]))
        return entry[1]
