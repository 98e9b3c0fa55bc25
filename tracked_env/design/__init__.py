"""Design studies on the steady-state turn solver: go/no-go grids, parameter sweeps, plots.

Pure functions over :func:`tracked_env.solve_turns` (SI units throughout):

- :func:`grid_axes` and :func:`solve_grid`: the go/no-go grid over speed V [m/s]
  x turning radius R [m], a :class:`~tracked_env.TurnBatch` of shape
  (n_speed, n_radius) with masked arrays where a failed verdict has no value;
  :func:`write_grid_csv` writes it as one CSV row per grid point;
- :func:`parameter_sweep`: one vehicle parameter varied at a time (paper Fig 12);
- :func:`plot_gonogo_map` and :data:`FIGURES` (``figure_2`` ... ``figure_12``):
  the ``tracked-env map`` plot and the paper's figures (MODEL.md section 8) as PNGs.

Plots are drawn on a bare ``matplotlib.figure.Figure`` (Agg canvas, no pyplot),
so nothing here touches the caller's matplotlib backend or global state.
matplotlib is imported inside the plotting functions only.
"""

from __future__ import annotations

import csv
import math
import textwrap
from pathlib import Path

import numpy as np

from tracked_env.physics.catalogue import load_soil, load_vehicle
from tracked_env.physics.params import G, Soil, Vehicle
from tracked_env.physics.solver import (DEFAULT_QUADRATURE, OUTPUT_KEYS, REASONS, ConstantMuT,
                                GeneralTheory, Quadrature, TurnBatch, WongEmpirical, solve_turn,
                                solve_turns)
from tracked_env.physics.terramechanics import thrust_at_full_slip

CATEGORIES = ("traversable",) + REASONS
"""Map categories: index k is the colour code of a grid point (0 = traversable)."""

CATEGORY_COLOURS = ("#b8e186", "#fdb863", "#d7191c", "#8073ac", "#92c5de")
"""Fill colour of each of ``CATEGORIES``."""

FROUDE_MAX = 1.6
"""Default top speed of a map as a Froude number V / sqrt(g B) [-]: about 8 m/s for
the Kar and Chiang vehicles (B 2.35, 2.54 m), 2.4 m/s for the King's rig (B 0.23 m)."""

CSV_COLUMNS = ("speed_m_s", "radius_m", "turn") + OUTPUT_KEYS
"""Columns of :func:`write_grid_csv` (units in the names; ``reason`` empty when traversable)."""


# --------------------------------------------------------------------------- grids

def grid_axes(vehicle: Vehicle, *, speed_min: float | None = None, speed_max: float | None = None,
              radius_min: float | None = None, radius_max: float | None = None,
              n_speed: int = 100, n_radius: int = 120) -> tuple[np.ndarray, np.ndarray]:
    """Speeds [m/s] (evenly spaced) and radii [m] (log-spaced) of a go/no-go grid.

    Defaults scale with the tread B [m]: radii from 0.4 B (just inside the pivot
    radius B/2, where the inner track stands still) to 100 B; speeds up to
    ``FROUDE_MAX * sqrt(g B)`` from 1/50 of that. Raises ``ValueError`` naming a
    bad argument.
    """
    for name, value, unit in (("speed_min", speed_min, "m/s"), ("speed_max", speed_max, "m/s"),
                              ("radius_min", radius_min, "m"), ("radius_max", radius_max, "m")):
        if value is not None and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                      and math.isfinite(value) and value > 0):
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
    for name, value in (("n_speed", n_speed), ("n_radius", n_radius)):
        if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= 10_000:
            raise ValueError(f"{name} [points] must be an integer in [2, 10000], got {value!r}")
    return np.linspace(speed_min, speed_max, n_speed), np.geomspace(radius_min, radius_max, n_radius)


def solve_grid(vehicle: Vehicle, soil: Soil, speeds, radii, *, turn: str = "left",
               lateral=GeneralTheory(), quadrature: Quadrature = DEFAULT_QUADRATURE,
               progress: bool = False) -> TurnBatch:
    """The go/no-go grid: ``solve_turns`` at every (speeds[i] [m/s], radii[j] [m]).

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
    parts = [solve_turns(vehicle, soil, speeds[rows, None], radii[None, :], turn=turn,
                         lateral=lateral, quadrature=quadrature) for rows in chunks]
    return TurnBatch(
        speed_m_s=np.concatenate([p.speed_m_s for p in parts]),
        radius_m=np.concatenate([p.radius_m for p in parts]),
        traversable=np.concatenate([p.traversable for p in parts]),
        reason=np.concatenate([p.reason for p in parts]),
        values={key: np.ma.concatenate([p.values[key] for p in parts]) for key in parts[0].values},
        turn=turn)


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


def write_grid_csv(batch: TurnBatch, path) -> Path:
    """One row per grid point, columns ``CSV_COLUMNS``; empty cells where there is no value.

    Floats are written with full precision (Python ``repr``); ``traversable`` is
    True/False; ``reason`` is the failure reason or empty when traversable.
    """
    path = Path(path)
    floats = OUTPUT_KEYS[2:]
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        flat = {key: (np.ma.getdata(batch.values[key]).ravel(),
                      np.ma.getmaskarray(batch.values[key]).ravel()) for key in floats}
        for k, (v, r, ok, why) in enumerate(zip(batch.speed_m_s.ravel(), batch.radius_m.ravel(),
                                                 batch.traversable.ravel(), batch.reason.ravel())):
            cells = ["" if flat[key][1][k] else repr(float(flat[key][0][k])) for key in floats]
            writer.writerow([repr(float(v)), repr(float(r)), batch.turn, bool(ok), why or "", *cells])
    return path


def parameter_sweep(vehicle: Vehicle, soil: Soil, field: str, values, speed: float, radii, *,
                    lateral=GeneralTheory()) -> list[tuple[Vehicle, TurnBatch]]:
    """Vary one ``Vehicle`` field (e.g. ``"track_length_m"``) over ``values`` at CG speed
    ``speed`` [m/s]: a list of (modified vehicle, ``TurnBatch`` over ``radii`` [m])."""
    variants = [vehicle.replace(**{field: value}) for value in values]
    return [(v, solve_turns(v, soil, speed, radii, lateral=lateral)) for v in variants]


# ------------------------------------------------------------------------ plotting

def _figure(width: float, height: float):
    from matplotlib.figure import Figure
    return Figure(figsize=(width, height), dpi=110, layout="constrained")


def _caption(fig, text: str) -> None:
    """A caption under the axes, wrapped to the figure width (constrained layout makes room)."""
    width = int(fig.get_figwidth() * 15.5)  # characters of 8 pt text per line
    pieces = text.split("$")  # odd pieces are mathtext: never break a line inside them
    glued = "$".join(p.replace(" ", "\0") if k % 2 else p for k, p in enumerate(pieces))
    lines = [line.replace("\0", " ") for line in textwrap.wrap(glued, width)]
    fig.supxlabel("\n".join(lines), fontsize=8, ha="left", x=0.01, color="0.25")


def _describe(vehicle: Vehicle, soil: Soil, mu_r: float) -> str:
    """One line of the vehicle's and soil's parameters (mathtext)."""
    weight = (f"{vehicle.weight_n / 1e3:.4g} kN" if vehicle.weight_n >= 1e3
              else f"{vehicle.weight_n:.4g} N")
    return (f"$W$ = {weight}, $h$ = {vehicle.cg_height_m:g} m, "
            f"$B$ = {vehicle.tread_m:g} m, $l$ = {vehicle.track_length_m:g} m, "
            f"$b$ = {vehicle.track_width_m:g} m;  $c$ = {soil.cohesion_pa / 1e3:g} kPa, "
            f"$\\varphi$ = {soil.friction_angle_deg:g}°, "
            f"$K$ = {soil.shear_deformation_modulus_m * 100:g} cm, $\\mu_r$ = {mu_r:.3g}")


def plot_gonogo_map(batch: TurnBatch, vehicle: Vehicle, soil: Soil, path) -> Path:
    """The go/no-go map of a ``solve_grid`` result as a PNG at ``path``.

    Radius [m] on a log x axis, speed [m/s] on y; cells coloured by verdict
    (traversable or the failure reason), contours of the larger track
    utilisation |F|/F_max inside the traversable region, the traversability
    boundary as a thick line, and R = B/2 (inner track at rest) dotted.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    speeds, radii = batch.speed_m_s[:, 0], batch.radius_m[0, :]
    codes = category_codes(batch)
    fig = _figure(10.5, 6.4)
    ax = fig.add_subplot()
    cmap = ListedColormap(CATEGORY_COLOURS)
    norm = BoundaryNorm(np.arange(len(CATEGORIES) + 1) - 0.5, cmap.N)
    ax.pcolormesh(_edges(radii, log=True), _edges(speeds, log=False), codes, cmap=cmap, norm=norm)
    ax.set_xscale("log")
    handles = [Patch(facecolor=colour, edgecolor="0.5",
                     label=f"{name.replace('_', ' ')} ({_share(codes == k)})")
               for k, (name, colour) in enumerate(zip(CATEGORIES, CATEGORY_COLOURS))]
    util = max_utilisation(batch)
    if util.count() > 3:
        cs = ax.contour(radii, speeds, util, levels=[0.25, 0.5, 0.75, 0.9, 0.95], colors="0.15",
                        linewidths=0.8, linestyles="--")
        ax.clabel(cs, fmt="%.2f", fontsize=7)
        handles.append(Line2D([], [], color="0.15", lw=0.8, ls="--",
                              label="max track utilisation $|F|/F_{\\max}$"))
    if 0 < batch.traversable.sum() < batch.traversable.size:
        ax.contour(radii, speeds, batch.traversable.astype(float), levels=[0.5], colors="k",
                   linewidths=2.2)
        handles.append(Line2D([], [], color="k", lw=2.2, label="traversability boundary"))
    half_tread = vehicle.tread_m / 2
    if radii[0] < half_tread < radii[-1]:
        ax.axvline(half_tread, color="k", lw=0.8, ls=":")
        handles.append(Line2D([], [], color="k", lw=0.8, ls=":", label="$R = B/2$ (inner track at rest)"))
    ax.set_xlabel("turning radius of the CG, $R$ [m]")
    ax.set_ylabel("CG speed, $V$ [m/s]")
    ax.set_title(f"Go/no-go map: vehicle '{vehicle.name}' on soil '{soil.name}', {batch.turn} turn",
                 fontsize=11)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
              title="verdict (share of grid)", title_fontsize=8, frameon=False)
    mu_r = float(batch.mu_r.compressed()[0])
    _caption(fig, f"{_describe(vehicle, soil, mu_r)}. Steady-state turn with the general-theory "
                  "$\\mu_t$ (Al-Milli et al. 2010). Verdict rules, first match wins: lateral skid "
                  "($a/g$ beyond the soil's lateral strength $\\tan\\varphi + 2blc/W$, or turn-centre "
                  "shift $s_0 \\geq R$), rollover (inner track unloaded), immobilised (a driving track "
                  "asks more than $F$ at 100 % slip), inner-track skid (a braking track asks more than "
                  "$F_{\\max}$).")
    return _save(fig, path)


def _share(selected: np.ndarray) -> str:
    share = 100.0 * selected.mean()
    return "none" if share == 0 else ("< 1 %" if share < 1 else f"{share:.0f} %")


def _edges(centres: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around grid centres (geometric midpoints on a log axis)."""
    c = np.log(centres) if log else centres
    mid = 0.5 * (c[1:] + c[:-1])
    e = np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])
    return np.exp(e) if log else e


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


# ------------------------------------------------------------- the paper's figures

PAPER_SPEEDS = (0.0447, 2.235, 4.47)
"""CG speeds [m/s] of the paper's Figs 2, 6 and 7 (0.1, 5 and 10 mph)."""
KAR_MU_T = 0.45
"""The constant lateral resistance coefficient [-] of the paper's Fig 2."""
FIG8_SPEEDS = (0.5, 2.0, 4.0)
"""CG speeds [m/s] of our Fig 8 (the paper does not give Ehlert's test speed)."""
FIG12_SPEED = 2.0
"""CG speed [m/s] of the paper's Fig 12."""
FIG12_SWEEPS = (
    ("track_length_m", "track length $l$", (2.5, 3.1, 4.7, 5.5)),
    ("tread_m", "tread $B$", (1.0, 1.6, 3.0, 3.6)),
    ("track_width_m", "track width $b$", (0.1, 0.3, 1.0)),
    ("cg_height_m", "CG height $h$", (0.6, 2.0, 2.6)),
)
"""(Vehicle field, label, values [m]) of the four panels of the paper's Fig 12."""
FIGURE_RADII = np.geomspace(1.0, 200.0, 161)
"""The R axis [m] of every figure."""
_SPEED_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def _shown(batch: TurnBatch, key: str, scale: float = 1.0) -> np.ma.MaskedArray:
    """``batch.<key> / scale`` where the verdict is traversable, masked (a gap) elsewhere."""
    return np.ma.masked_where(~batch.traversable, batch.values[key]) / scale


def _row(grid: TurnBatch, i: int) -> TurnBatch:
    """Row i (speed i) of a ``solve_grid`` result as a 1-D ``TurnBatch`` over the radii."""
    return TurnBatch(speed_m_s=grid.speed_m_s[i], radius_m=grid.radius_m[i],
                     traversable=grid.traversable[i], reason=grid.reason[i],
                     values={k: v[i] for k, v in grid.values.items()}, turn=grid.turn)


def _kar():
    return load_vehicle("kar"), load_soil("kar-dry-sand")


def _chiang():
    return load_vehicle("chiang"), load_soil("ehlert-sandy-loam")


def _style_r_axis(ax) -> None:
    ax.set_xscale("log")
    ax.set_xlim(FIGURE_RADII[0], FIGURE_RADII[-1])
    ax.set_xlabel("turning radius of the CG, $R$ [m]")
    ax.grid(True, which="both", lw=0.3, color="0.85")
    ax.axhline(0, color="0.4", lw=0.6)


def _speed_legend(ax, speeds, solid: str, dashed: str, **kwargs) -> None:
    """Legend: one colour per speed, solid/dashed for the two quantities."""
    from matplotlib.lines import Line2D
    ax.legend(handles=[Line2D([], [], color=c, label=f"$V$ = {s:g} m/s")
                       for s, c in zip(speeds, _SPEED_COLOURS)]
              + [Line2D([], [], color="k", label=solid), Line2D([], [], color="k", ls="--", label=dashed)],
              fontsize=8, **kwargs)


def _mark_failures(ax, radii, reasons) -> None:
    """Grey bands over the radii where the verdict failed, labelled by reason."""
    from matplotlib.transforms import blended_transform_factory
    trans = blended_transform_factory(ax.transData, ax.transAxes)
    edges = _edges(radii, log=True)
    k = 0
    while k < radii.size:
        if reasons[k] is None:
            k += 1
            continue
        j = k
        while j + 1 < radii.size and reasons[j + 1] == reasons[k]:
            j += 1
        ax.axvspan(edges[k], edges[j + 1], color="0.5", alpha=0.15, lw=0)
        ax.text(math.sqrt(radii[k] * radii[j]), 0.03, reasons[k].replace("_", " "), transform=trans,
                rotation=90, fontsize=7, ha="center", va="bottom", color="0.3")
        k = j + 1


def figure_2(path) -> Path:
    """Paper Fig 2: F_o, F_i [kN] against R [m] for Kar's vehicle with constant mu_t = 0.45,
    and the difference F_o - F_i beside the general theory's."""
    vehicle, soil = _kar()
    const = solve_grid(vehicle, soil, PAPER_SPEEDS, FIGURE_RADII, lateral=ConstantMuT(KAR_MU_T))
    general = solve_grid(vehicle, soil, PAPER_SPEEDS, FIGURE_RADII)
    mu_r = float(const.mu_r.compressed()[0])
    fig = _figure(11.5, 5.2)
    ax_f, ax_gap = fig.subplots(1, 2)
    for i, colour in enumerate(_SPEED_COLOURS):
        row = _row(const, i)
        fo, fi = _shown(row, "thrust_outer_n", 1e3), _shown(row, "thrust_inner_n", 1e3)
        ax_f.plot(FIGURE_RADII, fo, color=colour, lw=1.6)
        ax_f.plot(FIGURE_RADII, fi, color=colour, lw=1.6, ls="--")
        ax_gap.plot(FIGURE_RADII, fo - fi, color=colour, lw=1.6)
        row = _row(general, i)
        ax_gap.plot(FIGURE_RADII, _shown(row, "thrust_outer_n", 1e3) - _shown(row, "thrust_inner_n", 1e3),
                    color=colour, lw=1.2, ls="--")
    ax_f.set_ylabel("track thrust [kN]")
    ax_f.set_title(f"(a) outer $F_o$ and inner $F_i$, constant $\\mu_t$ = {KAR_MU_T}", fontsize=10)
    _speed_legend(ax_f, PAPER_SPEEDS, "outer $F_o$", "inner $F_i$")
    ax_gap.set_ylabel("$F_o - F_i$ [kN]")
    ax_gap.set_title("(b) thrust difference $F_o - F_i$", fontsize=10)
    _speed_legend(ax_gap, PAPER_SPEEDS, f"constant $\\mu_t$ = {KAR_MU_T}",
                  "general theory (Figs 6, 7)", loc="lower left")
    for ax in (ax_f, ax_gap):
        _style_r_axis(ax)
    ax_gap.set_ylim(bottom=0)
    fig.suptitle(f"Fig 2: track thrusts with a constant $\\mu_t$ = {KAR_MU_T} (Kar's vehicle on "
                 "Kar's dry sand)", fontsize=11)
    _caption(fig, f"{_describe(vehicle, soil, mu_r)}. $\\mu_r$ = {mu_r:.4f} is computed from the cone "
                  "index 828 kPa (eq 10); the paper rounds it to 0.076. Missing stretches are failed "
                  "verdicts, all lateral skid ($a/g \\geq \\mu_t$, or turn-centre shift "
                  "$s_0 = l a / (2 \\mu_t g) \\geq R$). With $\\mu_t$ fixed, $F_o - F_i$ never falls "
                  "as $R$ grows (flat at 0.0447 m/s, rising at speed); the field data and the general "
                  "theory (dashed in b) have it falling: the paper's case against a constant $\\mu_t$.")
    return _save(fig, path)


def figure_6(path) -> Path:
    """Paper Fig 6: general-theory mu_t [-] against R [m] for Kar's vehicle, with Wong's curve."""
    vehicle, soil = _kar()
    grid = solve_grid(vehicle, soil, PAPER_SPEEDS, FIGURE_RADII)
    wong = solve_turns(vehicle, soil, PAPER_SPEEDS[0], FIGURE_RADII, lateral=WongEmpirical())
    # Wong's mu_t at R = B/2 is its mu_t,max
    mu_max = solve_turn(vehicle, soil, PAPER_SPEEDS[0], vehicle.tread_m / 2, lateral=WongEmpirical()).mu_t
    fig = _figure(8.5, 5.6)
    ax = fig.add_subplot()
    for i, (speed, colour) in enumerate(zip(PAPER_SPEEDS, _SPEED_COLOURS)):
        ax.plot(FIGURE_RADII, _shown(_row(grid, i), "mu_t"), color=colour, lw=1.8,
                label=f"general theory, $V$ = {speed:g} m/s")
    ax.plot(FIGURE_RADII, _shown(wong, "mu_t"), color="0.3", lw=1.4, ls="--",
            label=f"Wong's empirical $\\mu_{{t,\\max}}/(0.925 + 0.15\\,R/B)$, "
                  f"$\\mu_{{t,\\max}}$ = {mu_max:.3f}")
    ax.axhline(KAR_MU_T, color="0.5", lw=1.0, ls=":", label=f"constant $\\mu_t$ = {KAR_MU_T} (Fig 2)")
    _style_r_axis(ax)
    ax.set_ylim(bottom=0)
    ax.set_ylabel("lateral resistance coefficient $\\mu_t$ [-]")
    ax.legend(fontsize=8)
    fig.suptitle("Fig 6: $\\mu_t$ from the soft-soil general theory (Kar's vehicle on Kar's dry sand)",
                 fontsize=11)
    _caption(fig, "$\\mu_t$ is the fixed point of eq 30. It falls with $R$ (except at and just above "
                  f"the pivot radius $B/2$ = {vehicle.tread_m / 2:.3g} m) and at tight radii it grows "
                  "with speed; at large $R$ the speeds agree. Gaps are failed verdicts (lateral or "
                  "inner-track skid). Wong's $\\mu_{t,\\max} = \\tan\\varphi + 2blc/W$, the soil's "
                  "lateral strength.")
    return _save(fig, path)


def figure_7(path) -> Path:
    """Paper Fig 7: general-theory F_o, F_i [kN] against R [m] with F_max, one panel per speed."""
    from matplotlib.lines import Line2D
    vehicle, soil = _kar()
    grid = solve_grid(vehicle, soil, PAPER_SPEEDS, FIGURE_RADII)
    fig = _figure(13.0, 5.0)
    axes = fig.subplots(1, 3, sharey=True)
    for i, (ax, speed) in enumerate(zip(axes, PAPER_SPEEDS)):
        row = _row(grid, i)
        ax.plot(FIGURE_RADII, _shown(row, "thrust_outer_n", 1e3), color="tab:red", lw=1.7)
        ax.plot(FIGURE_RADII, _shown(row, "thrust_inner_n", 1e3), color="tab:blue", lw=1.7)
        ax.plot(FIGURE_RADII, grid.fmax_outer_n[i] / 1e3, color="tab:red", lw=1.0, ls=":")
        ax.plot(FIGURE_RADII, -grid.fmax_inner_n[i] / 1e3, color="tab:blue", lw=1.0, ls=":")
        _mark_failures(ax, FIGURE_RADII, grid.reason[i])
        _style_r_axis(ax)
        ax.set_title(f"$V$ = {speed:g} m/s", fontsize=10)
    axes[0].set_ylabel("track thrust [kN]")
    axes[0].legend(handles=[Line2D([], [], color="tab:red", label="outer $F_o$"),
                            Line2D([], [], color="tab:blue", label="inner $F_i$"),
                            Line2D([], [], color="tab:red", ls=":", label="$+F_{\\max,o}$"),
                            Line2D([], [], color="tab:blue", ls=":", label="$-F_{\\max,i}$")],
                   fontsize=8, loc="center right")
    mu_r = float(grid.mu_r.compressed()[0])
    full_slip = thrust_at_full_slip(1.0, vehicle, soil)  # F(100 % slip) / F_max
    fig.suptitle("Fig 7: track thrusts from the general theory, with the shear strengths $F_{\\max}$ "
                 "(Kar's vehicle on Kar's dry sand)", fontsize=11)
    _caption(fig, f"{_describe(vehicle, soil, mu_r)}. $F_{{\\max,j}} = blc + W_j \\tan\\varphi$ with "
                  "the load transfer $W_{o,i} = W/2 \\pm h W a / (B g)$. A driving track gives at most "
                  f"$F$(100 % slip) = {full_slip:.3f} $F_{{\\max}}$ here. Shaded: failed verdicts, "
                  "no forces.")
    return _save(fig, path)


def figure_8(path) -> Path:
    """Paper Fig 8: sprocket torques T_o, T_i [kN m] against R [m], Chiang's vehicle on Ehlert's soil."""
    vehicle, soil = _chiang()
    grid = solve_grid(vehicle, soil, FIG8_SPEEDS, FIGURE_RADII)
    fig = _figure(8.5, 5.8)
    ax = fig.add_subplot()
    for i, colour in enumerate(_SPEED_COLOURS):
        row = _row(grid, i)
        ax.plot(FIGURE_RADII, _shown(row, "torque_outer_nm", 1e3), color=colour, lw=1.7)
        ax.plot(FIGURE_RADII, _shown(row, "torque_inner_nm", 1e3), color=colour, lw=1.7, ls="--")
    _style_r_axis(ax)
    ax.set_ylabel("sprocket torque $T = F r$ [kN m]")
    _speed_legend(ax, FIG8_SPEEDS, "outer $T_o$", "inner $T_i$")
    mu_r = float(grid.mu_r.compressed()[0])
    fig.suptitle("Fig 8: sprocket torques, Chiang's vehicle on Ehlert's dry sandy loam (model only)",
                 fontsize=11)
    _caption(fig, f"{_describe(vehicle, soil, mu_r)} ($K$ assumed, as in the paper). Model curves "
                  "only: we do not have Ehlert et al.'s field measurements (the paper reports 6 % "
                  "outer and 3 % inner mean error against them), and the paper does not state the "
                  "test speed, so three speeds are shown. Gaps are failed verdicts (lateral skid).")
    return _save(fig, path)


def figure_12(path) -> Path:
    """Paper Fig 12: F_o, F_i [kN] against R [m] for Chiang's vehicle at 2 m/s, one of l, B, b, h
    varied per panel."""
    from matplotlib.lines import Line2D
    vehicle, soil = _chiang()
    fig = _figure(12.0, 9.4)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
    base = solve_turns(vehicle, soil, FIG12_SPEED, FIGURE_RADII)
    for ax, letter, (field, label, values) in zip(axes, "abcd", FIG12_SWEEPS):
        handles = []
        sweep = parameter_sweep(vehicle, soil, field, values, FIG12_SPEED, FIGURE_RADII)
        for (variant, batch), colour in zip(sweep, colours):
            ax.plot(FIGURE_RADII, _shown(batch, "thrust_outer_n", 1e3), color=colour, lw=1.5)
            ax.plot(FIGURE_RADII, _shown(batch, "thrust_inner_n", 1e3), color=colour, lw=1.5, ls="--")
            handles.append(Line2D([], [], color=colour, label=f"{getattr(variant, field):g} m"))
        ax.plot(FIGURE_RADII, _shown(base, "thrust_outer_n", 1e3), color="k", lw=1.8)
        ax.plot(FIGURE_RADII, _shown(base, "thrust_inner_n", 1e3), color="k", lw=1.8, ls="--")
        handles.append(Line2D([], [], color="k", label=f"{getattr(vehicle, field):g} m (Ehlert)"))
        _style_r_axis(ax)
        ax.set_title(f"({letter}) {label}", fontsize=10)
        ax.set_ylabel("track thrust [kN]")
        ax.legend(handles=handles, fontsize=8, title=label, title_fontsize=8, ncol=2)
    for ax in axes[:2]:
        ax.set_xlabel("")
    mu_r = float(base.mu_r.compressed()[0])
    fig.suptitle(f"Fig 12: outer (solid) and inner (dashed) track thrusts at $V$ = {FIG12_SPEED:g} m/s, "
                 "one parameter of Chiang's vehicle varied at a time (Ehlert's dry sandy loam)",
                 fontsize=11)
    _caption(fig, f"Baseline (black, 'Ehlert'): {_describe(vehicle, soil, mu_r)}. $\\mu_r$ is "
                  "recomputed for each variant (the cone-index numeric depends on $b$ and $l$: "
                  "$b$ = 0.1 m gives $\\mu_r$ = 0.23, hence both thrusts positive at large $R$). "
                  "Gaps are failed verdicts: lateral skid at the tightest radii, and over a range of "
                  "tight radii inner-track skid for the narrow tread $B$ = 1.0 m and immobilisation "
                  "for $b$ = 0.1 m and $h$ = 0.6 m.")
    return _save(fig, path)


FIGURES = {
    "fig02_thrusts_constant_mu_t.png": figure_2,
    "fig06_mu_t.png": figure_6,
    "fig07_thrusts_general_theory.png": figure_7,
    "fig08_sprocket_torques_chiang.png": figure_8,
    "fig12_design_parameters.png": figure_12,
}
"""PNG file name -> function drawing it (``function(path) -> Path``)."""
