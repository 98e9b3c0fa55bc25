"""Procedural terrain: smooth hills, soil patches and obstacles across a start-goal line.

``generate_terrain(rng, config, start_m, goal_m)`` builds a :class:`Terrain` from a numpy
Generator (the env passes its ``np_random``); the same Generator state gives the same
terrain. The steps, in the order they draw from ``rng`` (docs/terrain.md):

1. Hills: white noise smoothed by a Gaussian of standard deviation
   ``correlation_length_m`` (an FFT convolution on a grid padded by four standard
   deviations, then cropped, so the map edges are no different from its middle);
   with ``roughness`` > 0 a second field smoothed over ``roughness_length_m`` is added,
   its RMS slope ``roughness`` times that of the hills. The sum is scaled so that its
   steepest node slope (the gradient of ``Terrain.gradient``, whose magnitude over the map
   peaks at a node) is ``max_slope_deg``.
2. Soil patches: Voronoi cells of uniformly placed seeds, one per ``patch_size_m``^2 of
   area, each cell a palette soil drawn with probability proportional to its weight.
3. Features (:class:`Feature`) across the segment from ``start_m`` to ``goal_m``, in order
   (one ``rng.uniform`` each when it has an ``offset_m``): the ground becomes the smooth
   maximum (ridge, climb) or minimum (soft hollow) of itself and the feature's surface, and
   the feature's soil is laid where it shows.

The heights are finally shifted so that the lowest node is at 0 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import lru_cache

import numba as nb
import numpy as np
import scipy.fft
from scipy.spatial import cKDTree
from scipy.special import ndtr

from tracked_env.config import ConfigError, Key, validate
from tracked_env.physics.catalogue import load_soil
from tracked_env.physics.params import Soil, check_range
from tracked_env.terrain.mapfile import soil_from_spec
from tracked_env.terrain.surface import Terrain, slope_magnitude

__all__ = [
    "TerrainConfig",
    "Feature",
    "generate_terrain",
    "default_palette",
    "soft_kar_sand",
    "CONFIG_SCHEMA",
    "FEATURE_SCHEMA",
    "FEATURE_KINDS",
    "FEATURE_DEFAULTS",
    "EDGE_ROUNDING_M",
    "PAD_SIGMAS",
]

EDGE_ROUNDING_M = 1.0
"""Standard deviation [m] of the Gaussian that rounds a feature's crest and foot."""

PAD_SIGMAS = 4.0
"""The noise grid extends at least this many smoothing lengths beyond the map on every side
(the Gaussian kernel there is exp(-8), 3e-4 of its peak)."""

FEATURE_KINDS = ("ridge", "hollow", "climb")


@lru_cache(maxsize=None)
def default_palette() -> tuple:
    """((Soil, weight), ...): Kar's dry sand (4) and Ehlert's sandy loam (2) from the
    catalogue, and their soft (wet) states (1 each), the cone index lowered to 120 kPa and
    140 kPa (the middle of the env's soft ranges, ``tracked_env.envs.soils.DEFAULT_SOILS``).
    On Kar's vehicle they climb about 25, 21, 16 and 13 deg."""
    kar, ehlert = load_soil("kar-dry-sand"), load_soil("ehlert-sandy-loam")
    return (
        (kar, 4.0),
        (ehlert, 2.0),
        (soft_kar_sand(), 1.0),
        (
            ehlert.replace(
                name="ehlert-sandy-loam-soft",
                cone_index_pa=140e3,
                description=ehlert.description + ", soft (wet) state",
            ),
            1.0,
        ),
    )


@lru_cache(maxsize=None)
def soft_kar_sand() -> Soil:
    """Kar's dry sand with the cone index lowered to 120 kPa (a soft, wet state): Kar's
    vehicle climbs about 16 deg on it and skids downhill beyond about 37 deg."""
    kar = load_soil("kar-dry-sand")
    return kar.replace(
        name="kar-dry-sand-soft", cone_index_pa=120e3, description=kar.description + ", soft (wet) state"
    )


# ---- features --------------------------------------------------------------------------
FEATURE_SCHEMA = {
    "kind": Key(str, choices=FEATURE_KINDS),
    "at": Key(float, "-", "[0, 1]", default=0.5),
    "length_m": Key(float, "m", "[0, 1e4)", default=None),
    "height_m": Key(float, "m", "(0, 1e3)", default=None),
    "slope_deg": Key(float, "deg", "(0, 80)", default=None),
    "top_m": Key(float, "m", "[0, 1e4)", default=None),
    "soil_band_m": Key(float, "m", "(0, inf]", default=None),
    "offset_m": Key(float, "m", "[0, 1e4)", default=0.0),
}
"""Feature keys: unit and range (``soil`` is separate: a ``Soil``, or in a mapping a
catalogue name, a YAML path or a mapping of soil parameters, see ``terrain.mapfile``)."""

FEATURE_DEFAULTS = {
    "ridge": {"length_m": 50.0, "height_m": 6.0, "slope_deg": 40.0, "top_m": 2.0, "soil_band_m": math.inf},
    "hollow": {"length_m": 16.0, "height_m": 3.0, "slope_deg": 24.0, "top_m": 8.0, "soil_band_m": math.inf},
    "climb": {"length_m": 60.0, "height_m": 4.0, "slope_deg": 20.0, "top_m": 12.0, "soil_band_m": 10.0},
}
"""Per-kind defaults of the keys whose schema default is None, chosen for Kar's vehicle
(straight-running limits of docs/model.md §9; tests/terrain checks them against the
reference model):

- ridge: 40 deg flanks exceed both Kar's climb (25 deg on Kar's sand) and, on any diagonal
  crossing, the side-slope slide (29 deg): (tan 25/tan 40)^2 + (sin 29/sin 40)^2 < 1, so
  no heading crosses (docs/terrain.md). The soil is left as the patches made it.
- hollow: 24 deg walls of soft Kar sand: entered downhill (the skid starts beyond 37 deg),
  not climbed out of (16 deg).
- climb: a 4 m plateau with 20 deg flanks, climbable on the firm palette soils (Kar's sand
  25 deg, Ehlert's loam 21 deg) but not on the soft Kar sand laid within 10 m of the line.
"""


_UNSET = object()


@dataclass(frozen=True)
class Feature:
    """An obstacle across the start-goal segment (docs/terrain.md, "Features").

    Its axis is a segment of ``length_m`` [m] perpendicular to the start-goal line, centred
    where the line is at fraction ``at`` [-] (0 start, 1 goal), shifted along the axis by
    U(-offset_m, offset_m) [m]. The feature's own surface, at distance d from the axis, is
    level for d <= top_m / 2 and falls (ridge, climb) or rises (hollow) at ``slope_deg``
    [deg] beyond, rounded over ``EDGE_ROUNDING_M``: a stadium in plan. Its level is
    ``height_m`` [m] above (ridge, climb) or below (hollow) the ground where the axis
    crosses the line (the node nearest to it). The ground becomes the smooth maximum
    (ridge, climb) or minimum (hollow) of the terrain and that surface, so wherever the
    feature shows its flanks have exactly ``slope_deg``, and every slope is a blend of the
    terrain's and the feature's (never steeper than both).
    ``soil`` (a ``Soil``, or None to keep the patches) covers the ground the feature shapes
    where it lies within ``soil_band_m`` [m] of the start-goal line.

    Keys left out (None) take the per-kind defaults (``FEATURE_DEFAULTS``), e.g.
    ``Feature("ridge", at=0.4, height_m=8.0)``; ``soil`` left out is soft Kar sand
    (``soft_kar_sand()``) for a hollow or a climb, None for a ridge.
    """

    kind: str
    at: float = 0.5
    length_m: float = None
    height_m: float = None
    slope_deg: float = None
    top_m: float = None
    soil_band_m: float = None
    offset_m: float = 0.0
    soil: Soil | None = _UNSET

    def __post_init__(self) -> None:
        if self.kind not in FEATURE_KINDS:
            raise ConfigError(f"feature: kind must be one of {', '.join(FEATURE_KINDS)}, got {self.kind!r}")
        for name, value in FEATURE_DEFAULTS[self.kind].items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        if self.soil is _UNSET:
            object.__setattr__(self, "soil", None if self.kind == "ridge" else soft_kar_sand())
        where = f"feature {self.kind!r}"
        values = validate(
            {f.name: getattr(self, f.name) for f in fields(self) if f.name != "soil"}, FEATURE_SCHEMA, where
        )
        for name, value in values.items():
            object.__setattr__(self, name, value)
        if self.soil is not None and not isinstance(self.soil, Soil):
            raise ConfigError(f"{where}: soil must be a Soil or None, got {self.soil!r}")
        room = self.length_m / 2 - self.footprint_m
        if self.offset_m > max(room, 0.0):
            raise ConfigError(
                f"{where}: offset_m [m] must be in [0, length_m / 2 - footprint_m] = "
                f"[0, {max(room, 0.0):g}] (the line must cross the straight flanks), "
                f"got {self.offset_m!r}"
            )

    @property
    def footprint_m(self) -> float:
        """Where the feature meets level ground, as a distance from its axis [m]:
        top_m / 2 + height_m / tan(slope_deg)."""
        return self.top_m / 2 + self.height_m / math.tan(math.radians(self.slope_deg))


# ---- the configuration -------------------------------------------------------------------
CONFIG_SCHEMA = {
    "size_m": Key(float, "m", "(0, 1e5)", default=120.0),
    "cell_size_m": Key(float, "m", "(0, 1e4)", default=1.0),
    "max_slope_deg": Key(float, "deg", "[0, 80)", default=35.0),
    "correlation_length_m": Key(float, "m", "(0, 1e4)", default=12.0),
    "roughness": Key(float, "-", "[0, 100)", default=0.15),
    "roughness_length_m": Key(float, "m", "(0, 1e4)", default=2.5),
    "patch_size_m": Key(float, "m", "(0, 1e5)", default=25.0),
}
"""Scalar keys of a :class:`TerrainConfig`: unit, range and default (docs/terrain.md)."""


@dataclass(frozen=True)
class TerrainConfig:
    """How :func:`generate_terrain` builds a terrain (docs/terrain.md, "Configuration").

    Attributes:
        size_m: side of the square arena [m], rounded to whole cells, at least 2 cells.
        cell_size_m: grid spacing [m].
        max_slope_deg: steepest slope of the hills [deg] (features add their own).
        correlation_length_m: standard deviation of the hills' smoothing kernel [m]; the
            heights' correlation falls as exp(-r^2 / (4 L^2)).
        roughness: RMS slope of the fine component relative to that of the hills [-].
        roughness_length_m: smoothing length of the fine component [m].
        patch_size_m: square root of the mean soil-patch area [m].
        palette: the patch soils, a tuple of ``Soil``; None: ``default_palette()``.
        weights: a weight [-] >= 0 per palette soil, not all 0 (patch probability
            proportional to it; 0: never a patch); None: equal weights (or the default
            palette's).
        features: obstacles (``Feature``) built across the start-goal segment, in order.
    """

    size_m: float = CONFIG_SCHEMA["size_m"].default
    cell_size_m: float = CONFIG_SCHEMA["cell_size_m"].default
    max_slope_deg: float = CONFIG_SCHEMA["max_slope_deg"].default
    correlation_length_m: float = CONFIG_SCHEMA["correlation_length_m"].default
    roughness: float = CONFIG_SCHEMA["roughness"].default
    roughness_length_m: float = CONFIG_SCHEMA["roughness_length_m"].default
    patch_size_m: float = CONFIG_SCHEMA["patch_size_m"].default
    palette: tuple | None = None
    weights: tuple | None = None
    features: tuple = ()

    def __post_init__(self) -> None:
        where = "terrain config"
        values = validate({k: getattr(self, k) for k in CONFIG_SCHEMA}, CONFIG_SCHEMA, where)
        for name, value in values.items():
            object.__setattr__(self, name, value)
        if self.size_m / self.cell_size_m < 2 - 1e-9:
            raise ConfigError(
                f"{where}: size_m [m] must be at least 2 cells of cell_size_m "
                f"{self.cell_size_m:g} m, got {self.size_m:g}"
            )
        if self.palette is None:
            if self.weights is not None:
                raise ConfigError(f"{where}: weights [-] need a palette")
            palette, weights = zip(*default_palette())
        else:
            palette = tuple(self.palette) if isinstance(self.palette, (list, tuple)) else ()
            if not palette or not all(isinstance(s, Soil) for s in palette):
                raise ConfigError(f"{where}: palette must be a non-empty tuple of Soil, got {self.palette!r}")
            weights = (1.0,) * len(palette) if self.weights is None else self.weights
        if not isinstance(weights, (list, tuple)) or len(weights) != len(palette):
            raise ConfigError(
                f"{where}: weights [-] must be one number per palette soil "
                f"({len(palette)}), got {self.weights!r}"
            )
        try:
            weights = tuple(
                check_range(f"weights[{k}]", w, "-", 0.0, math.inf, low_open=False)
                for k, w in enumerate(weights)
            )
        except ValueError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        if sum(weights) == 0:
            raise ConfigError(f"{where}: weights [-] must not all be 0, got {self.weights!r}")
        features = tuple(self.features) if isinstance(self.features, (list, tuple)) else None
        if features is None or not all(isinstance(f, Feature) for f in features):
            raise ConfigError(f"{where}: features must be a tuple of Feature, got {self.features!r}")
        object.__setattr__(self, "palette", palette)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "features", features)

    @classmethod
    def from_dict(cls, data: dict, where: str = "terrain", base_dir=".") -> "TerrainConfig":
        """A config from a mapping (e.g. a YAML section): the ``CONFIG_SCHEMA`` keys, plus
        ``palette`` (a list of soil specs: catalogue name, YAML path relative to ``base_dir``
        or a mapping of soil parameters), ``weights`` (a list of numbers) and ``features``
        (a list of mappings of ``FEATURE_SCHEMA`` keys and an optional ``soil`` spec, null
        for none). ConfigError naming ``where`` and the key."""
        schema = {
            **CONFIG_SCHEMA,
            "palette": Key(list, default=None),
            "weights": Key(list, "-", default=None),
            "features": Key(list, default=[]),
        }
        values = validate(data, schema, where)
        if values["palette"] is not None:
            values["palette"] = tuple(
                soil_from_spec(spec, base_dir, f"{where}: palette[{k}]")
                for k, spec in enumerate(values["palette"])
            )
        if values["weights"] is not None:
            values["weights"] = tuple(values["weights"])
        features = []
        for k, entry in enumerate(values["features"]):
            at = f"{where}: features[{k}]"
            if not isinstance(entry, dict):
                raise ConfigError(f"{at}: expected a mapping of feature keys, got {entry!r}")
            entry = dict(entry)
            if "soil" in entry and entry["soil"] is not None:
                entry["soil"] = soil_from_spec(entry["soil"], base_dir, f"{at}: soil")
            allowed = set(FEATURE_SCHEMA) | {"soil"}
            unknown = sorted(set(entry) - allowed)
            if unknown:
                raise ConfigError(
                    f"{at}: unknown key(s) {', '.join(unknown)}; allowed keys: "
                    f"{', '.join(FEATURE_SCHEMA)}, soil"
                )
            if "kind" not in entry:
                raise ConfigError(f"{at}: missing required key kind (one of {', '.join(FEATURE_KINDS)})")
            try:
                features.append(Feature(**entry))
            except ConfigError as exc:
                raise ConfigError(f"{at}: {exc}") from None
        values["features"] = tuple(features)
        return cls(**values)

    @property
    def nodes(self) -> int:
        """Nodes per side [-]: round(size_m / cell_size_m) + 1."""
        return int(round(self.size_m / self.cell_size_m)) + 1

    def replace(self, **changes) -> "TerrainConfig":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


# ---- generation ---------------------------------------------------------------------------
def _smooth_noise(rng, n: int, sigma_cells: float) -> np.ndarray:
    """White noise smoothed by a Gaussian of ``sigma_cells`` [cells], (n, n): a periodic
    convolution (FFT) on a grid at least ``PAD_SIGMAS`` sigma larger on every side, cropped,
    so that no noise sample reaches a map node from two sides."""
    m = scipy.fft.next_fast_len(n + 2 * int(math.ceil(PAD_SIGMAS * sigma_cells)), real=True)
    noise = rng.standard_normal((m, m))
    spectrum = scipy.fft.rfft2(noise)
    spectrum *= _gain(m, sigma_cells)
    return scipy.fft.irfft2(spectrum, s=(m, m))[:n, :n]


@lru_cache(maxsize=64)
def _gain(m: int, sigma_cells: float) -> np.ndarray:
    """The Gaussian's transfer function on the (m, m // 2 + 1) half spectrum of an (m, m)
    grid (read-only; the same few grids recur every reset)."""
    k, k_half = scipy.fft.fftfreq(m), scipy.fft.rfftfreq(m)  # [cycles/cell]
    gain = np.exp(-2.0 * (math.pi * sigma_cells) ** 2 * (k[:, None] ** 2 + k_half[None, :] ** 2))
    gain.setflags(write=False)
    return gain


def _hills(rng, cfg: TerrainConfig) -> np.ndarray:
    n, cell = cfg.nodes, cfg.cell_size_m
    hills = _smooth_noise(rng, n, cfg.correlation_length_m / cell)
    hills /= np.sqrt(np.mean(slope_magnitude(hills, cell) ** 2))
    if cfg.roughness > 0:
        fine = _smooth_noise(rng, n, cfg.roughness_length_m / cell)
        hills += cfg.roughness / np.sqrt(np.mean(slope_magnitude(fine, cell) ** 2)) * fine
    if cfg.max_slope_deg == 0:
        return np.zeros((n, n))
    return hills * (math.tan(math.radians(cfg.max_slope_deg)) / slope_magnitude(hills, cell).max())


def _patches(rng, cfg: TerrainConfig, xs: np.ndarray) -> np.ndarray:
    n = cfg.nodes
    span = xs[-1]
    count = max(1, int(round(span * span / cfg.patch_size_m**2)))
    seeds = rng.uniform(0.0, span, size=(count, 2))
    p = np.asarray(cfg.weights) / sum(cfg.weights)
    labels = rng.choice(len(cfg.palette), size=count, p=p)
    nearest = np.empty((n, n), np.int64)
    if _nearest_seed(xs, seeds, nearest):  # a (near) tie: the k-d tree decides, as it always did
        gx, gy = np.meshgrid(xs, xs)
        nearest = cKDTree(seeds).query(np.column_stack([gx.ravel(), gy.ravel()]))[1]
    return labels[nearest].reshape(n, n)


_TIE_TOLERANCE = 1e-9
"""Relative gap [-] between the nearest and the second-nearest seed's squared distance below
which ``_nearest_seed`` calls a node a tie (rounding errors are about 1e-16)."""


@nb.njit(cache=True, nogil=True)
def _nearest_seed(xs, seeds, nearest):
    """Index of the seed (x, y) [m] nearest to each grid node (row j, column i at
    (xs[i], xs[j])) into ``nearest``, by brute force over squared distances (a few dozen
    seeds); True if some node's two nearest seeds are within ``_TIE_TOLERANCE`` (then the
    caller asks the k-d tree, so that such a node gets the same seed as it always did)."""
    n, count = xs.size, seeds.shape[0]
    dx2, dy2 = np.empty((count, n)), np.empty((count, n))
    for k in range(count):
        for i in range(n):
            dx, dy = xs[i] - seeds[k, 0], xs[i] - seeds[k, 1]
            dx2[k, i], dy2[k, i] = dx * dx, dy * dy
    best, second = np.empty(n), np.empty(n)
    for j in range(n):  # a row at a time, the seeds in turn (vectorised over it)
        best[:] = np.inf
        second[:] = np.inf
        row = nearest[j]
        row[:] = 0
        for k in range(count):
            dyk = dy2[k, j]
            for i in range(n):
                d = dx2[k, i] + dyk
                if d < best[i]:
                    second[i], best[i], row[i] = best[i], d, k
                elif d < second[i]:
                    second[i] = d
        for i in range(n):
            if second[i] - best[i] <= _TIE_TOLERANCE * (best[i] + 1.0):
                return True
    return False


_RELU_ZERO_Z, _RELU_LINEAR_Z = -40.0, 10.0
"""Where ``_smooth_relu``'s formula is exactly 0 (z = x/s < -40: Phi and phi underflow to
0, so x * 0 + s * 0 = +0.0) or exactly x (z > 10: Phi(z) rounds to 1.0 and s phi(z) <
1e-22 s is below half an ulp of x >= 10 s); it is evaluated only between."""


def _smooth_relu(x, sigma):
    """ReLU convolved with a Gaussian of ``sigma``: x Phi(x/s) + s phi(x/s), elementwise
    over the array ``x`` (the formula itself only where it is neither 0 nor x in floating
    point, ``_RELU_ZERO_Z``; NaN stays NaN)."""
    z = x / sigma
    out = np.where(z > _RELU_LINEAR_Z, x, 0.0)
    mid = ~((z < _RELU_ZERO_Z) | (z > _RELU_LINEAR_Z))
    zm = z[mid]
    out[mid] = x[mid] * ndtr(zm) + sigma * np.exp(-0.5 * zm * zm) / math.sqrt(2 * math.pi)
    return out


def _surface(feat: Feature, d, level):
    """The feature's own surface [m] at distance ``d`` [m] from its axis: ``level`` [m] on
    the top (bottom), then the slope; the 1-D trapezoid edge convolved with a Gaussian, even
    in the signed distance so that the crest is smooth too."""
    a, r = feat.top_m / 2, EDGE_ROUNDING_M
    # relu(d - a) + relu(-d - a); where (d - a) / r > _RELU_LINEAR_Z the first term is
    # exactly d - a and the second (z < -10, below 1e-21 r) less than half an ulp of it,
    # so the sum is d - a: both terms are evaluated only nearer to the axis
    edges = d - a
    near = ~(edges / r > _RELU_LINEAR_Z)
    dn = d[near]
    edges[near] = _smooth_relu(edges[near], r) + _smooth_relu(-dn - a, r)
    fall = math.tan(math.radians(feat.slope_deg)) * edges
    return level + fall if feat.kind == "hollow" else level - fall


def _check_point(name, point, span):
    if (
        not isinstance(point, (list, tuple, np.ndarray))
        or len(point) != 2
        or not all(
            isinstance(v, (int, float, np.number)) and not isinstance(v, bool) and 0.0 <= v <= span
            for v in point
        )
    ):
        raise ValueError(
            f"{name} [m] must be a point (x, y) on the map, each in [0, {span:g}], got {point!r}"
        )
    return np.asarray(point, dtype=float)


def _axis_distance(rng, feat: Feature, gx, gy, start, goal):
    """(distance of every node to the feature's axis segment [m], the unit normal w to the
    start-goal line, pointing left)."""
    along = goal - start
    u = along / np.hypot(*along)
    w = np.array([-u[1], u[0]])
    shift = rng.uniform(-feat.offset_m, feat.offset_m) if feat.offset_m > 0 else 0.0
    centre = start + feat.at * along + shift * w
    px, py = gx - centre[0], gy - centre[1]
    s = np.clip(px * w[0] + py * w[1], -feat.length_m / 2, feat.length_m / 2)
    return np.hypot(px - s * w[0], py - s * w[1]), w


def _add_feature(rng, feat: Feature, heights, soil, palette, gx, gy, start, goal) -> None:
    """Shape ``heights`` with ``feat`` and lay its soil, in place (``palette``: a list that
    may grow by the feature's soil)."""
    d, w = _axis_distance(rng, feat, gx, gy, start, goal)
    crossing = start + feat.at * (goal - start)
    cell = gx[0, 1] - gx[0, 0]
    j, i = (int(round(v / cell)) for v in (crossing[1], crossing[0]))
    sign = -1.0 if feat.kind == "hollow" else 1.0
    surface = _surface(feat, d, heights[j, i] + sign * feat.height_m)
    sigma = EDGE_ROUNDING_M * math.tan(math.radians(feat.slope_deg))
    # smooth max (min for a hollow): the gradient is the blend Phi * feature + (1 - Phi) * ground
    shows = sign * (surface - heights)
    heights += sign * _smooth_relu(shows, sigma)
    if feat.soil is not None:
        if feat.soil not in palette:
            palette.append(feat.soil)
        across = (gx - start[0]) * w[0] + (gy - start[1]) * w[1]
        soil[(shows > 0) & (np.abs(across) <= feat.soil_band_m)] = palette.index(feat.soil)


def generate_terrain(
    rng: np.random.Generator, config: TerrainConfig | None = None, start_m=None, goal_m=None
) -> Terrain:
    """A procedural terrain (see the module doc) on [0, size] x [0, size] m (origin (0, 0)).

    ``rng``: a numpy Generator (its state advances); ``config``: a ``TerrainConfig`` (None:
    the defaults); ``start_m``, ``goal_m``: points (x, y) [m] on the map, needed when the
    config has features. The palette is the config's, then each feature soil not in it.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    cfg = TerrainConfig() if config is None else config
    if not isinstance(cfg, TerrainConfig):
        raise TypeError(f"config must be a TerrainConfig or None, got {type(cfg).__name__}")
    xs = np.arange(cfg.nodes) * cfg.cell_size_m
    if cfg.features:
        if start_m is None or goal_m is None:
            raise ValueError("start_m and goal_m [m] are needed to place the features")
        start = _check_point("start_m", start_m, xs[-1])
        goal = _check_point("goal_m", goal_m, xs[-1])
        if np.hypot(*(goal - start)) == 0:
            raise ValueError(f"goal_m [m] must differ from start_m, got {goal_m!r}")
    heights = _hills(rng, cfg)
    soil = _patches(rng, cfg, xs)
    palette = list(cfg.palette)
    if cfg.features:
        gx, gy = np.meshgrid(xs, xs)
        for feat in cfg.features:
            _add_feature(rng, feat, heights, soil, palette, gx, gy, start, goal)
    heights -= heights.min()
    return Terrain(heights, soil, tuple(palette), cfg.cell_size_m, (0.0, 0.0))
