"""Figures and the written report of a soil fit to measured tests (``tracked-env fit-soil``,
:func:`tracked_env.physics.soil_fit.fit_soil`, docs/soil_fitting.md); SI units.

:func:`plot_shear_fit` and :func:`plot_sinkage_fit` draw the measured points, the fitted
curves and the residuals (matplotlib imported inside them only); :func:`fit_report` is the
Markdown summary (report.md): fitted values, confidence intervals, correlation, RMS residuals
against the readings' bounds, and for shear tests the peak and residual envelopes.
"""

from __future__ import annotations

import math

import numpy as np

from tracked_env.physics.soil_fit import CONFIDENCE, ParameterFit, SoilFit

LABELS = {
    "cohesion_pa": ("c", "Pa"),
    "friction_angle_deg": ("phi", "deg"),
    "shear_deformation_modulus_m": ("K", "m"),
    "bekker_n": ("n", "-"),
    "bekker_kc": ("k_c", "N/m^(n+1)"),
    "bekker_kphi": ("k_phi", "N/m^(n+2)"),
}
"""Soil field -> (symbol, unit) in the report and the figures."""


def _curve_axes(
    fig, fit: ParameterFit, xlabel: str, ylabel: str, x_scale: float, y_scale: float, level_label
):
    """Measured points (filled: fitted, hollow: past the peak, not fitted), fitted curves and
    residuals of ``fit`` on two stacked axes; returns them."""
    from matplotlib import colormaps

    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2.2, 1.0))
    cmap = colormaps["viridis"]
    c = fit.curves
    for k in range(c.n_curves):
        rows = c.curve == k
        colour = cmap(k / max(c.n_curves - 1, 1) * 0.9)
        used = rows & fit.used
        past = rows & ~fit.used
        x = c.x[rows] * x_scale
        err = None if np.isnan(c.bound[used]).any() else c.bound[used] * y_scale
        top.errorbar(
            c.x[used] * x_scale,
            c.y[used] * y_scale,
            yerr=err,
            fmt="o",
            ms=4,
            color=colour,
            label=f"{c.labels[k]} ({level_label(c.level[rows][0])})",
        )
        top.plot(c.x[past] * x_scale, c.y[past] * y_scale, "o", ms=4, mfc="none", color=colour)
        grid = np.linspace(0.0, x.max() / x_scale, 200)
        top.plot(grid * x_scale, _model_at(fit, grid, c.level[rows][0]) * y_scale, "-", color=colour, lw=1.4)
        bottom.plot(c.x[used] * x_scale, fit.residuals[used] * y_scale, "o", ms=4, color=colour)
        bottom.plot(c.x[past] * x_scale, fit.residuals[past] * y_scale, "o", ms=4, mfc="none", color=colour)
    bottom.axhline(0.0, color="0.4", lw=0.8)
    top.set_ylabel(ylabel)
    top.legend(fontsize=7, loc="best")
    bottom.set_xlabel(xlabel)
    bottom.set_ylabel("measured − fitted [kPa]")
    return top, bottom


def _model_at(fit: ParameterFit, x: np.ndarray, level: float) -> np.ndarray:
    from tracked_env.physics.soil_fit import plate_pressure, shear_stress

    v = {p: fit.value(p) for p in fit.parameters}
    if fit.curves.kind == "shear":
        return shear_stress(
            x, level, v["cohesion_pa"], v["friction_angle_deg"], v["shear_deformation_modulus_m"]
        )
    return plate_pressure(x, level, v["bekker_n"], v["bekker_kc"], v["bekker_kphi"])


def _values_text(fit: ParameterFit) -> str:
    parts = []
    for p in fit.parameters:
        sym, unit = LABELS[p]
        lo, hi = fit.interval(p)
        unit = "" if unit == "-" else f" {unit}"
        parts.append(f"{sym} = {fit.value(p):.4g}{unit} ({lo:.4g} to {hi:.4g})")
    return "; ".join(parts)


def _summary(fit: ParameterFit, over: str) -> str:
    """The caption's first sentences: values, intervals, RMS residual (and reading bound)."""
    bounds = (
        "" if fit.rms_bound is None else (f" against an RMS reading bound of {fit.rms_bound / 1e3:.3g} kPa")
    )
    return (
        f"Fit over all {over}, {int(CONFIDENCE * 100)} % intervals: {_values_text(fit)}. "
        f"RMS residual {fit.rms_residual / 1e3:.3g} kPa{bounds}."
    )


def plot_shear_fit(fit: SoilFit, path):
    """Shear stress against shear displacement (measured, fitted), residuals, and the peak and
    residual envelopes against normal stress, as a PNG at ``path``."""
    from tracked_env.design.plotting import finish, new_figure

    shear = fit.shear
    fig = new_figure(11.0, 6.6)
    left, right = fig.subfigures(1, 2, width_ratios=(1.7, 1.0))
    _curve_axes(
        left,
        shear,
        "shear displacement $j$ [mm]",
        "shear stress $\\tau$ [kPa]",
        1e3,
        1e-3,
        lambda s: f"$\\sigma$ = {s / 1e3:.4g} kPa",
    )
    ax = right.subplots()
    sigma_max = shear.curves.level.max()
    grid = np.linspace(0.0, 1.1 * sigma_max, 50)
    c, phi = shear.value("cohesion_pa"), shear.value("friction_angle_deg")
    ax.plot(
        grid / 1e3,
        (c + grid * math.tan(math.radians(phi))) / 1e3,
        "k-",
        lw=1.6,
        label=f"fit: $c$ = {c / 1e3:.3g} kPa, $\\varphi$ = {phi:.3g}°",
    )
    for env, marker, ls in ((shear.peak_envelope, "^", "--"), (shear.residual_envelope, "v", ":")):
        ax.plot(
            env.normal_stress_pa / 1e3,
            env.shear_stress_pa / 1e3,
            marker,
            color="C3" if env.name == "peak" else "C0",
            ms=7,
        )
        ax.plot(
            grid / 1e3,
            (env.cohesion_pa + grid * math.tan(math.radians(env.friction_angle_deg))) / 1e3,
            ls,
            color="C3" if env.name == "peak" else "C0",
            lw=1.2,
            label=f"{env.name}: $c$ = {env.cohesion_pa / 1e3:.3g} kPa, "
            f"$\\varphi$ = {env.friction_angle_deg:.3g}°",
        )
    ax.set_xlabel("normal stress $\\sigma$ [kPa]")
    ax.set_ylabel("shear strength [kPa]")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7, loc="upper left")
    return finish(
        fig,
        path,
        "Shear tests: Janosi–Hanamoto fit (docs/model.md §4, eq 22)",
        f"{_summary(shear, 'curves')} Filled points: each curve's rising branch up to its highest "
        "reading (fitted); hollow: past the peak (not fitted). Right: highest (peak, ▲) and last "
        "(residual, ▼) reading of each curve with their Mohr–Coulomb lines, and the fit's "
        "c + σ tan φ.",
    )


def plot_sinkage_fit(fit: SoilFit, path):
    """Plate pressure against sinkage (measured, fitted) and residuals, as a PNG at ``path``."""
    from tracked_env.design.plotting import finish, new_figure

    sink = fit.sinkage
    fig = new_figure(8.5, 6.6)
    _curve_axes(
        fig,
        sink,
        "sinkage $z$ [mm]",
        "plate pressure $p$ [kPa]",
        1e3,
        1e-3,
        lambda b: f"$b$ = {b * 1e3:.4g} mm",
    )
    return finish(
        fig,
        path,
        "Plate sinkage tests: Bekker fit $p = (k_c/b + k_\\varphi)\\,z^n$",
        f"{_summary(sink, 'plate sizes')} Filled points: each curve up to its highest pressure "
        "(fitted); hollow: past a bearing-capacity peak (not fitted).",
    )


def _fit_section(title: str, fit: ParameterFit) -> list[str]:
    lines = [
        f"## {title}",
        "",
        f"Files: {', '.join(fit.curves.sources)}; {fit.curves.n_curves} curves, "
        f"{fit.curves.x.size} readings, {int(fit.used.sum())} fitted (each curve up to and "
        f"including its highest reading), {fit.dof} degrees of freedom.",
        "",
        f"| parameter | value | {int(CONFIDENCE * 100)} % interval | sd of the fitted coordinate |",
        "|---|---|---|---|",
    ]
    for p in fit.parameters:
        sym, unit = LABELS[p]
        lo, hi = fit.interval(p)
        coord = (
            f"{fit.sd(p):.4g} (ln {unit})"
            if p in fit.log_parameters
            else f"{fit.sd(p):.4g}" + ("" if unit == "-" else f" {unit}")
        )
        flag = " (at the bound of the search)" if p in fit.at_bound else ""
        lines.append(f"| {sym} [{unit}] | {fit.value(p):.6g}{flag} | {lo:.6g} to {hi:.6g} | {coord} |")
    names = [("ln " if p in fit.log_parameters else "") + LABELS[p][0] for p in fit.parameters]
    corr = fit.correlation()
    lines += [
        "",
        "Correlation of the fitted coordinates:",
        "",
        "| | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    lines += [f"| {n} | " + " | ".join(f"{v:.3f}" for v in row) + " |" for n, row in zip(names, corr)]
    unit = "Pa"
    bound = "" if fit.rms_bound is None else f"; RMS reading bound {fit.rms_bound:.4g} {unit}"
    lines += [
        "",
        f"RMS residual of the fitted readings: {fit.rms_residual:.4g} {unit}{bound}.",
        "",
        "| curve | level | readings | fitted | RMS residual [Pa] |",
        "|---|---|---|---|---|",
    ]
    c = fit.curves
    for k in range(c.n_curves):
        rows = c.curve == k
        level = f"sigma = {c.level[rows][0]:.6g} Pa" if c.kind == "shear" else f"b = {c.level[rows][0]:.6g} m"
        used = rows & fit.used
        lines.append(
            f"| {c.labels[k]} | {level} | {int(rows.sum())} | {int(used.sum())} | "
            f"{math.sqrt(np.mean(fit.residuals[used] ** 2)):.4g} |"
        )
    return lines + [""]


def fit_report(fit: SoilFit, command: str) -> str:
    """The Markdown report (report.md) of ``fit``, made by ``command``."""
    s = fit.soil
    lines = [
        "# Soil fitted to measured tests",
        "",
        f"Command: `{command}`",
        "",
        f"Soil `{s.name}` (soil.yaml): c = {s.cohesion_pa:.6g} Pa, phi = "
        f"{s.friction_angle_deg:.6g} deg, K = {s.shear_deformation_modulus_m:.6g} m"
        + (
            f", n = {s.bekker_n:.6g}, k_c = {s.bekker_kc:.6g} N/m^(n+1), k_phi = "
            f"{s.bekker_kphi:.6g} N/m^(n+2)"
            if s.has_bekker
            else ""
        )
        + (f", cone index {s.cone_index_pa:.6g} Pa" if s.cone_index_pa is not None else "")
        + (f"; the parameters the tests do not determine come from `{fit.base}`." if fit.base else "."),
        "",
        "uncertainty.yaml holds the fitted parameters as a multivariate normal (mean and "
        "covariance of the fit, K as ln K); `tracked-env map --soil soil.yaml --uncertainty "
        "uncertainty.yaml` draws correlated soils from it. The covariance treats the "
        "readings as independent with equal scatter; readings along one curve are not, "
        "so the intervals are a lower bound on the parameters' uncertainty.",
        "",
    ]
    lines += _fit_section("Shear tests (Janosi–Hanamoto, docs/model.md §4 eq 22)", fit.shear)
    lines += [
        "Mohr–Coulomb envelopes through one stress per curve (least-squares line):",
        "",
        "| envelope | c [Pa] | sd c [Pa] | phi [deg] | sd phi [deg] |",
        "|---|---|---|---|---|",
    ]
    for env in (fit.shear.peak_envelope, fit.shear.residual_envelope):
        sd_c = "-" if env.cohesion_sd_pa is None else f"{env.cohesion_sd_pa:.4g}"
        sd_phi = "-" if env.friction_angle_sd_deg is None else f"{env.friction_angle_sd_deg:.3g}"
        what = "highest reading" if env.name == "peak" else "last reading (largest displacement)"
        lines.append(
            f"| {env.name} ({what}) | {env.cohesion_pa:.6g} | {sd_c} | "
            f"{env.friction_angle_deg:.4g} | {sd_phi} |"
        )
    lines.append("")
    if fit.sinkage is not None:
        lines += _fit_section("Plate sinkage tests (Bekker, docs/model.md §2)", fit.sinkage)
    return "\n".join(lines)
