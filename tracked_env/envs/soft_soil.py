"""``TrackedSoftSoil-v0``: drive a skid-steered tracked vehicle to a goal over a random soft soil.

A thin Gymnasium adapter over the steady-state turn solver (``tracked_env.solve_turn``,
MODEL.md): each step commands one steady manoeuvre (speed, signed curvature) held for
``dt_s`` seconds; the solver's verdict decides whether the soil can carry it, and the pose
advances exactly along the steady-state motion (a rigid rotation about the turn centre O).
SI units throughout; see docs/environment.md for the full description.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tracked_env.physics.catalogue import SOIL_SCHEMA, load_soil, load_vehicle
from tracked_env.config import ConfigError, Key, validate
from tracked_env.physics.params import Soil, Vehicle
from tracked_env.physics.solver import REASONS, solve_turn

FAILURE_REASONS = REASONS
"""Every non-traversable verdict of the solver (MODEL.md section 5)."""

DEFAULT_SOILS = (
    "dry-sand",
    "sandy-loam-15",
    "sandy-loam-11-michigan",
    "sandy-loam-23-michigan",
    "clayey-soil-38",
    "clayey-soil-55",
    "lean-clay-32",
    "snow-us",
    "snow-sweden",
    "kar-dry-sand",
    "ehlert-sandy-loam",
    {"soil": "kar-dry-sand", "name": "kar-dry-sand-soft", "ranges": {"cone_index_pa": [90e3, 150e3]}},
    {"soil": "ehlert-sandy-loam", "name": "ehlert-sandy-loam-soft",
     "ranges": {"cone_index_pa": [110e3, 170e3]}},
)
"""The default soil distribution, each entry drawn with equal probability, then perturbed
by ``soil_perturbation``. The last two are soft (low cone index, wet) states of the two
cone-index soils: their high motion resistance makes tight turns immobilise the vehicle."""

PERTURBED_FIELDS = ("cohesion_pa", "friction_angle_deg", "shear_deformation_modulus_m",
                    "bekker_kc", "bekker_kphi", "cone_index_pa")
"""Soil fields scaled by ``soil_perturbation`` (the sinkage exponent n is left alone)."""

RANGE_FIELDS = PERTURBED_FIELDS + ("bekker_n",)
"""Soil fields that a soils entry's ``ranges`` may draw uniformly."""

OBS_NAMES = (
    "goal_distance", "goal_bearing_sin", "goal_bearing_cos", "speed", "curvature",
    "thrust_fraction_left", "thrust_fraction_right", "slip_left", "slip_right",
    "mu_t", "margin", "time_left",
)
"""Observation entries in order; ``observe_soil=True`` appends ``SOIL_OBS_NAMES``."""

SOIL_OBS_NAMES = ("soil_cohesion", "soil_friction_angle", "soil_shear_modulus", "soil_mu_r")

_OBS_LOW = (0.0, -1.0, -1.0, 0.0, -1.0, -2.0, -2.0, -1.0, -1.0, 0.0, -1.0, 0.0)
_OBS_HIGH = (3.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 1.0, 1.0, 2.0, 1.0, 1.0)
_SOIL_LOW = (0.0, 0.0, 0.0, 0.0)
_SOIL_HIGH = (1.0, 1.0, 2.0, 1.0)
_NOISY = (0, 1, 2, 5, 6, 7, 8, 9, 10)  # measured entries that get measurement noise

_WHERE = "TrackedSoftSoil-v0"

DEFAULT_MAX_STEPS = 100
"""Default time limit [segments]; also the registration's ``max_episode_steps``."""

ENV_SCHEMA = {
    "vehicle": Key(str, default="kar"),
    "soils": Key(list, default=None),
    "soil_perturbation": Key(float, "-", "[0, 0.9]", default=0.2),
    "dt_s": Key(float, "s", "(0, 3600]", default=1.0),
    "speed_min_m_s": Key(float, "m/s", "(0, 1000)", default=0.5),
    "speed_max_m_s": Key(float, "m/s", "(0, 1000)", default=4.5),
    "radius_min_m": Key(float, "m", "(0, 1e6)", default=3.0),
    "goal_distance_m": Key(list, "m", default=[20.0, 50.0]),
    "goal_radius_m": Key(float, "m", "(0, 1e6)", default=3.0),
    "arena_half_size_m": Key(float, "m", "(0, 1e7)", default=100.0),
    "max_steps": Key(int, "segments", "[1, 1e7]", default=DEFAULT_MAX_STEPS),
    "observe_soil": Key(bool, default=False),
    "noise_std": Key(float, "scaled observation units", "[0, 10]", default=0.0),
    "progress_weight_per_m": Key(float, "1/m", "[0, 1e6)", default=0.1),
    "time_penalty_per_s": Key(float, "1/s", "[0, 1e6)", default=0.01),
    "success_bonus": Key(float, "-", "[0, 1e6)", default=10.0),
    "failure_penalty": Key(float, "-", "[0, 1e6)", default=10.0),
    "terminal_failures": Key(list, default=list(FAILURE_REASONS)),
    "cost_threshold": Key(float, "-", "(0, 1]", default=0.8),
}
"""Constructor keywords (besides ``render_mode``): type, unit, valid range, default.
``vehicle`` may also be a ``Vehicle``; ``soils`` may hold ``Soil`` objects; tuples are
accepted where a list is expected."""

_STRAIGHT_FRACTION = 1e-4  # |curvature| <= this x max curvature is driven straight


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


class TrackedSoftSoilEnv(gym.Env):
    """Drive a tracked vehicle to a goal on a randomly drawn soft soil without getting stuck.

    ## Description

    A skid-steered tracked vehicle (default: Kar's, 178 kN, paper Table 1) starts at the
    origin heading along +x. A goal lies at a random distance and bearing (possibly behind
    it). The soil is drawn at random each episode and is hidden from the agent. Each step
    the agent commands a steady manoeuvre, a speed V and a signed path curvature kappa,
    held for ``dt_s`` seconds. The quasi-static turn solver of Al-Milli et al. (2010)
    decides whether the soil can carry it: too fast or too tight a turn makes the outer
    track demand more thrust than the soil can give at 100 % slip (``immobilised``), makes
    the vehicle slide sideways (``lateral_skid``) or roll over (``rollover``), or makes the
    braking inner track skid (``inner_track_skid``). A traversable manoeuvre moves the
    vehicle exactly along its steady-state motion: a rigid rotation about the turn centre
    O with yaw rate V*kappa, O lying ahead of the CG by the turn-centre shift s0, so the CG
    slips sideways (towards the outside of the turn) by the angle asin(s0 * kappa).
    Positive curvature turns left (counter-clockwise).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``; out-of-range values are clipped, NaN raises ValueError.

    | index | action | maps to | unit |
    |---|---|---|---|
    | 0 | speed command | V = V_min + (a + 1)/2 (V_max - V_min) | m/s |
    | 1 | curvature command | kappa = a / R_min (left positive; 0 = straight) | 1/m |

    ``action_to_manoeuvre(action)`` and ``manoeuvre_to_action(speed, curvature)`` convert.
    ``|kappa| <= 1e-4 / R_min`` is driven as straight running (R = inf).

    ## Observation Space

    ``Box(low, high, (12,), float32)`` (16 with ``observe_soil=True``), each entry clipped
    to its bounds. Track quantities are those of the last segment (after reset: of the
    straight roll-in at V_min, see Starting State).

    | index | observation | scaling | bounds | unit of the raw value |
    |---|---|---|---|---|
    | 0 | distance CG to goal | d / max(goal_distance_m) | [0, 3] | m |
    | 1 | sin of the goal bearing (vehicle frame, left positive) | - | [-1, 1] | - |
    | 2 | cos of the goal bearing | - | [-1, 1] | - |
    | 3 | speed of the last segment | V / V_max | [0, 1] | m/s |
    | 4 | curvature of the last segment | kappa R_min | [-1, 1] | 1/m |
    | 5 | left track thrust demand / its F_max (signed) | - | [-2, 2] | - |
    | 6 | right track thrust demand / its F_max (signed) | - | [-2, 2] | - |
    | 7 | left track slip i | - | [-1, 1] | - |
    | 8 | right track slip i | - | [-1, 1] | - |
    | 9 | lateral resistance coefficient mu_t | - | [0, 2] | - |
    | 10 | verdict margin 1 - max utilisation (-1 on failure) | - | [-1, 1] | - |
    | 11 | time left | 1 - steps / max_steps | [0, 1] | - |
    | 12 | soil cohesion c (``observe_soil``) | log10(1 + c / 1 kPa) / 3.1 | [0, 1] | Pa |
    | 13 | soil friction angle phi (``observe_soil``) | phi / 90 deg | [0, 1] | deg |
    | 14 | soil shear deformation modulus K (``observe_soil``) | K / 0.05 m | [0, 2] | m |
    | 15 | motion resistance coefficient mu_r (``observe_soil``) | - | [0, 1] | - |

    On a failed step the unknown quantities read: thrust fraction 0, slip +1 (driving) or
    -1 (braking) or 0 (unknown), mu_t 0, margin -1. With ``noise_std > 0``, Gaussian
    measurement noise of that standard deviation (in the scaled units) is added to
    entries 0-2 and 5-10 before clipping, drawn from ``self.np_random``.

    ## Rewards

    The reward is the sum of ``info["reward_terms"]``:
    - ``progress``: ``progress_weight_per_m`` x (distance before - distance after) [1/m x m];
    - ``time``: ``-time_penalty_per_s`` x ``dt_s``;
    - ``success``: ``+success_bonus`` on reaching the goal;
    - ``failure``: ``-failure_penalty`` on a non-traversable step (terminal or not).

    ``info["cost"]`` is 1.0 on a step that fails or whose larger track utilisation
    |F|/F_max exceeds ``cost_threshold``, else 0.0 (safety-gymnasium convention).

    ## Starting State

    CG at (0, 0) m, heading 0 rad (+x); goal at a distance uniform in ``goal_distance_m``
    and a bearing uniform in [-pi, pi); soil drawn from the soil distribution (see
    Arguments); all through ``self.np_random``. ``reset(options={"soil": s})`` forces the
    soil ``s`` (catalogue name, YAML path or ``Soil``) unperturbed, ``options={"goal":
    (x, y)}`` the goal [m]. The vehicle is rolling straight at V_min when the episode
    starts: the first observation carries that straight run's speed, thrust demand
    against F_max, slips and margin, as a real vehicle's drive would measure them.

    ## Episode End

    - terminated, success: the CG passes within ``goal_radius_m`` of the goal during the
      segment (``info["is_success"]`` True);
    - terminated, failure: the verdict is a reason listed in ``terminal_failures``
      (``info["failure"]`` names it). A failing step whose reason is not terminal is
      penalised and leaves the pose unchanged (the vehicle could not perform it);
    - truncated: ``max_steps`` segments (the registration's ``max_episode_steps`` is the
      same default), or the CG leaves the square arena ``|x|, |y| <= arena_half_size_m``.

    ``info`` also carries ``verdict`` (the solver's ``to_dict()`` for the step), ``soil``
    (the soil's name) and ``energy_j`` (sum over tracks of |thrust x r x omega| x dt [J],
    over the tracks for which the solver gives both on a failing step).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | vehicle | "kar" | catalogue name, YAML path or ``Vehicle`` |
    | soils | None | list of soil entries; None = ``DEFAULT_SOILS`` (see below) |
    | soil_perturbation | 0.2 | each of ``PERTURBED_FIELDS`` scaled by U(1 - p, 1 + p) [-], in [0, 0.9] |
    | dt_s | 1.0 | segment duration [s] |
    | speed_min_m_s, speed_max_m_s | 0.5, 4.5 | speed limits V_min, V_max [m/s] |
    | radius_min_m | 3.0 | tightest turning radius R_min [m] (max curvature 1/R_min) |
    | goal_distance_m | (20.0, 50.0) | range of the initial goal distance [m] |
    | goal_radius_m | 3.0 | success radius [m] |
    | arena_half_size_m | 100.0 | half side of the square arena [m] |
    | max_steps | 100 | segments per episode (time limit) |
    | observe_soil | False | append the soil entries 12-15 |
    | noise_std | 0.0 | measurement noise std (scaled units) |
    | progress_weight_per_m | 0.1 | reward per metre of progress [1/m] |
    | time_penalty_per_s | 0.01 | reward lost per second [1/s] |
    | success_bonus | 10.0 | reward on success |
    | failure_penalty | 10.0 | reward lost on a failing step |
    | terminal_failures | all four | verdict reasons that end the episode |
    | cost_threshold | 0.8 | utilisation above which ``cost`` is 1 [-] |
    | render_mode | None | "human" or "rgb_array" |

    A soils entry is a catalogue name, a YAML path, a ``Soil``, or a mapping
    ``{"soil": <one of those>, "name": label, "ranges": {field: [low, high]}}`` (name and
    ranges optional) whose listed fields (any of ``RANGE_FIELDS``, in the field's unit) are
    drawn uniformly instead of perturbed. Each episode draws one entry with equal
    probability; ``info["soil"]`` is the entry's name.

    All keywords are checked against ``ENV_SCHEMA``: a bad value raises
    ``tracked_env.config.ConfigError`` (a ``ValueError``) naming the argument, its unit and
    the valid range; an unknown argument raises it too, naming it and listing the valid ones.

    ## Version History

    - v0: initial version (the first observation carries the straight roll-in at V_min).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **config):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"{_WHERE}: render_mode must be None or one of "
                              f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        vehicle = config.get("vehicle")
        if isinstance(vehicle, Vehicle):
            config = {**config, "vehicle": vehicle.name}
        for key in ("soils", "goal_distance_m", "terminal_failures"):
            if isinstance(config.get(key), tuple):
                config = {**config, key: list(config[key])}
        cfg = validate(config, ENV_SCHEMA, _WHERE)
        self.config = cfg
        """The validated configuration (every ENV_SCHEMA key, defaults filled in)."""
        self.vehicle: Vehicle = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(cfg["vehicle"])
        soils = DEFAULT_SOILS if cfg["soils"] is None else cfg["soils"]
        if not soils:
            raise ConfigError(f"{_WHERE}: soils must be a non-empty list of soil entries")
        self._soil_pool = tuple(self._soil_entry(entry) for entry in soils)
        """(base Soil, {field: (low, high)}) per entry of the soil distribution."""
        self.soil_perturbation = cfg["soil_perturbation"]
        self.dt_s = cfg["dt_s"]
        self.speed_min_m_s, self.speed_max_m_s = cfg["speed_min_m_s"], cfg["speed_max_m_s"]
        if self.speed_max_m_s < self.speed_min_m_s:
            raise ConfigError(f"{_WHERE}: speed_max_m_s [m/s] must be >= speed_min_m_s "
                              f"({self.speed_min_m_s:g}), got {self.speed_max_m_s:g}")
        self.radius_min_m = cfg["radius_min_m"]
        self.goal_distance_m = self._check_pair("goal_distance_m", cfg["goal_distance_m"], "m",
                                                "(0, 1e6)")
        self.goal_radius_m = cfg["goal_radius_m"]
        if self.goal_radius_m >= self.goal_distance_m[0]:
            raise ConfigError(f"{_WHERE}: goal_radius_m [m] must be below the smallest goal "
                              f"distance {self.goal_distance_m[0]:g} m, got {self.goal_radius_m:g}")
        self.arena_half_size_m = cfg["arena_half_size_m"]
        if self.arena_half_size_m <= self.goal_distance_m[1]:
            raise ConfigError(f"{_WHERE}: arena_half_size_m [m] must exceed the largest goal "
                              f"distance {self.goal_distance_m[1]:g} m, got {self.arena_half_size_m:g}")
        self.max_steps = cfg["max_steps"]
        self.observe_soil = cfg["observe_soil"]
        self.noise_std = cfg["noise_std"]
        self.progress_weight_per_m = cfg["progress_weight_per_m"]
        self.time_penalty_per_s = cfg["time_penalty_per_s"]
        self.success_bonus = cfg["success_bonus"]
        self.failure_penalty = cfg["failure_penalty"]
        bad = [r for r in cfg["terminal_failures"] if r not in FAILURE_REASONS]
        if bad:
            raise ConfigError(f"{_WHERE}: terminal_failures: unknown reason(s) {bad}; "
                              f"valid: {', '.join(FAILURE_REASONS)}")
        self.terminal_failures = frozenset(cfg["terminal_failures"])
        self.cost_threshold = cfg["cost_threshold"]

        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        low, high = _OBS_LOW, _OBS_HIGH
        if self.observe_soil:
            low, high = low + _SOIL_LOW, high + _SOIL_HIGH
        self._obs_low, self._obs_high = low, high
        self.observation_space = spaces.Box(np.array(low, np.float32), np.array(high, np.float32),
                                            dtype=np.float32)
        self._kappa_max = 1.0 / self.radius_min_m
        self._kappa_straight = _STRAIGHT_FRACTION * self._kappa_max
        self._speed_half_span = 0.5 * (self.speed_max_m_s - self.speed_min_m_s)

        # episode state (set by reset)
        self.soil: Soil | None = None
        self.soil_name: str | None = None
        self.pose = (0.0, 0.0, 0.0)
        self.goal = (0.0, 0.0)
        self.steps = 0
        self.last_verdict: dict | None = None
        self.last_manoeuvre = (0.0, 0.0)
        self.trajectory: list = []  # per segment (x0, y0, heading0, ox, oy, turn angle)
        self._soil_obs = ()
        self._track_obs = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self._renderer = None

    # ----------------------------------------------------------------- configuration
    @staticmethod
    def _check_pair(name, value, unit, interval):
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ConfigError(f"{_WHERE}: {name} [{unit}] must be a (low, high) pair, got {value!r}")
        key = Key(float, unit, interval)
        try:
            lo, hi = (key.check(name, v) for v in value)
        except ValueError as exc:
            raise ConfigError(f"{_WHERE}: {exc}") from None
        if lo > hi:
            raise ConfigError(f"{_WHERE}: {name} [{unit}] must have low <= high, got {value!r}")
        return (lo, hi)

    def _soil_entry(self, entry):
        if isinstance(entry, dict):
            unknown = set(entry) - {"soil", "name", "ranges"}
            if unknown or "soil" not in entry:
                raise ConfigError(f"{_WHERE}: a soils mapping needs 'soil' and may have 'name' "
                                  f"and 'ranges', got keys {sorted(entry)}")
            base, ranges = self._soil_entry(entry["soil"])[0], entry.get("ranges") or {}
            if entry.get("name") is not None:
                try:
                    base = base.replace(name=entry["name"])
                except ValueError as exc:
                    raise ConfigError(f"{_WHERE}: soils: {exc}") from None
            if not isinstance(ranges, dict):
                raise ConfigError(f"{_WHERE}: soils: ranges of {base.name!r} must be a mapping "
                                  f"field -> [low, high], got {ranges!r}")
            checked = {}
            for key, pair in ranges.items():
                if key not in RANGE_FIELDS:
                    raise ConfigError(f"{_WHERE}: soils: ranges of {base.name!r}: unknown soil "
                                      f"field {key!r}; valid: {', '.join(RANGE_FIELDS)}")
                if getattr(base, key) is None:
                    raise ConfigError(f"{_WHERE}: soils: soil {base.name!r} has no {key}")
                lo, hi = self._check_pair(f"soils: ranges of {base.name!r}: {key}", pair,
                                          SOIL_SCHEMA[key].unit, "(-inf, inf)")
                try:
                    base.replace(**{key: lo}), base.replace(**{key: hi})  # both ends valid
                except ValueError as exc:
                    raise ConfigError(f"{_WHERE}: soils: ranges of {base.name!r}: {exc}") from None
                checked[key] = (lo, hi)
            return base, checked
        if isinstance(entry, Soil):
            return entry, {}
        return load_soil(entry), {}

    # ----------------------------------------------------------------- public helpers
    def action_to_manoeuvre(self, action) -> tuple[float, float]:
        """Map an action in [-1, 1]^2 to (speed [m/s], signed curvature [1/m]); clips."""
        a0, a1 = float(action[0]), float(action[1])
        if a0 != a0 or a1 != a1:
            raise ValueError(f"action must be finite, got {action!r}")
        a0 = -1.0 if a0 < -1.0 else 1.0 if a0 > 1.0 else a0
        a1 = -1.0 if a1 < -1.0 else 1.0 if a1 > 1.0 else a1
        return (self.speed_min_m_s + (a0 + 1.0) * self._speed_half_span, a1 * self._kappa_max)

    def manoeuvre_to_action(self, speed: float, curvature: float) -> np.ndarray:
        """Map (speed [m/s], signed curvature [1/m]) to a float32 action (clipped to [-1, 1])."""
        span = self._speed_half_span
        a0 = (speed - self.speed_min_m_s) / span - 1.0 if span > 0 else 0.0
        a1 = curvature / self._kappa_max
        return np.clip(np.array((a0, a1), np.float32), -1.0, 1.0)

    # ----------------------------------------------------------------- soils
    def _draw_soil(self) -> Soil:
        rng = self.np_random
        base, ranges = self._soil_pool[int(rng.integers(len(self._soil_pool)))]
        p = self.soil_perturbation
        changes = {}
        if p > 0:
            factors = rng.uniform(1.0 - p, 1.0 + p, len(PERTURBED_FIELDS)).tolist()
            for key, factor in zip(PERTURBED_FIELDS, factors):
                value = getattr(base, key)
                if value is not None and key not in ranges:
                    changes[key] = value * factor
            if "friction_angle_deg" in changes:
                changes["friction_angle_deg"] = min(changes["friction_angle_deg"], 89.0)
        for key, (lo, hi) in ranges.items():
            changes[key] = float(rng.uniform(lo, hi))
        return base.replace(**changes) if changes else base

    def _set_soil(self, soil: Soil) -> None:
        self.soil = soil
        self.soil_name = soil.name
        if self.observe_soil:
            mu_r = solve_turn(self.vehicle, soil, self.speed_min_m_s, math.inf).mu_r
            self._soil_obs = (
                _clip(math.log10(1.0 + soil.cohesion_pa / 1000.0) / 3.1, 0.0, 1.0),
                soil.friction_angle_deg / 90.0,
                _clip(soil.shear_deformation_modulus_m / 0.05, 0.0, 2.0),
                _clip(mu_r, 0.0, 1.0),
            )

    # ----------------------------------------------------------------- gym API
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"soil", "goal"}
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {sorted(unknown)}; valid: soil, goal")
        rng = self.np_random
        if options.get("soil") is not None:
            s = options["soil"]
            self._set_soil(s if isinstance(s, Soil) else load_soil(s))
        else:
            self._set_soil(self._draw_soil())
        if options.get("goal") is not None:
            gx, gy = (float(v) for v in options["goal"])
            if not (abs(gx) <= self.arena_half_size_m and abs(gy) <= self.arena_half_size_m):
                raise ValueError(f"reset option goal [m] must lie inside the arena "
                                 f"|x|, |y| <= {self.arena_half_size_m:g}, got {options['goal']!r}")
            self.goal = (gx, gy)
        else:
            d = float(rng.uniform(*self.goal_distance_m))
            bearing = float(rng.uniform(-math.pi, math.pi))
            self.goal = (d * math.cos(bearing), d * math.sin(bearing))
        self.pose = (0.0, 0.0, 0.0)
        self.steps = 0
        # the vehicle starts rolling straight at V_min: the first observation carries that
        # straight run's track measurements (thrust demand against F_max, slips)
        roll_in = solve_turn(self.vehicle, self.soil, self.speed_min_m_s, math.inf)
        self.last_verdict = roll_in.to_dict()
        self.last_manoeuvre = (self.speed_min_m_s, 0.0)
        self._track_obs = self._measure(roll_in, left=False)
        self.trajectory = []
        if self.render_mode == "human":
            self.render()
        return self._observation(), {"soil": self.soil_name}

    def step(self, action):
        speed, kappa = self.action_to_manoeuvre(action)
        vehicle, soil, dt = self.vehicle, self.soil, self.dt_s
        straight = -self._kappa_straight <= kappa <= self._kappa_straight
        left = kappa > 0.0
        if straight:
            radius = math.inf
            res = solve_turn(vehicle, soil, speed, radius)
        else:
            radius = 1.0 / abs(kappa)
            res = solve_turn(vehicle, soil, speed, radius, turn="left" if left else "right")
        x, y, psi = self.pose
        psi0 = psi
        gx, gy = self.goal
        d_before = math.hypot(gx - x, gy - y)
        ok = res.traversable
        turn_angle, ox, oy = 0.0, x, y
        closest = d_before
        if ok:
            if straight:
                step_len = speed * dt
                c, s = math.cos(psi), math.sin(psi)
                nx, ny = x + step_len * c, y + step_len * s
                t = _clip((gx - x) * c + (gy - y) * s, 0.0, step_len)  # closest approach
                closest = math.hypot(gx - x - t * c, gy - y - t * s)
            else:
                # rigid rotation about O (MODEL.md section 4): O lies s0 ahead of the CG
                # along the hull and R'' = sqrt(R^2 - s0^2) to the inside of the turn
                s0 = res.turn_centre_shift_m
                sigma = 1.0 if left else -1.0
                r2 = math.sqrt(radius * radius - s0 * s0)
                c, s = math.cos(psi), math.sin(psi)
                ox = x + s0 * c - sigma * r2 * s
                oy = y + s0 * s + sigma * r2 * c
                turn_angle = sigma * speed / radius * dt
                cr, sr = math.cos(turn_angle), math.sin(turn_angle)
                rx, ry = x - ox, y - oy
                nx, ny = ox + cr * rx - sr * ry, oy + sr * rx + cr * ry
                psi = math.remainder(psi + turn_angle, math.tau)
                # closest approach to the goal along the swept arc of radius R about O
                qx, qy = gx - ox, gy - oy
                swept = sigma * (math.atan2(qy, qx) - math.atan2(ry, rx)) % math.tau
                if swept <= abs(turn_angle):
                    closest = abs(math.hypot(qx, qy) - radius)
                else:
                    closest = math.hypot(gx - nx, gy - ny)
            self.pose = (nx, ny, psi)
            d_after = math.hypot(gx - nx, gy - ny)
        else:
            nx, ny, d_after = x, y, d_before
        if self.render_mode is not None:
            self.trajectory.append((x, y, psi0, ox, oy, turn_angle))
        self.steps += 1
        self.last_manoeuvre = (speed, kappa)

        self._track_obs = self._measure(res, left)
        f_o, f_i = res.thrust_outer_n, res.thrust_inner_n

        # energy over the segment: sum over tracks |F r omega| dt [J]
        r_s = vehicle.sprocket_radius_m
        energy = 0.0
        w_o, w_i = res.sprocket_speed_outer_rad_s, res.sprocket_speed_inner_rad_s
        if f_o is not None and w_o is not None:
            energy += abs(f_o * r_s * w_o)
        if f_i is not None and w_i is not None:
            energy += abs(f_i * r_s * w_i)
        energy *= dt

        success = ok and closest <= self.goal_radius_m
        failure = None if ok else res.reason
        terms = {
            "progress": self.progress_weight_per_m * (d_before - d_after),
            "time": -self.time_penalty_per_s * dt,
            "success": self.success_bonus if success else 0.0,
            "failure": 0.0 if ok else -self.failure_penalty,
        }
        reward = terms["progress"] + terms["time"] + terms["success"] + terms["failure"]
        if ok:
            u = res.utilisation_outer if res.utilisation_outer > res.utilisation_inner \
                else res.utilisation_inner
            cost = 1.0 if u > self.cost_threshold else 0.0
        else:
            cost = 1.0
        terminated = success or (failure is not None and failure in self.terminal_failures)
        half = self.arena_half_size_m
        truncated = (not terminated) and (self.steps >= self.max_steps
                                          or not (-half <= nx <= half and -half <= ny <= half))
        verdict = res.to_dict()
        self.last_verdict = verdict
        info = {"reward_terms": terms, "cost": cost, "is_success": success, "failure": failure,
                "verdict": verdict, "soil": self.soil_name, "energy_j": energy}
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, truncated, info

    @staticmethod
    def _measure(res, left: bool) -> tuple:
        """Per-track measurements of a segment, left then right (a left turn's outer
        track is the right one): thrust fractions F/F_max, slips (+-1 for a track beyond
        capacity), mu_t and margin (-1 on a failed verdict)."""
        f_o, f_i = res.thrust_outer_n, res.thrust_inner_n
        frac_o = f_o / res.fmax_outer_n if f_o is not None else 0.0
        frac_i = f_i / res.fmax_inner_n if f_i is not None else 0.0
        i_o, i_i = res.slip_outer, res.slip_inner
        slip_o = i_o if i_o is not None else (1.0 if frac_o > 0 else -1.0 if frac_o < 0 else 0.0)
        slip_i = i_i if i_i is not None else (1.0 if frac_i > 0 else -1.0 if frac_i < 0 else 0.0)
        mu_t = res.mu_t if res.mu_t is not None else 0.0
        margin = res.margin if res.traversable else -1.0
        if left:
            return frac_i, frac_o, slip_i, slip_o, mu_t, margin
        return frac_o, frac_i, slip_o, slip_i, mu_t, margin

    def _observation(self) -> np.ndarray:
        x, y, psi = self.pose
        dx, dy = self.goal[0] - x, self.goal[1] - y
        d = math.hypot(dx, dy)
        c, s = math.cos(psi), math.sin(psi)
        if d > 0.0:
            b_cos, b_sin = (c * dx + s * dy) / d, (c * dy - s * dx) / d
        else:
            b_cos, b_sin = 1.0, 0.0
        speed, kappa = self.last_manoeuvre
        fl, fr, il, ir, mu_t, margin = self._track_obs
        obs = [d / self.goal_distance_m[1], b_sin, b_cos, speed / self.speed_max_m_s,
               kappa * self.radius_min_m, fl, fr, il, ir, mu_t, margin,
               1.0 - self.steps / self.max_steps, *self._soil_obs]
        if self.noise_std > 0.0:
            noise = self.np_random.normal(0.0, self.noise_std, len(_NOISY))
            for k, j in enumerate(_NOISY):
                obs[j] += float(noise[k])
        lo, hi = self._obs_low, self._obs_high
        return np.array([lo[j] if v < lo[j] else hi[j] if v > hi[j] else v
                         for j, v in enumerate(obs)], np.float32)

    # ----------------------------------------------------------------- rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode="
                            "'rgb_array' or 'human' to the constructor.")
            return None
        if self._renderer is None:
            from tracked_env.envs.render import EnvRenderer
            self._renderer = EnvRenderer(human=self.render_mode == "human")
        frame = self._renderer.draw(self)
        return frame if self.render_mode == "rgb_array" else None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None  # a matplotlib figure does not pickle; redrawn on demand
        return state
