"""``TrackedSoftSoil-v0`` and ``-v1``: drive a skid-steered tracked vehicle to a goal over a random soft soil.

A thin Gymnasium adapter over the steady-state turn solver (``tracked_env.solve_turn``,
docs/model.md): each step commands one steady manoeuvre (speed, signed curvature) held for
``dt_s`` seconds; the solver's verdict decides whether the soil can carry it, and the pose
advances exactly along the steady-state motion (``tracked_env.physics.kinematics``: a rigid
rotation about the turn centre O). The step itself is compiled (``envs/vector_step.py``,
shared with the native vector env ``envs/vector.py``); the configuration lives in
``envs/config.py``, the soil distribution in ``envs/soils.py``, the observation in
``envs/observation.py``, the episode loop and outcomes in ``envs/episodes.py``. SI units
throughout; see docs/environment.md.
"""

from __future__ import annotations

from dataclasses import fields

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tracked_env.config import ConfigError
from tracked_env.envs import vector_step as V
from tracked_env.envs.config import EnvConfig
from tracked_env.envs.observation import TrackMeasurements, bounds, obs_names
from tracked_env.envs.soils import WHERE
from tracked_env.envs.step_slots import decode_step
from tracked_env.physics import kernel as K
from tracked_env.physics.params import Soil
from tracked_env.physics.solver import verdict_dict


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
    driven straight. With ``speed_ramp`` (v1's default) V is a set-point: over the segment
    the speed ramps from the vehicle's own towards it at a_x = (V - V_now) / dt_s, limited
    to |a_x| <= ``accel_max_m_s2`` (v1: 2 m/s^2; ``vector_step.speed_ramp``), and the
    segment is judged at that a_x and driven at the ramp's mean speed (docs/model.md §9).

    ## Observation Space

    ``Box(low, high, (12,), float32)`` (16 with ``observe_soil``, one more with
    ``observe_headroom``, v1's default): goal distance and bearing, the last segment's speed,
    curvature and per-track measurements (thrust / F_max, slips), mu_t, verdict margin and
    time left (``tracked_env.envs.observation.OBS_NAMES``), the soil's entries, and the thrust
    headroom for speeding up (``accel_headroom``: the a_x at which the last manoeuvre would
    bring its tighter track to F_max, / g); ``env.obs_names`` names them. The
    speed entry is the speed the last segment ended at (with the ramp: where the rate
    limit let it get). After reset the track entries are those of a straight roll-in at
    V_min.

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
    (the commanded manoeuvre after clipping), ``acceleration_m_s2`` (the ramp's a_x; 0
    without it) and ``energy_j``.

    ## Arguments

    ``render_mode`` (None, "human", "rgb_array") and the keywords of ``ENV_SCHEMA``
    (``tracked_env.envs.config``), validated into ``self.config``, an ``EnvConfig``; a bad
    or unknown one raises ``tracked_env.config.ConfigError`` naming it, its unit and range.

    ## Version History

    - v1: speed changes cost thrust by default: ``speed_ramp=True`` with the rate-limited
      set-point ``accel_max_m_s2=2.0``, and the observation adds the thrust headroom for
      speeding up (``observe_headroom=True``); the same class (``tracked_env.registration``).
    - v0: initial version (the first observation carries the straight roll-in at V_min);
      a speed change is free (``speed_ramp=False``).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **config):
        self._apply_config(render_mode, EnvConfig.from_kwargs(**config), WHERE)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        low, high = bounds(self.observe_soil, self.observe_headroom)
        self.observation_space = spaces.Box(
            np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32
        )
        self.obs_names = obs_names(self.observe_soil, self.observe_headroom)
        """The observation's entry names in order."""
        self._batch = V.SoftSoilBatch(self.config, 1)
        """The compiled step's state of this one env (``tracked_env.envs.vector_step``)."""

        # episode state (set by reset; a copy of the batch's, as plain Python values)
        self.soil: Soil | None = None
        self.soil_name: str | None = None
        self.pose = (0.0, 0.0, 0.0)
        self.goal = (0.0, 0.0)
        self.steps = 0
        self.last_verdict: dict | None = None
        self.last_manoeuvre = (0.0, 0.0)
        """(speed [m/s], curvature [1/m]) of the last segment (after reset: the roll-in)."""
        self.speed_m_s = self.speed_min_m_s
        """The vehicle's speed [m/s]: where the last carried segment ended (the commanded
        speed, or with ``speed_ramp`` where the rate limit let it get; V_min after reset; a
        failed segment leaves it). With ``speed_ramp`` a segment ramps from it."""
        self._track = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # measure() of the last segment
        self.trajectory: list = []
        """Per segment when rendering: (x0, y0, heading0, ox, oy, turn angle) [m, rad]."""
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
            raise ConfigError(
                f"{where}: render_mode must be None or one of "
                f"{self.metadata['render_modes']}, got {render_mode!r}"
            )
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
        return V.manoeuvre(a0, a1, self.speed_min_m_s, self._speed_half_span, self.curvature_max_1_m)

    def manoeuvre_to_action(self, speed: float, curvature: float) -> np.ndarray:
        """Map (speed [m/s], signed curvature [1/m]) to a float32 action (clipped to [-1, 1])."""
        span = self._speed_half_span
        a0 = (speed - self.speed_min_m_s) / span - 1.0 if span > 0 else 0.0
        a1 = curvature / self.curvature_max_1_m
        return np.clip(np.array((a0, a1), np.float32), -1.0, 1.0)

    # ----------------------------------------------------------------- gym API
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        batch = self._batch
        batch.reset_slot(0, self.np_random, options)
        st = batch.state[0].tolist()
        self.soil = batch.soils[0]
        self.soil_name = self.soil.name
        self.goal = (st[V.S_GX], st[V.S_GY])
        self.pose = (0.0, 0.0, 0.0)
        self.steps = 0
        self.last_verdict = batch.roll_ins[0].to_dict()
        self.last_manoeuvre = (self.speed_min_m_s, 0.0)
        self.speed_m_s = self.speed_min_m_s
        self._track = tuple(st[V.S_TRACK : V.S_TRACK + 6])
        self.trajectory = []
        if self.render_mode == "human":
            self.render()
        return batch.obs[0].copy(), {"soil": self.soil_name}

    def step(self, action):
        batch = self._batch
        batch.step(action, (self.np_random,), parallel=False)
        st, r = batch.state[0].tolist(), batch.results[0].tolist()
        self.pose = (st[V.S_X], st[V.S_Y], st[V.S_PSI])
        self.steps += 1
        self.last_manoeuvre = (r[V.R_SPEED], r[V.R_KAPPA])
        self.speed_m_s = st[V.S_SPEED]
        self._track = tuple(st[V.S_TRACK : V.S_TRACK + 6])
        self.last_verdict = verdict = verdict_dict(batch.verdicts[0])
        if self.render_mode is not None:
            self.trajectory.append((r[V.R_X0], r[V.R_Y0], r[V.R_PSI0], r[V.R_OX], r[V.R_OY], r[V.R_ANGLE]))
        reward, terminated, truncated, info = decode_step(
            r, int(batch.verdicts[0, K.O_REASON]), self.soil_name, verdict
        )
        if self.render_mode == "human":
            self.render()
        return batch.obs[0].copy(), reward, terminated, truncated, info

    # ----------------------------------------------------------------- rendering
    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode="
                "'rgb_array' or 'human' to the constructor."
            )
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
