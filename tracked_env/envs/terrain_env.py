"""``TrackedTerrain-v0`` and ``TrackedTerrain{Easy,Medium,Hard}-v1``: drive a tracked vehicle
to a goal over hills and soil patches.

The same vehicle, actions, rewards and conventions as ``TrackedSoftSoil-v0`` (this class
extends ``TrackedSoftSoilEnv``, whose configuration plumbing, action mapping and rendering
it reuses; both decode their step's results with ``step_slots.decode_step``), on a terrain
(``tracked_env.terrain``): a heightfield and a soil map, generated per episode from
``self.np_random`` (``generate_terrain``, with obstacle features across the start-goal
line), fixed (``terrain=``) or a task bank's. Each step holds the commanded manoeuvre for
``dt_s`` through the segment model ``tracked_env.terrain.drive``: the speed ramps from the
current one towards the command (a_x = dV / dt_s, limited to |a_x| <= ``accel_max_m_s2``:
``vector_step.speed_ramp``), every sub-step (at most ``max_step_m`` of path,
``max_turn_deg`` of heading) is judged by the turn solver on the soil, grade and side slope
under the vehicle (docs/model.md §9), and the first failing one ends the episode there. The
configuration is ``envs/terrain_config.py``; the observation, its table and the defaults are
in docs/environment.md ("TrackedTerrain-v0").
"""

from __future__ import annotations

import math
import weakref

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tracked_env.baselines.planner import LatticePlanner, detour_exists
from tracked_env.envs import terrain_step as T
from tracked_env.envs.observation import (
    HEADROOM_OBS_HIGH,
    HEADROOM_OBS_LOW,
    HEADROOM_OBS_NAMES,
    OBS_HIGH,
    OBS_LOW,
    OBS_NAMES,
    headroom,
    measure,
)
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.envs.step_slots import decode_step
from tracked_env.envs.task_bank import MAP_CACHE
from tracked_env.envs.terrain_config import WHERE, TerrainEnvConfig
from tracked_env.envs.terrain_step import HEIGHT_BOUND, MAP_CHANNELS, MAP_VIEWS, STRENGTH_HIGH, STRENGTH_LOW
from tracked_env.physics import kernel as K
from tracked_env.physics.solver import solve_turn, verdict_dict
from tracked_env.terrain import Contact, generate_terrain, prior_map, prior_on_grid
from tracked_env.terrain.drive import SolverJudge, loop_segment

INCLINATION_NAMES = ("grade", "side_slope")
"""Observation entries 12-13: grade and side slope under the vehicle, / (pi / 2)."""

ROUTE_NAMES = ("route_bearing_sin", "route_bearing_cos", "route_time")
"""The ``route_hint`` entries, appended last: the bearing of the route's look-ahead point
(``route_lookahead_m`` along the coarse route to the current target) relative to the
heading, as sin (left positive) and cos, and the route's time to the target at V_max over
the map's diagonal at V_max (route length / diagonal), clipped to [0, 1]. Where the
vehicle's node has no route: the target's own bearing and 1."""

ROUTE_FIELDS = weakref.WeakKeyDictionary()
"""The route hint's ``RouteField`` by terrain (weakly: each goes with its ``Terrain``), then by
(``route_map``, target, vehicle name, V_min, V_max): searched once per terrain and target in a
process, so that a task bank's map, kept in ``MAP_CACHE``, is searched at its first episode
only, for every env of the process (the native vector env's too)."""

MAX_DRAWS = 100
"""Attempts at drawing an episode (start, goal, terrain) before reset gives up."""

_OPTIONS = ("start", "goal", "waypoints", "speed", "task")
_DRAW_OPTIONS = ("start", "goal", "waypoints", "speed")
"""The reset options that force an episode (without a task bank only)."""


def observation_space(fmt: str, low, high, map_shapes: dict) -> spaces.Space:
    """The observation space: with ``fmt`` "flat" one float32 ``Box`` of the vector's bounds
    (``low``, ``high``) then the map views' cells in [0, 1] (their uint8 codes / 255, in
    ``MAP_VIEWS`` order); with "dict" a ``Dict`` of "vector" (that ``Box``) and, for each map
    view of ``map_shapes`` (its name -> (channels, G, G); G = 0: none), a uint8 ``Box`` [0,
    255] of that shape under its name (an image, channels first, for SB3's
    ``MultiInputPolicy``)."""
    shown = {name: shape for name, shape in map_shapes.items() if int(np.prod(shape))}
    if fmt == "flat":
        cells = sum(int(np.prod(shape)) for shape in shown.values())
        return spaces.Box(
            np.array(tuple(low) + (0.0,) * cells, np.float32),
            np.array(tuple(high) + (1.0,) * cells, np.float32),
            dtype=np.float32,
        )
    parts = {"vector": spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)}
    for name, shape in shown.items():
        parts[name] = spaces.Box(0, 255, shape, np.uint8)
    return spaces.Dict(parts)


def soil_strength(vehicle, soil, speed_m_s: float) -> float:
    """A soil's strength as the "noisy" perception sees it [-]: the tracks' shear strength
    per unit normal load less the motion resistance coefficient, (F_max,o + F_max,i) /
    (W_o + W_i) - mu_r, of straight running on level ground at ``speed_m_s`` [m/s] (the
    net traction coefficient; < 0: the vehicle cannot move)."""
    res = solve_turn(vehicle, soil, speed_m_s, math.inf)
    return (res.fmax_outer_n + res.fmax_inner_n) / (
        res.normal_load_outer_n + res.normal_load_inner_n
    ) - res.mu_r


class TrackedTerrainEnv(TrackedSoftSoilEnv):
    """Drive a tracked vehicle to a goal across hills and soil patches without getting stuck.

    The ids ``TrackedTerrain-v0`` and ``TrackedTerrain{Easy,Medium,Hard}-v1`` are this one
    class with the keywords of their row in ``tracked_env.registration.ENVS``;
    docs/environment.md ("TrackedTerrain-v0", "TrackedTerrain-v1") holds the tables
    (observation, arguments, info) and the calibration; in short:

    ## Description

    An arena (default 120 m x 120 m, 1 m cells) of smooth hills and Voronoi soil patches of
    the ``soils`` palette, with ``features_per_episode`` obstacles (a ridge too steep to climb
    or cross diagonally, a soft hollow that can be entered but not climbed out of, a steep
    climb on weak soil, a mud hollow of wet clay) laid across the straight line from the
    start to the goal, so that driving straight is often unsafe; or a fixed terrain
    (``terrain=``). Each step holds a manoeuvre for ``dt_s`` (1 s) through the segment model
    ``tracked_env.terrain.drive``: sub-steps of at most ``max_step_m`` (1 m) and
    ``max_turn_deg`` (10 deg), each judged by the turn solver on the soil, grade and side
    slope under the vehicle; the first failing one ends the segment where it starts.

    The v1 levels differ only in their keywords (``registration.LEVELS``): Easy, hills whose
    steepest node is at 25 deg, no obstacle feature, goals 20-40 m away; Medium, 30 deg, one
    feature, 35-65 m; Hard, v0's 40 deg, one feature, 50-90 m; all on v0's palette with its
    clays.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, clipped (NaN raises ValueError), as TrackedSoftSoil's:
    a speed command V = V_min + (a0 + 1) / 2 (V_max - V_min) (0.5-4.5 m/s) and a curvature
    command kappa = a1 / R_min (|kappa| <= 1/3 1/m; ``manoeuvre_to_action`` and
    ``action_to_manoeuvre`` map them). The speed is a set-point: over the segment it ramps
    linearly from the vehicle's own speed towards V at a_x = (V - V_now) / dt_s, limited to
    |a_x| <= ``accel_max_m_s2`` (``vector_step.speed_ramp``; a limited ramp ends short of
    the command). v0: no limit (inf; the ramp ends at the command); v1: 2 m/s^2, the
    rate-limited command a drive controller tracks.

    ## Observation Space

    A vector of float32 entries, every entry clipped to its finite bounds (``obs_names``
    names each): the 12 entries of TrackedSoftSoil (``OBS_NAMES``: goal distance and
    bearing, the last segment's speed and curvature, per-track thrust / F_max and slips,
    mu_t, margin, time left) of the current target and the last judged sub-step; with
    ``observe_headroom`` (v1) the thrust headroom for speeding up (``accel_headroom``: the
    least over the last segment's sub-steps, / g, in [-1, 1]); the grade and side slope under
    the vehicle / (pi / 2); the egocentric grid (``grid_shape``, 11 x 11 cells of 2 m,
    forward x left, row-major): relative heights / ``height_scale_m`` (5 m) in [-2, 2], and
    with ``perception`` "class" (default) or "noisy" the perceived soil; with ``route_hint``
    (opt-in) the route hint (``ROUTE_NAMES``) last.

    With ``map_radius_m`` > 0 the observation adds the map view: the episode's coarse prior
    map (``tracked_env.terrain.prior_map``: mean heights and the most common soil of each
    ``map_resolution_m`` cell) within ``map_radius_m`` of the view's centre, in the frame
    ``map_frame`` says: "vehicle", sampled each step on a grid that turns and moves with the
    vehicle; "arena" (v1: 60 m at 120 / 36 m, the whole arena's 37 x 37 nodes), the prior's
    nodes about the arena's middle, rows along +x, written once an episode, with the pose in
    the vector (``terrain_step.POSE_OBS_NAMES``). It is coded as uint8 images, channels
    ``MAP_CHANNELS`` (height, soil class; the target is in the vector).
    ``observation_format`` "flat" (v0) gives one ``Box`` (the vector, then the map codes /
    255 in [0, 1]); "dict" (v1) a ``Dict`` of "vector" (that ``Box``) and "map"
    (``Box(0, 255, (2, G, G), uint8)``, channels first, for SB3's ``MultiInputPolicy``).
    With ``near_map_radius_m`` > 0 (v1: 40 m at ``near_map_resolution_m`` 2 m, 41 x 41
    cells) a second map view of the same channels follows it, "near_map": the prior map
    made at the finer cell (``near_prior_map``) within that reach, in the same frame
    (``terrain_step.MAP_VIEWS``; "arena": its 41 x 41 nodes about the node nearest the
    vehicle, rows along +x, heights relative to the near prior's under the vehicle).

    ## Rewards

    As TrackedSoftSoil's: the sum of ``info["reward_terms"]``: progress towards the current
    target (``progress_weight_per_m``, 0.1 per m), time (-``time_penalty_per_s``, 0.01 per
    s), the success bonus (10) and the failure penalty (-10). ``info["cost"]`` is the
    largest of the sub-steps' costs (1.0 on a failing sub-step or one whose larger track
    utilisation exceeds ``cost_threshold``), ``info["energy_j"]`` their energy [J].

    ## Starting State

    Without a task bank (v0, or v1 with ``task_bank=None``) each reset draws from
    ``self.np_random`` the start (``edge_margin_m`` from the map's edges), the goal
    (``goal_distance_m`` away), the heading (uniform), the palette soils, the features, the
    terrain and the start speed (uniform in ``start_speed_m_s``); a start whose straight
    roll-in fails is redrawn, as is an episode the detour check refuses (``detour_check``:
    v0 "none", v1 "full", the planner's full search, slower: ``DETOUR_CHECKS``) or
    ``episode_filter`` rejects. ``reset(options={"start": (x, y, heading), "goal": (x, y),
    "waypoints": [(x, y), ...], "speed": v})`` forces them; waypoints are visited in order
    before the goal.

    With a task bank (v1's default: the level's shipped bank, ``tracked_env.envs.task_bank``)
    a reset takes a task of the bank's ``split`` ("train", "val" or "test", disjoint maps),
    drawn uniformly from its first ``num_maps`` maps (0: all), or task k with
    ``options={"task": k}``: a map generated from its own seed, with its start, heading,
    start speed and goal, verified by the planner's full search when the bank was built; a
    map is generated at its first use in the process and kept in memory. ``task`` is
    (split, k) of the episode.

    ## Episode End

    Terminated on success (the CG passes within ``goal_radius_m`` of the last target) or a
    failure listed in ``terminal_failures``; truncated after ``max_steps`` (200) segments.
    When a sub-step leaves the map ("left_arena") the episode is truncated (v0,
    ``arena_exit="truncate"``) or terminated with the failure penalty and a cost of 1 (v1,
    "fail"). ``info["outcome"]`` says why (None while
    the episode goes on); ``info`` also has TrackedSoftSoil's keys (``verdict`` the last
    judged sub-step's, ``soil`` the soil under the vehicle) and ``grade_rad``,
    ``side_slope_rad``, ``acceleration_m_s2`` (the ramp's a_x), ``substeps``, ``left_map``
    and ``waypoints_left``.

    ## Arguments

    ``render_mode`` (None, "human", "rgb_array") and the keywords of ``TERRAIN_ENV_SCHEMA``
    (``tracked_env.envs.terrain_config``: each declared once on a ``TerrainEnvConfig``
    field, with its unit, range, default and docstring), validated into ``self.config``; a
    bad or unknown one raises ``tracked_env.config.ConfigError`` naming it, its unit and
    range. A level's id sets its row's keywords; keywords given to ``gymnasium.make``
    override them (a bank's ``BANK_KEYS`` must keep the bank's values, or set
    ``task_bank=None``). For example:

        env = gymnasium.make("TrackedTerrainEasy-v1")                 # the train split's maps
        env = gymnasium.make("TrackedTerrainHard-v1", split="test")   # unseen maps
        env = gymnasium.make("TrackedTerrainEasy-v1", num_maps=50)    # 50 training maps
        obs, info = env.reset(seed=0, options={"task": 3})
        save_terrain(env.unwrapped.terrain, "map.npz")                # tracked_env.terrain
        env = gymnasium.make("TrackedTerrain-v0", terrain="map.npz", perception="noisy")

    ## Version History

    - v1: three levels, ``TrackedTerrain{Easy,Medium,Hard}-v1``, over this class (the same
      step and physics as v0): each episode solvable by default (the level's task bank of
      verified tasks with train, val and test splits, ``num_maps`` and
      ``options={"task": k}``; episodes drawn on the fly with ``task_bank=None`` are checked
      by the planner's full search, ``detour_check="full"``); the map views of a coarse
      prior map over the arena (in the arena's frame, the pose in the vector) and of a
      finer one within 40 m (uint8 images "map" and
      "near_map" in a ``Dict`` observation, or a flat ``Box`` with
      ``observation_format="flat"``); the rate-limited speed command
      (``accel_max_m_s2=2.0``, 2 m/s^2) and the thrust headroom entry
      (``observe_headroom=True``); leaving the map ends the episode as a failure
      (``arena_exit="fail"``: terminated, with the failure penalty and a cost of 1).
    - v0: initial version: episodes drawn on the fly and unchecked (``detour_check="none"``),
      a flat ``Box`` observation without a map view, the speed ramp unlimited.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **config):
        cfg = TerrainEnvConfig.from_kwargs(**config)
        self._apply_config(render_mode, cfg, WHERE)
        self.max_turn_rad = cfg.max_turn_rad
        self._judge = SolverJudge(self.vehicle)

        k = math.floor(cfg.perception_radius_m / cfg.perception_resolution_m * (1 + 1e-12))
        self.grid_shape = (2 * k + 1, 2 * k + 1)
        """Shape of the egocentric grid (forward x left)."""
        cells = self.grid_shape[0] * self.grid_shape[1]
        channels = ["height"] + ([] if cfg.perception == "none" else ["soil"])
        arena = T.map_in_arena_frame(cfg)
        head = (
            OBS_NAMES
            + (HEADROOM_OBS_NAMES if cfg.observe_headroom else ())
            + (T.POSE_OBS_NAMES if arena else ())
        )
        self.obs_names = (
            head
            + INCLINATION_NAMES
            + tuple(
                f"{c}_{a}_{b}"
                for c in channels
                for a in range(self.grid_shape[0])
                for b in range(self.grid_shape[1])
            )
        )
        """Every entry's name in the flat observation: the vector's (grid cells as
        ``height_a_b`` / ``soil_a_b``, then ``ROUTE_NAMES`` with ``route_hint``), then the
        map view's cells (``map_<channel>_a_b``)."""
        if cfg.route_hint:
            self.obs_names += ROUTE_NAMES
        soil_lo, soil_hi = (0.0, 1.0) if cfg.perception == "class" else (STRENGTH_LOW, STRENGTH_HIGH)
        low = (
            OBS_LOW
            + (HEADROOM_OBS_LOW if cfg.observe_headroom else ())
            + (T.POSE_OBS_LOW if arena else ())
            + (-1.0, -1.0)
            + (-HEIGHT_BOUND,) * cells
        )
        high = (
            OBS_HIGH
            + (HEADROOM_OBS_HIGH if cfg.observe_headroom else ())
            + (T.POSE_OBS_HIGH if arena else ())
            + (1.0, 1.0)
            + (HEIGHT_BOUND,) * cells
        )
        if cfg.perception != "none":
            low, high = low + (soil_lo,) * cells, high + (soil_hi,) * cells
        if cfg.route_hint:
            low, high = low + (-1.0, -1.0, 0.0), high + (1.0, 1.0, 1.0)
        self.map_cells = dict(zip(MAP_VIEWS, (cfg.map_resolution_m, cfg.near_map_resolution_m)))
        """Cell [m] of each map view's prior map (``MAP_VIEWS``)."""
        offsets = []
        for name, radius in zip(MAP_VIEWS, (cfg.map_radius_m, cfg.near_map_radius_m)):
            m = math.floor(radius / self.map_cells[name] * (1 + 1e-12))
            o = np.arange(-m, m + 1) * self.map_cells[name] if radius > 0 else np.empty(0)
            offsets.append(o)
            self.obs_names += tuple(
                f"{name}_{c}_{a}_{b}" for c in MAP_CHANNELS for a in range(o.size) for b in range(o.size)
            )
        self.map_shapes = {name: (len(MAP_CHANNELS), o.size, o.size) for name, o in zip(MAP_VIEWS, offsets)}
        """Shape of each map view (``MAP_VIEWS``: channels ``MAP_CHANNELS`` x forward x left;
        0 x 0 without it)."""
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = observation_space(cfg.observation_format, low, high, self.map_shapes)
        fixed = cfg.terrain
        if fixed is not None:
            shape = fixed.shape
            x_min, x_max, y_min, y_max = fixed.extent_m
        else:
            shape = (cfg.terrain_config.nodes,) * 2
            x_min = y_min = 0.0
            x_max = y_max = (cfg.terrain_config.nodes - 1) * cfg.terrain_config.cell_size_m
        views = tuple(
            (
                o,
                tuple(
                    max(math.ceil(span / self.map_cells[name] - 1e-9) + 1, 2)
                    for span in (y_max - y_min, x_max - x_min)
                )
                if o.size
                else (0, 0),
            )
            for name, o in zip(MAP_VIEWS, offsets)
        )
        self._batch = T.TerrainBatch(
            cfg, 1, shape, np.arange(-k, k + 1) * cfg.perception_resolution_m, len(low), views
        )
        """The episode's state and its compiled step (``terrain_step``, N = 1)."""

        # episode state (set by reset)
        self.terrain = cfg.terrain
        """The episode's ``Terrain`` (the fixed one, or generated per reset)."""
        self.prior_map = self.near_prior_map = None
        """The episode's prior maps (``tracked_env.terrain.prior_map`` of the terrain at
        ``map_resolution_m`` and at ``near_map_resolution_m``), what the map view and the
        near map view show; None without that view."""
        self.task = None
        """The episode's (split, index) in the task bank; None without one."""
        self.soil = None
        self.soil_name = None
        """The soil under the vehicle (a ``Soil``) and its name."""
        self.contact = None
        """``Terrain.under`` the vehicle now: height, grade, side slope, soil."""
        self.start = (0.0, 0.0, 0.0)
        self.pose = (0.0, 0.0, 0.0)
        self.goal = (0.0, 0.0)
        """The current target (x, y) [m]: the next waypoint, then the goal."""
        self.waypoints: tuple = ()
        """Targets still to visit after the current one, the goal last."""
        self.speed_m_s = self.speed_min_m_s
        """The vehicle's speed now [m/s] (a segment ramps from it)."""
        self.steps = 0
        self.last_verdict = None
        self.last_manoeuvre = (0.0, 0.0)
        self.last_segment = None
        """The last step's ``tracked_env.terrain.drive.Segment``."""
        self._track = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.trajectory: list = []
        """Per sub-step when rendering: (x0, y0, heading0, ox, oy, turn angle) [m, rad]."""
        self.planned_path = None
        """None, or an (N, 2) float array of points [m] a policy plans to drive through
        (the renderer draws it; reset clears it)."""
        self.episode_filter = None
        """None, or a callable ``f(env) -> bool`` called after an episode is drawn in
        reset (``env.terrain``, ``env.start``, ``env.goal`` set); False redraws it."""
        self._renderer = None
        self.route = None
        """With ``route_hint``: the current target's ``RouteField`` (``LatticePlanner.
        route_field``, at the detour check's margin, on the ``route_map``), set at reset and
        on a target change."""

    # ----------------------------------------------------------------- gym API
    def reset(self, *, seed=None, options=None):
        self._begin_episode(seed, options)
        self._load_episode(self._batch, 0)
        if self.render_mode == "human":
            self.render()
        return self._observation(), {
            "soil": self.soil_name,
            "grade_rad": self.contact.grade_rad,
            "side_slope_rad": self.contact.side_slope_rad,
        }

    def _begin_episode(self, seed, options) -> None:
        """A reset up to the compiled state: seed, draw (or take from the bank) the
        episode, set the pose, the roll-in's measurements and the route field."""
        gym.Env.reset(self, seed=seed)
        options = options or {}
        unknown = set(options) - set(_OPTIONS)
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {sorted(unknown)}; valid: {', '.join(_OPTIONS)}")
        if self.task_bank is not None:
            entry = self._bank_episode(options)
            self.draws = 1 if entry is None else 0
        else:
            if options.get("task") is not None:
                raise ValueError(
                    "reset option task needs a task bank (task_bank); this env draws its episodes on the fly"
                )
            self._draw_verified(options)
        self.pose = self.start
        self.steps = 0
        roll_in = self._roll_in
        self.last_verdict = roll_in.to_dict()
        self.last_manoeuvre = (self.speed_m_s, 0.0)
        self.last_segment = None
        self._track = measure(roll_in, left=False)
        self.trajectory = []
        self.planned_path = None
        if self.route_hint:
            self._set_route()

    def _load_episode(self, batch, k: int) -> None:
        """Load the begun episode into ``batch``'s env k (this env's own batch, k = 0, or
        the native vector env's) and write its observation there, the noise drawn from
        ``self.np_random`` (the route hint is the caller's to write)."""
        batch.load(
            k,
            self.terrain,
            self._params,
            self._strengths,
            self.start,
            (self.goal, *self.waypoints),
            self.speed_m_s,
            self._track,
            headroom(self._roll_in, self.vehicle.mass_kg),
            tuple(p for p in (self.prior_map, self.near_prior_map) if p is not None),
        )
        batch.observe(k, self.np_random)

    def _draw_verified(self, options) -> None:
        """Draw episodes (``_draw_episode``) until one has a traversable roll-in and passes
        ``_accept``; forced options that admit none raise ValueError."""
        fixed = self.config.terrain is not None
        for draws in range(1, MAX_DRAWS + 1):
            roll_in = self._draw_episode(options, self.np_random)
            if not roll_in.traversable:
                if fixed and options.get("start") is not None:
                    raise ValueError(
                        f"reset option start {options['start']!r}: the straight "
                        f"roll-in at {self.speed_m_s:g} m/s fails there "
                        f"({roll_in.reason})"
                    )
            elif self._accept():
                break
            elif fixed and options.get("start") is not None and options.get("goal") is not None:
                raise ValueError(
                    f"reset options start {options['start']!r} and goal "
                    f"{options['goal']!r}: no safe route between them on this fixed "
                    f"terrain (detour_check {self.detour_check!r}, episode_filter)"
                )
        else:
            raise RuntimeError(
                f"{WHERE}: no acceptable episode in {MAX_DRAWS} draws "
                f"(start roll-in, detour_check {self.detour_check!r}, "
                f"episode_filter)"
            )
        self.draws = draws
        """Episodes drawn by the last reset (1 + the redrawn ones; 0: a bank map from memory)."""
        self.task = None
        self._roll_in = roll_in
        self._episode_arrays()

    def _episode_arrays(self) -> None:
        """The drawn episode's palette parameters, "noisy" strengths and prior maps."""
        self._params = self._judge.palette_params(self.terrain.palette)
        self._strengths = (
            [soil_strength(self.vehicle, s, self.speed_min_m_s) for s in self.terrain.palette]
            if self.perception == "noisy"
            else []
        )
        self.prior_map, self.near_prior_map = (
            prior_map(self.terrain, self.map_cells[name]) if self.map_shapes[name][1] else None
            for name in MAP_VIEWS
        )

    def _bank_episode(self, options):
        """Start the bank task of ``options["task"]`` (an index into the split's first
        ``num_maps`` maps, or all) or, without it, one drawn uniformly from
        ``self.np_random``; generated at its first use in the process and checked against
        the bank (``TaskBank.check_map``), then kept (``MAP_CACHE``). Returns None when it
        came from memory."""
        forced = [key for key in _DRAW_OPTIONS if options.get(key) is not None]
        if forced:
            raise ValueError(
                f"reset options {', '.join(forced)} need task_bank=None (a bank's "
                f"tasks are fixed; options={{'task': k}} picks one)"
            )
        bank, split = self.task_bank, self.split
        n = self.num_maps or bank.size(split)
        k = options.get("task")
        if k is None:
            k = int(self.np_random.integers(n))
        elif isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n:
            raise ValueError(
                f"reset option task [-] must be an int in [0, {n - 1}] (the "
                f"{split} split's maps in use), got {k!r}"
            )
        # what the kept arrays depend on beyond the map: the vehicle (palette parameters),
        # the perception ("noisy" strengths) and the map views' cells (the prior maps)
        key = (
            bank.path,
            split,
            int(k),
            self.vehicle.name,
            self.perception,
            *(self.map_cells[name] if self.map_shapes[name][1] else None for name in MAP_VIEWS),
        )
        entry = MAP_CACHE.get(key)
        self.task = (split, int(k))
        if entry is None:
            self._roll_in = self.draw_map(int(bank.seeds[split][k]))
            bank.check_map(split, int(k), self.terrain, (*self.start, self.speed_m_s, *self.goal))
            self._episode_arrays()
            MAP_CACHE[key] = (
                self.terrain,
                self.start,
                self.speed_m_s,
                self.goal,
                self._roll_in,
                self._params,
                self._strengths,
                self.prior_map,
                self.near_prior_map,
            )
            return None
        (
            self.terrain,
            self.start,
            self.speed_m_s,
            self.goal,
            self._roll_in,
            self._params,
            self._strengths,
            self.prior_map,
            self.near_prior_map,
        ) = entry
        self.waypoints = ()
        self.pose = self.start
        self._set_contact()
        return entry

    def draw_map(self, seed: int):
        """Draw the episode of map seed ``seed`` (the terrain, start, start speed and goal a
        ``numpy.random.default_rng(seed)`` gives, as a reset draws them; what a task bank's
        maps are) and return its roll-in verdict (a ``TurnResult``)."""
        return self._draw_episode({}, np.random.default_rng(seed))

    def step(self, action):
        batch = self._batch
        batch.step(action, (self.np_random,), parallel=False)
        res = batch.results[0].tolist()
        st = batch.state[0].tolist()
        count = int(res[T.R_COUNT])
        rows = batch.rows[0, :count].copy()
        seg = loop_segment(
            int(res[T.R_STATUS]),
            rows,
            batch.tables[0, :count].copy(),
            res[T.R_ACCEL],
            res[T.R_H],
            res[T.R_CURVATURE],
            res[T.R_SPEED_FROM],
            res[T.R_SPEED_TO],
            (st[T.S_X], st[T.S_Y], st[T.S_PSI]),
            res[T.R_CLOSEST],
        )
        self.pose = seg.final_pose
        self.speed_m_s = st[T.S_SPEED]
        self.steps += 1
        self.last_segment = seg
        self.last_manoeuvre = (res[T.R_SPEED], res[T.R_KAPPA])
        self.last_verdict = verdict = verdict_dict(rows[-1])
        self._track = tuple(st[T.S_TRACK : T.S_TRACK + 6])
        if self.render_mode is not None:
            self.trajectory.extend((*s.pose, *s.centre, s.angle_rad) for s in seg.substeps)
        k = int(st[T.S_SOIL])  # the compiled step's Terrain.under at the new pose
        self._set_contact(Contact(st[T.S_HEIGHT], st[T.S_GRADE], st[T.S_SIDE], k, self.terrain.palette[k]))
        success = res[T.R_SUCCESS] == 1.0
        if res[T.R_REACHED] == 1.0 and self.waypoints:
            self.goal, self.waypoints = self.waypoints[0], self.waypoints[1:]
            if self.route_hint:
                self._set_route()
        reward, terminated, truncated, info = decode_step(
            res, int(rows[-1, K.O_REASON]), self.soil_name, verdict
        )
        info.update(
            grade_rad=self.contact.grade_rad,
            side_slope_rad=self.contact.side_slope_rad,
            substeps=count,
            left_map=seg.left_map,
            waypoints_left=len(self.waypoints) + (0 if success else 1),
        )
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, truncated, info

    # ----------------------------------------------------------------- episode drawing
    def _draw_episode(self, options, rng):
        """Draw from ``rng`` (or take from ``options``) the start, goal, waypoints, terrain
        and start speed; returns the verdict of the straight roll-in at the start speed
        (held) at the start."""
        fixed = self.config.terrain
        if fixed is not None:
            x_min, x_max, y_min, y_max = fixed.extent_m
        else:
            x_min = y_min = 0.0
            x_max = y_max = (self.terrain_config.nodes - 1) * self.terrain_config.cell_size_m
        box = (
            x_min + self.edge_margin_m,
            x_max - self.edge_margin_m,
            y_min + self.edge_margin_m,
            y_max - self.edge_margin_m,
        )
        start, goal = options.get("start"), options.get("goal")
        waypoints = tuple((float(p[0]), float(p[1])) for p in options.get("waypoints") or ())
        given = [(f"waypoints[{k}]", p) for k, p in enumerate(waypoints)]
        if start is not None:
            sx, sy, heading = (float(v) for v in start)
            given.insert(0, ("start", (sx, sy)))
        if goal is not None:
            gx, gy = (float(v) for v in goal)
            given.append(("goal", (gx, gy)))
        for name, (px, py) in given:  # before any draw: a point off the map has no episode
            if not (x_min <= px <= x_max and y_min <= py <= y_max):
                raise ValueError(
                    f"reset option {name} ({px:g}, {py:g}) [m] lies off the map: "
                    f"it must be a point with x in [{x_min:g}, {x_max:g}] m and y "
                    f"in [{y_min:g}, {y_max:g}] m (the map's extent)"
                )
        if start is None or goal is None:
            if start is None and goal is None:
                (sx, sy), (gx, gy) = self._draw_line(rng, box)
            elif start is None:
                (gx, gy), (sx, sy) = self._draw_line(rng, box, (gx, gy))
            else:
                (sx, sy), (gx, gy) = self._draw_line(rng, box, (sx, sy))
            if start is None:
                heading = float(rng.uniform(-math.pi, math.pi))
        targets = waypoints + ((gx, gy),)
        if fixed is None:
            palette = tuple(entry.draw(rng, self.soil_perturbation) for entry in self.soils.entries)
            k = self.features_per_episode
            chosen = sorted(rng.choice(len(self.features), k, replace=False).tolist()) if k else []
            cfg = self.terrain_config.replace(
                palette=palette,
                weights=tuple(float(e.weight) for e in self.soils.entries),
                features=tuple(self.features[j] for j in chosen),
            )
            self.terrain = generate_terrain(rng, cfg, start_m=(sx, sy), goal_m=(gx, gy))
        else:
            self.terrain = fixed
        speed = options.get("speed")
        if speed is None:
            speed = rng.uniform(*self.start_speed_m_s)
        elif not self.speed_min_m_s <= float(speed) <= self.speed_max_m_s:
            raise ValueError(
                f"reset option speed [m/s] must be in [{self.speed_min_m_s:g}, "
                f"{self.speed_max_m_s:g}], got {speed!r}"
            )
        self.speed_m_s = float(speed)
        self.start = (sx, sy, heading)
        self.goal, self.waypoints = targets[0], targets[1:]
        self.pose = self.start
        self._set_contact()
        return self._judge(
            self.contact.soil,
            self.contact.soil_index,
            self.speed_m_s,
            0.0,
            self.contact.grade_rad,
            self.contact.side_slope_rad,
            0.0,
        )

    def _accept(self) -> bool:
        """Whether the drawn episode is kept: the detour check (``detour_check``) finds a
        safe route from the start to the goal through the waypoints, and ``episode_filter``
        (if set) agrees."""
        if self.detour_check != "none" and not detour_exists(self, full=self.detour_check == "full"):
            return False
        return self.episode_filter is None or self.episode_filter(self)

    def _draw_line(self, rng, box, anchor=None):
        """A pair of points in ``box`` (x_min, x_max, y_min, y_max) [m] ``goal_distance_m``
        apart: the first uniform (or ``anchor``), the second at a uniform bearing (bearings
        that leave the box are redrawn)."""
        x_min, x_max, y_min, y_max = box
        if not (x_min < x_max and y_min < y_max):
            raise ValueError(
                f"{WHERE}: edge_margin_m {self.edge_margin_m:g} m leaves no room "
                f"on the map (inner box {box} [m])"
            )
        for _ in range(MAX_DRAWS):
            d = float(rng.uniform(*self.goal_distance_m))
            bearing = float(rng.uniform(-math.pi, math.pi))
            dx, dy = d * math.cos(bearing), d * math.sin(bearing)
            if anchor is not None:
                ax, ay = anchor
                if x_min <= ax + dx <= x_max and y_min <= ay + dy <= y_max:
                    return (ax, ay), (ax + dx, ay + dy)
                continue
            lo_x, hi_x = x_min - min(dx, 0.0), x_max - max(dx, 0.0)
            lo_y, hi_y = y_min - min(dy, 0.0), y_max - max(dy, 0.0)
            if lo_x <= hi_x and lo_y <= hi_y:
                ax, ay = float(rng.uniform(lo_x, hi_x)), float(rng.uniform(lo_y, hi_y))
                return (ax, ay), (ax + dx, ay + dy)
        raise ValueError(
            f"{WHERE}: goal_distance_m {list(self.goal_distance_m)} [m] does not fit "
            f"the map's {x_max - x_min:g} m x {y_max - y_min:g} m inside edge_margin_m"
        )

    def _set_contact(self, contact=None) -> None:
        """``self.contact`` and its soil: ``contact`` (a ``Contact`` at the pose), or
        ``Terrain.under`` at the pose."""
        if contact is None:
            contact = self.terrain.under(*self.pose)
        self.contact, self.soil, self.soil_name = contact, contact.soil, contact.soil.name

    def _set_route(self) -> None:
        """``self.route``: the current target's ``RouteField`` on the ``route_map`` (the true
        terrain, or its prior map at ``map_resolution_m`` on the terrain's grid), searched once
        per terrain and target (``ROUTE_FIELDS``; ``LatticePlanner``'s defaults, margin 0.1 as
        the detour check's)."""
        fields = ROUTE_FIELDS.setdefault(self.terrain, {})
        key = (self.route_map, tuple(self.goal), self.vehicle.name, self.speed_min_m_s, self.speed_max_m_s)
        route = fields.get(key)
        if route is None:
            searched = self.terrain
            if self.route_map == "prior":
                prior = self.prior_map
                if prior is None:
                    prior = prior_map(self.terrain, self.map_cells["map"])
                searched = prior_on_grid(self.terrain, prior)
            route = fields[key] = LatticePlanner.from_env(self).route_field(searched, key[1])
        self.route = route

    def _route_hint(self, out) -> None:
        """Write the ``ROUTE_NAMES`` entries into ``out`` (3 float32)."""
        x, y, psi = self.pose
        route = self.route
        point = route.lookahead(x, y, self.route_lookahead_m)
        if point is None:
            point, scaled = self.goal, 1.0
        else:
            x_min, x_max, y_min, y_max = self.terrain.extent_m
            scaled = min(
                route.time_to_goal(x, y) * route.speed_m_s / math.hypot(x_max - x_min, y_max - y_min), 1.0
            )
        dx, dy = point[0] - x, point[1] - y
        d = math.hypot(dx, dy)
        c, s = math.cos(psi), math.sin(psi)
        out[0], out[1] = ((c * dy - s * dx) / d, (c * dx + s * dy) / d) if d > 0.0 else (0.0, 1.0)
        out[2] = scaled

    # ----------------------------------------------------------------- observation
    def _observation(self):
        """The observation (``observation_format``): the compiled step's vector (v0's
        entries, the headroom, the inclination, the grid channels, the "noisy" soil) with
        the route hint last, and the map views (``terrain_step.format_observation``)."""
        vector = self._batch.obs[0]
        if self.route_hint:
            self._route_hint(vector[vector.size - len(ROUTE_NAMES) :])
        return T.format_observation(
            self.observation_format, vector, tuple(codes[0] for codes in self._batch.map_obs)
        )

    # ----------------------------------------------------------------- rendering
    def _make_renderer(self):
        from tracked_env.envs.render import TerrainRenderer  # matplotlib only when rendering

        return TerrainRenderer(human=self.render_mode == "human")
