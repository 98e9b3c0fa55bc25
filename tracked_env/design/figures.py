"""The paper's figures (docs/model.md §8), and the slope limits across the catalogue soils
(§9), as PNGs: ``FIGURES`` maps a file name to the function drawing it. Captions and
titles are built from the data shown."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tracked_env.design.gonogo import CATEGORIES, CATEGORY_COLOURS, solve_grid
from tracked_env.design.limits import ACCEL_STEP_M_S2, ANGLE_STEP_DEG, slope_limits
from tracked_env.design.plotting import cell_edges, describe, finish, new_figure, reason_words
from tracked_env.design.sweeps import parameter_sweep
from tracked_env.physics.catalogue import load_soil, load_vehicle, soil_names
from tracked_env.physics.params import G
from tracked_env.physics.solver import (
    REASONS,
    ConstantMuT,
    GeneralTheory,
    TurnBatch,
    WongEmpirical,
    solve_turn,
    solve_turns,
)
from tracked_env.physics.terramechanics import thrust_at_full_slip

PAPER_SPEEDS = (0.0447, 2.235, 4.47)
"""CG speeds [m/s] of the paper's Figs 2, 6 and 7 (0.1, 5 and 10 mph)."""
KAR_MU_T = 0.45
"""The constant lateral resistance coefficient [-] of the paper's Fig 2."""
PAPER_KAR_MU_R = 0.076
"""The paper's (rounded) motion resistance coefficient [-] of Kar's vehicle on Kar's sand."""
FIG8_SPEEDS = (0.5, 2.0, 4.0)
"""CG speeds [m/s] of our Fig 8 (the paper does not give Ehlert's test speed)."""
PAPER_FIG8_ERRORS = (0.06, 0.03)
"""Mean relative error [-] of the paper's outer and inner sprocket torques against Ehlert
et al.'s field data (quoted in the Fig 8 caption; we do not have the data)."""
FIG12_SPEED = 2.0
"""CG speed [m/s] of the paper's Fig 12."""
FIG12_SWEEPS = (
    ("track_length_m", "track length", "$l$", (2.5, 3.1, 4.7, 5.5)),
    ("tread_m", "tread", "$B$", (1.0, 1.6, 3.0, 3.6)),
    ("track_width_m", "track width", "$b$", (0.1, 0.3, 1.0)),
    ("cg_height_m", "CG height", "$h$", (0.6, 2.0, 2.6)),
)
"""(Vehicle field, label, symbol, values [m]) of the four panels of the paper's Fig 12."""
FIGURE_RADII = np.geomspace(1.0, 200.0, 161)
"""The R axis [m] of every figure."""
_SPEED_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def _shown(batch: TurnBatch, key: str, scale: float = 1.0) -> np.ma.MaskedArray:
    """``batch.<key> / scale`` where the verdict is traversable, masked (a gap) elsewhere."""
    return np.ma.masked_where(~batch.traversable, batch.values[key]) / scale


def _row(grid: TurnBatch, i: int) -> TurnBatch:
    """Row i (speed i) of a ``solve_grid`` result as a 1-D ``TurnBatch`` over the radii."""
    return TurnBatch(
        speed_m_s=grid.speed_m_s[i],
        radius_m=grid.radius_m[i],
        grade_rad=grid.grade_rad[i],
        side_slope_rad=grid.side_slope_rad[i],
        acceleration_m_s2=grid.acceleration_m_s2[i],
        traversable=grid.traversable[i],
        reason=grid.reason[i],
        values={k: v[i] for k, v in grid.values.items()},
        turn=grid.turn,
    )


def _kar():
    return load_vehicle("kar"), load_soil("kar-dry-sand")


def _kar_grid(lateral=GeneralTheory()):
    """Kar's vehicle, Kar's sand and their grid over ``PAPER_SPEEDS`` x ``FIGURE_RADII``."""
    vehicle, soil = _kar()
    return vehicle, soil, solve_grid(vehicle, soil, PAPER_SPEEDS, FIGURE_RADII, lateral=lateral)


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

    ax.legend(
        handles=[Line2D([], [], color=c, label=f"$V$ = {s:g} m/s") for s, c in zip(speeds, _SPEED_COLOURS)]
        + [Line2D([], [], color="k", label=solid), Line2D([], [], color="k", ls="--", label=dashed)],
        fontsize=8,
        **kwargs,
    )


def _mark_failures(ax, radii, reasons) -> None:
    """Grey bands over the radii where the verdict failed, labelled by reason."""
    from matplotlib.transforms import blended_transform_factory

    trans = blended_transform_factory(ax.transData, ax.transAxes)
    edges = cell_edges(radii, log=True)
    k = 0
    while k < radii.size:
        if reasons[k] is None:
            k += 1
            continue
        j = k
        while j + 1 < radii.size and reasons[j + 1] == reasons[k]:
            j += 1
        ax.axvspan(edges[k], edges[j + 1], color="0.5", alpha=0.15, lw=0)
        ax.text(
            math.sqrt(radii[k] * radii[j]),
            0.03,
            reasons[k].replace("_", " "),
            transform=trans,
            rotation=90,
            fontsize=7,
            ha="center",
            va="bottom",
            color="0.3",
        )
        k = j + 1


def figure_2(path) -> Path:
    """Paper Fig 2: F_o, F_i [kN] against R [m] for Kar's vehicle with constant mu_t = 0.45,
    and the difference F_o - F_i beside the general theory's."""
    vehicle, soil, const = _kar_grid(ConstantMuT(KAR_MU_T))
    general = solve_grid(vehicle, soil, PAPER_SPEEDS, FIGURE_RADII)
    mu_r = float(const.mu_r.compressed()[0])
    fig = new_figure(11.5, 5.2)
    ax_f, ax_gap = fig.subplots(1, 2)
    for i, colour in enumerate(_SPEED_COLOURS):
        row = _row(const, i)
        fo, fi = _shown(row, "thrust_outer_n", 1e3), _shown(row, "thrust_inner_n", 1e3)
        ax_f.plot(FIGURE_RADII, fo, color=colour, lw=1.6)
        ax_f.plot(FIGURE_RADII, fi, color=colour, lw=1.6, ls="--")
        ax_gap.plot(FIGURE_RADII, fo - fi, color=colour, lw=1.6)
        row = _row(general, i)
        ax_gap.plot(
            FIGURE_RADII,
            _shown(row, "thrust_outer_n", 1e3) - _shown(row, "thrust_inner_n", 1e3),
            color=colour,
            lw=1.2,
            ls="--",
        )
    ax_f.set_ylabel("track thrust [kN]")
    ax_f.set_title(f"(a) outer $F_o$ and inner $F_i$, constant $\\mu_t$ = {KAR_MU_T}", fontsize=10)
    _speed_legend(ax_f, PAPER_SPEEDS, "outer $F_o$", "inner $F_i$")
    ax_gap.set_ylabel("$F_o - F_i$ [kN]")
    ax_gap.set_title("(b) thrust difference $F_o - F_i$", fontsize=10)
    _speed_legend(
        ax_gap,
        PAPER_SPEEDS,
        f"constant $\\mu_t$ = {KAR_MU_T}",
        "general theory (Figs 6, 7)",
        loc="lower left",
    )
    for ax in (ax_f, ax_gap):
        _style_r_axis(ax)
    ax_gap.set_ylim(bottom=0)
    return finish(
        fig,
        path,
        f"Fig 2: track thrusts with a constant $\\mu_t$ = {KAR_MU_T} (Kar's vehicle on Kar's dry sand)",
        f"{describe(vehicle, soil, mu_r)}. $\\mu_r$ = {mu_r:.4f} is computed from the cone index "
        f"{soil.cone_index_pa / 1e3:g} kPa (eq 10); the paper rounds it to {PAPER_KAR_MU_R}. Missing "
        f"stretches are failed verdicts ({reason_words(const.reason)}; lateral skid is "
        "$a/g \\geq \\mu_t$, or turn-centre shift $s_0 = l a / (2 \\mu_t g) \\geq R$). With "
        f"$\\mu_t$ fixed, $F_o - F_i$ never falls as $R$ grows (flat at {PAPER_SPEEDS[0]:g} m/s, "
        "rising at speed); the field data and the general theory (dashed in b) have it falling: "
        "the paper's case against a constant $\\mu_t$.",
    )


def figure_6(path) -> Path:
    """Paper Fig 6: general-theory mu_t [-] against R [m] for Kar's vehicle, with Wong's curve."""
    vehicle, soil, grid = _kar_grid()
    wong = solve_turns(vehicle, soil, PAPER_SPEEDS[0], FIGURE_RADII, lateral=WongEmpirical())
    # Wong's mu_t at R = B/2 is its mu_t,max
    mu_max = solve_turn(vehicle, soil, PAPER_SPEEDS[0], vehicle.tread_m / 2, lateral=WongEmpirical()).mu_t
    fig = new_figure(8.5, 5.6)
    ax = fig.add_subplot()
    for i, (speed, colour) in enumerate(zip(PAPER_SPEEDS, _SPEED_COLOURS)):
        ax.plot(
            FIGURE_RADII,
            _shown(_row(grid, i), "mu_t"),
            color=colour,
            lw=1.8,
            label=f"general theory, $V$ = {speed:g} m/s",
        )
    ax.plot(
        FIGURE_RADII,
        _shown(wong, "mu_t"),
        color="0.3",
        lw=1.4,
        ls="--",
        label=f"Wong's empirical $\\mu_{{t,\\max}}/(0.925 + 0.15\\,R/B)$, $\\mu_{{t,\\max}}$ = {mu_max:.3f}",
    )
    ax.axhline(KAR_MU_T, color="0.5", lw=1.0, ls=":", label=f"constant $\\mu_t$ = {KAR_MU_T} (Fig 2)")
    _style_r_axis(ax)
    ax.set_ylim(bottom=0)
    ax.set_ylabel("lateral resistance coefficient $\\mu_t$ [-]")
    ax.legend(fontsize=8)
    return finish(
        fig,
        path,
        "Fig 6: $\\mu_t$ from the soft-soil general theory (Kar's vehicle on Kar's dry sand)",
        "$\\mu_t$ is the fixed point of eq 30. It falls with $R$ (except at and just above the pivot "
        f"radius $B/2$ = {vehicle.tread_m / 2:.3g} m) and at tight radii it grows with speed; at "
        f"large $R$ the speeds agree. Gaps are failed verdicts ({reason_words(grid.reason)}). "
        "Wong's $\\mu_{t,\\max} = \\tan\\varphi + 2blc/W$, the soil's lateral strength.",
    )


def figure_7(path) -> Path:
    """Paper Fig 7: general-theory F_o, F_i [kN] against R [m] with F_max, one panel per speed."""
    from matplotlib.lines import Line2D

    vehicle, soil, grid = _kar_grid()
    fig = new_figure(13.0, 5.0)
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
    axes[0].legend(
        handles=[
            Line2D([], [], color="tab:red", label="outer $F_o$"),
            Line2D([], [], color="tab:blue", label="inner $F_i$"),
            Line2D([], [], color="tab:red", ls=":", label="$+F_{\\max,o}$"),
            Line2D([], [], color="tab:blue", ls=":", label="$-F_{\\max,i}$"),
        ],
        fontsize=8,
        loc="center right",
    )
    mu_r = float(grid.mu_r.compressed()[0])
    full_slip = thrust_at_full_slip(1.0, vehicle, soil)  # F(100 % slip) / F_max
    return finish(
        fig,
        path,
        "Fig 7: track thrusts from the general theory, with the shear strengths "
        "$F_{\\max}$ (Kar's vehicle on Kar's dry sand)",
        f"{describe(vehicle, soil, mu_r)}. $F_{{\\max,j}} = blc + W_j \\tan\\varphi$ with the load "
        "transfer $W_{o,i} = W/2 \\pm h W a / (B g)$. A driving track gives at most "
        f"$F$(100 % slip) = {full_slip:.3f} $F_{{\\max}}$ here. Shaded: failed verdicts, no forces.",
    )


def figure_8(path) -> Path:
    """Paper Fig 8: sprocket torques T_o, T_i [kN m] against R [m], Chiang's vehicle on Ehlert's soil."""
    vehicle, soil = _chiang()
    grid = solve_grid(vehicle, soil, FIG8_SPEEDS, FIGURE_RADII)
    fig = new_figure(8.5, 5.8)
    ax = fig.add_subplot()
    for i, colour in enumerate(_SPEED_COLOURS):
        row = _row(grid, i)
        ax.plot(FIGURE_RADII, _shown(row, "torque_outer_nm", 1e3), color=colour, lw=1.7)
        ax.plot(FIGURE_RADII, _shown(row, "torque_inner_nm", 1e3), color=colour, lw=1.7, ls="--")
    _style_r_axis(ax)
    ax.set_ylabel("sprocket torque $T = F r$ [kN m]")
    _speed_legend(ax, FIG8_SPEEDS, "outer $T_o$", "inner $T_i$")
    mu_r = float(grid.mu_r.compressed()[0])
    err_o, err_i = PAPER_FIG8_ERRORS
    return finish(
        fig,
        path,
        "Fig 8: sprocket torques, Chiang's vehicle on Ehlert's dry sandy loam (model only)",
        f"{describe(vehicle, soil, mu_r)} ($K$ assumed, as in the paper). Model curves only: we do "
        f"not have Ehlert et al.'s field measurements (the paper reports {err_o:.0%} outer and "
        f"{err_i:.0%} inner mean error against them), and the paper does not state the test speed, "
        f"so {len(FIG8_SPEEDS)} speeds are shown. Gaps are failed verdicts "
        f"({reason_words(grid.reason)}).",
    )


def figure_12(path) -> Path:
    """Paper Fig 12: F_o, F_i [kN] against R [m] for Chiang's vehicle at 2 m/s, one of l, B, b, h
    varied per panel."""
    from matplotlib.lines import Line2D

    vehicle, soil = _chiang()
    fig = new_figure(12.0, 9.4)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
    base = solve_turns(vehicle, soil, FIG12_SPEED, FIGURE_RADII)
    variants = []  # (symbol, value [m], TurnBatch) of every curve but the baseline
    for ax, letter, (field, label, symbol, values) in zip(axes, "abcd", FIG12_SWEEPS):
        handles = []
        sweep = parameter_sweep(vehicle, soil, field, values, FIG12_SPEED, FIGURE_RADII)
        for (variant, batch), colour in zip(sweep, colours):
            ax.plot(FIGURE_RADII, _shown(batch, "thrust_outer_n", 1e3), color=colour, lw=1.5)
            ax.plot(FIGURE_RADII, _shown(batch, "thrust_inner_n", 1e3), color=colour, lw=1.5, ls="--")
            handles.append(Line2D([], [], color=colour, label=f"{getattr(variant, field):g} m"))
            variants.append((symbol, getattr(variant, field), batch))
        ax.plot(FIGURE_RADII, _shown(base, "thrust_outer_n", 1e3), color="k", lw=1.8)
        ax.plot(FIGURE_RADII, _shown(base, "thrust_inner_n", 1e3), color="k", lw=1.8, ls="--")
        handles.append(Line2D([], [], color="k", label=f"{getattr(vehicle, field):g} m (Ehlert)"))
        _style_r_axis(ax)
        ax.set_title(f"({letter}) {label} {symbol}", fontsize=10)
        ax.set_ylabel("track thrust [kN]")
        ax.legend(handles=handles, fontsize=8, title=f"{label} {symbol}", title_fontsize=8, ncol=2)
    for ax in axes[:2]:
        ax.set_xlabel("")
    mu_r = float(base.mu_r.compressed()[0])
    return finish(
        fig,
        path,
        f"Fig 12: outer (solid) and inner (dashed) track thrusts at $V$ = {FIG12_SPEED:g} "
        "m/s, one parameter of Chiang's vehicle varied at a time (Ehlert's dry sandy loam)",
        f"Baseline (black, 'Ehlert'): {describe(vehicle, soil, mu_r)}. {_fig12_mu_r(variants)} "
        f"Gaps are failed verdicts: {reason_words(base.reason) or 'none'} for the baseline; "
        f"{_fig12_failures(variants)}.",
    )


def _fig12_mu_r(variants) -> str:
    """Caption sentence on the variants' mu_r: the largest, and its thrusts at the largest R."""
    symbol, value, batch = max(variants, key=lambda v: float(v[2].mu_r.compressed()[0]))
    top = float(batch.mu_r.compressed()[0])
    both = bool(batch.traversable[-1]) and min(batch.thrust_outer_n[-1], batch.thrust_inner_n[-1]) > 0
    return (
        f"$\\mu_r$ is recomputed for each variant (it depends on $b$ and $l$): {symbol} = "
        f"{value:g} m gives the largest, $\\mu_r$ = {top:.2g}"
        + (", hence both thrusts positive at large $R$." if both else ".")
    )


def _fig12_failures(variants) -> str:
    """Which variants fail, and how, over the R axis: "lateral skid for every variant; ..."."""
    names = [f"{symbol} = {value:g} m" for symbol, value, _ in variants]
    failing = {
        reason: [name for name, (_, _, batch) in zip(names, variants) if reason in batch.reason]
        for reason in REASONS
    }
    parts = []
    for reason, which in failing.items():
        if not which:
            continue
        others = [name for name in names if name not in which]
        who = (
            "every variant"
            if not others
            else "every variant but " + ", ".join(others)
            if len(others) < len(which)
            else ", ".join(which)
        )
        parts.append(f"{reason.replace('_', ' ')} for {who}")
    return "; ".join(parts) or "none for the variants"


SLOPE_LIMITS_VEHICLE = "kar"
"""Catalogue vehicle of the slope-limits figure."""
SLOPE_LIMITS_SPEED = 1.0
"""CG speed [m/s] of the slope-limits figure (docs/model.md §9's limits are at 1 m/s)."""
_SLOPE_PANELS = (
    ("max_grade_up_deg", "up_reason", "(a) steepest grade climbed", "grade [deg]"),
    ("max_grade_down_deg", "down_reason", "(b) steepest grade descended", "grade [deg]"),
    ("max_side_slope_deg", "side_reason", "(c) steepest side slope", "side slope [deg]"),
    ("max_acceleration_m_s2", "accel_reason", "(d) hardest acceleration", "acceleration [m/s²]"),
    ("max_braking_m_s2", "braking_reason", "(e) hardest braking", "deceleration [m/s²]"),
)


def figure_slope_limits(
    path, vehicle_name: str = SLOPE_LIMITS_VEHICLE, speed: float = SLOPE_LIMITS_SPEED
) -> Path:
    """Straight-running limits (``slope_limits``) of one vehicle on every catalogue soil:
    grade up and down, side slope [deg], acceleration and braking [m/s^2], each bar
    coloured by the failure reason just past the limit (docs/model.md §9)."""
    from matplotlib.patches import Patch

    vehicle = load_vehicle(vehicle_name)
    names = soil_names()
    limits = [slope_limits(vehicle, load_soil(name), speed) for name in names]
    fig = new_figure(15.0, 0.32 * len(names) + 3.2)
    axes = fig.subplots(1, len(_SLOPE_PANELS), sharey=True)
    rows = np.arange(len(names))
    seen = set()
    for ax, (key, reason_key, title, label) in zip(axes, _SLOPE_PANELS):
        values = [getattr(lim, key) for lim in limits]
        top = max(v for v in values if v is not None) if any(v is not None for v in values) else 1.0
        for k, (value, lim) in enumerate(zip(values, limits)):
            reason = getattr(lim, reason_key)
            seen.add(reason)
            colour = CATEGORY_COLOURS[CATEGORIES.index(reason)] if reason else "0.85"
            if value is None:  # cannot run straight on level ground
                ax.text(
                    0.01 * top,
                    k,
                    "no-go on level ground",
                    va="center",
                    fontsize=6.5,
                    color=CATEGORY_COLOURS[CATEGORIES.index(reason)],
                    style="italic",
                )
                continue
            ax.barh(k, value, color=colour, edgecolor="0.35", lw=0.5, height=0.75)
            ax.text(value + 0.01 * top, k, f"{value:.3g}", va="center", fontsize=6.5)
        ax.set_xlim(0, 1.18 * top)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(label, fontsize=8)
        ax.grid(True, axis="x", lw=0.3, color="0.85")
        ax.tick_params(labelsize=7)
    axes[0].set_yticks(rows, names)
    axes[0].invert_yaxis()
    shown = [r for r in REASONS if r in seen] + ([None] if None in seen else [])
    fig.legend(
        handles=[
            Patch(
                facecolor=CATEGORY_COLOURS[CATEGORIES.index(r)] if r else "0.85",
                edgecolor="0.35",
                label=r.replace("_", " ") if r else "search bound reached",
            )
            for r in shown
        ],
        loc="outside right upper",
        fontsize=8,
        frameon=False,
    )
    ok = [(name, lim) for name, lim in zip(names, limits) if lim.max_grade_up_deg is not None]
    level_fail = [name for name, lim in zip(names, limits) if lim.max_grade_up_deg is None]
    tip = math.degrees(math.atan2(vehicle.tread_m, 2 * vehicle.cg_height_m))
    pitch = math.degrees(math.atan2(vehicle.track_length_m, 2 * vehicle.cg_height_m))

    def extreme(key, pick, unit):
        name, lim = pick(ok, key=lambda item: getattr(item[1], key))
        return f"{name} ({getattr(lim, key):.3g}{unit})"

    summary = (
        f"Steepest climb on {extreme('max_grade_up_deg', max, '°')}, least on "
        f"{extreme('max_grade_up_deg', min, '°')}; hardest braking on "
        f"{extreme('max_braking_m_s2', max, ' m/s²')}. "
        if ok
        else ""
    )
    caption = (
        f"Vehicle '{vehicle.name}': $W$ = {vehicle.weight_n / 1e3:.4g} kN, $h$ = "
        f"{vehicle.cg_height_m:g} m, $B$ = {vehicle.tread_m:g} m, $l$ = {vehicle.track_length_m:g} m, "
        f"$b$ = {vehicle.track_width_m:g} m; running straight at $V$ = {speed:g} m/s, one input "
        f"varied at a time (the others level ground at constant speed), each limit the largest "
        f"traversable multiple of {ANGLE_STEP_DEG:g}° or {ACCEL_STEP_M_S2:g} m/s² found by "
        f"bisection on the verdict (quasi-static, docs/model.md §9); a bar's colour is the verdict "
        f"one step past its limit. {summary}The vehicle tips "
        f"sideways at $\\tan\\beta = B/2h$ ({tip:.1f}°) and pitches over at "
        f"$\\tan\\theta = l/2h$ ({pitch:.1f}°) or a deceleration of $g\\,l/2h$ "
        f"({G * vehicle.track_length_m / (2 * vehicle.cg_height_m):.3g} m/s²) wherever the soil "
        f"holds that long. " + (f"No-go on level ground: {', '.join(level_fail)}." if level_fail else "")
    )
    return finish(
        fig,
        path,
        f"Slope and acceleration limits of vehicle '{vehicle.name}' on the {len(names)} catalogue soils",
        caption,
    )


FIGURES = {
    "fig02_thrusts_constant_mu_t.png": figure_2,
    "fig06_mu_t.png": figure_6,
    "fig07_thrusts_general_theory.png": figure_7,
    "fig08_sprocket_torques_chiang.png": figure_8,
    "fig12_design_parameters.png": figure_12,
    "slope_limits_kar.png": figure_slope_limits,
}
"""PNG file name -> function drawing it (``function(path) -> Path``)."""
