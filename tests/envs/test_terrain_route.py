"""TrackedTerrain-v0's opt-in ``route_hint`` observation: the bearing of the coarse route's
look-ahead point and the route's time to the target (``LatticePlanner.route_field``), on
flat ground, round an impassable ridge, without a route, with waypoints, searched on the
true map or on the prior map (``route_map``); and the conventions (checkers, determinism,
pickling, vector env, fuzzing, validation)."""

import math

import gymnasium as gym
import numpy as np
import pytest
from envkit import (
    assert_gymnasium_checker_passes,
    assert_pickled_clone_continues,
    assert_same_rollout,
    assert_sb3_checker_passes,
    rollout,
)
from terrainkit import TERRAIN_ID, flat_terrain, make_terrain_env

from tracked_env.baselines.planner import LatticePlanner
from tracked_env.config import ConfigError
from tracked_env.envs.terrain_env import ROUTE_NAMES
from tracked_env.terrain import prior_map, prior_on_grid

DIAGONAL_M = math.hypot(200.0, 200.0)  # flat_terrain's 200 m x 200 m map
OCTILE = 1.0 / math.cos(math.radians(22.5))  # 8-connected path / straight line, at most


def _route_env(**kw):
    return make_terrain_env(route_hint=True, **kw)


def _reset(env, start, goal, **options):
    return env.reset(seed=0, options={"start": start, "goal": goal, "speed": env.speed_min_m_s, **options})[0]


def _bearing_deg(obs):
    return math.degrees(math.atan2(obs[-3], obs[-2]))


def _ridge(y_from, y_to, x_m=20.0, height_m=6.0, width_m=2.0):
    """Heights of flat_terrain's grid: a Gaussian ridge (flanks up to ~69 deg) along y at
    ``x_m`` from ``y_from`` to ``y_to`` [m]."""
    xs = np.arange(-100.0, 101.0)
    gx, gy = np.meshgrid(xs, xs)
    return np.where((gy >= y_from) & (gy <= y_to), height_m * np.exp(-(((gx - x_m) / width_m) ** 2)), 0.0)


def _route_nodes(env, start, limit=500):
    """The route's nodes from ``start`` (x, y) [m] to the goal, one grid step at a time."""
    nodes, point = [start], start
    for _ in range(limit):
        point = env.route.lookahead(*point, env.route.cell)
        nodes.append(point)
        if point == env.route.goal:
            return np.array(nodes)
    raise AssertionError("the route does not reach the goal")


def test_off_by_default_and_appended_last():
    off, on = make_terrain_env(terrain=flat_terrain()), _route_env(terrain=flat_terrain())
    assert off.route_hint is False and off.route_lookahead_m == 10.0
    assert on.obs_names == off.obs_names + ROUTE_NAMES
    assert on.observation_space.shape[0] == off.observation_space.shape[0] + 3
    assert np.array_equal(on.observation_space.low[-3:], [-1.0, -1.0, 0.0])
    assert np.array_equal(on.observation_space.high[-3:], [1.0, 1.0, 1.0])
    # the other entries are bit for bit those without the hint (it draws no random numbers)
    actions = [on.manoeuvre_to_action(v, k) for v, k in [(1.0, 0.0), (2.0, 0.1), (3.0, -0.1)] * 4]
    a, b = rollout(off, 3, actions), rollout(on, 3, actions)
    assert np.array_equal(a[0], b[0][:-3])
    for x, y in zip(a[1:], b[1:]):
        assert np.array_equal(x[0], y[0][:-3]) and x[1:] == y[1:]


@pytest.mark.parametrize(
    "heading_deg, expected_deg", [(0.0, 0.0), (90.0, -90.0), (-90.0, 90.0), (180.0, 180.0)]
)
def test_flat_ground_points_at_the_goal(heading_deg, expected_deg):
    env = _route_env(terrain=flat_terrain())
    obs = _reset(env, (0.0, 0.0, math.radians(heading_deg)), (40.0, 0.0))
    assert abs(math.remainder(math.radians(_bearing_deg(obs) - expected_deg), math.tau)) < 1e-6
    # time to goal: from node (0, 0) to the goal's nodes (within 3 m of (40, 0)): 38 m at V_max
    assert env.route.time_to_goal(0.0, 0.0) == pytest.approx(38.0 / env.speed_max_m_s)
    assert obs[-1] == pytest.approx(38.0 / DIAGONAL_M, rel=1e-6)


@pytest.mark.parametrize("bearing_deg", [10.0, 30.0, 45.0, 100.0, -160.0])
def test_flat_ground_any_bearing_within_a_cell_and_the_8_connected_bound(bearing_deg):
    env = _route_env(terrain=flat_terrain())
    d = 40.0
    goal = (d * math.cos(math.radians(bearing_deg)), d * math.sin(math.radians(bearing_deg)))
    obs = _reset(env, (0.0, 0.0, 0.0), goal)
    # the look-ahead node lies within about a cell (2 m) of the line at >= 10 m: < 8 deg off
    assert abs(math.remainder(math.radians(_bearing_deg(obs) - bearing_deg), math.tau)) < math.radians(8.0)
    # route length: to a goal node (within max(goal_radius, 0.75 cell) = 3 m of the goal;
    # one lies within a half-diagonal cell, 1.42 m), at most the octile factor longer
    length = env.route.time_to_goal(0.0, 0.0) * env.speed_max_m_s
    assert d - 3.0 <= length <= OCTILE * (d + 1.42)
    assert obs[-1] == pytest.approx(length / DIAGONAL_M, rel=1e-6)


@pytest.mark.parametrize("wall, side", [((-70.0, 40.0), 1.0), ((-40.0, 70.0), -1.0)])
def test_the_hint_points_round_an_impassable_ridge(wall, side):
    """A ridge across the start-goal line, open beyond y = 40 m (left of a vehicle heading +x)
    or below y = -40 m (right): the hint turns to the open end, not through the ridge."""
    env = _route_env(terrain=flat_terrain(heights=_ridge(*wall)))
    obs = _reset(env, (0.0, 0.0, 0.0), (40.0, 0.0))
    assert obs[1] == pytest.approx(0.0, abs=1e-6)  # the goal itself is straight ahead
    assert side * obs[-3] > 0.5  # the route's point: > 30 deg aside
    nodes = _route_nodes(env, (0.0, 0.0))
    assert (side * nodes[:, 1]).max() > 40.0  # beyond the ridge's open end
    on_ridge = (np.abs(nodes[:, 0] - 20.0) < 2.0) & (nodes[:, 1] >= wall[0]) & (nodes[:, 1] <= wall[1])
    assert not on_ridge.any()
    # round the end: at least the straight lines to (20, +-40) and from there to the goal
    length = env.route.time_to_goal(0.0, 0.0) * env.speed_max_m_s
    assert length >= 2 * math.hypot(20.0, 40.0) - 3.0 - 2.0
    assert 0.0 < obs[-1] < 1.0


def test_no_route_gives_the_goal_bearing_and_one():
    """Inside a ring ridge (radius 8 m about the start) no route leaves: the goal's bearing, 1."""
    xs = np.arange(-100.0, 101.0)
    gx, gy = np.meshgrid(xs, xs)
    ring = 6.0 * np.exp(-(((np.hypot(gx, gy) - 8.0) / 2.0) ** 2))
    env = _route_env(terrain=flat_terrain(heights=ring))
    obs = _reset(env, (0.0, 0.0, 0.3), (40.0, 20.0))
    assert math.isinf(env.route.time_to_goal(0.0, 0.0)) and env.route.lookahead(0.0, 0.0, 10.0) is None
    assert obs[-1] == 1.0
    assert obs[-3] == pytest.approx(obs[1]) and obs[-2] == pytest.approx(obs[2])


def test_waypoints_switch_the_route_to_the_next_target():
    env = _route_env(terrain=flat_terrain(), goal_radius_m=2.0)
    obs = _reset(env, (0.0, 0.0, 0.0), (10.0, 30.0), waypoints=[(10.0, 0.0)])
    first = env.route
    assert first.goal == (10.0, 0.0) and abs(obs[-3]) < 1e-6
    for _ in range(20):
        obs, _, term, trunc, _ = env.step(env.manoeuvre_to_action(1.0, 0.0))
        if env.goal != (10.0, 0.0):
            break
    assert env.route.goal == (10.0, 30.0) and not (term or trunc)
    x, y, _ = env.pose
    assert 7.5 < x < 10.0
    assert obs[-3] > 0.99 and obs[-3] == pytest.approx(obs[1], abs=0.05)  # the new target: left
    # the field is kept per target on a fixed terrain: a new reset reuses both
    _reset(env, (0.0, 0.0, 0.0), (10.0, 30.0), waypoints=[(10.0, 0.0)])
    assert env.route is first


def test_lookahead_distance_is_the_route_lookahead_m():
    heights = _ridge(-70.0, 40.0)
    near = _route_env(terrain=flat_terrain(heights=heights), route_lookahead_m=2.0)
    far = _route_env(terrain=flat_terrain(heights=heights), route_lookahead_m=100.0)
    a = _reset(near, (0.0, 0.0, 0.0), (40.0, 0.0))
    b = _reset(far, (0.0, 0.0, 0.0), (40.0, 0.0))
    assert near.route.lookahead(0.0, 0.0, 2.0) in ((2.0, 0.0), (2.0, 2.0), (0.0, 2.0))
    assert a[-1] == b[-1] and a[-3] != b[-3]


def test_the_prior_route_is_searched_on_the_prior_map_and_on_flat_ground_is_the_truths():
    heights = _ridge(-70.0, 40.0)
    truth = _route_env(terrain=flat_terrain(heights=heights))
    prior = _route_env(terrain=flat_terrain(heights=heights), route_map="prior", map_resolution_m=6.0)
    assert truth.route_map == "truth" and prior.route_map == "prior"
    _reset(truth, (0.0, 0.0, 0.0), (40.0, 0.0))
    _reset(prior, (0.0, 0.0, 0.0), (40.0, 0.0))
    t = prior.terrain
    expected = LatticePlanner.from_env(prior).route_field(prior_on_grid(t, prior_map(t, 6.0)), (40.0, 0.0))
    assert np.array_equal(prior.route.time_s, expected.time_s)
    # the 2 m wide ridge, averaged over 6 m cells, is lower and gentler on the prior map
    assert not np.array_equal(prior.route.time_s, truth.route.time_s)
    # no relief, one soil: the prior map is the truth, and so is its route
    flat = [_route_env(terrain=flat_terrain(), route_map=m) for m in ("truth", "prior")]
    a, b = (_reset(env, (0.0, 0.0, 0.4), (30.0, 20.0)) for env in flat)
    assert np.array_equal(a, b) and np.array_equal(flat[0].route.time_s, flat[1].route.time_s)


def test_v1_searches_the_prior_once_per_bank_map_for_every_env():
    kw = {"route_hint": True, "observation_format": "flat"}
    envs = [gym.make("TrackedTerrainEasy-v1", **kw).unwrapped for _ in range(2)]
    assert envs[0].route_map == "prior"
    for env in envs:
        env.reset(seed=0, options={"task": 3})
    assert envs[0].terrain is envs[1].terrain and envs[0].route is envs[1].route
    t = envs[0].terrain
    expected = LatticePlanner.from_env(envs[0]).route_field(prior_on_grid(t, envs[0].prior_map), envs[0].goal)
    assert np.array_equal(envs[0].route.time_s, expected.time_s)


# ------------------------------------------------------------------ conventions


def test_gymnasium_and_sb3_checkers_pass_with_route_hint():
    assert_gymnasium_checker_passes(TERRAIN_ID, {"route_hint": True})
    assert_sb3_checker_passes(_route_env(perception="noisy"))


def test_route_hint_is_deterministic_and_pickles():
    actions = np.random.default_rng(5).uniform(-0.8, -0.3, (40, 2)).astype(np.float32) * [1, 0.2]
    a = rollout(_route_env(), 11, actions)
    b = rollout(_route_env(), 11, actions)
    assert_same_rollout(a, b)
    env = _route_env(render_mode="rgb_array")
    env.reset(seed=4)
    env.step(env.manoeuvre_to_action(0.8, 0.0))
    assert_pickled_clone_continues(env, [env.manoeuvre_to_action(v, 0.0) for v in (1.0, 1.2, 1.0)])


def test_make_vec_sync_with_route_hint():
    envs = gym.make_vec(TERRAIN_ID, num_envs=2, vectorization_mode="sync", route_hint=True)
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, envs.single_observation_space.shape[0]) and obs.dtype == np.float32
    for _ in range(15):
        obs, rew, *_ = envs.step(envs.action_space.sample())
        assert np.all(np.isfinite(obs)) and envs.single_observation_space.contains(obs[0])
    envs.close()


def test_fuzzing_with_route_hint_never_yields_nan():
    env = _route_env(perception="noisy", noise_std=0.5)
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        assert env.observation_space.contains(obs) and np.all(np.isfinite(obs))
        obs, reward, term, trunc, _ = env.step(rng.uniform(-1.5, 1.5, 2).astype(np.float32))
        assert math.isfinite(reward)
        if term or trunc:
            obs, _ = env.reset()
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"route_hint": "yes"}, "route_hint"),
        ({"route_lookahead_m": 0.0}, r"route_lookahead_m \[m\]"),
        ({"route_lookahead_m": 101.0}, r"route_lookahead_m \[m\]"),
        ({"route_map": "map"}, "route_map.*truth.*prior"),
    ],
)
def test_bad_route_keywords_are_named(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        make_terrain_env(**kwargs)
