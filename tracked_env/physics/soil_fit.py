"""Soil parameters from measured tests (docs/soil_fitting.md), SI units throughout.

Two fits, each a nonlinear least-squares fit (``scipy.optimize.least_squares``) over all the
curves of a test type at once:

- **shear** (direct shear, shear annulus, bevameter): the Janosi-Hanamoto law of
  docs/model.md §4 (paper eq 22), tau = (c + sigma tan phi)(1 - exp(-j/K)), fitted jointly for
  the cohesion c [Pa], friction angle phi [deg] and shear deformation modulus K [m] (fitted as
  ln K, so K > 0). The law rises monotonically to the Mohr-Coulomb strength c + sigma tan phi,
  so a humped (dense-soil) curve is fitted on its **rising branch**: every reading up to and
  including the curve's highest one; the readings past the peak are kept, drawn and reported
  but not fitted. :attr:`ShearFit.peak_envelope` (the highest reading of each curve) and
  :attr:`ShearFit.residual_envelope` (the last reading, at the largest displacement) are the
  two Mohr-Coulomb envelopes of the tests, each a straight-line fit over the curves.
- **sinkage** (plate-load or bevameter tests of at least two plate sizes): Bekker's
  p = (k_c/b + k_phi) z^n (docs/model.md §2, paper eq 1) for n [-], k_c [N/m^(n+1)] and
  k_phi [N/m^(n+2)], b the plate's smaller side (or a circular plate's radius) [m]. A curve
  with a bearing-capacity peak is fitted, in the same way, up to and including its highest
  pressure.

The parameter covariance is the Gauss-Newton estimate s^2 (J^T J)^-1 at the solution, with s^2
the residual variance (sum of squared residuals over the degrees of freedom); the intervals
are Student-t intervals on the fitted coordinates (for K the interval of ln K, mapped back).

Measured records are CSV files with a header line; the columns are ``SHEAR_COLUMNS`` and
``SINKAGE_COLUMNS`` (required) and the optional ones of ``OPTIONAL_COLUMNS``. A curve is the
consecutive rows of one file with the same ``record`` (when given) and the same normal stress
(shear) or plate size (sinkage). Every bad input raises :class:`~tracked_env.config.ConfigError`
naming the file, the line and the column, with the unit and the valid range.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracked_env.config import ConfigError
from tracked_env.physics.params import Soil

__all__ = [
    "SHEAR_COLUMNS",
    "SINKAGE_COLUMNS",
    "OPTIONAL_COLUMNS",
    "Curves",
    "ParameterFit",
    "Envelope",
    "ShearFit",
    "SinkageFit",
    "read_shear",
    "read_sinkage",
    "fit_shear",
    "fit_sinkage",
    "shear_stress",
    "plate_pressure",
    "CONFIDENCE",
    "SoilFit",
    "fit_soil",
]

CONFIDENCE = 0.95
"""Level of the reported confidence intervals [-]."""

SHEAR_COLUMNS = {
    "normal_stress_pa": ("Pa", 0.0, 1e8, True),
    "shear_displacement_m": ("m", 0.0, 1.0, False),
    "shear_stress_pa": ("Pa", 0.0, 1e8, False),
}
"""Required columns of a shear-test CSV -> (unit, low, high, low bound open)."""
SINKAGE_COLUMNS = {
    "b_m": ("m", 0.0, 5.0, True),
    "sinkage_m": ("m", 0.0, 2.0, False),
    "pressure_pa": ("Pa", 0.0, 1e9, False),
}
"""Required columns of a plate-sinkage CSV -> (unit, low, high, low bound open). ``b_m`` is
Bekker's width: the smaller side of a rectangular plate, the radius of a circular one."""
OPTIONAL_COLUMNS = {
    "shear": {"shear_stress_bound_pa": ("Pa", 0.0, 1e8, False)},
    "sinkage": {"pressure_bound_pa": ("Pa", 0.0, 1e9, False)},
}
"""Optional numeric columns: the reading (or measurement) bound of each point, reported beside
the RMS residual and drawn as error bars; never used as weights. Either test type may also
have a text column ``record`` naming the test a row belongs to (kept in the outputs)."""
STRESS_FLOOR_PA = 100.0
"""A stress or pressure column whose largest value is below this [Pa] looks like kPa."""


@dataclass(frozen=True)
class Curves:
    """The readings of one test type, all files together (SI units).

    Attributes:
        kind: "shear" or "sinkage".
        x: (m,) shear displacement j [m] or sinkage z [m].
        y: (m,) shear stress tau [Pa] or plate pressure p [Pa].
        level: (m,) normal stress sigma [Pa] (shear) or plate width b [m] (sinkage).
        bound: (m,) reading bound of y [Pa], NaN where the file gives none.
        curve: (m,) int, the curve each reading belongs to (0, 1, ...).
        labels: one label per curve (the record, or file and level).
        sources: the files read, in order.
    """

    kind: str
    x: np.ndarray
    y: np.ndarray
    level: np.ndarray
    bound: np.ndarray
    curve: np.ndarray
    labels: tuple
    sources: tuple

    @property
    def n_curves(self) -> int:
        return len(self.labels)

    def rising_branch(self) -> np.ndarray:
        """(m,) bool: the readings up to and including each curve's highest y."""
        keep = np.zeros(self.x.size, dtype=bool)
        for k in range(self.n_curves):
            rows = np.flatnonzero(self.curve == k)
            keep[rows[: int(np.argmax(self.y[rows])) + 1]] = True
        return keep

    def curve_level(self) -> np.ndarray:
        """(n_curves,) the normal stress [Pa] or plate width [m] of each curve."""
        return np.array([self.level[self.curve == k][0] for k in range(self.n_curves)])


def _number(text: str, where: str, column: str, unit: str, low: float, high: float, low_open: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{where}, column {column} [{unit}]: expected a number, got {text!r}") from None
    inside = (value > low if low_open else value >= low) and value < high
    if not (math.isfinite(value) and inside):
        hint = " (a length in mm given as m?)" if unit == "m" and value >= high else ""
        raise ConfigError(
            f"{where}, column {column} [{unit}] must be in "
            f"{'(' if low_open else '['}{low:g}, {high:g}), got {text!r}{hint}"
        )
    return value


def _read(paths, kind: str) -> Curves:
    """Read and check the CSV files ``paths`` of test type ``kind``."""
    required = SHEAR_COLUMNS if kind == "shear" else SINKAGE_COLUMNS
    numeric = {**required, **OPTIONAL_COLUMNS[kind]}
    x_col, y_col, level_col = list(required)[1], list(required)[2], list(required)[0]
    allowed = [*numeric, "record"]
    if isinstance(paths, (str, Path)):
        paths = [paths]
    if not paths:
        raise ConfigError(f"{kind}: no files given")
    x, y, level, bound, curve, labels = [], [], [], [], [], []
    for path in map(Path, paths):
        if not path.is_file():
            raise ConfigError(f"{path}: file not found")
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        header = [h.strip() for h in rows[0]] if rows else []
        unknown = [h for h in header if h not in allowed]
        if unknown:
            raise ConfigError(
                f"{path}, line 1: unknown column(s) {', '.join(map(repr, unknown))}; "
                f"a {kind} test has the columns {', '.join(allowed[:3])} "
                f"(SI units) and optionally {', '.join(allowed[3:])}"
            )
        missing = [c for c in required if c not in header]
        if missing:
            raise ConfigError(
                f"{path}, line 1: missing column(s) {', '.join(missing)} "
                f"(a {kind} test needs {', '.join(required)})"
            )
        if len(rows) < 2:
            raise ConfigError(f"{path}: no data rows below the header")
        first, key = len(x), None
        for lineno, row in enumerate(rows[1:], start=2):
            where = f"{path}, line {lineno}"
            if len(row) != len(header):
                raise ConfigError(
                    f"{where}: expected {len(header)} values ({', '.join(header)}), got {len(row)}"
                )
            cells = dict(zip(header, (c.strip() for c in row)))
            vals = {
                c: _number(cells[c], where, c, *numeric[c])
                for c in numeric
                if c in cells and (c in required or cells[c] != "")
            }
            this = (cells.get("record", ""), vals[level_col])
            if this != key:
                if any(lab == (str(path), *this) for lab in labels):
                    raise ConfigError(
                        f"{where}: the curve {this[0] or level_col} = "
                        f"{this[1]:g} starts again; keep each curve's rows together"
                    )
                labels.append((str(path), *this))
                key = this
            elif vals[x_col] < x[-1]:
                raise ConfigError(
                    f"{where}, column {x_col} [m]: the readings of a curve must not "
                    f"go back; got {vals[x_col]:g} m after {x[-1]:g} m"
                )
            x.append(vals[x_col])
            y.append(vals[y_col])
            level.append(vals[level_col])
            bound.append(vals.get(next(iter(OPTIONAL_COLUMNS[kind])), math.nan))
            curve.append(len(labels) - 1)
        for column in (level_col, y_col) if kind == "shear" else (y_col,):
            top = max(y[first:]) if column == y_col else max(level[first:])
            if top < STRESS_FLOOR_PA:
                raise ConfigError(
                    f"{path}, column {column} [Pa]: the largest value is {top:g} Pa, "
                    f"below {STRESS_FLOOR_PA:g} Pa: the values look like kPa; give "
                    "them in Pa"
                )
    counts = np.bincount(curve)
    short = [labels[k] for k in np.flatnonzero(counts < 3)]
    if short:
        src, rec, lev = short[0]
        raise ConfigError(
            f"{src}: the curve {rec or level_col} = {lev:g} has {counts[labels.index(short[0])]} "
            "reading(s); a curve needs at least 3"
        )
    return Curves(
        kind=kind,
        x=np.array(x),
        y=np.array(y),
        level=np.array(level),
        bound=np.array(bound),
        curve=np.array(curve),
        labels=tuple(rec or f"{Path(src).name} {level_col} = {lev:g}" for src, rec, lev in labels),
        sources=tuple(str(p) for p in paths),
    )


def read_shear(paths) -> Curves:
    """The shear-test readings of the CSV files ``paths`` (one path or several), checked."""
    curves = _read(paths, "shear")
    if np.unique(curves.level).size < 2:
        raise ConfigError(
            f"{', '.join(curves.sources)}: shear tests at {np.unique(curves.level).size} "
            "normal stress; c and phi need at least 2 different normal stresses "
            "(normal_stress_pa [Pa])"
        )
    return curves


def read_sinkage(paths) -> Curves:
    """The plate-sinkage readings of the CSV files ``paths`` (one path or several), checked."""
    curves = _read(paths, "sinkage")
    if np.unique(curves.level).size < 2:
        raise ConfigError(
            f"{', '.join(curves.sources)}: plate tests of {np.unique(curves.level).size} "
            "plate size; k_c and k_phi need at least 2 different plate widths (b_m [m])"
        )
    return curves


def shear_stress(j, sigma, c: float, phi_deg: float, k: float):
    """Janosi-Hanamoto shear stress [Pa] at displacement j [m] under normal stress sigma [Pa]
    (docs/model.md §4, paper eq 22): (c + sigma tan phi)(1 - exp(-j/K))."""
    return (c + sigma * math.tan(math.radians(phi_deg))) * -np.expm1(-np.asarray(j) / k)


def plate_pressure(z, b, n: float, kc: float, kphi: float):
    """Bekker plate pressure [Pa] at sinkage z [m] of a plate of width b [m]:
    (k_c/b + k_phi) z^n (docs/model.md §2, paper eq 1)."""
    return (kc / np.asarray(b) + kphi) * np.power(np.asarray(z, dtype=float), n)


@dataclass(frozen=True)
class ParameterFit:
    """A least-squares fit of soil parameters over measured curves.

    Attributes:
        curves: the readings fitted.
        parameters: the Soil fields fitted, e.g. ("cohesion_pa", "friction_angle_deg",
            "shear_deformation_modulus_m").
        log_parameters: those fitted (and with covariance) as their natural logarithm.
        estimate: (p,) the solution in the fitted coordinates (ln for ``log_parameters``).
        covariance: (p, p) its covariance, in the same coordinates.
        used: (m,) bool, the readings fitted (the rising branch of each curve).
        model: (m,) the fitted curve at every reading [Pa].
        dof: degrees of freedom (fitted readings minus parameters).
        lower, upper: (p,) the bounds of the search in the fitted coordinates.
        at_bound: the parameters whose solution lies on a bound of the search (the
            covariance there describes one side only; intervals are cut at the bound).
    """

    curves: Curves
    parameters: tuple
    log_parameters: tuple
    estimate: np.ndarray
    covariance: np.ndarray
    used: np.ndarray
    model: np.ndarray
    dof: int
    lower: np.ndarray
    upper: np.ndarray
    at_bound: tuple

    @property
    def residuals(self) -> np.ndarray:
        """(m,) measured minus fitted y at every reading [Pa] (fitted or not)."""
        return self.curves.y - self.model

    @property
    def rms_residual(self) -> float:
        """RMS of the residuals of the fitted readings [Pa]."""
        return float(np.sqrt(np.mean(self.residuals[self.used] ** 2)))

    @property
    def rms_bound(self) -> float | None:
        """RMS reading bound of the fitted readings [Pa], None when the files give none."""
        b = self.curves.bound[self.used]
        return None if np.isnan(b).any() else float(np.sqrt(np.mean(b**2)))

    def value(self, name: str) -> float:
        """The fitted value of Soil field ``name`` in its unit."""
        v = float(self.estimate[self.parameters.index(name)])
        return math.exp(v) if name in self.log_parameters else v

    def sd(self, name: str) -> float:
        """Standard deviation of the fitted coordinate of ``name`` (ln units for a log one)."""
        k = self.parameters.index(name)
        return float(math.sqrt(self.covariance[k, k]))

    def interval(self, name: str, level: float = CONFIDENCE) -> tuple[float, float]:
        """The ``level`` confidence interval of ``name`` in its unit (Student t on the fitted
        coordinate, cut at the bounds of the search, mapped back through exp for a log one)."""
        from scipy.special import stdtrit  # the Student t quantile; imported here, see below

        k = self.parameters.index(name)
        half = stdtrit(self.dof, 0.5 + level / 2) * self.sd(name)
        lo = max(self.estimate[k] - half, self.lower[k])
        hi = min(self.estimate[k] + half, self.upper[k])
        return (math.exp(lo), math.exp(hi)) if name in self.log_parameters else (float(lo), float(hi))

    def correlation(self) -> np.ndarray:
        """(p, p) correlation matrix of the fitted coordinates."""
        s = np.sqrt(np.diag(self.covariance))
        return self.covariance / np.outer(s, s)


@dataclass(frozen=True)
class Envelope:
    """A Mohr-Coulomb line tau = c + sigma tan phi through one stress per curve.

    Attributes:
        name: "peak" or "residual".
        normal_stress_pa, shear_stress_pa: (n_curves,) the points [Pa].
        cohesion_pa, friction_angle_deg: the line.
        cohesion_sd_pa, friction_angle_sd_deg: their standard deviations, None with only two
            curves (no degree of freedom left).
    """

    name: str
    normal_stress_pa: np.ndarray
    shear_stress_pa: np.ndarray
    cohesion_pa: float
    friction_angle_deg: float
    cohesion_sd_pa: float | None
    friction_angle_sd_deg: float | None


@dataclass(frozen=True)
class ShearFit(ParameterFit):
    """:class:`ParameterFit` of c [Pa], phi [deg] and K [m] (fitted as ln K), with the peak and
    residual envelopes of the tests."""

    peak_envelope: Envelope = None
    residual_envelope: Envelope = None


@dataclass(frozen=True)
class SinkageFit(ParameterFit):
    """:class:`ParameterFit` of Bekker's n [-], k_c [N/m^(n+1)] and k_phi [N/m^(n+2)]."""


def _envelope(name: str, sigma: np.ndarray, tau: np.ndarray) -> Envelope:
    a = np.column_stack([np.ones_like(sigma), sigma])
    coef, *_ = np.linalg.lstsq(a, tau, rcond=None)
    dof = sigma.size - 2
    c_sd = phi_sd = None
    if dof > 0:
        s2 = float(np.sum((tau - a @ coef) ** 2)) / dof
        cov = s2 * np.linalg.inv(a.T @ a)
        c_sd = float(math.sqrt(cov[0, 0]))
        phi_sd = float(math.degrees(math.sqrt(cov[1, 1]) / (1.0 + coef[1] ** 2)))
    return Envelope(name, sigma, tau, float(coef[0]), float(math.degrees(math.atan(coef[1]))), c_sd, phi_sd)


def _least_squares(
    fn, curves: Curves, x0, lower, upper, parameters, log_parameters, cls, **extra
) -> ParameterFit:
    """Fit ``fn(theta, x, level) -> y`` to the rising branch of ``curves`` from ``x0`` within
    [lower, upper] (scipy.optimize.least_squares, trust-region reflective)."""
    # imported here, as stdtrit above: ``import tracked_env`` (which exports fit_soil) need not
    # pay for scipy.optimize and scipy.special (about 1 s together) until a fit runs
    from scipy.optimize import least_squares

    used = curves.rising_branch()
    x, y, level = curves.x[used], curves.y[used], curves.level[used]
    dof = int(used.sum()) - len(parameters)
    if dof < 1:
        raise ConfigError(
            f"{', '.join(curves.sources)}: {int(used.sum())} readings on the rising "
            f"branches for {len(parameters)} parameters; give more readings"
        )
    x0 = np.clip(np.asarray(x0, dtype=float), lower, upper)
    sol = least_squares(
        lambda th: fn(th, x, level) - y,
        x0,
        bounds=(lower, upper),
        x_scale="jac",
        method="trf",
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=10_000,
    )
    jtj = sol.jac.T @ sol.jac
    if not sol.success or np.linalg.matrix_rank(jtj) < len(parameters):
        raise ConfigError(
            f"{', '.join(curves.sources)}: the readings do not determine "
            f"{', '.join(parameters)} (least squares: {sol.message})"
        )
    covariance = float(np.sum(sol.fun**2)) / dof * np.linalg.inv(jtj)
    covariance = 0.5 * (covariance + covariance.T)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    span = upper - lower
    near_low, near_high = (
        np.abs(sol.x - b) <= 1e-6 * np.where(np.isfinite(span), span, np.maximum(np.abs(sol.x), 1.0))
        for b in (lower, upper)
    )
    near = near_low | near_high
    sol.x = np.where(near_low, lower, np.where(near_high, upper, sol.x))  # on the bound exactly
    return cls(
        curves=curves,
        parameters=tuple(parameters),
        log_parameters=tuple(log_parameters),
        estimate=sol.x,
        covariance=covariance,
        used=used,
        model=fn(sol.x, curves.x, curves.level),
        dof=dof,
        lower=lower,
        upper=upper,
        at_bound=tuple(p for p, b in zip(parameters, near) if b),
        **extra,
    )


SHEAR_PARAMETERS = ("cohesion_pa", "friction_angle_deg", "shear_deformation_modulus_m")
SINKAGE_PARAMETERS = ("bekker_n", "bekker_kc", "bekker_kphi")


def fit_shear(curves: Curves) -> ShearFit:
    """Fit c [Pa] >= 0, phi [deg] in (0, 90) and K [m] in (1e-6, 1) to the rising branches of
    the shear ``curves`` (:func:`read_shear`), jointly over all of them."""
    peak = _envelope(
        "peak",
        curves.curve_level(),
        np.array([curves.y[curves.curve == k].max() for k in range(curves.n_curves)]),
    )
    residual = _envelope(
        "residual",
        curves.curve_level(),
        np.array([curves.y[curves.curve == k][-1] for k in range(curves.n_curves)]),
    )
    # start from the peak envelope and the displacement at 63 % (1 - 1/e) of each curve's peak
    j63 = [
        curves.x[curves.curve == k][np.argmax(curves.y[curves.curve == k] >= 0.632 * tau)]
        for k, tau in enumerate(peak.shear_stress_pa)
    ]
    x0 = [max(peak.cohesion_pa, 0.0), peak.friction_angle_deg, math.log(max(np.median(j63), 1e-5))]

    def model(theta, j, sigma):
        return shear_stress(j, sigma, theta[0], theta[1], math.exp(theta[2]))

    return _least_squares(
        model,
        curves,
        x0,
        [0.0, 1e-3, math.log(1e-6)],
        [1e6, 89.999, 0.0],
        SHEAR_PARAMETERS,
        ("shear_deformation_modulus_m",),
        ShearFit,
        peak_envelope=peak,
        residual_envelope=residual,
    )


def fit_sinkage(curves: Curves) -> SinkageFit:
    """Fit n [-] in (0, 5), k_c [N/m^(n+1)] and k_phi [N/m^(n+2)] to the rising branches of the
    plate ``curves`` (:func:`read_sinkage`), jointly over all plate sizes."""
    used = curves.rising_branch() & (curves.x > 0) & (curves.y > 0)
    if used.sum() < 3:
        raise ConfigError(
            f"{', '.join(curves.sources)}: fewer than 3 readings with sinkage > 0 and pressure > 0"
        )
    # start: n from a log-log line through all readings, then k_c, k_phi linear in 1/b
    slope, _ = np.polyfit(np.log(curves.x[used]), np.log(curves.y[used]), 1)
    n0 = float(np.clip(slope, 0.05, 4.9))
    kb = curves.y[used] / curves.x[used] ** n0
    (kc0, kphi0), *_ = np.linalg.lstsq(
        np.column_stack([1 / curves.level[used], np.ones(used.sum())]), kb, rcond=None
    )

    def model(theta, z, b):
        return plate_pressure(z, b, theta[0], theta[1], theta[2])

    return _least_squares(
        model,
        curves,
        [n0, kc0, kphi0],
        [1e-3, -np.inf, -np.inf],
        [5.0 - 1e-9, np.inf, np.inf],
        SINKAGE_PARAMETERS,
        (),
        SinkageFit,
    )


@dataclass(frozen=True)
class SoilFit:
    """A soil fitted to measured tests (:func:`fit_soil`).

    Attributes:
        soil: the fitted Soil (the base soil's values where the tests determine nothing).
        shear: the shear fit; sinkage: the sinkage fit, or None.
        base: the name of the base soil, or None.
    """

    soil: Soil
    shear: ShearFit
    sinkage: SinkageFit | None
    base: str | None

    @property
    def fits(self) -> tuple:
        return (self.shear,) if self.sinkage is None else (self.shear, self.sinkage)

    def uncertainty(self) -> dict:
        """The fitted parameters as a multivariate normal, the mapping of an uncertainty YAML
        (:func:`tracked_env.design.uncertainty.parse_uncertainty`): ``parameters``,
        ``log_parameters`` (drawn as ln of the value), ``mean`` and ``covariance`` in the fitted
        coordinates. The shear and sinkage fits are independent (zero cross-covariance)."""
        names = [p for f in self.fits for p in f.parameters]
        cov = np.zeros((len(names), len(names)))
        k = 0
        for f in self.fits:
            p = len(f.parameters)
            cov[k : k + p, k : k + p] = f.covariance
            k += p
        return {
            "multivariate_normal": {
                "parameters": names,
                "log_parameters": [p for f in self.fits for p in f.log_parameters],
                "mean": [float(v) for f in self.fits for v in f.estimate],
                "covariance": [[float(v) for v in row] for row in cov],
            }
        }


def fit_soil(
    shear, sinkage=None, cone_index_pa: float | None = None, base=None, name: str = "fitted-soil"
) -> SoilFit:
    """A Soil from measured tests: c, phi and K from the shear-test CSV files ``shear``, n, k_c
    and k_phi from the plate-sinkage files ``sinkage`` (optional), the cone index
    ``cone_index_pa`` [Pa] (optional, e.g. from a cone penetrometer), the rest from ``base`` (a
    catalogue name or soil YAML path, optional). The soil needs a motion-resistance model:
    sinkage tests, a cone index, or a base soil that has one. Raises ConfigError naming the
    file, line and column of bad input."""
    from tracked_env.physics.catalogue import load_soil

    shear_fit = fit_shear(read_shear(shear))
    sinkage_fit = fit_sinkage(read_sinkage(sinkage)) if sinkage else None
    values = {
        "name": name,
        "motion_resistance": "auto",
        "description": "fitted by tracked-env fit-soil to "
        + ", ".join(Path(s).name for f in (shear_fit, sinkage_fit) if f for s in f.curves.sources),
    }
    base_name = None
    if base is not None:
        base_soil = load_soil(base)
        base_name = base_soil.name
        values = {**base_soil.as_dict(), **values, "motion_resistance": base_soil.motion_resistance}
    for f in (shear_fit, sinkage_fit):
        if f is not None:
            values.update({p: f.value(p) for p in f.parameters})
    if cone_index_pa is not None:
        values["cone_index_pa"] = cone_index_pa
    if not any(values.get(k) is not None for k in ("bekker_n", "cone_index_pa")):
        raise ConfigError(
            "fit-soil: the soil needs a motion resistance model: give sinkage tests "
            "(--sinkage), a cone index (--cone-index PA) or a base soil that has one "
            "(--base)"
        )
    try:
        soil = Soil(**values)
    except ValueError as exc:
        raise ConfigError(f"fit-soil: the fitted soil is not valid: {exc}") from None
    return SoilFit(soil=soil, shear=shear_fit, sinkage=sinkage_fit, base=base_name)
