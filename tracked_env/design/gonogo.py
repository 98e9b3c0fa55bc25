"""The go/no-go grid over speed V [m/s] x turning radius R [m]: axes, solve, CSV and map.

:func:`grid_axes` and :func:`solve_grid` give a :class:`~tracked_env.TurnBatch` of shape
(n_speed, n_radius) with masked arrays where a failed verdict has no value;
:func:`write_grid_csv` writes it as one CSV row per grid point and
:func:`plot_gonogo_map` draws it (the ``tracked-env map`` plot), coloured by
``CATEGORY_COLOURS``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from tracked_env.design.plotting import add_caption, cell_edges, describe, new_figure, save
from tracked_env.physics.params import G, Soil, Vehicle, check_range
from tracked_env.physics.solver import (
    DEFAULT_QUADRATURE,
    OUTPUT_KEYS,
    REASONS,
    GeneralTheory,
    Quadrature,
    TurnBatch,
    solve_turns,
)
from tracked_env.physics.terramechanics import motion_resistance_coefficient

CATEGORIES = ("traversable",) + REASONS
"""Map categories: index k is the colour code of a grid point (0 = traversable)."""

CATEGORY_COLOURS = ("#b8e186", "#fdb863", "#d7191c", "#8073ac", "#f1b6da", "#92c5de")
"""Fill colour of each of ``CATEGORIES`` (traversable, then ``REASONS`` in order)."""

FROUDE_MAX = 1.6
"""Default top speed of a map as a Froude number V / sqrt(g B) [-]: about 8 m/s for
the Kar and Chiang vehicles (B 2.35, 2.54 m), 2.4 m/s for the King's rig (B 0.23 m)."""

CSV_COLUMNS = ("speed_m_s", "radius_m", "turn") + OUTPUT_KEYS
"""Columns of :func:`write_grid_csv` (units in the names; ``reason`` empty when traversable)."""

SLOPE_CSV_INPUTS = ("grade_rad", "side_slope_rad", "speed_m_s", "radius_m", "acceleration_m_s2")
"""Leading columns of the slope map's CSV (``write_grid_csv(..., inputs=SLOPE_CSV_INPUTS)``)."""
SLOPE_CSV_COLUMNS = SLOPE_CSV_INPUTS + ("turn",) + OUTPUT_KEYS
"""Columns of the slope map's CSV."""
MAX_SLOPE_DEG = 89.9
"""Steepest grade or side slope [deg] of a slope map (the loads of §9 need |angle| < 90 deg)."""


def _check_points(**counts) -> None:
    """``ValueError`` naming the first count (grid points along an axis) that is not an
    integer in [2, 10000]."""
    for name, value in counts.items():
        if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= 10_000:
            raise ValueError(f"{name} [points] must be an integer in [2, 10000], got {value!r}")


def grid_axes(
    vehicle: Vehicle,
    *,
    speed_min: float | None = None,
    speed_max: float | None = None,
    radius_min: float | None = None,
    radius_max: float | None = None,
    n_speed: int = 100,
    n_radius: int = 120,
) -> tuple[np.ndarray, np.ndarray]:
    """Speeds [m/s] (evenly spaced) and radii [m] (log-spaced) of a go/no-go grid.

    Defaults scale with the tread B [m]: radii from 0.4 B (just inside the pivot
    radius B/2, where the inner track stands still) to 100 B; speeds up to
    ``FROUDE_MAX * sqrt(g B)`` from 1/50 of that. Raises ``ValueError`` naming a
    bad argument.
    """
    for name, value, unit in (
        ("speed_min", speed_min, "m/s"),
        ("speed_max", speed_max, "m/s"),
        ("radius_min", radius_min, "m"),
        ("radius_max", radius_max, "m"),
    ):
        if value is not None and not (
            isinstance(value, (int, float))
            and not isinstance(value, bool)
            and math.isfinite(value)
            and value > 0
        ):
            raise ValueError(f"{name} [{unit}] must be a finite number > 0, got {value!r}")
    tread = vehicle.tread_m
    speed_max = FROUDE_MAX * math.sqrt(G * tread) if speed_max is None else speed_max
    speed_min = speed_max / 50.0 if speed_min is None else speed_min
    radius_min = 0.4 * tread if radius_min is None else radius_min
    radius_max = 100.0 * tread if radius_max is None else radius_max
    if not speed_min < speed_max:
        raise ValueError(f"speed_min [m/s] must be below speed_max = {speed_max:g} m/s, got {speed_min!r}")
    if not radius_min < radius_max:
        raise ValueError(f"radius_min [m] must be below radius_max = {radius_max:g} m, got {radius_min!r}")
    _check_points(n_speed=n_speed, n_radius=n_radius)
    return np.linspace(speed_min, speed_max, n_speed), np.geomspace(radius_min, radius_max, n_radius)


def solve_grid(
    vehicle: Vehicle,
    soil: Soil,
    speeds,
    radii,
    *,
    turn: str = "left",
    grade: float = 0.0,
    side_slope: float = 0.0,
    acceleration: float = 0.0,
    lateral=GeneralTheory(),
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    progress: bool = False,
) -> TurnBatch:
    """The go/no-go grid: ``solve_turns`` at every (speeds[i] [m/s], radii[j] [m]), on one
    ``grade`` and ``side_slope`` [rad] at one longitudinal ``acceleration`` [m/s^2] (as in
    ``solve_turn``; 0 = level ground at constant speed).

    Returns a ``TurnBatch`` of shape (len(speeds), len(radii)); row i is the
    curve against R at speed i. Solved in chunks of speed rows; with
    ``progress`` a tqdm bar appears on stderr once the work has taken 1 s.
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    if speeds.ndim != 1 or radii.ndim != 1:
        raise ValueError("speeds [m/s] and radii [m] must be 1-D sequences")
    chunks = np.array_split(np.arange(speeds.size), min(speeds.size, 20))
    if progress:
        from tqdm import tqdm

        chunks = tqdm(chunks, desc="go/no-go grid", unit="chunk", delay=1.0)
    parts = [
        solve_turns(
            vehicle,
            soil,
            speeds[rows, None],
            radii[None, :],
            turn=turn,
            grade=grade,
            side_slope=side_slope,
            acceleration=acceleration,
            lateral=lateral,
            quadrature=quadrature,
        )
        for rows in chunks
    ]
    arrays = (
        "speed_m_s",
        "radius_m",
        "grade_rad",
        "side_slope_rad",
        "acceleration_m_s2",
        "traversable",
        "reason",
    )
    return TurnBatch(
        **{name: np.concatenate([getattr(p, name) for p in parts]) for name in arrays},
        values={key: np.ma.concatenate([p.values[key] for p in parts]) for key in parts[0].values},
        turn=turn,
    )


def category_codes(batch: TurnBatch) -> np.ndarray:
    """Integer index into ``CATEGORIES`` of every point (0 traversable, 1 + index in REASONS)."""
    codes = np.zeros(batch.shape, dtype=int)
    for k, reason in enumerate(REASONS, start=1):
        codes[batch.reason == reason] = k
    return codes


def max_utilisation(batch: TurnBatch) -> np.ma.MaskedArray:
    """max(|F_o|/F_max,o, |F_i|/F_max,i) [-] where traversable, masked elsewhere."""
    util = np.ma.maximum(batch.utilisation_outer, batch.utilisation_inner)
    return np.ma.masked_where(~batch.traversable, util)


def write_grid_csv(batch: TurnBatch, path, *, inputs: tuple = ("speed_m_s", "radius_m")) -> Path:
    """One row per grid point, columns ``CSV_COLUMNS``; empty cells where there is no value.

    Floats are written with full precision (Python ``repr``); ``traversable`` is
    True/False; ``reason`` is the failure reason or empty when traversable. ``inputs``
    names the ``TurnBatch`` input arrays of the leading columns: ``SLOPE_CSV_INPUTS`` for a
    :func:`solve_slope_grid` result (columns ``SLOPE_CSV_COLUMNS``).
    """
    path = Path(path)
    floats = OUTPUT_KEYS[2:]
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(tuple(inputs) + ("turn",) + OUTPUT_KEYS)
        flat = {
            key: (np.ma.getdata(batch.values[key]).ravel(), np.ma.getmaskarray(batch.values[key]).ravel())
            for key in floats
        }
        leading = [np.ravel(getattr(batch, name)) for name in inputs]
        for k, (ok, why) in enumerate(zip(batch.traversable.ravel(), batch.reason.ravel())):
            cells = ["" if flat[key][1][k] else repr(float(flat[key][0][k])) for key in floats]
            writer.writerow([*(repr(float(x[k])) for x in leading), batch.turn, bool(ok), why or "", *cells])
    return path


def _verdict_mesh(ax, x: np.ndarray, y: np.ndarray, codes: np.ndarray, x_log: bool) -> list:
    """Cells at the grid centres ``x`` (columns), ``y`` (rows) coloured by verdict code;
    returns the legend handles, each category with its share of the grid."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    cmap = ListedColormap(CATEGORY_COLOURS)
    norm = BoundaryNorm(np.arange(len(CATEGORIES) + 1) - 0.5, cmap.N)
    ax.pcolormesh(cell_edges(x, log=x_log), cell_edges(y, log=False), codes, cmap=cmap, norm=norm)
    return [
        Patch(facecolor=colour, edgecolor="0.5", label=f"{name.replace('_', ' ')} ({_share(codes == k)})")
        for k, (name, colour) in enumerate(zip(CATEGORIES, CATEGORY_COLOURS))
    ]


_RULES = (
    "Verdict rules, first match wins: lateral skid "
    "(outward load $|Q|$ beyond the soil's lateral strength $N\\tan\\varphi + 2blc$, "
    "or turn-centre shift $|s_0| \\geq R$), rollover (a track unloaded, or pitch-over), "
    "immobilised (a driving track asks more than $F$ at 100 % slip), longitudinal skid "
    "(the outer track must brake harder than $F_{\\max}$), inner-track skid (the inner "
    "track must brake harder than $F_{\\max}$)."
)


def plot_gonogo_map(batch: TurnBatch, vehicle: Vehicle, soil: Soil, path) -> Path:
    """The go/no-go map of a ``solve_grid`` result as a PNG at ``path``.

    Radius [m] on a log x axis, speed [m/s] on y; cells coloured by verdict
    (traversable or the failure reason), contours of the larger track
    utilisation |F|/F_max inside the traversable region, the traversability
    boundary as a thick line, and R = B/2 (inner track at rest) dotted.
    """
    from matplotlib.lines import Line2D

    speeds, radii = batch.speed_m_s[:, 0], batch.radius_m[0, :]
    codes = category_codes(batch)
    fig = new_figure(10.5, 6.4)
    ax = fig.add_subplot()
    handles = _verdict_mesh(ax, radii, speeds, codes, x_log=True)
    ax.set_xscale("log")
    util = max_utilisation(batch)
    if util.count() > 3:
        cs = ax.contour(
            radii,
            speeds,
            util,
            levels=[0.25, 0.5, 0.75, 0.9, 0.95],
            colors="0.15",
            linewidths=0.8,
            linestyles="--",
        )
        ax.clabel(cs, fmt="%.2f", fontsize=7)
        handles.append(
            Line2D([], [], color="0.15", lw=0.8, ls="--", label="max track utilisation $|F|/F_{\\max}$")
        )
    if 0 < batch.traversable.sum() < batch.traversable.size:
        ax.contour(radii, speeds, batch.traversable.astype(float), levels=[0.5], colors="k", linewidths=2.2)
        handles.append(Line2D([], [], color="k", lw=2.2, label="traversability boundary"))
    half_tread = vehicle.tread_m / 2
    if radii[0] < half_tread < radii[-1]:
        ax.axvline(half_tread, color="k", lw=0.8, ls=":")
        handles.append(Line2D([], [], color="k", lw=0.8, ls=":", label="$R = B/2$ (inner track at rest)"))
    ax.set_xlabel("turning radius of the CG, $R$ [m]")
    ax.set_ylabel("CG speed, $V$ [m/s]")
    ax.set_title(
        f"Go/no-go map: vehicle '{vehicle.name}' on soil '{soil.name}', {batch.turn} turn", fontsize=11
    )
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        title="verdict (share of grid)",
        title_fontsize=8,
        frameon=False,
    )
    mu_r = float(batch.mu_r.compressed()[0])
    add_caption(
        fig,
        f"{describe(vehicle, soil, mu_r)}. Steady-state turn with the general-theory "
        "$\\mu_t$ (Al-Milli et al. 2010). " + _RULES + _slope_words(batch),
    )
    return save(fig, path)


def _slope_words(batch: TurnBatch) -> str:
    """The grid's grade, side slope and acceleration (one value each, as ``solve_grid`` takes
    them) as a caption sentence, e.g. " On grade 5°."; "" on level ground at constant speed."""
    parts = []
    for name, values, unit in (
        ("grade", batch.grade_rad, "°"),
        ("side slope", batch.side_slope_rad, "°"),
        ("longitudinal acceleration", batch.acceleration_m_s2, " m/s²"),
    ):
        value = float(np.ravel(values)[0])
        if value != 0.0:
            shown = math.degrees(value) if unit == "°" else value
            parts.append(f"{name} {shown:g}{unit}")
    return f" On {', '.join(parts)}." if parts else ""


def _share(selected: np.ndarray) -> str:
    share = 100.0 * selected.mean()
    return "none" if share == 0 else ("< 1 %" if share < 1 else f"{share:.0f} %")


def slope_axes(
    *, grade_max_deg: float = 45.0, side_slope_max_deg: float = 45.0, n_grade: int = 61, n_side: int = 61
) -> tuple[np.ndarray, np.ndarray]:
    """Grades and side slopes [rad] of a slope map, evenly spaced over [-max, max].

    The bounds are in degrees, in (0, ``MAX_SLOPE_DEG``]; an odd count puts 0 on the axis.
    Raises ``ValueError`` naming a bad argument.
    """
    for name, value in (("grade_max_deg", grade_max_deg), ("side_slope_max_deg", side_slope_max_deg)):
        check_range(name, value, "deg", 0.0, MAX_SLOPE_DEG, high_open=False)
    _check_points(n_grade=n_grade, n_side=n_side)
    return (
        np.radians(np.linspace(-grade_max_deg, grade_max_deg, n_grade)),
        np.radians(np.linspace(-side_slope_max_deg, side_slope_max_deg, n_side)),
    )


def solve_slope_grid(
    vehicle: Vehicle,
    soil: Soil,
    speed: float,
    radius: float,
    grades,
    side_slopes,
    *,
    turn: str = "left",
    acceleration: float = 0.0,
    lateral=GeneralTheory(),
    quadrature: Quadrature = DEFAULT_QUADRATURE,
) -> TurnBatch:
    """The slope map: ``solve_turns`` at one CG ``speed`` [m/s] and ``radius`` [m] (inf =
    straight) over every (grades[i], side_slopes[j]) [rad], at one ``acceleration`` [m/s^2].

    Returns a ``TurnBatch`` of shape (len(grades), len(side_slopes)); row i is grade i.
    """
    grades = np.atleast_1d(np.asarray(grades, dtype=float))
    side_slopes = np.atleast_1d(np.asarray(side_slopes, dtype=float))
    if grades.ndim != 1 or side_slopes.ndim != 1:
        raise ValueError("grades [rad] and side_slopes [rad] must be 1-D sequences")
    return solve_turns(
        vehicle,
        soil,
        speed,
        radius,
        turn=turn,
        grade=grades[:, None],
        side_slope=side_slopes[None, :],
        acceleration=acceleration,
        lateral=lateral,
        quadrature=quadrature,
    )


def plot_slope_map(batch: TurnBatch, vehicle: Vehicle, soil: Soil, path) -> Path:
    """The slope map of a ``solve_slope_grid`` result as a PNG at ``path``.

    Side slope [deg] on x, grade [deg] on y; cells coloured by verdict, the traversability
    boundary as a thick line, and the sideways tipping angles +-atan(B/2h) dotted.
    """
    from matplotlib.lines import Line2D

    grades = np.degrees(batch.grade_rad[:, 0])
    sides = np.degrees(batch.side_slope_rad[0, :])
    codes = category_codes(batch)
    fig = new_figure(10.5, 6.4)
    ax = fig.add_subplot()
    handles = _verdict_mesh(ax, sides, grades, codes, x_log=False)
    if 0 < batch.traversable.sum() < batch.traversable.size:
        ax.contour(sides, grades, batch.traversable.astype(float), levels=[0.5], colors="k", linewidths=2.2)
        handles.append(Line2D([], [], color="k", lw=2.2, label="traversability boundary"))
    tip = math.degrees(math.atan2(vehicle.tread_m, 2 * vehicle.cg_height_m))
    if tip < max(abs(sides[0]), abs(sides[-1])):
        for sign in (-1, 1):
            ax.axvline(sign * tip, color="k", lw=0.8, ls=":")
        handles.append(
            Line2D(
                [], [], color="k", lw=0.8, ls=":", label=f"$\\tan\\beta = B/2h$ ({tip:.1f}°, static tipping)"
            )
        )
    speed, radius = float(np.ravel(batch.speed_m_s)[0]), float(np.ravel(batch.radius_m)[0])
    accel = float(np.ravel(batch.acceleration_m_s2)[0])
    manoeuvre = "straight" if math.isinf(radius) else f"{batch.turn} turn, $R$ = {radius:g} m"
    ax.set_xlabel("side slope $\\beta$ [deg] (> 0: left side higher)")
    ax.set_ylabel("grade $\\theta$ [deg] (> 0: nose uphill)")
    ax.set_title(
        f"Slope map: vehicle '{vehicle.name}' on soil '{soil.name}', $V$ = {speed:g} m/s, {manoeuvre}",
        fontsize=11,
    )
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        title="verdict (share of grid)",
        title_fontsize=8,
        frameon=False,
    )
    mu_r = motion_resistance_coefficient(vehicle, soil)
    convention = (
        "Straight running takes the left-turn convention: $\\beta$ > 0 loads the right (outer) track."
        if math.isinf(radius)
        else f"In a {batch.turn} turn $\\beta$ {'>' if batch.turn == 'left' else '<'} 0 puts the "
        "outer side lower."
    )
    add_caption(
        fig,
        f"{describe(vehicle, soil, mu_r)} ($\\mu_r$ on level ground; on a slope it is "
        "taken from the mean track load $N/2$). Quasi-static steady state on a grade "
        "and side slope (docs/model.md §9)"
        + (f", longitudinal acceleration {accel:g} m/s²" if accel else "")
        + ". "
        + convention
        + " "
        + _RULES,
    )
    return save(fig, path)
