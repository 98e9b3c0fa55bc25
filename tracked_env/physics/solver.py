"""Public steady-state turn solver (docs/model.md §§3-5, slopes and acceleration §9), SI units.

``solve_turn`` answers one manoeuvre (speed V [m/s], turning radius R [m] of the
CG, ``math.inf`` for straight running, ``turn`` "left" or "right"; optionally on a
grade and a side slope [rad] while speeding up or slowing down [m/s^2]) with a
``TurnResult``: track loads and thrusts, slips, sprocket speeds and torques, the lateral
resistance coefficient mu_t and the go/no-go verdict with its reason.
``solve_turns`` does the same over broadcast arrays and returns a ``TurnBatch``.

The lateral resistance coefficient comes from one of three models:
``GeneralTheory()`` (the paper's soft-soil extension of Wong's general theory,
eq 30, the default), ``ConstantMuT(mu_t)`` (paper Fig 2) or
``WongEmpirical(mu_max)`` (Wong's mu_t = mu_max / (0.925 + 0.15 R/B)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np

from tracked_env.physics import kernel as K
from tracked_env.physics.params import Soil, Vehicle, check_range

REASONS = ("lateral_skid", "rollover", "immobilised", "longitudinal_skid", "inner_track_skid")
"""Failure reasons, in the order they are checked (docs/model.md §9; §5 on level ground at
constant speed, where longitudinal_skid cannot occur)."""
_REASON_OF_CODE = (None,) + REASONS
TURNS = ("left", "right")
MAX_SPEED_M_S = 1000.0


@dataclass(frozen=True)
class Quadrature:
    """Accuracy settings of the general-theory integrals and fixed point.

    Attributes:
        n_y: Gauss-Legendre nodes along the track in each of the six graded pieces, in [2, 512].
        n_x: Gauss-Legendre nodes across the track width in each of the two graded pieces, in [1, 512].
        tol: relative tolerance on mu_t of the fixed point, in (0, 1e-2].
    """

    n_y: int = 5
    n_x: int = 3
    tol: float = 1e-5

    def __post_init__(self) -> None:
        for name, lo in (("n_y", 2), ("n_x", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= 512:
                raise ValueError(f"{name} [nodes] must be an integer in [{lo}, 512], got {value!r}")
        check_range("tol", self.tol, "-", 0.0, 1e-2, high_open=False)

    def nodes(self):
        """(y nodes, y weights, x nodes, x weights): graded rules on [0, 1]."""
        return _nodes(self.n_y, self.n_x)


DEFAULT_QUADRATURE = Quadrature()
FINE_QUADRATURE = Quadrature(n_y=64, n_x=32, tol=1e-12)


GRADING = 2
"""Exponent of the node grading towards the stagnation point of the sliding velocity."""


@lru_cache(maxsize=None)
def _graded(n: int):
    """Gauss-Legendre on [0, 1] mapped by t -> t^GRADING: (nodes, weights)."""
    x, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * (x + 1.0)
    return t**GRADING, 0.5 * w * GRADING * t ** (GRADING - 1)


def _nodes(n_y: int, n_x: int):
    return (*_graded(n_y), *_graded(n_x))


@dataclass(frozen=True)
class GeneralTheory:
    """mu_t as the fixed point of the soft-soil general theory (eqs 14-30)."""


@dataclass(frozen=True)
class ConstantMuT:
    """A constant lateral resistance coefficient mu_t [-] in (0, 10) (paper Fig 2)."""

    mu_t: float

    def __post_init__(self) -> None:
        check_range("mu_t", self.mu_t, "-", 0.0, 10.0)


@dataclass(frozen=True)
class WongEmpirical:
    """Wong's empirical mu_t = mu_max / (0.925 + 0.15 R/B).

    Attributes:
        mu_max: lateral resistance coefficient [-] at a pivot turn (R = B/2), in
            (0, 10); None takes the soil's lateral shear-strength coefficient
            tan(phi) + 2 b l c / W.
    """

    mu_max: float | None = None

    def __post_init__(self) -> None:
        if self.mu_max is not None:
            check_range("mu_max", self.mu_max, "-", 0.0, 10.0)


LateralModel = GeneralTheory | ConstantMuT | WongEmpirical


@dataclass(frozen=True)
class TurnResult:
    """One steady-state manoeuvre (docs/model.md §§3-5, §9). SI units; None = no value.

    Attributes:
        traversable: True when no failure rule holds.
        reason: None, or one of ``REASONS``: "lateral_skid", "rollover", "immobilised",
            "longitudinal_skid", "inner_track_skid".
        mu_t: lateral resistance coefficient [-] (0 for straight running).
        mu_r: motion resistance coefficient [-].
        turn_centre_shift_m: longitudinal shift s0 of the turn centre ahead of the CG [m].
        thrust_outer_n, thrust_inner_n: track thrusts F_o, F_i [N], positive forward.
        fmax_outer_n, fmax_inner_n: track shear strengths F_max [N].
        utilisation_outer, utilisation_inner: |F| / F_max [-].
        margin: 1 - max(utilisations) [-] (traversable only).
        slip_outer, slip_inner: track slips i [-] (positive when driving).
        sprocket_speed_outer_rad_s, sprocket_speed_inner_rad_s: omega [rad/s].
        torque_outer_nm, torque_inner_nm: sprocket torques F r [N m].
        normal_load_outer_n, normal_load_inner_n: track normal loads W_o, W_i [N]
            (N/2 +- h Q/B, docs/model.md §9; <= 0 for an unloaded track, rollover).
        speed_m_s, radius_m, turn: the manoeuvre asked for.
        grade_rad, side_slope_rad, acceleration_m_s2: the slope and longitudinal
            acceleration asked for [rad], [rad], [m/s^2].
        evaluations: map evaluations of the mu_t fixed point (diagnostic).
        residual: |mu_t - map(mu_t)| at the solution [-] (diagnostic).

    For "lateral_skid" and "rollover" only mu_r, the normal loads and the F_max
    values are given; for "immobilised", "longitudinal_skid" and "inner_track_skid"
    the slip and sprocket speed of a track beyond its capacity, and the margin, are
    None. For a left turn, and for straight running whatever ``turn``, the outer
    track is the right one.
    """

    traversable: bool
    reason: str | None
    mu_t: float | None
    mu_r: float
    turn_centre_shift_m: float | None
    thrust_outer_n: float | None
    thrust_inner_n: float | None
    fmax_outer_n: float
    fmax_inner_n: float
    utilisation_outer: float | None
    utilisation_inner: float | None
    margin: float | None
    slip_outer: float | None
    slip_inner: float | None
    sprocket_speed_outer_rad_s: float | None
    sprocket_speed_inner_rad_s: float | None
    torque_outer_nm: float | None
    torque_inner_nm: float | None
    normal_load_outer_n: float
    normal_load_inner_n: float
    speed_m_s: float
    radius_m: float
    turn: str
    grade_rad: float
    side_slope_rad: float
    acceleration_m_s2: float
    evaluations: int
    residual: float

    @classmethod
    def _from_fields(cls, values) -> "TurnResult":
        """The solver's fast path: a result from every field's value in field order, set
        straight into the instance (a frozen dataclass's __init__ costs about 3 us for
        these 28 fields, a tenth of a straight-running solve); ``solve_turn`` only."""
        result = object.__new__(cls)
        result.__dict__.update(zip(_FIELD_NAMES, values))
        return result

    def to_dict(self) -> dict:
        """The JSON form: exactly the keys of ``OUTPUT_KEYS`` (None for no value)."""
        values = self.__dict__
        return {key: values[key] for key in OUTPUT_KEYS}


_FIELD_NAMES = tuple(f.name for f in fields(TurnResult))

OUTPUT_KEYS = _FIELD_NAMES[:20]
"""Keys of ``TurnResult.to_dict()`` and of ``tracked-env predict --json``."""

# output slot of each float field (the first 20 fields minus traversable/reason)
_SLOTS = (
    K.O_MU_T,
    K.O_MU_R,
    K.O_S0,
    K.O_FO,
    K.O_FI,
    K.O_FMAX_O,
    K.O_FMAX_I,
    K.O_U_O,
    K.O_U_I,
    K.O_MARGIN,
    K.O_I_O,
    K.O_I_I,
    K.O_W_O,
    K.O_W_I,
    K.O_T_O,
    K.O_T_I,
    K.O_N_O,
    K.O_N_I,
)
_FLOAT_KEYS = OUTPUT_KEYS[2:]
_SLOT_INDEX = np.array(_SLOTS)


def verdict_dict(out) -> dict:
    """``TurnResult.to_dict()`` of a kernel output row ``out`` (length ``N_OUT``; NaN: None),
    keys in ``OUTPUT_KEYS`` order: for callers that run ``kernel.solve_into`` themselves
    (the compiled env step)."""
    code = int(out[K.O_REASON])
    verdict = {"traversable": code == K.TRAVERSABLE, "reason": _REASON_OF_CODE[code]}
    verdict.update(zip(_FLOAT_KEYS, [None if v != v else v for v in out[_SLOT_INDEX].tolist()]))
    return verdict


def turn_result(out, speed, radius, turn, grade, side_slope, acceleration) -> TurnResult:
    """The ``TurnResult`` of a kernel output row ``out`` (length ``N_OUT``; NaN: None) for the
    manoeuvre it solved (speed [m/s], radius [m], turn, grade [rad], side slope [rad],
    acceleration [m/s^2], as floats): how ``solve_turn`` ends, and for callers that run
    ``kernel.solve_into`` themselves (``tracked_env.terrain.drive.SolverJudge``)."""
    values = out.tolist()
    code = int(values[K.O_REASON])
    # in the field order of TurnResult (traversable, reason, the _FLOAT_KEYS, the inputs,
    # evaluations, residual); NaN (no value) becomes None
    return TurnResult._from_fields(
        (
            code == K.TRAVERSABLE,
            _REASON_OF_CODE[code],
            *[None if v != v else v for v in map(values.__getitem__, _SLOTS)],
            speed,
            radius,
            turn,
            grade,
            side_slope,
            acceleration,
            int(values[K.O_EVALS]),
            abs(values[K.O_RESIDUAL]),
        )
    )


@lru_cache(maxsize=4096)
def _params(vehicle: Vehicle, soil: Soil, turn: str) -> np.ndarray:
    return K.pack(vehicle, soil, turn)


def _model(vehicle: Vehicle, soil: Soil, lateral: LateralModel) -> tuple[int, float]:
    if isinstance(lateral, GeneralTheory):
        return K.GENERAL, 0.0
    if isinstance(lateral, ConstantMuT):
        return K.CONSTANT, lateral.mu_t
    if isinstance(lateral, WongEmpirical):
        mu_max = lateral.mu_max
        if mu_max is None:
            mu_max = soil.tan_phi + (
                2 * vehicle.track_width_m * vehicle.track_length_m * soil.cohesion_pa / vehicle.weight_n
            )
        return K.WONG, mu_max
    raise ValueError(
        f"lateral must be GeneralTheory(), ConstantMuT(mu_t) or WongEmpirical(), got {lateral!r}"
    )


def _check_common(vehicle, soil, turn, quadrature) -> None:
    if not isinstance(vehicle, Vehicle):
        raise ValueError(f"vehicle must be a Vehicle (see load_vehicle), got {type(vehicle).__name__}")
    if not isinstance(soil, Soil):
        raise ValueError(f"soil must be a Soil (see load_soil), got {type(soil).__name__}")
    if turn not in TURNS:
        raise ValueError(f"turn must be 'left' or 'right', got {turn!r}")
    if not isinstance(quadrature, Quadrature):
        raise ValueError(f"quadrature must be a Quadrature, got {quadrature!r}")


_HALF_PI = 0.5 * math.pi


def plain_arguments(speed, grade, side_slope, acceleration, mu_guess) -> bool:
    """True when ``solve_turn``'s ``speed``, ``grade``, ``side_slope``, ``acceleration`` and
    ``mu_guess`` need neither conversion nor checks: floats inside their ranges (mu_guess
    None or a float > 0). The common case, tested first; also for callers that run
    ``kernel.solve_into`` themselves (``tracked_env.terrain.drive.SolverJudge``)."""
    return (
        speed.__class__ is float
        and 0.0 < speed <= MAX_SPEED_M_S
        and grade.__class__ is float
        and -_HALF_PI < grade < _HALF_PI
        and side_slope.__class__ is float
        and -_HALF_PI < side_slope < _HALF_PI
        and acceleration.__class__ is float
        and -math.inf < acceleration < math.inf
        and (mu_guess is None or mu_guess.__class__ is float and 0.0 < mu_guess < math.inf)
    )


def _angle(name: str, value) -> float:
    """``value`` [rad] as a float if finite and inside (-pi/2, pi/2), else ``ValueError``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(float(value)) < math.pi / 2:
        raise ValueError(f"{name} [rad] must be finite and in (-pi/2, pi/2), got {value!r}")
    return float(value)


def _acceleration(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"acceleration [m/s^2] must be finite, got {value!r}")
    return float(value)


def _mu_guess(value) -> float:
    """``mu_guess`` as the kernel takes it (NaN: none), else ``ValueError``."""
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value < math.inf:
        raise ValueError(f"mu_guess [-] must be None or a finite number > 0, got {value!r}")
    return float(value)


def solve_turn(
    vehicle: Vehicle,
    soil: Soil,
    speed: float,
    radius: float,
    *,
    turn: str = "left",
    grade: float = 0.0,
    side_slope: float = 0.0,
    acceleration: float = 0.0,
    lateral: LateralModel = GeneralTheory(),
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    mu_guess: float | None = None,
) -> TurnResult:
    """Steady-state turn of ``vehicle`` on ``soil`` at CG speed ``speed`` [m/s], in (0, 1000],
    and CG turning radius ``radius`` [m], in (0, inf] (inf = straight running).

    On a slope and while speeding up or slowing down (docs/model.md §9): ``grade`` theta [rad],
    > 0 when the nose points uphill, and ``side_slope`` beta [rad], > 0 when the vehicle's
    left side is higher, both in (-pi/2, pi/2) and taken at the vehicle's heading (pitch
    first, then roll); ``acceleration`` a_x [m/s^2] of the CG along the heading, finite,
    > 0 speeding up. All three 0 (the default) is level ground at constant speed.

    ``mu_guess`` [-]: None, or a finite number > 0 to start the general theory's mu_t fixed
    point from (a warm start, e.g. the mu_t of a neighbouring manoeuvre; a guess at or
    below the fixed point's lower bound |Q|/N is ignored). The answer is the cold start's
    to the fixed point's tolerance ``quadrature.tol`` and a failure verdict is exactly the
    cold start's (docs/model.md §4); a good guess saves map evaluations.

    Returns a ``TurnResult``; raises ``ValueError`` naming the bad argument.
    """
    _check_common(vehicle, soil, turn, quadrature)
    if not (radius.__class__ is float and 0.0 < radius <= math.inf):
        radius = check_range("radius", radius, "m", 0.0, math.inf, high_open=False)
    if plain_arguments(speed, grade, side_slope, acceleration, mu_guess):
        guess = math.nan if mu_guess is None else mu_guess
    else:
        speed = check_range("speed", speed, "m/s", 0.0, MAX_SPEED_M_S, high_open=False)
        grade, side_slope = _angle("grade", grade), _angle("side_slope", side_slope)
        acceleration = _acceleration(acceleration)
        guess = _mu_guess(mu_guess)
    model, param = _model(vehicle, soil, lateral)
    out = np.empty(K.N_OUT)
    yn, yw, xn, xw = quadrature.nodes()
    K.solve_into(
        _params(vehicle, soil, turn),
        speed,
        radius,
        grade,
        side_slope,
        acceleration,
        model,
        param,
        yn,
        yw,
        xn,
        xw,
        quadrature.tol,
        guess,
        out,
    )
    return turn_result(out, speed, radius, turn, grade, side_slope, acceleration)


@dataclass(frozen=True)
class TurnBatch:
    """``solve_turns`` results over the broadcast shape of its inputs.

    Attributes:
        speed_m_s, radius_m: the broadcast speeds [m/s] and radii [m].
        grade_rad, side_slope_rad, acceleration_m_s2: the broadcast grades [rad], side
            slopes [rad] and longitudinal accelerations [m/s^2].
        traversable: bool array.
        reason: object array of None or a reason string.
        values: float field name (as in ``TurnResult``) -> ``numpy.ma.MaskedArray``,
            masked where ``TurnResult`` would hold None; also reachable as
            attributes, e.g. ``batch.margin``.
        turn: "left" or "right".
    """

    speed_m_s: np.ndarray
    radius_m: np.ndarray
    grade_rad: np.ndarray
    side_slope_rad: np.ndarray
    acceleration_m_s2: np.ndarray
    traversable: np.ndarray
    reason: np.ndarray
    values: dict
    turn: str

    def __getattr__(self, name):
        try:
            return self.__dict__["values"][name]
        except KeyError:
            raise AttributeError(name) from None

    @property
    def shape(self) -> tuple:
        return self.traversable.shape


def solve_turns(
    vehicle: Vehicle,
    soil: Soil,
    speeds,
    radii,
    *,
    turn: str = "left",
    grade=0.0,
    side_slope=0.0,
    acceleration=0.0,
    lateral: LateralModel = GeneralTheory(),
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    mu_guess=None,
) -> TurnBatch:
    """``solve_turn`` over broadcast arrays of speeds [m/s], radii [m] (inf = straight) and,
    optionally, grades [rad], side slopes [rad] and longitudinal accelerations [m/s^2]
    (keywords ``grade``, ``side_slope``, ``acceleration``, as in ``solve_turn``).
    ``mu_guess`` [-]: None, or warm starts as in ``solve_turn``, broadcast with the others,
    each finite and > 0 or NaN (no guess for that case)."""
    _check_common(vehicle, soil, turn, quadrature)
    guesses = math.nan if mu_guess is None else mu_guess
    speeds, radii, grades, sides, accels, guesses = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (speeds, radii, grade, side_slope, acceleration, guesses))
    )
    bad = ~(np.isnan(guesses) | ((guesses > 0) & (guesses < math.inf)))
    if bad.any():
        raise ValueError(
            f"mu_guess [-] must be NaN (no guess) or finite and > 0, got {guesses[bad].flat[0]!r}"
        )
    bad = ~((speeds > 0) & (speeds <= MAX_SPEED_M_S))
    if bad.any():
        raise ValueError(f"speeds [m/s] must be in (0, {MAX_SPEED_M_S:g}], got {speeds[bad].flat[0]!r}")
    bad = ~(radii > 0)
    if bad.any():
        raise ValueError(f"radii [m] must be in (0, inf], got {radii[bad].flat[0]!r}")
    for name, angles in (("grade", grades), ("side_slope", sides)):
        bad = ~(np.abs(angles) < math.pi / 2)
        if bad.any():
            raise ValueError(f"{name} [rad] must be finite and in (-pi/2, pi/2), got {angles[bad].flat[0]!r}")
    bad = ~np.isfinite(accels)
    if bad.any():
        raise ValueError(f"acceleration [m/s^2] must be finite, got {accels[bad].flat[0]!r}")
    model, param = _model(vehicle, soil, lateral)
    flat = [np.ascontiguousarray(x.ravel()) for x in (speeds, radii, grades, sides, accels)]
    out = np.empty((flat[0].size, K.N_OUT))
    yn, yw, xn, xw = quadrature.nodes()
    K.solve_many(
        _params(vehicle, soil, turn),
        *flat,
        model,
        param,
        yn,
        yw,
        xn,
        xw,
        quadrature.tol,
        np.ascontiguousarray(guesses.ravel()),
        out,
    )
    codes = out[:, K.O_REASON].astype(int).reshape(speeds.shape)
    reasons = np.array(_REASON_OF_CODE, dtype=object)[codes]
    values = {
        key: np.ma.masked_invalid(out[:, slot].reshape(speeds.shape))
        for key, slot in zip(_FLOAT_KEYS, _SLOTS)
    }
    return TurnBatch(
        speed_m_s=speeds,
        radius_m=radii,
        grade_rad=grades,
        side_slope_rad=sides,
        acceleration_m_s2=accels,
        traversable=codes == K.TRAVERSABLE,
        reason=reasons,
        values=values,
        turn=turn,
    )
