"""One commanded manoeuvre driven over a terrain: the segment model shared by the terrain
env's step and the planner (layer 1: numpy and the physics only, never Gymnasium).

A segment holds a steady manoeuvre (signed curvature kappa [1/m], left positive) for
``dt_s`` [s] while the speed ramps linearly from ``speed_from`` to ``speed_to`` [m/s]:
a_x = (speed_to - speed_from) / dt_s on every sub-step (docs/model.md §9). It is cut into
``substep_count`` equal sub-steps in time, each at most ``max_step_m`` of path and
``max_turn_rad`` of heading (``substep_count``). Each sub-step is judged at its start pose on the soil, the
grade and the side slope under the vehicle at its heading (``Terrain.under``), at its mean
speed and a_x, then moved as a steady segment at that mean speed
(``tracked_env.physics.kinematics.steady_segment``: with a linear ramp the path length of
the sub-step is exactly its mean speed times its duration). The first failing sub-step
ends the segment at its start; a sub-step whose end leaves the terrain's extent ends the
segment at its start too, flagged ``left_map`` (not a solver reason).

    seg = drive_segment(vehicle, terrain, (10.0, 60.0, 0.0), 2.0, 3.0, 0.05, 1.0,
                        straight_curvature=1e-4 / 3.0, goal=(110.0, 60.0))
    seg.failed, seg.reason, seg.final_pose, seg.verdict
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np

from tracked_env.physics import kernel as K
from tracked_env.physics.kinematics import COMPILED, hypot
from tracked_env.physics.params import Soil, Vehicle
from tracked_env.physics.solver import (
    DEFAULT_QUADRATURE,
    MAX_SPEED_M_S,
    REASONS,
    plain_arguments,
    solve_turn,
    turn_result,
)
from tracked_env.terrain.surface import under_compiled

MAX_STEP_M = 1.0
"""Default cap on the CG path length of one sub-step [m]."""

MAX_TURN_RAD = math.radians(10.0)
"""Default cap on the heading change of one sub-step [rad]."""


class SubStep(NamedTuple):
    """One judged sub-step of a segment (SI units; an immutable record)."""

    pose: tuple
    """(x [m], y [m], heading [rad]) at the sub-step's start."""
    speed_m_s: float
    """Mean speed over the sub-step [m/s] (the speed it is judged and moved at)."""
    acceleration_m_s2: float
    """a_x [m/s^2] along the heading (> 0 speeding up)."""
    grade_rad: float
    """Grade under the vehicle at its heading [rad] (> 0 nose uphill)."""
    side_slope_rad: float
    """Side slope under the vehicle [rad] (> 0 left side higher)."""
    soil_index: int
    """Palette index of the soil under the CG [-]."""
    verdict: object
    """What the judge returned (a ``TurnResult`` for the default judge)."""
    duration_s: float
    """Duration of the sub-step [s]."""
    centre: tuple
    """Turn centre O (x, y) [m] of the sub-step's motion (its start point when straight or
    when the sub-step failed)."""
    angle_rad: float
    """Heading change over the sub-step [rad] (0 when straight or failed)."""


class Segment(NamedTuple):
    """A driven segment: its sub-steps and where it ended (SI units; an immutable record)."""

    substeps: tuple
    """``SubStep`` records, up to and including the first failing one."""
    failed: bool
    """A sub-step's verdict was not traversable."""
    reason: str | None
    """The first failing sub-step's reason (None if none failed)."""
    final_pose: tuple
    """(x, y, heading) [m, rad] where the vehicle stops: the end of the segment, or the
    start of the failing (or map-leaving) sub-step."""
    final_speed_m_s: float
    """Speed there [m/s]: ``speed_to``, or the speed at that sub-step's start."""
    closest_m: float | None
    """Closest approach of the CG to ``goal`` [m] over the traversed sub-steps (the start
    pose included; None without a goal)."""
    left_map: bool = False
    """A sub-step's end left the terrain's extent (the env truncates: "left_arena")."""

    @property
    def verdict(self):
        """The verdict of the last judged sub-step."""
        return self.substeps[-1].verdict


# columns of a ``SubStepTable``'s ``table``: a sub-step's start pose (x, y [m], heading
# [rad]), mean speed [m/s], grade and side slope [rad], palette index [-], turn centre (x, y)
# [m] and heading change [rad] (``SubStep``'s fields)
T_X, T_Y, T_PSI, T_SPEED, T_GRADE, T_SIDE, T_SOIL, T_OX, T_OY, T_ANGLE = range(10)
N_TABLE = 10

# how ``_drive_solver``'s loop ended
DRIVEN, FAILED, LEFT_MAP, OFF_MAP, UNCHECKED = range(5)


class SubStepTable(Sequence):
    """The sub-steps of a segment judged by a ``SolverJudge``, as the compiled loop wrote
    them: ``rows`` (n, ``kernel.N_OUT``), each sub-step's kernel output row, and ``table``
    (n, ``N_TABLE``), the rest of its ``SubStep``. A sequence of ``SubStep`` records, each
    made (its verdict a ``TurnResult``) when first read; a caller that needs only numbers
    (the env's cost and energy) reads the rows."""

    __slots__ = ("rows", "table", "acceleration_m_s2", "duration_s", "_turn", "_made")

    def __init__(self, rows, table, acceleration_m_s2, duration_s, radius, turn):
        self.rows, self.table = rows, table
        self.acceleration_m_s2 = acceleration_m_s2  # a_x of every sub-step [m/s^2]
        self.duration_s = duration_s  # duration of every sub-step [s]
        self._turn = (radius, turn)
        self._made = None  # the SubStep records made so far (a list, once one is read)

    def __len__(self) -> int:
        return len(self.table)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return tuple(self[i] for i in range(*k.indices(len(self))))
        if self._made is None:
            self._made = [None] * len(self.table)
        made = self._made[k]
        if made is None:
            accel, h, (radius, turn) = self.acceleration_m_s2, self.duration_s, self._turn
            x, y, psi, speed, grade, side, soil, ox, oy, angle = self.table[k].tolist()
            made = self._made[k] = SubStep(
                (x, y, psi),
                speed,
                accel,
                grade,
                side,
                int(soil),
                turn_result(self.rows[k], speed, radius, turn, grade, side, accel),
                h,
                (ox, oy),
                angle,
            )
        return made

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and tuple(self) == tuple(other)

    def __repr__(self) -> str:
        return repr(tuple(self))


def _check_positive(name, value, unit):
    if value.__class__ is float and 0.0 < value < math.inf:  # the common case, first
        return value
    value = float(value)
    if not (value > 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} [{unit}] must be finite and > 0, got {value!r}")
    return value


def substep_count(
    speed_from, speed_to, curvature, dt_s, max_step_m=MAX_STEP_M, max_turn_rad=MAX_TURN_RAD
) -> int:
    """Number of equal-time sub-steps of a segment ramping from ``speed_from`` to
    ``speed_to`` [m/s] over ``dt_s`` [s] at ``curvature`` [1/m] (0: straight): the fewest,
    at least 1, for which a sub-step at the faster of the two speeds runs at most
    ``max_step_m`` [m] of path and turns at most ``max_turn_rad`` [rad] of heading (so
    every sub-step of the ramp obeys both caps)."""
    max_step_m = _check_positive("max_step_m", max_step_m, "m")
    max_turn_rad = _check_positive("max_turn_rad", max_turn_rad, "rad")
    reach = max(speed_from, speed_to) * dt_s
    if not (reach >= 0.0 and math.isfinite(reach)):
        raise ValueError(
            f"the segment's reach max(speed_from, speed_to) * dt_s [m] must be finite and >= 0, got {reach!r}"
        )
    return count_substeps(reach, curvature, max_step_m, max_turn_rad)


@nb.njit(cache=True)
def count_substeps(reach, curvature, max_step_m, max_turn_rad):
    """``substep_count``'s arithmetic for a reach [m] (the faster speed times dt_s), without
    its checks (numba callers: the compiled env step)."""
    by_length = math.ceil(reach / max_step_m - 1e-9)
    by_turn = math.ceil(abs(curvature) * reach / max_turn_rad - 1e-9)
    return max(1, by_length, by_turn)


@nb.njit(cache=True)
def _move(x, y, psi, speed, radius, s0, sigma, h, gx, gy):
    """A sub-step's motion: ``tracked_env.physics.kinematics.steady_segment``'s, flat (x', y',
    heading', ox, oy, angle, closest), through ``COMPILED.segment`` (the same bits, about a
    quarter of the time from Python); a cached entry point, so that no process compiles it."""
    return COMPILED.segment(x, y, psi, speed, radius, s0, sigma, h, gx, gy)


MAX_PACKED = 256
"""Packed kernel parameter vectors a ``SolverJudge`` keeps (then it starts afresh)."""


@dataclass(frozen=True)
class SolverJudge:
    """The judge of ``drive_segment`` when none is given: ``tracked_env.solve_turn`` of
    ``vehicle`` on the sub-step's soil, grade, side slope and a_x (curvature 0: straight
    running, else the radius 1 / |curvature| turning left for curvature > 0). A frozen
    dataclass rather than a closure, so that an env holding one pickles.

    The same ``TurnResult`` as ``solve_turn``'s, for less: the kernel's parameters are packed
    once per soil (object) and turn, the kernel (``kernel.solve_into``, the default
    quadrature and lateral model) writes into one reused row, and ``solver.turn_result``
    makes the verdict of it. Arguments ``solver.plain_arguments`` does not pass (and a vehicle
    or soil of the wrong type) go to ``solve_turn`` itself, for its conversions and errors."""

    vehicle: object
    _packed: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """(id(soil), turn) -> (soil, its packed parameters)."""
    _out: np.ndarray = field(default_factory=lambda: np.empty(K.N_OUT), init=False, repr=False, compare=False)
    _stacks: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """id(palette) -> (palette, its packed parameters (len(palette), 2, N_PARAM))."""

    def __call__(self, soil, soil_index, speed, curvature, grade, side_slope, acceleration, mu_guess=None):
        """``mu_guess``: None, or a warm start of the mu_t fixed point (``solve_turn``)."""
        if curvature == 0.0:
            radius, turn, mu_guess = math.inf, "left", None  # straight running: no fixed point
        else:
            radius, turn = 1.0 / abs(curvature), "left" if curvature > 0.0 else "right"
        params = self._params(soil, turn)
        if params is None or not plain_arguments(speed, grade, side_slope, acceleration, mu_guess):
            return solve_turn(
                self.vehicle,
                soil,
                speed,
                radius,
                turn=turn,
                grade=grade,
                side_slope=side_slope,
                acceleration=acceleration,
                mu_guess=mu_guess,
            )  # its checks and errors
        q = DEFAULT_QUADRATURE
        yn, yw, xn, xw = q.nodes()
        K.solve_into(
            params,
            speed,
            radius,
            grade,
            side_slope,
            acceleration,
            K.GENERAL,
            0.0,
            yn,
            yw,
            xn,
            xw,
            q.tol,
            math.nan if mu_guess is None else mu_guess,
            self._out,
        )
        return turn_result(self._out, speed, radius, turn, grade, side_slope, acceleration)

    def _params(self, soil, turn):
        """The packed kernel parameters of ``soil`` and ``turn`` (None: not a Vehicle and a
        Soil, for ``solve_turn`` to refuse)."""
        entry = self._packed.get((id(soil), turn))
        if entry is None or entry[0] is not soil:
            if not (isinstance(self.vehicle, Vehicle) and isinstance(soil, Soil)):
                return None
            if len(self._packed) >= MAX_PACKED:
                self._packed.clear()
            entry = self._packed[(id(soil), turn)] = (soil, K.pack(self.vehicle, soil, turn))
        return entry[1]

    def palette_params(self, palette):
        """The packed kernel parameters of every soil of ``palette`` (a terrain's tuple of
        ``Soil``), left and right turn: (len(palette), 2, ``kernel.N_PARAM``), for
        ``_drive_solver``; None when the vehicle is not a ``Vehicle``."""
        entry = self._stacks.get(id(palette))
        if entry is None or entry[0] is not palette:
            if not isinstance(self.vehicle, Vehicle):
                return None
            if len(self._stacks) >= MAX_PACKED:
                self._stacks.clear()
            stack = np.array([[self._params(soil, turn) for turn in ("left", "right")] for soil in palette])
            entry = self._stacks[id(palette)] = (palette, stack)
        return entry[1]


@nb.njit(cache=True)
def _drive_loop(
    fields,
    soil_index,
    x0,
    y0,
    cell,
    params,
    x,
    y,
    psi,
    speed_from,
    accel,
    n,
    h,
    radius,
    sigma,
    turn,
    gx,
    gy,
    warm,
    guess,
    yn,
    yw,
    xn,
    xw,
    tol,
    rows,
    table,
):
    """``drive_segment``'s sub-step loop with ``SolverJudge``'s verdicts, compiled: the same
    arithmetic in the same order, so the same bits. ``params``: ``palette_params``;
    ``turn``: 0 left (and straight), 1 right; ``warm``: warm-start each sub-step's fixed
    point from the last mu_t (``guess`` first; NaN or <= 0: cold). Writes sub-step k's
    kernel row into rows[k] and the rest of its ``SubStep`` into table[k] (``T_*``).
    Returns (how it ended: ``DRIVEN``, ``FAILED``, ``LEFT_MAP``, ``OFF_MAP`` (the start of
    sub-step k lies off the map) or ``UNCHECKED`` (sub-step k's speed or inclination is
    outside ``solve_turn``'s ranges: its error is for the Python loop to raise), the
    sub-steps judged, the final pose x, y [m], heading [rad], the closest approach to
    (gx, gy) [m])."""
    ny, nx = soil_index.shape
    x_max, y_max = x0 + (nx - 1) * cell, y0 + (ny - 1) * cell
    closest = hypot(gx - x, gy - y)
    half_pi = 0.5 * math.pi
    straight = math.isinf(radius)
    for k in range(n):
        speed = speed_from + accel * (k + 0.5) * h
        _, grade, side, index = under_compiled(fields, soil_index, x0, y0, cell, x, y, psi)
        row = table[k]
        row[T_X], row[T_Y], row[T_PSI], row[T_SPEED] = x, y, psi, speed
        row[T_GRADE], row[T_SIDE], row[T_SOIL] = grade, side, index
        if index < 0:
            return OFF_MAP, k, x, y, psi, closest
        if not (0.0 < speed <= MAX_SPEED_M_S and -half_pi < grade < half_pi and -half_pi < side < half_pi):
            return UNCHECKED, k, x, y, psi, closest
        mu = guess if warm and not straight and guess > 0.0 else math.nan
        out = rows[k]
        K.solve_into(
            params[index, turn],
            speed,
            radius,
            grade,
            side,
            accel,
            K.GENERAL,
            0.0,
            yn,
            yw,
            xn,
            xw,
            tol,
            mu,
            out,
        )
        if warm and out[K.O_MU_T] == out[K.O_MU_T] and out[K.O_MU_T] != 0.0:
            guess = out[K.O_MU_T]
        if out[K.O_REASON] != K.TRAVERSABLE:
            row[T_OX], row[T_OY], row[T_ANGLE] = x, y, 0.0
            return FAILED, k + 1, x, y, psi, closest
        nx_, ny_, npsi, ox, oy, angle, near = COMPILED.segment(
            x, y, psi, speed, radius, out[K.O_S0], sigma, h, gx, gy
        )
        row[T_OX], row[T_OY], row[T_ANGLE] = ox, oy, angle
        if near < closest:
            closest = near
        if not (x0 <= nx_ <= x_max and y0 <= ny_ <= y_max):
            return LEFT_MAP, k + 1, x, y, psi, closest
        x, y, psi = nx_, ny_, npsi
    return DRIVEN, n, x, y, psi, closest


def _drive_solver(
    judge,
    terrain,
    x,
    y,
    psi,
    speed_from,
    speed_to,
    accel,
    n,
    h,
    curvature,
    radius,
    sigma,
    gx,
    gy,
    has_goal,
    warm,
    guess,
):
    """``drive_segment`` for a ``SolverJudge``, through ``_drive_loop``: the ``Segment``
    (its sub-steps a ``SubStepTable``), or None for the Python loop (a vehicle that is not
    a ``Vehicle``; a speed or inclination that ``solve_turn`` must refuse)."""
    params = judge.palette_params(terrain.palette)
    if params is None:
        return None
    q = DEFAULT_QUADRATURE
    rows, table = np.empty((n, K.N_OUT)), np.empty((n, N_TABLE))
    status, count, fx, fy, fpsi, closest = _drive_loop(
        *terrain.grid,
        params,
        x,
        y,
        psi,
        speed_from,
        accel,
        n,
        h,
        radius,
        sigma,
        0 if curvature >= 0.0 else 1,
        gx,
        gy,
        warm,
        guess,
        *q.nodes(),
        q.tol,
        rows,
        table,
    )
    if status == OFF_MAP:
        raise terrain._outside_error(fx, fy)
    if status == UNCHECKED:
        return None
    return loop_segment(
        status,
        rows[:count],
        table[:count],
        accel,
        h,
        curvature,
        speed_from,
        speed_to,
        (fx, fy, fpsi),
        closest if has_goal else None,
    )


def loop_segment(
    status, rows, table, accel, h, curvature, speed_from, speed_to, final_pose, closest
) -> Segment:
    """The ``Segment`` of a ``_drive_loop`` that ended ``DRIVEN``, ``FAILED`` or ``LEFT_MAP``
    with the kernel ``rows`` and ``table`` of the sub-steps it judged (a_x ``accel``
    [m/s^2], sub-steps of ``h`` [s], ``curvature`` [1/m] as driven, 0: straight), at
    ``final_pose`` (x, y [m], heading [rad]), ``closest`` [m] (None: no goal)."""
    radius = math.inf if curvature == 0.0 else 1.0 / abs(curvature)
    subs = SubStepTable(rows, table, accel, h, radius, "left" if curvature >= 0.0 else "right")
    if status == DRIVEN:
        return Segment(subs, False, None, final_pose, speed_to, closest)
    k = len(table) - 1  # the failing (or map-leaving) sub-step
    failed = status == FAILED
    return Segment(
        subs,
        failed,
        REASONS[int(rows[k, K.O_REASON]) - 1] if failed else None,
        final_pose,
        speed_from + accel * k * h,
        closest,
        left_map=not failed,
    )


def drive_segment(
    vehicle,
    terrain,
    pose,
    speed_from,
    speed_to,
    curvature,
    dt_s,
    *,
    straight_curvature,
    judge=None,
    goal=None,
    max_step_m=MAX_STEP_M,
    max_turn_rad=MAX_TURN_RAD,
    mu_guess=None,
) -> Segment:
    """Drive one segment over ``terrain`` from ``pose`` (x [m], y [m], heading [rad]).

    Args:
        vehicle: the ``Vehicle`` (used by the default judge).
        terrain: a ``tracked_env.terrain.Terrain``; ``pose`` must lie on it.
        speed_from, speed_to: speed [m/s] at the start and the end (linear ramp, both > 0).
        curvature: signed curvature [1/m] (left positive); |curvature| <=
            ``straight_curvature`` [1/m] is driven straight (and judged with curvature 0).
        dt_s: duration [s], > 0.
        judge: ``judge(soil, soil_index, speed, curvature, grade, side_slope, acceleration)``
            returning a verdict with ``.traversable``, ``.reason``, ``.turn_centre_shift_m``
            (None when failed) and ``.margin``; None: ``SolverJudge(vehicle)``.
        goal: (x, y) [m] whose closest approach is wanted, or None.
        max_step_m, max_turn_rad: the sub-step caps (``substep_count``).
        mu_guess: None: the judge is called with the seven arguments above (a cached table
            needs no more). A number [-] (NaN: none): warm start; the judge (such as
            ``SolverJudge``) is also passed ``mu_guess=``: this value (None for NaN) on the
            first sub-step, then the mu_t of the sub-step before (all of a segment's
            sub-steps share its curvature). The verdicts are the cold start's to the fixed
            point's tolerance (``solve_turn``).
    """
    dt_s = _check_positive("dt_s", dt_s, "s")
    speed_from = _check_positive("speed_from", speed_from, "m/s")
    speed_to = _check_positive("speed_to", speed_to, "m/s")
    curvature = float(curvature)
    if not math.isfinite(curvature):
        raise ValueError(f"curvature [1/m] must be finite, got {curvature!r}")
    if abs(curvature) <= straight_curvature:
        curvature = 0.0
    if judge is None:
        judge = SolverJudge(vehicle)
    n = substep_count(speed_from, speed_to, curvature, dt_s, max_step_m, max_turn_rad)
    h = dt_s / n
    accel = (speed_to - speed_from) / dt_s
    radius = math.inf if curvature == 0.0 else 1.0 / abs(curvature)
    sigma = 1.0 if curvature > 0.0 else -1.0
    x, y, psi = pose
    x, y, psi = float(x), float(y), float(psi)
    gx, gy = (0.0, 0.0) if goal is None else (float(goal[0]), float(goal[1]))
    warm = mu_guess is not None
    guess = float(mu_guess) if warm else math.nan
    if judge.__class__ is SolverJudge and math.isfinite(accel):
        seg = _drive_solver(
            judge,
            terrain,
            x,
            y,
            psi,
            speed_from,
            speed_to,
            accel,
            n,
            h,
            curvature,
            radius,
            sigma,
            gx,
            gy,
            goal is not None,
            warm,
            guess,
        )
        if seg is not None:
            return seg
    closest = None if goal is None else math.hypot(gx - x, gy - y)
    subs = []
    for k in range(n):
        speed = speed_from + accel * (k + 0.5) * h
        _, grade, side, soil_index, soil = terrain.under(x, y, psi)
        if warm:
            verdict = judge(
                soil,
                soil_index,
                speed,
                curvature,
                grade,
                side,
                accel,
                mu_guess=guess if guess > 0.0 else None,
            )
            if verdict.mu_t:  # a turn's fixed point (straight running reports 0)
                guess = verdict.mu_t
        else:
            verdict = judge(soil, soil_index, speed, curvature, grade, side, accel)
        start = (x, y, psi)
        if not verdict.traversable:
            subs.append(SubStep(start, speed, accel, grade, side, soil_index, verdict, h, (x, y), 0.0))
            return Segment(tuple(subs), True, verdict.reason, start, speed_from + accel * k * h, closest)
        nx, ny, npsi, ox, oy, angle, near = _move(
            x, y, psi, speed, radius, verdict.turn_centre_shift_m, sigma, h, gx, gy
        )
        subs.append(SubStep(start, speed, accel, grade, side, soil_index, verdict, h, (ox, oy), angle))
        if closest is not None and near < closest:
            closest = near
        if not terrain.inside(nx, ny):
            return Segment(
                tuple(subs), False, None, start, speed_from + accel * k * h, closest, left_map=True
            )
        x, y, psi = nx, ny, npsi
    return Segment(tuple(subs), False, None, (x, y, psi), speed_to, closest)
