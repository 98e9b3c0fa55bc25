"""Go probability under soil uncertainty: P(go) over speed V [m/s] x turning radius R [m].

:func:`go_probability` draws soils around a nominal one (a seeded
``numpy.random.Generator``), solves every (speed, radius) cell for each with the batched
solver :func:`tracked_env.solve_turns` and returns the share of soils on which the
manoeuvre is traversable, with the most frequent failure reason per cell.
:func:`write_probability_csv` and :func:`plot_go_probability` are the
``tracked-env map --uncertainty`` outputs.

The uncertainty is either one relative standard deviation for every parameter the soil
has (normal about the nominal value), or a mapping (or a YAML file holding one) naming a
distribution per parameter; parameters it does not name stay at their nominal values::

    friction_angle_deg: {distribution: normal, sd: 2.0}          # sd in the parameter's unit
    cohesion_pa: {distribution: normal, rel_sd: 0.3}             # sd as a share of nominal
    shear_deformation_modulus_m: {distribution: lognormal, sigma: 0.25}   # median nominal
    cone_index_pa: {distribution: uniform, low: 6.0e5, high: 9.0e5}
    bekker_n: {distribution: uniform, rel_half_width: 0.1}       # nominal (1 -+ 0.1)

Correlated parameters, as ``tracked-env fit-soil`` writes them (uncertainty.yaml, from the
fit's covariance), are one multivariate normal over several parameters::

    multivariate_normal:
      parameters: [cohesion_pa, friction_angle_deg, shear_deformation_modulus_m]
      log_parameters: [shear_deformation_modulus_m]    # drawn as ln(K): always K > 0
      mean: [19407.3, 33.84, -7.093]                  # units of the parameters (ln m for K)
      covariance: [[...], [...], [...]]               # the same coordinates, symmetric, PSD

Its mean must be the soil's own values (the file describes the fit that made that soil); it
may sit beside per-parameter entries for other parameters.

A draw outside the soil's valid ranges (those :class:`~tracked_env.Soil` checks, e.g.
friction angle in (0, 90) deg, c >= 0, K in (0, 1) m) is **resampled**: the whole soil of
that sample is drawn again (rejection sampling of the joint distribution, so the draws keep
their shape inside the valid region; nothing piles up on a bound as clipping would). A
log parameter is positive by construction.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracked_env.config import ConfigError, Key, load_yaml, validate
from tracked_env.physics.params import Soil, Vehicle, check_range
from tracked_env.physics.solver import DEFAULT_QUADRATURE, REASONS, GeneralTheory, Quadrature, solve_turns

UNCERTAIN_PARAMETERS = {
    "cohesion_pa": "Pa",
    "friction_angle_deg": "deg",
    "shear_deformation_modulus_m": "m",
    "bekker_n": "-",
    "bekker_kc": "N/m^(n+1)",
    "bekker_kphi": "N/m^(n+2)",
    "cone_index_pa": "Pa",
}
"""Soil fields that can be uncertain -> their unit."""
DISTRIBUTIONS = ("normal", "lognormal", "uniform")
MAX_REDRAWS = 1000
"""Redraws of one sample before its distribution is declared to miss the valid range."""
PROBABILITY_LEVELS = (0.5, 0.95)
"""P(go) [-] of the contour lines drawn on the map."""
CSV_COLUMNS = ("speed_m_s", "radius_m", "p_go", "likely_reason") + tuple(f"n_{r}" for r in REASONS)
"""Columns of :func:`write_probability_csv` (``likely_reason`` empty where no sample fails)."""


@dataclass(frozen=True)
class ParameterDistribution:
    """The distribution of one soil parameter about its nominal value.

    Attributes:
        parameter: a key of ``UNCERTAIN_PARAMETERS``.
        distribution: "normal" (mean nominal, standard deviation ``scale`` in the
            parameter's unit), "lognormal" (median nominal, ``scale`` the standard
            deviation of its logarithm [-]) or "uniform" (on [``low``, ``high``] in the
            parameter's unit).
        scale, low, high: as above (None where not used).
    """

    parameter: str
    distribution: str
    scale: float | None = None
    low: float | None = None
    high: float | None = None

    def draw(self, rng: np.random.Generator, nominal: float, size: int) -> np.ndarray:
        """``size`` draws [parameter's unit]."""
        if self.distribution == "normal":
            return rng.normal(nominal, self.scale, size)
        if self.distribution == "lognormal":
            return nominal * np.exp(rng.normal(0.0, self.scale, size))
        return rng.uniform(self.low, self.high, size)

    @property
    def parameters(self) -> tuple:
        """The parameters drawn: (``parameter``,)."""
        return (self.parameter,)

    def draws(self, rng: np.random.Generator, soil: Soil, size: int) -> dict:
        """parameter -> ``size`` draws about ``soil``'s value."""
        return {self.parameter: self.draw(rng, getattr(soil, self.parameter), size)}


@dataclass(frozen=True)
class MultivariateNormal:
    """Correlated soil parameters: a multivariate normal over ``parameters`` (``log_parameters``
    among them drawn as ln of the value).

    Attributes:
        parameters: keys of ``UNCERTAIN_PARAMETERS``.
        log_parameters: those whose coordinate is ln(value) [ln of the unit].
        mean: (p,) the mean in the coordinates (the soil's values).
        covariance: (p, p) symmetric positive semi-definite, same coordinates.
    """

    parameters: tuple
    log_parameters: tuple
    mean: np.ndarray
    covariance: np.ndarray
    distribution: str = "multivariate_normal"

    def draws(self, rng: np.random.Generator, soil: Soil, size: int) -> dict:
        """parameter -> ``size`` correlated draws [parameter's unit]."""
        x = rng.multivariate_normal(
            self.mean,
            self.covariance,
            size,
            method="cholesky" if np.all(np.linalg.eigvalsh(self.covariance) > 0) else "svd",
        )
        return {
            name: np.exp(x[:, k]) if name in self.log_parameters else x[:, k]
            for k, name in enumerate(self.parameters)
        }


def _parse_multivariate(entry, soil: Soil, where: str) -> MultivariateNormal:
    here = f"{where}: multivariate_normal"
    schema = {
        "parameters": Key(list),
        "log_parameters": Key(list, default=[]),
        "mean": Key(list),
        "covariance": Key(list),
    }
    cfg = validate(entry, schema, here)
    names, logs = cfg["parameters"], cfg["log_parameters"]
    bad = [n for n in names if n not in UNCERTAIN_PARAMETERS]
    if bad or not names or len(set(names)) != len(names):
        raise ConfigError(
            f"{here}: parameters must be distinct soil parameters "
            f"({', '.join(UNCERTAIN_PARAMETERS)}), got {names!r}"
        )
    if any(n not in names for n in logs):
        raise ConfigError(f"{here}: log_parameters must be among parameters, got {logs!r}")
    p = len(names)
    try:
        mean = np.array(cfg["mean"], dtype=float)
        cov = np.array(cfg["covariance"], dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{here}: mean and covariance must hold numbers only") from None
    if mean.shape != (p,) or cov.shape != (p, p):
        raise ConfigError(
            f"{here}: mean needs {p} numbers and covariance {p} x {p}, got shapes "
            f"{mean.shape} and {cov.shape}"
        )
    if not (np.isfinite(mean).all() and np.isfinite(cov).all()):
        raise ConfigError(f"{here}: mean and covariance must be finite")
    scale = max(float(np.abs(cov).max()), 1e-300)
    if not np.allclose(cov, cov.T, rtol=1e-9, atol=1e-12 * scale):
        raise ConfigError(f"{here}: covariance must be symmetric")
    if np.linalg.eigvalsh(cov).min() < -1e-9 * scale:
        raise ConfigError(f"{here}: covariance must be positive semi-definite")
    for k, name in enumerate(names):
        nominal = getattr(soil, name)
        unit = UNCERTAIN_PARAMETERS[name]
        if nominal is None:
            raise ConfigError(f"{where}: soil '{soil.name}' has no {name}, it cannot be uncertain")
        if name in logs and nominal <= 0:
            raise ConfigError(
                f"{here}: {name} is drawn as its logarithm, it needs a nominal "
                f"value > 0, got {nominal!r} {unit}"
            )
        own = math.log(nominal) if name in logs else nominal
        if not math.isclose(mean[k], own, rel_tol=1e-9, abs_tol=1e-9 * math.sqrt(cov[k, k])):
            raise ConfigError(
                f"{here}: the mean of {name} is {float(mean[k])!r} "
                f"{'ln ' if name in logs else ''}{unit}, soil '{soil.name}' has "
                f"{own!r}: the distribution must be about the soil's own values "
                "(use the soil.yaml written with it)"
            )
    return MultivariateNormal(tuple(names), tuple(logs), mean, 0.5 * (cov + cov.T))


def parse_uncertainty(spec, soil: Soil) -> tuple:
    """The distributions of ``spec`` for ``soil``: ParameterDistribution and
    MultivariateNormal records.

    ``spec``: a relative standard deviation [-] in [0, 10) (normal about nominal for
    every parameter the soil has), a mapping parameter -> {distribution, ...} and/or
    ``multivariate_normal`` -> {...} (see the module's docstring), or the path of a YAML
    file holding such a mapping. Raises
    ``ValueError`` (``ConfigError``) naming the bad entry, its unit and the valid range.
    """
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        rel = check_range("uncertainty", spec, "-", 0.0, 10.0, low_open=False)
        return tuple(
            ParameterDistribution(name, "normal", scale=rel * abs(getattr(soil, name)))
            for name in UNCERTAIN_PARAMETERS
            if getattr(soil, name) is not None
        )
    where = "uncertainty"
    if isinstance(spec, (str, Path)):
        where, spec = str(spec), load_yaml(spec)
    if not isinstance(spec, dict) or not spec:
        raise ConfigError(
            f"{where}: expected a relative standard deviation [-] or a non-empty "
            f"mapping of soil parameters ({', '.join(UNCERTAIN_PARAMETERS)}) to "
            f"distributions, got {spec!r}"
        )
    parsed = tuple(
        _parse_multivariate(entry, soil, where)
        if name == "multivariate_normal"
        else _parse_one(name, entry, soil, where)
        for name, entry in spec.items()
    )
    named = [n for d in parsed for n in d.parameters]
    twice = sorted({n for n in named if named.count(n) > 1})
    if twice:
        raise ConfigError(
            f"{where}: {', '.join(twice)} named twice (once alone and once in multivariate_normal)"
        )
    return parsed


def _parse_one(name, entry, soil: Soil, where: str) -> ParameterDistribution:
    if name not in UNCERTAIN_PARAMETERS:
        raise ConfigError(
            f"{where}: unknown soil parameter {name!r}; allowed: "
            f"{', '.join(UNCERTAIN_PARAMETERS)}, or multivariate_normal"
        )
    nominal = getattr(soil, name)
    if nominal is None:
        raise ConfigError(f"{where}: soil '{soil.name}' has no {name}, it cannot be uncertain")
    unit, here = UNCERTAIN_PARAMETERS[name], f"{where}: {name}"
    kind = entry.get("distribution") if isinstance(entry, dict) else None
    if kind not in DISTRIBUTIONS:
        raise ConfigError(
            f"{here}: expected a mapping with distribution one of {', '.join(DISTRIBUTIONS)}, got {entry!r}"
        )
    schemas = {
        "normal": {
            "sd": Key(float, unit, "[0, inf)", default=None),
            "rel_sd": Key(float, "-", "[0, 10)", default=None),
        },
        "lognormal": {"sigma": Key(float, "-", "[0, 5]")},
        "uniform": {
            "low": Key(float, unit, default=None),
            "high": Key(float, unit, default=None),
            "rel_half_width": Key(float, "-", "[0, 10)", default=None),
        },
    }
    schema = {"distribution": Key(str, choices=DISTRIBUTIONS), **schemas[kind]}
    cfg = validate(entry, schema, here)
    if kind == "normal":
        if (cfg["sd"] is None) == (cfg["rel_sd"] is None):
            raise ConfigError(
                f"{here}: a normal distribution needs exactly one of sd [{unit}] and rel_sd [-]"
            )
        scale = cfg["sd"] if cfg["sd"] is not None else cfg["rel_sd"] * abs(nominal)
        return ParameterDistribution(name, kind, scale=scale)
    if kind == "lognormal":
        if nominal <= 0:
            raise ConfigError(
                f"{here}: a lognormal distribution needs a nominal value > 0, got {nominal!r} {unit}"
            )
        return ParameterDistribution(name, kind, scale=cfg["sigma"])
    bounds = cfg["low"] is not None and cfg["high"] is not None
    if bounds == (cfg["rel_half_width"] is not None) or (cfg["low"] is None) != (cfg["high"] is None):
        raise ConfigError(
            f"{here}: a uniform distribution needs low and high [{unit}], or rel_half_width [-]"
        )
    if not bounds:
        half = cfg["rel_half_width"] * abs(nominal)
        cfg["low"], cfg["high"] = nominal - half, nominal + half
    if not cfg["low"] <= cfg["high"]:
        raise ConfigError(
            f"{here}: low [{unit}] must not exceed high = {cfg['high']:g} {unit}, got {cfg['low']!r}"
        )
    return ParameterDistribution(name, kind, low=cfg["low"], high=cfg["high"])


def sample_soils(soil: Soil, distributions, samples: int, rng: np.random.Generator) -> list[Soil]:
    """``samples`` soils drawn about ``soil``; a draw the Soil record rejects is redrawn whole."""
    soils: list[Soil | None] = [None] * samples
    pending = np.arange(samples)
    for _ in range(MAX_REDRAWS):
        draws = {}
        for d in distributions:
            draws.update(d.draws(rng, soil, pending.size))
        rejected = []
        for j, k in enumerate(pending):
            try:
                soils[k] = soil.replace(**{name: float(v[j]) for name, v in draws.items()})
            except ValueError:
                rejected.append(k)
        pending = np.array(rejected, dtype=int)
        if pending.size == 0:
            return soils
    names = ", ".join(n for d in distributions for n in d.parameters)
    raise ValueError(
        f"uncertainty: after {MAX_REDRAWS} redraws {pending.size} of {samples} sampled "
        f"soils still lie outside the valid ranges of {names}; narrow the distributions"
    )


@dataclass(frozen=True)
class GoProbability:
    """P(go) over speed x radius under soil uncertainty (SI units).

    Attributes:
        speed_m_s: (n_speed,) CG speeds [m/s]; radius_m: (n_radius,) CG radii [m].
        p_go: (n_speed, n_radius) share of the sampled soils on which the cell is
            traversable [-].
        likely_reason: (n_speed, n_radius) object array, the most frequent failure reason
            among the samples (ties: the first in ``REASONS``), None where none fails.
        reason_counts: reason -> (n_speed, n_radius) int array of samples failing by it.
        samples, seed: the sample count and generator seed.
        distributions: the distributions drawn from (ParameterDistribution, MultivariateNormal).
        turn, grade_rad, side_slope_rad, acceleration_m_s2: the manoeuvre's other inputs.
    """

    speed_m_s: np.ndarray
    radius_m: np.ndarray
    p_go: np.ndarray
    likely_reason: np.ndarray
    reason_counts: dict
    samples: int
    seed: int | None
    distributions: tuple
    turn: str
    grade_rad: float
    side_slope_rad: float
    acceleration_m_s2: float


def go_probability(
    vehicle: Vehicle,
    soil: Soil,
    speeds,
    radii,
    uncertainty=0.1,
    samples: int = 256,
    seed: int | None = 0,
    turn: str = "left",
    grade: float = 0.0,
    side_slope: float = 0.0,
    acceleration: float = 0.0,
    *,
    lateral=GeneralTheory(),
    quadrature: Quadrature = DEFAULT_QUADRATURE,
    progress: bool = False,
) -> GoProbability:
    """P(go) at every (speeds[i] [m/s], radii[j] [m]) over ``samples`` soils about ``soil``.

    ``uncertainty``: see :func:`parse_uncertainty`. ``seed`` seeds
    ``numpy.random.default_rng`` (same seed, same map). ``grade`` and ``side_slope`` [rad],
    ``acceleration`` [m/s^2] and ``turn`` are passed to ``solve_turns`` (docs/model.md §9).
    With ``progress`` a tqdm bar over the samples appears on a terminal.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= 1_000_000:
        raise ValueError(f"samples [-] must be an integer in [1, 1000000], got {samples!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ValueError(f"seed must be an integer >= 0 or None, got {seed!r}")
    speeds = np.asarray(speeds, dtype=float)
    radii = np.asarray(radii, dtype=float)
    if speeds.ndim != 1 or radii.ndim != 1 or not speeds.size or not radii.size:
        raise ValueError("speeds [m/s] and radii [m] must be non-empty 1-D sequences")
    distributions = parse_uncertainty(uncertainty, soil)
    soils = sample_soils(soil, distributions, samples, np.random.default_rng(seed))
    go = np.zeros((speeds.size, radii.size), dtype=int)
    counts = {reason: np.zeros_like(go) for reason in REASONS}
    if progress:
        from tqdm import tqdm

        soils = tqdm(soils, desc="P(go) samples", unit="soil", disable=None)
    for sampled in soils:
        batch = solve_turns(
            vehicle,
            sampled,
            speeds[:, None],
            radii[None, :],
            turn=turn,
            grade=grade,
            side_slope=side_slope,
            acceleration=acceleration,
            lateral=lateral,
            quadrature=quadrature,
        )
        go += batch.traversable
        for reason in REASONS:
            counts[reason] += batch.reason == reason
    stacked = np.stack([counts[r] for r in REASONS])
    likely = np.array((None,) + REASONS, dtype=object)[
        np.where(stacked.max(axis=0) > 0, stacked.argmax(axis=0) + 1, 0)
    ]
    return GoProbability(
        speed_m_s=speeds,
        radius_m=radii,
        p_go=go / samples,
        likely_reason=likely,
        reason_counts=counts,
        samples=samples,
        seed=seed,
        distributions=distributions,
        turn=turn,
        grade_rad=float(grade),
        side_slope_rad=float(side_slope),
        acceleration_m_s2=float(acceleration),
    )


def write_probability_csv(result: GoProbability, path) -> Path:
    """One row per (speed, radius) cell, columns ``CSV_COLUMNS`` (full-precision floats)."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        for i, v in enumerate(result.speed_m_s):
            for j, r in enumerate(result.radius_m):
                writer.writerow(
                    [
                        repr(float(v)),
                        repr(float(r)),
                        repr(float(result.p_go[i, j])),
                        result.likely_reason[i, j] or "",
                        *(int(result.reason_counts[k][i, j]) for k in REASONS),
                    ]
                )
    return path


def _describe_distributions(result: GoProbability) -> str:
    parts = []
    for d in result.distributions:
        if d.distribution == "multivariate_normal":
            sds = np.sqrt(np.diag(d.covariance))
            parts.append(
                "correlated normal: "
                + ", ".join(
                    f"{n} sd {s:.3g} {'(ln)' if n in d.log_parameters else UNCERTAIN_PARAMETERS[n]}"
                    for n, s in zip(d.parameters, sds)
                )
            )
            continue
        unit = UNCERTAIN_PARAMETERS[d.parameter]
        if d.distribution == "normal":
            parts.append(f"{d.parameter} normal, sd {d.scale:.3g} {unit}")
        elif d.distribution == "lognormal":
            parts.append(f"{d.parameter} lognormal, $\\sigma_{{\\ln}}$ {d.scale:.3g}")
        else:
            parts.append(f"{d.parameter} uniform on [{d.low:.3g}, {d.high:.3g}] {unit}")
    return "; ".join(parts) or "none"


def plot_go_probability(result: GoProbability, vehicle: Vehicle, soil: Soil, path) -> Path:
    """Filled contours of P(go) over R [m] (log) x V [m/s], with the ``PROBABILITY_LEVELS``
    lines, as a PNG at ``path``."""
    from matplotlib.lines import Line2D

    from tracked_env.design.plotting import describe, finish, new_figure
    from tracked_env.physics.terramechanics import motion_resistance_coefficient

    radii, speeds = result.radius_m, result.speed_m_s
    fig = new_figure(10.0, 6.4)
    ax = fig.add_subplot()
    filled = ax.contourf(
        radii, speeds, result.p_go, levels=np.linspace(0.0, 1.0, 11), cmap="RdYlGn", vmin=0.0, vmax=1.0
    )
    fig.colorbar(filled, ax=ax, label="P(go): share of sampled soils traversable [-]")
    handles = []
    styles = {0.5: ("k", "--"), 0.95: ("k", "-")}
    for level in PROBABILITY_LEVELS:
        colour, ls = styles.get(level, ("0.2", ":"))
        if result.p_go.min() < level < result.p_go.max():
            cs = ax.contour(
                radii, speeds, result.p_go, levels=[level], colors=colour, linestyles=ls, linewidths=1.8
            )
            ax.clabel(cs, fmt=f"P = {level:g}", fontsize=7)
        handles.append(Line2D([], [], color=colour, ls=ls, lw=1.8, label=f"P(go) = {level:g}"))
    ax.set_xscale("log")
    ax.set_xlabel("turning radius of the CG, $R$ [m]")
    ax.set_ylabel("CG speed, $V$ [m/s]")
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    slope = (
        f"grade {math.degrees(result.grade_rad):g}°, side slope "
        f"{math.degrees(result.side_slope_rad):g}°, acceleration {result.acceleration_m_s2:g} m/s²"
    )
    present = [r.replace("_", " ") for r in REASONS if result.reason_counts[r].any()]
    mu_r = motion_resistance_coefficient(vehicle, soil)
    return finish(
        fig,
        path,
        f"P(go) under soil uncertainty: vehicle '{vehicle.name}' on soil '{soil.name}', "
        f"{result.turn} turn, {result.samples} samples",
        f"Nominal: {describe(vehicle, soil, mu_r)}. Sampled soils (seed {result.seed}; draws "
        f"outside the soil's valid ranges redrawn): {_describe_distributions(result)}. "
        f"Manoeuvre: {slope}. P(go) is the share of samples on which the steady-state verdict is "
        f"traversable; failures seen: {', '.join(present) or 'none'}. Lines at P(go) = "
        f"{' and '.join(f'{p:g}' for p in PROBABILITY_LEVELS)}.",
    )
