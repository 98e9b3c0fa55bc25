"""The TrackedTerrain-v0 baselines: make_policy and the predict interface, the go/no-go cache
against the solver, and the planner on a ridge the straight line cannot cross."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tracked_env.baselines import TERRAIN_POLICIES, make_policy, policies_for
from tracked_env.baselines.gonogo_cache import LOW_MARGIN, GoNoGoCache
from tracked_env.baselines.planner import (
    CHECK_MOVES,
    FALLBACKS,
    LatticePlanner,
    Plan,
    PlannerPolicy,
    detour_exists,
    planner_finds_path,
)
from tracked_env.envs.episodes import run_episode
from tracked_env.envs.terrain_env import TrackedTerrainEnv
from tracked_env.physics.catalogue import load_soil, load_vehicle
from tracked_env.physics.solver import REASONS, solve_turn
from tracked_env.terrain import Terrain, prior_map

FLANK_DEG = 40.0
SIZE_M = 60


def ridge_terrain(gap: bool) -> Terrain:
    """A 60 m x 60 m map of Kar's dry sand, flat but for a ridge along x = 30 m with 40 deg
    flanks, 6 m high (Kar's vehicle climbs 25 deg there); with ``gap`` it ends at y = 40 m
    (falling to the ground over 4 m), leaving a way round at y > 44 m."""
    xs = np.arange(SIZE_M + 1.0)
    x, y = np.meshgrid(xs, xs)
    ridge = np.maximum(0.0, 6.0 - math.tan(math.radians(FLANK_DEG)) * np.abs(x - 30.0))
    if gap:
        ridge = ridge * np.clip((44.0 - y) / 4.0, 0.0, 1.0)
    return Terrain(ridge, np.zeros(x.shape, int), (load_soil("kar-dry-sand"),), 1.0)


START, GOAL = (10.0, 20.0, 0.0), (50.0, 20.0)
OPTIONS = {"start": START, "goal": GOAL, "speed": 0.5}


@pytest.fixture(scope="module")
def ridge_env():
    env = TrackedTerrainEnv(terrain=ridge_terrain(gap=True), edge_margin_m=2.0)
    yield env
    env.close()


def test_policy_names_for_both_envs():
    env = TrackedTerrainEnv()
    assert TERRAIN_POLICIES == ("random", "naive", "oracle", "planner", "planner_matched")
    assert policies_for(env) == TERRAIN_POLICIES[:4]  # v0 has no map view
    mapped = TrackedTerrainEnv(map_radius_m=108.0)  # one with a map view (v1's)
    assert policies_for(mapped) == TERRAIN_POLICIES
    mapped.close()
    with pytest.raises(ValueError, match="policy must be one of"):
        make_policy("greedy", env)


@pytest.mark.parametrize("name", TERRAIN_POLICIES)
def test_predict_interface_and_bounds(name, ridge_env):
    policy = make_policy(name, ridge_env, seed=1)
    obs, _ = ridge_env.reset(seed=0, options=OPTIONS)
    ridge_env.prior_map = prior_map(ridge_env.terrain, 6.0)  # planner_matched's map view
    for k in range(3):
        action, state = policy.predict(obs, state=None, episode_start=np.array([k == 0]), deterministic=True)
        assert state is None and action.dtype == np.float32 and action.shape == (2,)
        assert ridge_env.action_space.contains(action)
        obs, _, terminated, truncated, _ = ridge_env.step(action)
        if terminated or truncated:
            break


def test_planner_goes_round_the_ridge_and_naive_does_not(ridge_env):
    options = OPTIONS
    planner = make_policy("planner", ridge_env)
    episode = run_episode(ridge_env, planner, seed=0, options=options, record=True)
    assert episode.outcome == "success"
    ys = [step.pose[1] for step in episode.steps]
    assert max(ys) > 44.0  # round the end of the ridge
    path = ridge_env.planned_path
    assert path.ndim == 2 and path.shape[1] == 2 and np.isfinite(path).all()
    assert np.median(planner.decision_times_s) < 0.05
    naive = run_episode(ridge_env, make_policy("naive", ridge_env), seed=0, options=options)
    assert naive.outcome in REASONS


def test_planner_finds_path_only_with_a_gap(ridge_env):
    assert planner_finds_path(ridge_env, ridge_terrain(gap=True), START, GOAL)
    assert not planner_finds_path(ridge_env, ridge_terrain(gap=False), START, GOAL, max_expansions=1500)


def test_detour_check_on_a_fixed_terrain():
    """Across a ridge without a gap there is no safe route: a forced start and goal raise,
    a drawn goal is redrawn until it lies on the start's side (the check agrees with
    detour_exists); without the check the same reset is accepted."""
    closed = ridge_terrain(gap=False)
    env = TrackedTerrainEnv(
        terrain=closed, edge_margin_m=2.0, goal_distance_m=[10.0, 30.0], detour_check="planner"
    )
    with pytest.raises(ValueError, match="no safe route.*detour_check 'planner'"):
        env.reset(seed=0, options=OPTIONS)
    redrawn = 0
    for seed in range(6):
        env.reset(seed=seed, options={"start": START, "speed": 0.5})
        assert env.goal[0] < 30.0 and detour_exists(env)
        redrawn += env.draws > 1
    assert redrawn >= 1  # a goal beyond the ridge was drawn and refused
    unchecked = TrackedTerrainEnv(terrain=closed, edge_margin_m=2.0, detour_check="none")
    unchecked.reset(seed=0, options=OPTIONS)
    assert unchecked.goal == GOAL and unchecked.draws == 1


def test_detour_check_follows_the_waypoints():
    """The check plans leg by leg: a waypoint across the closed ridge has no safe route."""
    env = TrackedTerrainEnv(terrain=ridge_terrain(gap=False), edge_margin_m=2.0, detour_check="planner")
    env.reset(seed=0, options={**OPTIONS, "goal": (20.0, 50.0)})
    with pytest.raises(ValueError, match="no safe route"):
        env.reset(seed=0, options={**OPTIONS, "goal": (20.0, 50.0), "waypoints": [(50.0, 40.0)]})


def test_cache_agrees_with_solve_turn_at_bin_centres():
    vehicle, soil = load_vehicle("kar"), load_soil("ehlert-sandy-loam")
    grades = np.radians(np.arange(-30.0, 30.1, 6.0))
    cache = GoNoGoCache(
        vehicle,
        speeds=[0.5, 2.5, 4.5],
        curvatures=[0.0, 1 / 6, 1 / 3],
        accelerations=[-2.0, 0.0, 2.0],
        grades=grades,
        sides=grades,
    )
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(150):
        g, b = rng.choice(grades), rng.choice(grades)
        v, a = rng.choice([0.5, 2.5, 4.5]), rng.choice([-2.0, 0.0, 2.0])
        kappa = rng.choice([0.0, 1 / 6, -1 / 6, 1 / 3, -1 / 3])
        # a hair off the centre must not change the bin
        verdict = cache.judge(soil, 0, v + 1e-3, kappa, g + 1e-4, b - 1e-4, a)
        direct = solve_turn(
            vehicle,
            soil,
            v,
            math.inf if kappa == 0 else 1 / abs(kappa),
            turn="left" if kappa >= 0 else "right",
            grade=g,
            side_slope=b,
            acceleration=a,
        )
        assert verdict.traversable == direct.traversable and verdict.reason == direct.reason
        seen.add(direct.reason)
        if direct.traversable:
            assert verdict.margin == pytest.approx(direct.margin, abs=1e-9)
            assert verdict.turn_centre_shift_m == pytest.approx(direct.turn_centre_shift_m, abs=1e-9)
    assert None in seen and len(seen) >= 3  # the sample reaches several verdicts
    # the margin judge fails a traversable bin below its margin, and arrays agree with scalars
    code, margin, _ = cache.lookup(soil, 2.5, 0.0, 0.0, 0.0, 0.0)
    assert (
        code == 0 and not cache.judge_with_margin(margin + 0.01)(soil, 0, 2.5, 0.0, 0.0, 0.0, 0.0).traversable
    )
    assert cache.judge_with_margin(margin + 0.01)(soil, 0, 2.5, 0.0, 0.0, 0.0, 0.0).reason == LOW_MARGIN
    qs = rng.uniform(-0.5, 0.5, (4, 50))
    arr = cache.margins((soil,), np.zeros(50, int), 2.5, qs[0], qs[1], qs[2], qs[3])
    assert arr.tolist() == [cache.lookup(soil, 2.5, *q)[1] for q in qs.T]


def test_cache_tables_are_shared_by_soil_parameters():
    vehicle, soil = load_vehicle("kar"), load_soil("kar-dry-sand")
    axes = dict(speeds=[1.0, 2.0], curvatures=[0.0, 0.2], accelerations=[0.0], grades=[0.0], sides=[0.0])
    a, b = GoNoGoCache(vehicle, **axes), GoNoGoCache(vehicle, **axes)
    assert a.table(soil) is b.table(replace(soil, name="renamed"))
    assert a.table(soil) is not a.table(replace(soil, cohesion_pa=soil.cohesion_pa + 100.0))


def test_planner_rejects_bad_settings():
    vehicle = load_vehicle("kar")
    kw = dict(
        dt_s=1.0,
        speed_min_m_s=0.5,
        speed_max_m_s=4.5,
        curvature_max_1_m=1 / 3,
        straight_curvature_1_m=1e-4 / 3,
        goal_radius_m=3.0,
    )
    with pytest.raises(ValueError, match="n_speeds"):
        LatticePlanner(vehicle, n_speeds=1, **kw)
    with pytest.raises(ValueError, match="weight"):
        LatticePlanner(vehicle, weight=0.5, **kw)
    with pytest.raises(ValueError, match="horizon_m"):
        LatticePlanner(vehicle, horizon_m=0.0, **kw)


def test_a_horizon_plan_ends_at_its_frontier_and_the_policy_still_rounds_the_ridge(ridge_env):
    """With ``horizon_m`` the search ends at the first node it takes up that far from the
    start (its parent lies nearer); the policy plans afresh each step and, the route field
    showing the way round, still goes round the ridge's end."""
    terrain = ridge_terrain(gap=True)
    full = LatticePlanner.from_env(ridge_env).plan(terrain, START, 0.5, GOAL)
    assert full.reached and not full.frontier
    plan = LatticePlanner.from_env(ridge_env, horizon_m=8.0).plan(terrain, START, 0.5, GOAL)
    assert plan.frontier and not plan.reached and 1 <= len(plan.manoeuvres) < len(full.manoeuvres)
    distances = [math.hypot(x - START[0], y - START[1]) for x, y, _ in plan.poses]
    assert distances[-1] >= 8.0 and all(d < 8.0 for d in distances[:-1])
    policy = PlannerPolicy(ridge_env, horizon_m=15.0)
    episode = run_episode(ridge_env, policy, seed=0, options=OPTIONS, record=True)
    assert episode.outcome == "success"
    assert max(step.pose[1] for step in episode.steps) > 44.0
    assert policy.plans >= episode.length - policy.rescues  # a plan from every new pose


def test_bracketing_table_takes_the_worse_centre_around_a_query():
    vehicle, soil = load_vehicle("kar"), load_soil("clayey-soil-55")
    grades = np.radians(np.arange(-24.0, 24.1, 6.0))
    axes = dict(
        speeds=[0.5, 2.5, 4.5],
        curvatures=[0.0, 1 / 6, 1 / 3],
        accelerations=[-1.0, 0.0, 1.0],
        grades=grades,
        sides=grades,
    )
    nearest, bracket = GoNoGoCache(vehicle, **axes), GoNoGoCache(vehicle, **axes, bracket=True)
    assert nearest.table(soil) is not bracket.table(soil)
    rng = np.random.default_rng(1)
    verdicts = set()
    for _ in range(300):
        g, b = rng.uniform(-0.45, 0.45, 2)
        v, a, kappa = rng.uniform(0.3, 4.7), rng.choice([-1.0, 0.0, 1.0]), rng.choice([0.0, 1 / 6, -1 / 3])
        # the centres around (g, b, v) on each axis: below the first, the first two; above
        # the last, the last
        around = [
            list(centres[:2]) if x < centres[0] else [c for c in centres if abs(c - x) < step]
            for x, centres, step in (
                (g, grades, grades[1] - grades[0]),
                (b if kappa >= 0 else -b, grades, grades[1] - grades[0]),
                (v, (0.5, 2.5, 4.5), 2.0),
            )
        ]
        corners = [
            nearest.lookup(soil, vc, kappa, gc, bc if kappa >= 0 else -bc, a)
            for gc in around[0]
            for bc in around[1]
            for vc in around[2]
        ]
        code, margin, _ = bracket.lookup(soil, v, kappa, g, b, a)
        worst = min(m for _, m, _ in corners)
        assert margin == worst  # the worse centre's margin (-1: one of them fails)
        assert (code == 0) == all(c == 0 for c, _, _ in corners)
        if code:
            assert code == max(c for c, _, _ in corners)
        verdicts.add(code == 0)
        # arrays agree with scalars
        assert bracket.margins((soil,), 0, v, kappa, g, b, a) == margin
    assert verdicts == {True, False}


def test_planner_least_bad_avoids_a_dead_end():
    """Flat sand with a wall: a segment ending beyond x = WALL fails. From x = 10 m at full
    speed heading +x the move with the largest margin (straight on) ends where every move
    runs into the wall; least_bad takes one after which some move is safe."""
    wall = 16.8  # [m] the continuations of straight on stop at 16.91 m or more, a turn at 16.67 m
    terrain = Terrain(np.zeros((41, 41)), np.zeros((41, 41), int), (load_soil("kar-dry-sand"),), 1.0)
    env = TrackedTerrainEnv(terrain=terrain, edge_margin_m=2.0)
    planner = LatticePlanner.from_env(env)
    judge = planner.cache.judge  # flat ground: the tables are exact at grade 0
    real_drive = planner.drive

    def drive(terrain_, pose_, speed_, move, judge_, goal=None):
        seg = real_drive(terrain_, pose_, speed_, move, judge_, goal)
        return seg._replace(failed=True) if seg.final_pose[0] > wall else seg

    planner.drive = drive
    pose, speed = (10.0, 20.0, 0.0), 4.5
    moves = planner.moves(speed)
    assert sorted({m[0] for m in moves}) == [3.5, 4.5] and len(moves) == 2 * len(planner.curvatures)
    segs = {m: drive(terrain, pose, speed, m, judge) for m in moves}
    best = max(moves, key=lambda m: _margin(segs[m]))
    assert not segs[best].failed and not planner.escapes(terrain, segs[best], judge)  # a dead end
    choice = planner.least_bad(terrain, pose, speed, judge)
    assert choice != best and not segs[choice].failed
    assert planner.escapes(terrain, segs[choice], judge)
    assert _margin(segs[choice]) == max(
        _margin(segs[m]) for m in moves if not segs[m].failed and planner.escapes(terrain, segs[m], judge)
    )
    env.close()


def _margin(seg) -> float:
    return min(-1.0 if not s.verdict.traversable else s.verdict.margin for s in seg.substeps)


def flat_env(size=61):
    terrain = Terrain(np.zeros((size, size)), np.zeros((size, size), int), (load_soil("kar-dry-sand"),), 1.0)
    return TrackedTerrainEnv(terrain=terrain, edge_margin_m=2.0)


FLAT_OPTIONS = {"start": (10.0, 20.0, 0.0), "goal": (50.0, 50.0), "speed": 0.5}


def test_planner_policy_searches_the_fallbacks_when_a_plan_misses_the_goal():
    """On flat sand 20 expansions leave the route 50 m long unfinished (an 11-move plan), 100
    reach the goal: the first fallback that reaches it is followed, else the first plan."""
    env = flat_env()
    obs, _ = env.reset(seed=0, options=FLAT_OPTIONS)
    lengths = {}
    for name, fallbacks in {
        "none": (),
        "short": ({"max_expansions": 30},),
        "reaching": ({"max_expansions": 30}, {"max_expansions": 100}),
    }.items():
        policy = PlannerPolicy(env, max_expansions=20, fallbacks=fallbacks)
        policy.predict(obs, episode_start=np.array([True]))
        lengths[name] = (policy._plan.reached, len(policy._plan.manoeuvres))
    assert lengths["none"] == lengths["short"] == (False, 11)
    assert lengths["reaching"][0] and lengths["reaching"][1] > 11
    env.close()


def test_planner_policy_replans_when_the_last_moves_miss_the_goal_circle():
    """A plan marked as reaching the goal whose last moves (at most the checked two), driven
    by the solver, end far from it is checked as unsafe (a new plan is made); the same plan marked as not
    reaching the goal (a partial route) is followed."""
    env = flat_env()
    obs, _ = env.reset(seed=0, options=FLAT_OPTIONS)
    u = env.unwrapped
    for reached, plans in ((True, 1), (False, 0)):
        policy = PlannerPolicy(env)
        short = policy.planner.plan(u.terrain, tuple(u.pose), float(u.speed_m_s), (13.0, 20.0))
        assert short.reached and 1 <= len(short.manoeuvres) <= CHECK_MOVES  # a goal 3 m ahead
        policy._plan = Plan(
            short.manoeuvres, short.poses, short.speeds, short.path, reached, short.expansions, short.time_s
        )
        policy._episode, policy._k = (id(u.terrain), tuple(u.goal)), 0
        policy.predict(obs, episode_start=np.array([False]))
        assert policy.plans == plans
    env.close()


def test_planner_and_oracle_model_the_rate_limited_ramp():
    """With the env's accel_max_m_s2 = 0.5 m/s^2 (below the planner's 1 m/s^2 speed steps)
    the planner's moves ramp as the env's (``vector_step.speed_ramp``): every planned
    sub-step's |a_x| <= 0.5, the plan's speeds are where the limit lets the vehicle get, and
    the env driven with the plan's commands reaches them; the local oracle's candidates move
    at the reached speed (at most V_now + 0.5 dt_s)."""
    env = TrackedTerrainEnv(terrain=ridge_terrain(gap=True), edge_margin_m=2.0, accel_max_m_s2=0.5)
    env.reset(seed=0, options=OPTIONS)
    planner = LatticePlanner.from_env(env)
    assert planner.accel_max == 0.5
    plan = planner.plan(env.terrain, START, 0.5, GOAL)
    assert plan.reached and len(plan.manoeuvres) > 5
    speed = 0.5
    for (command, kappa), expected in zip(plan.manoeuvres, plan.speeds):
        seg = planner.drive(env.terrain, env.pose, env.speed_m_s, (command, kappa), planner.exact_judge)
        assert all(abs(s.acceleration_m_s2) <= 0.5 for s in seg.substeps)
        assert expected == pytest.approx(min(max(command, speed - 0.5), speed + 0.5), abs=1e-12)
        _, _, terminated, truncated, info = env.step(env.manoeuvre_to_action(command, kappa))
        assert abs(info["acceleration_m_s2"]) <= 0.5 and not truncated
        assert env.speed_m_s == pytest.approx(expected, abs=1e-6)
        speed = expected
        if terminated:
            break
    assert max(plan.speeds) > 2.0  # the plan still speeds up, 0.5 m/s per segment
    oracle = make_policy("oracle", env)
    env.reset(seed=0, options=OPTIONS)
    oracle.predict(None)
    assert oracle.c_moved.size and oracle.c_moved.max() == pytest.approx(1.0)
    unlimited = TrackedTerrainEnv(terrain=ridge_terrain(gap=True), edge_margin_m=2.0)
    unlimited.reset(seed=0, options=OPTIONS)
    free = make_policy("oracle", unlimited)
    free.predict(None)
    assert free.c_moved.max() > 2.0


@pytest.mark.parametrize(
    "env_id, task, before",
    [
        # the policy's own searches miss the goal; the full check's search (the last fallback) finds it
        ("TrackedTerrainHard-v1", 49, {"fallbacks": FALLBACKS[:2]}),
        # a refused move found only one segment ahead at speed; the 3-move check finds it in time
        ("TrackedTerrainMedium-v1", 242, {"check_moves": 2}),
    ],
)
def test_planner_solves_the_bank_tasks_its_earlier_settings_failed(env_id, task, before, monkeypatch):
    """Two test tasks of the v1 banks the planner policy failed before its third fallback and
    its 3-move solver check: it now reaches the goal, and with the earlier setting it fails."""
    import gymnasium as gym

    import tracked_env.baselines.planner as planner

    env = gym.make(env_id, split="test")
    assert run_episode(env, PlannerPolicy(env), seed=0, options={"task": task}).outcome == "success"
    if "check_moves" in before:
        monkeypatch.setattr(planner, "CHECK_MOVES", before["check_moves"])
        policy = PlannerPolicy(env)
    else:
        policy = PlannerPolicy(env, fallbacks=before["fallbacks"])
    assert run_episode(env, policy, seed=0, options={"task": task}).outcome != "success"
