"""The information-matched planner (``make_policy("planner_matched", env)``): it plans on the
prior map and the local view only (its actions are the same on an env whose true terrain
beyond the view is anything else), it finds its way round a wall the prior map does not show,
and it asks for the prior map where an env has none; its cruising speed (one move and slowing
to the lowest speed within the trusted view), which a task that starts faster slows down to."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from tracked_env.baselines import make_policy, policies_for
from tracked_env.baselines.matched import MATCHED_FALLBACKS, MatchedPlannerPolicy, view_speeds
from tracked_env.baselines.planner import LatticePlanner
from tracked_env.envs.episodes import run_episode
from tracked_env.envs.terrain_env import TrackedTerrainEnv
from tracked_env.physics.catalogue import load_soil
from tracked_env.terrain import Terrain, perceived_terrain, prior_map, prior_on_grid

SIZE_M = 60
WALL_X_M, GAP_Y_M = 30.0, 44.0
START, GOAL = (10.0, 20.0, 0.0), (50.0, 20.0)
OPTIONS = {"start": START, "goal": GOAL, "speed": 0.5}


def wall_terrain() -> Terrain:
    """A 60 m x 60 m map of Kar's dry sand, flat but for a wall 2 m high along x = 30 m
    (45 deg flanks, 4 m wide: no heading crosses it, as the ridge of test_terrain.py) that
    ends at y = 44 m (falling to the ground over 4 m). Its 6 m prior map is a bump 0.57 m
    high, 5.4 deg steep: the prior shows no obstacle."""
    xs = np.arange(SIZE_M + 1.0)
    x, y = np.meshgrid(xs, xs)
    wall = np.maximum(0.0, 2.0 - np.abs(x - WALL_X_M))
    wall = wall * np.clip((GAP_Y_M - y) / 4.0, 0.0, 1.0)
    return Terrain(wall, np.zeros(x.shape, int), (load_soil("kar-dry-sand"),), 1.0)


def first_actions(env, policy, prior, steps):
    """The policy's actions and the vehicle's poses over the first ``steps`` steps of the
    episode from OPTIONS, ``env.unwrapped.prior_map`` set to ``prior``."""
    obs, _ = env.reset(seed=0, options=OPTIONS)
    env.unwrapped.prior_map = prior
    actions, poses = [], []
    for k in range(steps):
        poses.append(env.unwrapped.pose)
        action, _ = policy.predict(obs, episode_start=np.array([k == 0]))
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
    return np.array(actions), poses


def test_the_prior_map_does_not_show_the_wall():
    terrain = wall_terrain()
    prior = prior_map(terrain, 6.0)
    # the mean of the 7 columns 27..33 m: 0, 0, 1, 2, 1, 0, 0 m
    assert prior.heights_m.max() == pytest.approx(4.0 / 7.0, abs=1e-12)
    assert math.degrees(math.atan(4.0 / 7.0 / 6.0)) < 5.5 and terrain.heights_m.max() == 2.0


def test_its_actions_depend_on_the_view_and_the_prior_only():
    """On the true wall map and on a map that is the wall map within the view from the start
    (10 m) and the prior (no wall) beyond, with the same prior map, the matched planner makes
    the same moves while the wall is beyond its view (the first steps: farther than 10 m from
    x = 30 m); the privileged planner's routes differ (beyond the view lies what matters: on
    the true map the route goes round the wall's end, on the other straight on)."""
    terrain = wall_terrain()
    prior = prior_map(terrain, 6.0)
    seen = perceived_terrain(
        terrain, prior_on_grid(terrain, prior), START[0], START[1], radius_m=10.0, blend_m=0.0
    )
    envs = [TrackedTerrainEnv(terrain=t, edge_margin_m=2.0) for t in (terrain, seen)]
    (on_true, poses), (on_seen, _) = (
        first_actions(env, make_policy("planner_matched", env), prior, 4) for env in envs
    )
    before = [k for k, (x, _, _) in enumerate(poses) if WALL_X_M - x > 10.0 + 4.5]
    assert len(before) >= 3  # the view of the next pose holds no wall either
    np.testing.assert_array_equal(on_true[before], on_seen[before])
    round_, straight = (
        LatticePlanner.from_env(env).plan(env.unwrapped.terrain, START, 0.5, GOAL) for env in envs
    )
    assert round_.reached and round_.path[:, 1].max() > GAP_Y_M - 4.0  # where the wall falls
    assert straight.reached and straight.path[:, 1].max() < START[1] + 5.0
    for env in envs:
        env.close()


def test_it_finds_the_gap_in_a_wall_it_sees_only_when_near():
    """The plan on the prior runs straight at the goal; the wall comes into view 10 m before
    it, and the policy drives along it to where it falls (y > 40 m) and on to the goal."""
    env = TrackedTerrainEnv(
        terrain=wall_terrain(), edge_margin_m=2.0, map_radius_m=60.0, map_resolution_m=6.0
    )
    policy = make_policy("planner_matched", env)
    episode = run_episode(env, policy, seed=0, options=OPTIONS, record=True)
    assert episode.outcome == "success"
    assert max(step.pose[1] for step in episode.steps) > GAP_Y_M - 4.0
    assert len(policy.decision_times_s) == episode.length
    env.close()


@pytest.mark.parametrize("level", ["Easy", "Medium", "Hard"])
def test_every_v1_level_lists_it_and_its_prior_is_the_map_views(level):
    """The v1 levels have a map view (the arena at 120 / 36 m) and a near map view (40 m at
    2 m); after a reset the policy plans on the env's own prior maps, resampled on the
    terrain's grid once per episode: at the grid's nodes, the near one 30 m away (inside the
    near view's square at any heading), the coarse one 60 m away (outside it at any heading:
    60 / sqrt(2) > 40 m)."""
    env = gym.make(f"TrackedTerrain{level}-v1", split="test")
    assert policies_for(env)[-1] == "planner_matched"
    policy = make_policy("planner_matched", env)
    env.reset(seed=0, options={"task": 0})
    u = env.unwrapped
    assert u.prior_map.cell_size_m == 120.0 / 36
    assert u.prior_map.extent_m[:3:2] == u.terrain.extent_m[:3:2]
    assert u.near_prior_map.cell_size_m == 2.0
    seen = policy._terrain(u.pose)
    assert seen.shape == u.terrain.shape and policy._prior is u.prior_map
    for reach, prior in ((30.0, u.near_prior_map), (60.0, u.prior_map)):
        x, y = round(u.pose[0]), round(u.pose[1])  # a node of the terrain's 1 m grid
        at = (x + reach, y) if x < 60.0 else (x - reach, y)
        assert seen.height(*at) == pytest.approx(float(prior.height(*at)), abs=1e-9)
    here = float(u.terrain.height(u.pose[0], u.pose[1]))
    assert seen.height(u.pose[0], u.pose[1]) == pytest.approx(here, abs=1e-9)
    env.close()


def test_it_asks_for_the_prior_map_where_the_env_has_none():
    env = TrackedTerrainEnv(terrain=wall_terrain(), edge_margin_m=2.0)
    assert "planner_matched" not in policies_for(env)
    policy = make_policy("planner_matched", env)
    obs, _ = env.reset(seed=0, options=OPTIONS)
    with pytest.raises(ValueError, match=r"prior_map is None.*map_radius_m > 0.*TrackedTerrain-v1"):
        policy.predict(obs, episode_start=np.array([True]))
    env.close()


def test_the_top_speed_leaves_room_to_slow_down_within_the_view():
    """Speeds 0.5..4.5 m/s 1 m/s apart, one step a move (dt 1 s): one move at 2.5 m/s and
    slowing to 0.5 m/s run 2.5 + 2 + 1 = 5.5 m, at 3.5 m/s 3.5 + 3 + 2 + 1 = 9.5 m: within
    the 8 m of a 10 m view less its 2 m seam, 2.5 m/s; within a 20 m view's 18 m, 4.5 m/s
    (4.5 + 10 = 14.5 m); a ramp limit of 0.5 m/s^2 slows half a step a move, so 2.5 m/s
    needs 2.5 + 2.25 + 1.75 + 1.25 + 0.75 = 8.5 m and 1.5 m/s (1.5 + 1.25 + 0.75 = 3.5 m) is
    the fastest."""

    def env(**kwargs):
        return TrackedTerrainEnv(terrain=wall_terrain(), edge_margin_m=2.0, **kwargs)

    assert view_speeds(env(accel_max_m_s2=2.0)).tolist() == [0.5, 1.5, 2.5]
    assert view_speeds(env(perception_radius_m=20.0)).tolist() == [0.5, 1.5, 2.5, 3.5, 4.5]
    assert view_speeds(env(accel_max_m_s2=0.5)).tolist() == [0.5, 1.5]
    assert view_speeds(env(perception_radius_m=2.0)).tolist() == [0.5, 1.5]  # at least two
    policy = make_policy("planner_matched", env(accel_max_m_s2=2.0))
    assert policy.planner.cruise_max == 2.5 and policy.planner.speeds.tolist() == [0.5, 1.5, 2.5, 3.5, 4.5]


def test_a_move_may_speed_up_to_the_cruising_speed_and_one_from_faster_holds_or_slows():
    """Speeds 0.5..4.5 m/s, cruising at most 2.5 m/s: from 1.5 m/s a move commands 0.5, 1.5 or
    2.5 m/s, from 2.5 m/s 1.5 or 2.5 (not 3.5); from a start at 4.29 m/s (faster than the
    cruise) 3.5 or 4.5, the set speed nearest (4.5) and below; without the cap from 2.5 m/s
    3.5 too. Within a route, a move after one that commanded 3.5 m/s slows to 2.5: the route
    from a fast start on open ground slows a step a move down to 2.5 m/s and stays at or below it."""
    e = TrackedTerrainEnv(terrain=wall_terrain(), edge_margin_m=2.0)
    capped = LatticePlanner.from_env(e, cruise_max_m_s=2.5)

    def speeds(planner, v):
        return sorted({m[0] for m in planner.moves(v)})

    assert speeds(capped, 1.5) == [0.5, 1.5, 2.5] and speeds(capped, 2.5) == [1.5, 2.5]
    assert speeds(capped, 4.29) == [3.5, 4.5] and speeds(capped, 3.5) == [2.5, 3.5]
    assert speeds(LatticePlanner.from_env(e), 2.5) == [1.5, 2.5, 3.5]
    assert [capped.speeds[k] for k in capped._speed_choices(3.5, 3)] == [2.5]
    plan = capped.plan(e.terrain, (5.0, 10.0, 0.0), 4.29, (40.0, 10.0))
    assert plan.reached and plan.speeds[:3] == (4.5, 3.5, 2.5) and max(plan.speeds[2:]) == 2.5
    with pytest.raises(ValueError, match=r"cruise_max_m_s \[m/s\] must be >= speed_min_m_s"):
        LatticePlanner.from_env(e, cruise_max_m_s=0.1)


def test_a_plan_just_made_passes_its_own_check():
    """The kept plan is judged as the search that made it judged it (its margin, the solver on
    its first ``exact_depth`` moves): at the
    pose and on the terrain it was made on, every plan of an episode round the wall passes
    the check that decides whether it is kept (judged by the tables at the policy's margin
    throughout, a plan the solver or a margin-0.1 fallback found was dropped a step later),
    and the episode needs fewer plans than steps."""
    env = TrackedTerrainEnv(
        terrain=wall_terrain(), edge_margin_m=2.0, map_radius_m=60.0, map_resolution_m=6.0
    )
    policy = make_policy("planner_matched", env)
    obs, _ = env.reset(seed=0, options=OPTIONS)
    u, checked, steps = env.unwrapped, 0, 0
    while True:
        plans, pose = policy.plans, u.pose
        action, _ = policy.predict(obs, episode_start=np.array([steps == 0]))
        if policy.plans > plans and policy._plan.manoeuvres:
            k, policy._k = policy._k, 0
            assert policy._plan_is_safe(policy._terrain(pose), pose, tuple(u.goal))
            policy._k, checked = k, checked + 1
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            break
    assert info["outcome"] == "success" and checked >= 1 and policy.plans < 0.6 * steps
    env.close()


@pytest.mark.slow  # about 9 s: a full 6000-expansion search after five others
def test_with_the_true_map_as_its_prior_it_finds_the_route_that_verified_the_task():
    """Hard test task 49 starts at 2.9 m/s across a 20 deg slope of soft sand, heading away
    from the goal. With the true map as the prior (``map_resolution_m`` 1: the map's own
    cell), the first plan that reaches the goal is the last fallback's, the task bank's
    verifying search (no cruise cap, weight 2); without it none does, and the episode
    ended immobilised after 14 steps."""
    env = gym.make("TrackedTerrainHard-v1", split="test", map_resolution_m=1.0)
    obs, _ = env.reset(seed=0, options={"task": 49})
    found = []
    for fallbacks in (MATCHED_FALLBACKS, MATCHED_FALLBACKS[:-1]):
        policy = MatchedPlannerPolicy(env, fallbacks=fallbacks)
        policy.predict(obs, episode_start=np.array([True]))
        found.append((policy._plan.reached, policy._maker is policy._fallbacks[-1]))
    assert found == [(True, True), (False, False)]
    env.close()


def test_within_the_near_map_view_it_knows_the_near_prior_map():
    """With a near map view (30 m at 2 m), the terrain the policy knows at the start is the
    near prior map within the view's square (the wall 20 m ahead: the mean of its 1, 2, 1 m
    columns, 4/3 m high, where the 6 m prior map has 4/7 m) and the prior map beyond it (1 m
    outside the square)."""
    env = TrackedTerrainEnv(
        terrain=wall_terrain(),
        edge_margin_m=2.0,
        map_radius_m=60.0,
        map_resolution_m=6.0,
        near_map_radius_m=30.0,
    )
    policy = make_policy("planner_matched", env)
    env.reset(seed=0, options=OPTIONS)
    u = env.unwrapped
    known = policy._terrain(u.pose)
    assert u.near_prior_map.cell_size_m == 2.0
    assert float(known.height(WALL_X_M, START[1])) == pytest.approx(4.0 / 3.0, abs=1e-9)
    assert float(u.prior_map.height(WALL_X_M, START[1])) == pytest.approx(4.0 / 7.0, abs=1e-9)
    x_out = START[0] + 31.0  # 1 m outside the square
    assert float(known.height(x_out, START[1])) == pytest.approx(
        float(u.prior_map.height(x_out, START[1])), abs=1e-9
    )
    env.close()


@pytest.mark.parametrize("frame, inside", [("arena", 1.0), ("vehicle", 0.0)])
def test_its_near_map_lies_in_the_near_map_view_s_frame(frame, inside):
    """The near prior map is known within the near map view's square, which in the arena's
    frame lies along the arena's axes about the near prior's node nearest the vehicle,
    whatever its heading (here 45 deg): with a near prior 1 m high and a prior map at 0 m, a
    point 24 m off that node in x and y (33 m ahead of a vehicle-frame square's centre) is
    at 1 m in the arena's frame and at 0 m in the vehicle's; in the arena's frame a point
    30.5 m off it in x is at 0 m, and the heights blend over the last 6 m (a prior map's
    cell) inside the edge."""
    env = TrackedTerrainEnv(
        terrain=wall_terrain(),
        edge_margin_m=2.0,
        map_radius_m=60.0,
        map_resolution_m=6.0,
        near_map_radius_m=30.0,
        map_frame=frame,
    )
    policy = make_policy("planner_matched", env)
    env.reset(seed=0, options={**OPTIONS, "start": (10.7, 20.3, math.pi / 4)})
    u = env.unwrapped
    u.prior_map = Terrain(np.zeros((11, 11)), np.zeros((11, 11), int), u.terrain.palette, 6.0)
    u.near_prior_map = Terrain(np.ones((31, 31)), np.zeros((31, 31), int), u.terrain.palette, 2.0)
    known = policy._terrain(u.pose)
    assert float(known.height(34.0, 44.0)) == pytest.approx(inside, abs=1e-12)
    if frame == "arena":  # 27 m off the node in x: halfway through the blend
        assert float(known.height(40.5, 20.0)) == pytest.approx(0.0, abs=1e-12)
        assert float(known.height(37.0, 20.0)) == pytest.approx(0.5, abs=1e-12)
    env.close()


def _episode_plans(policy, env, steps):
    """Plans made over the first ``steps`` steps of the episode from OPTIONS (none ends)."""
    obs, _ = env.reset(seed=0, options=OPTIONS)
    for k in range(steps):
        action, _ = policy.predict(obs, episode_start=np.array([k == 0]))
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)
    return policy.plans


def test_a_plan_searched_without_the_cruise_cap_is_followed_a_move_at_a_time():
    """Where its own search finds nothing (here a margin of 0.99 that no move keeps), the policy
    follows a fallback's plan: one searched without the cruise cap it searches again every
    step (5 plans in 5 steps), a capped one it keeps while it stays safe (fewer)."""
    env = TrackedTerrainEnv(
        terrain=wall_terrain(), edge_margin_m=2.0, map_radius_m=60.0, map_resolution_m=6.0
    )
    uncapped = MatchedPlannerPolicy(
        env, margin=0.99, fallbacks=({"margin": 0.1, "cruise_max_m_s": math.inf},)
    )
    capped = MatchedPlannerPolicy(env, margin=0.99, fallbacks=({"margin": 0.1},))
    assert _episode_plans(uncapped, env, 5) == 5
    assert _episode_plans(capped, env, 5) < 5
    assert capped._maker is capped._fallbacks[0]
    env.close()


def test_along_a_capped_fallback_s_plan_it_tries_the_greedy_searches_before_it_first():
    """Following the plan of a fallback (margin 0.1, weight 2), the policy first searches again
    with the greedy capped fallback before it (weight 10) and, when that reaches the goal,
    follows its plan from the first move; it does not search again with the searches after
    its own or with weight 2."""
    env = TrackedTerrainEnv(
        terrain=wall_terrain(), edge_margin_m=2.0, map_radius_m=60.0, map_resolution_m=6.0
    )
    policy = MatchedPlannerPolicy(env, fallbacks=({"weight": 10.0}, {"margin": 0.1}))
    env.reset(seed=0, options=OPTIONS)
    u = env.unwrapped
    pose, goal = u.pose, tuple(u.goal)
    terrain = policy._terrain(pose)
    greedy, own = policy._fallbacks
    policy._plan = own.plan(terrain, pose, float(u.speed_m_s), goal)
    policy._maker, policy._k, plans = own, 2, policy.plans
    policy._greedy_first(terrain, pose, goal)
    assert policy._maker is greedy and policy._k == 0 and policy._plan.reached
    assert policy.plans == plans + 1
    policy._maker, policy._k = greedy, 2  # the greedy one's own plan: nothing before it runs
    policy._greedy_first(terrain, pose, goal)
    assert policy._maker is greedy and policy._k == 2 and policy.plans == plans + 1
    env.close()
