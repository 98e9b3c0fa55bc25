"""``TrackedSoftSoil-v0``: drive a skid-steered tracked vehicle to a goal over a random soft soil.

A thin Gymnasium adapter over the steady-state turn solver (``tracked_env.solve_turn``,
docs/model.md): each step commands one steady manoeuvre (speed, signed curvature) held for
``dt_s`` seconds; the solver's verdict decides whether the soil can carry it, and the pose
advances exactly along the steady-state motion (``tracked_env.physics.kinematics``: a rigid
rotation about the turn centre O). The configuration lives in ``envs/config.py``, the soil
distribution in ``envs/soils.py``, the observation in ``envs/observation.py``, the episode
loop and outcomes in ``envs/episodes.py``. SI units throughout; see docs/environment.md.
"""

from __future__ import annotations

import math
from dataclasses import fields

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tracked_env.config import ConfigError
from tracked_env.envs.config import EnvConfig
from tracked_env.envs.observation import TrackMeasurements, bounds, measure, observe, soil_features
from tracked_env.envs.soils import WHERE
from tracked_env.physics.catalogue import load_soil
from tracked_env.physics.kinematics import steady_segment
from tracked_env.physics.params import Soil
from tracked_env.physics.solver import solve_turn


class TrackedSoftSoilEnv(gym.Env):
    """Drive a tracked vehicle to a goal on a randomly drawn soft soil without getting stuck.

    The full description (tables of the spaces, rewards, arguments, the default soils and
    the calibrated difficulty) is docs/environment.md; in short:

    ## Description

    A skid-steered tracked vehicle (default: Kar's, 178 kN, paper Table 1) starts at the
    origin heading along +x; a goal lies at a random distance and bearing; the soil is drawn
    each episode (``soils``, see ``tracked_env.envs.soils``) and hidden from the agent. Each
    step commands a steady manoeuvre (speed V, signed curvature kappa, left positive) held
    for ``dt_s``. The turn solver decides whether the soil carries it (else the verdict's
    reason: ``immobilised``, ``lateral_skid``, ``rollover``, ...); a traversable manoeuvre
    moves the vehicle along its steady-state motion, a rigid rotation about the turn centre
    O (``tracked_env.physics.kinematics``).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, clipped; NaN raises ValueError. V = V_min + (a0 + 1)/2
    (V_max - V_min) [m/s], kappa = a1 / R_min [1/m] (``action_to_manoeuvre``,
    ``manoeuvre_to_action``); ``|kappa| <= straight_curvature_1_m`` (1e-4 / R_min) is
    driven straight.

    ## Observation Space

    ``Box(low, high, (12,), float32)`` (16 with ``observe_soil``): goal distance and bearing,
    the last segment's speed, curvature and per-track measurements (thrust / F_max, slips),
    mu_t, verdict margin and time left; ``tracked_env.envs.observation.OBS_NAMES``. After
    reset the track entries are those of a straight roll-in at V_min.

    ## Rewards

    The sum of ``info["reward_terms"]``: progress, time, success bonus, failure penalty.
    ``info["cost"]`` is 1.0 on a failing step or one whose larger track utilisation exceeds
    ``cost_threshold``.

    ## Starting State

    CG at (0, 0) m heading +x; goal distance uniform in ``goal_distance_m``, bearing in
    [-pi, pi); ``reset(options={"soil": s, "goal": (x, y)})`` forces either.

    ## Episode End

    Terminated on success (the CG passes within ``goal_radius_m``) or a failure listed in
    ``terminal_failures``; truncated after ``max_steps`` segments or when the CG leaves the
    arena. ``info["outcome"]`` says why (None while it goes on): "success", the reason,
    "time_limit" or "left_arena" (``tracked_env.envs.episodes.OUTCOMES``). ``info`` also
    has ``is_success``, ``failure``, ``verdict``, ``soil``, ``speed_m_s``, ``curvature_1_m``
    (the commanded manoeuvre after clipping) and ``energy_j``.

    ## Arguments

    ``render_mode`` (None, "human", "rgb_array") and the keywords of ``ENV_SCHEMA``
    (``tracked_env.envs.config``), validated into ``self.config``, an ``EnvConfig``; a bad
    or unknown one raises ``tracked_env.config.ConfigError`` naming it, its unit and range.

    ## Version History

    - v0: initial version (the first observation carries the straight roll-in at V_min).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **config):
        self._apply_config(render_mode, EnvConfig.from_kwargs(**config), WHERE)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._obs_low, self._obs_high = bounds(self.observe_soil)
        self.observation_space = spaces.Box(np.array(self._obs_low, np.float32),
                                            np.array(self._obs_high, np.float32), dtype=np.float32)

        # episode state (set by reset)
        self.soil: Soil | None = None
        self.soil_name: str | None = None
        self.pose = (0.0, 0.0, 0.0)
        self.goal = (0.0, 0.0)
        self.steps = 0
        self.last_verdict: dict | None = None
        self.last_manoeuvre = (0.0, 0.0)
        """(speed [m/s], curvature [1/m]) of the last segment (after reset: the roll-in)."""
        self.speed_m_s = self.speed_min_m_s
        """The vehicle's speed [m/s]: the last carried segment's commanded speed (V_min after
        reset; a failed segment leaves it). With ``speed_ramp`` a segment ramps from it."""
        self._track = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # measure() of the last segment
        self.trajectory: list = []
        """Per segment when rendering: (x0, y0, heading0, ox, oy, turn angle) [m, rad]."""
        self._soil_obs = ()
        self._renderer = None

    # ----------------------------------------------------------------- public helpers
    @property
    def track_measurements(self) -> TrackMeasurements:
        """Per-track measurements of the last segment (observation entries 5-10, unscaled,
        without noise; after reset: of the straight roll-in)."""
        return TrackMeasurements(*self._track)

    def _apply_config(self, render_mode: str | None, cfg, where: str) -> None:
        """Check ``render_mode`` and hold the validated ``cfg``; every config field also
        becomes a public attribute: env.vehicle (a Vehicle), env.soils (the SoilDistribution
        the episodes draw from), env.dt_s, env.speed_max_m_s, ... (shared with the terrain
        env, whose config has these fields too)."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"{where}: render_mode must be None or one of "
                              f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = cfg
        """The validated configuration (every schema key, defaults filled in)."""
        for field in fields(cfg):
            setattr(self, field.name, getattr(cfg, field.name))
        self.terminal_failures = frozenset(cfg.terminal_failures)
        self.curvature_max_1_m = cfg.curvature_max_1_m
        """Largest commandable |curvature| 1 / R_min [1/m] (action 1 = +this)."""
        self.straight_curvature_1_m = cfg.straight_curvature_1_m
        """|curvature| [1/m] at or below which a command is driven straight (1e-4 / R_min)."""
        self._speed_half_span = 0.5 * (self.speed_max_m_s - self.speed_min_m_s)

    def action_to_manoeuvre(self, action) -> tuple[float, float]:
        """Map an action in [-1, 1]^2 to (speed [m/s], signed curvature [1/m]); clips."""
        a0, a1 = float(action[0]), float(action[1])
        if a0 != a0 or a1 != a1:
            raise ValueError(f"action must be finite, got {action!r}")
        a0 = -1.0 if a0 < -1.0 else 1.0 if a0 > 1.0 else a0
        a1 = -1.0 if a1 < -1.0 else 1.0 if a1 > 1.0 else a1
        return (self.speed_min_m_s + (a0 + 1.0) * self._speed_half_span,
                a1 * self.curvature_max_1_m)

    def manoeuvre_to_action(self, speed: float, curvature: float) -> np.ndarray:
        """Map (speed [m/s], signed curvature [1/m]) to a float32 action (clipped to [-1, 1])."""
        span = self._speed_half_span
        a0 = (speed - self.speed_min_m_s) / span - 1.0 if span > 0 else 0.0
        a1 = curvature / self.curvature_max_1_m
        return np.clip(np.array((a0, a1), np.float32), -1.0, 1.0)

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
            self._set_soil(self.soils.draw(rng, self.soil_perturbation))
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
        self.speed_m_s = self.speed_min_m_s
        self._track = measure(roll_in, left=False)
        self.trajectory = []
        if self.render_mode == "human":
            self.render()
        return self._observation(), {"soil": self.soil_name}

    def step(self, action):
        speed, kappa = self.action_to_manoeuvre(action)
        res, d_before, closest = self._simulate(speed, kappa)
        success = res.traversable and closest <= self.goal_radius_m
        terms = self._reward(res, success, d_before)
        reward = terms["progress"] + terms["time"] + terms["success"] + terms["failure"]
        outcome = self._termination(res, success)
        terminated = outcome is not None
        if not terminated:
            outcome = self._truncation()
        info = self._info(res, terms, success, outcome, speed, kappa, self._cost(res),
                          self._energy(res))
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, outcome is not None and not terminated, info

    # ----------------------------------------------------------------- step phases
    def _set_soil(self, soil: Soil) -> None:
        self.soil = soil
        self.soil_name = soil.name
        if self.observe_soil:
            self._soil_obs = soil_features(self.vehicle, soil, self.speed_min_m_s)

    def _simulate(self, speed: float, kappa: float):
        """Solve the commanded steady manoeuvre and, if the soil carries it, move along it.
        Returns (the solver's TurnResult, distance to the goal before [m], closest approach
        to the goal during the segment [m])."""
        left = kappa > 0.0
        moved, accel = speed, 0.0
        if self.speed_ramp:  # a linear ramp from the vehicle's speed: its mean speed and a_x
            moved, accel = 0.5 * (self.speed_m_s + speed), (speed - self.speed_m_s) / self.dt_s
        if abs(kappa) <= self.straight_curvature_1_m:
            radius = math.inf
            res = solve_turn(self.vehicle, self.soil, moved, radius, acceleration=accel)
        else:
            radius = 1.0 / abs(kappa)
            res = solve_turn(self.vehicle, self.soil, moved, radius, turn="left" if left else "right",
                             acceleration=accel)
        x, y, psi = self.pose
        gx, gy = self.goal
        d_before = closest = math.hypot(gx - x, gy - y)
        centre, angle = (x, y), 0.0
        if res.traversable:
            self.pose, centre, angle, closest = steady_segment(
                x, y, psi, moved, radius, res.turn_centre_shift_m, 1.0 if left else -1.0,
                self.dt_s, gx, gy)
            self.speed_m_s = speed
        if self.render_mode is not None:
            self.trajectory.append((x, y, psi, *centre, angle))
        self.steps += 1
        self.last_manoeuvre = (speed, kappa)
        self.last_verdict = res.to_dict()
        self._track = measure(res, left)
        return res, d_before, closest

    def _reward(self, res, success: bool, d_before: float) -> dict:
        """The reward terms of the step (their sum is the reward)."""
        x, y, _ = self.pose
        d_after = math.hypot(self.goal[0] - x, self.goal[1] - y)
        return {
            "progress": self.progress_weight_per_m * (d_before - d_after),
            "time": -self.time_penalty_per_s * self.dt_s,
            "success": self.success_bonus if success else 0.0,
            "failure": 0.0 if res.traversable else -self.failure_penalty,
        }

    def _cost(self, res) -> float:
        """1.0 on a failing step or one whose larger track utilisation exceeds the threshold."""
        if not res.traversable:
            return 1.0
        u = res.utilisation_outer if res.utilisation_outer > res.utilisation_inner \
            else res.utilisation_inner
        return 1.0 if u > self.cost_threshold else 0.0

    def _energy(self, res) -> float:
        """Sum over tracks of |F r omega| dt [J] (over the tracks the solver gives both for)."""
        r_s = self.vehicle.sprocket_radius_m
        f_o, f_i = res.thrust_outer_n, res.thrust_inner_n
        w_o, w_i = res.sprocket_speed_outer_rad_s, res.sprocket_speed_inner_rad_s
        energy = 0.0
        if f_o is not None and w_o is not None:
            energy += abs(f_o * r_s * w_o)
        if f_i is not None and w_i is not None:
            energy += abs(f_i * r_s * w_i)
        return energy * self.dt_s

    def _termination(self, res, success: bool) -> str | None:
        """Why the episode terminates here ("success" or a terminal failure reason), or None."""
        if success:
            return "success"
        if not res.traversable and res.reason in self.terminal_failures:
            return res.reason
        return None

    def _truncation(self) -> str | None:
        """Why the episode is truncated here ("time_limit", "left_arena"), or None."""
        if self.steps >= self.max_steps:
            return "time_limit"
        x, y, _ = self.pose
        half = self.arena_half_size_m
        if not (-half <= x <= half and -half <= y <= half):
            return "left_arena"
        return None

    def _info(self, res, terms, success, outcome, speed, kappa, cost, energy_j) -> dict:
        """The step's info; ``cost`` [-] and ``energy_j`` [J] as the env reckons them."""
        return {"reward_terms": terms, "cost": cost, "is_success": success,
                "failure": None if res.traversable else res.reason, "outcome": outcome,
                "verdict": self.last_verdict, "soil": self.soil_name, "energy_j": energy_j,
                "speed_m_s": speed, "curvature_1_m": kappa}

    def _observation(self) -> np.ndarray:
        return observe(self.pose, self.goal, self.last_manoeuvre, self._track,
                       1.0 - self.steps / self.max_steps, self._soil_obs, self.config,
                       self.np_random if self.noise_std > 0.0 else None,
                       self._obs_low, self._obs_high)

    # ----------------------------------------------------------------- rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode="
                            "'rgb_array' or 'human' to the constructor.")
            return None
        if self._renderer is None:
            self._renderer = self._make_renderer()
        frame = self._renderer.draw(self)
        return frame if self.render_mode == "rgb_array" else None

    def _make_renderer(self):
        from tracked_env.envs.render import EnvRenderer  # matplotlib only when rendering
        return EnvRenderer(human=self.render_mode == "human")

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None  # a matplotlib figure does not pickle; redrawn on demand
        return state
