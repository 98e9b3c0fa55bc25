"""TrackedTerrain-v0's step and observation: v0's step on flat uniform ground, the speed
ramp, a patch entered mid-segment, the map edge, waypoints, the observation's layout and
values (inclination, egocentric heights, soil perception), the episode tools."""

import math

import gymnasium
import numpy as np
import pytest
from terrainkit import SAND, SOFT, flat_terrain, make_terrain_env

from tracked_env.envs.episodes import OUTCOMES, run_episode, tally
from tracked_env.envs.observation import OBS_HIGH, OBS_LOW, OBS_NAMES, draw_noise, observe_into
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.envs.terrain_env import soil_strength
from tracked_env.terrain.drive import drive_segment

START = (0.0, 0.0, 0.0)
GOAL = (45.0, 0.0)


def forced(env, start=START, goal=GOAL, speed=0.5, **options):
    """Reset at a given start, goal and start speed [m/s] (V_min by default)."""
    return env.reset(seed=0, options={"start": start, "goal": goal, "speed": speed, **options})


@pytest.mark.parametrize("kappa", [0.0, 0.1, -0.25, 1 / 3.0])
def test_flat_uniform_ground_at_held_speed_is_v0(kappa):
    """On level Kar sand, at the speed it already has (V_min after reset), the terrain env's
    step is v0's: pose, reward terms, cost, energy, verdict and outcome."""
    v0 = TrackedSoftSoilEnv()
    v0.reset(seed=0, options={"soil": SAND, "goal": GOAL})
    env = make_terrain_env(terrain=flat_terrain())
    forced(env)
    action = v0.manoeuvre_to_action(v0.speed_min_m_s, kappa)
    _, r0, te0, tr0, i0 = v0.step(action)
    _, r1, te1, tr1, i1 = env.step(action)
    assert env.pose == pytest.approx(v0.pose, abs=1e-9)
    assert r1 == pytest.approx(r0, abs=1e-9) and (te1, tr1) == (te0, tr0)
    for key in ("cost", "failure", "outcome", "is_success", "verdict", "speed_m_s", "curvature_1_m"):
        assert i1[key] == i0[key], key
    assert i1["energy_j"] == pytest.approx(i0["energy_j"], rel=1e-12)
    assert i1["reward_terms"] == pytest.approx(i0["reward_terms"], abs=1e-9)
    assert i1["soil"] == "kar-dry-sand" and i1["grade_rad"] == 0.0 and i1["side_slope_rad"] == 0.0


def test_step_is_drive_segment_and_speed_ramps():
    """The step is drive_segment from the pose at the current speed; a_x = dV / dt_s on
    every sub-step; the next step ramps from the commanded speed."""
    terrain = flat_terrain()
    env = make_terrain_env(terrain=terrain)
    forced(env)
    plan = [(3.5, 0.05), (1.0, -0.1), (1.0, 0.0)]
    speed_before = env.speed_min_m_s
    for speed, kappa in plan:
        pose = env.pose
        _, _, term, trunc, info = env.step(env.manoeuvre_to_action(speed, kappa))
        v, k = info["speed_m_s"], info["curvature_1_m"]
        seg = drive_segment(
            env.vehicle,
            terrain,
            pose,
            speed_before,
            v,
            k,
            env.dt_s,
            straight_curvature=env.straight_curvature_1_m,
            goal=env.goal,
            mu_guess=math.nan,
        )  # the step warm-starts sub-steps as this does
        assert env.pose == seg.final_pose and info["substeps"] == len(seg.substeps)
        accel = (v - speed_before) / env.dt_s
        assert all(s.acceleration_m_s2 == accel for s in env.last_segment.substeps)
        assert info["acceleration_m_s2"] == accel
        assert not (term or trunc)
        speed_before = v
    assert env.speed_m_s == pytest.approx(1.0)


def test_accel_max_limits_the_ramp_as_soft_soil_v1():
    """With accel_max_m_s2 = 1.0 m/s^2 a full-speed command from V_min = 0.5 m/s is judged
    at a_x = 1.0 on every sub-step and ends the segment at V_min + 1.0 dt_s = 1.5 m/s:
    drive_segment's segment with that speed_to, bit for bit; then a full brake ramps down
    at -1.0 to 0.5 m/s, and a command within the limit is reached."""
    terrain = flat_terrain()
    env = make_terrain_env(terrain=terrain, accel_max_m_s2=1.0)
    forced(env)
    speed_before = env.speed_min_m_s
    for command, kappa, accel, speed_to in [
        (4.5, 0.05, 1.0, 1.5),
        (0.5, -0.1, -1.0, 0.5),
        (1.2, 0.0, 0.7, 1.2),
    ]:
        pose = env.pose
        _, _, term, trunc, info = env.step(env.manoeuvre_to_action(command, kappa))
        assert info["speed_m_s"] == pytest.approx(command) and not (term or trunc)
        assert info["acceleration_m_s2"] == pytest.approx(accel, abs=1e-6)  # float32 actions
        if abs(accel) == 1.0:  # limited: exactly the limit and V + a_x dt
            assert info["acceleration_m_s2"] == accel
            assert env.speed_m_s == speed_before + accel * env.dt_s
        assert all(s.acceleration_m_s2 == info["acceleration_m_s2"] for s in env.last_segment.substeps)
        assert env.speed_m_s == pytest.approx(speed_to, abs=1e-6)
        seg = drive_segment(
            env.vehicle,
            terrain,
            pose,
            speed_before,
            env.speed_m_s,
            info["curvature_1_m"],
            env.dt_s,
            straight_curvature=env.straight_curvature_1_m,
            goal=env.goal,
            mu_guess=math.nan,
        )
        assert env.pose == seg.final_pose and info["substeps"] == len(seg.substeps)
        assert env.last_segment.final_speed_m_s == seg.final_speed_m_s == env.speed_m_s
        assert [s.speed_m_s for s in env.last_segment.substeps] == [s.speed_m_s for s in seg.substeps]
        speed_before = env.speed_m_s
    # the sub-step count is the reached speed's: 1.5 m/s over 1 s at most 1 m per sub-step
    forced(env)
    env.step(env.manoeuvre_to_action(4.5, 0.0))
    assert len(env.last_segment.substeps) == 2


def test_accel_max_is_validated():
    """accel_max_m_s2 is v0's key: (0, inf] m/s^2, default inf."""
    from tracked_env.config import ConfigError

    assert make_terrain_env(terrain=flat_terrain()).accel_max_m_s2 == math.inf
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ConfigError, match=r"accel_max_m_s2 \[m/s\^2\]"):
            make_terrain_env(terrain=flat_terrain(), accel_max_m_s2=bad)


def test_cost_and_energy_are_the_substeps_max_and_time_weighted_sum():
    """info's cost is the largest sub-step cost (1 for a failing sub-step, else a track
    utilisation above the threshold) and its energy the sum of the sub-steps' track energy,
    each weighted by its share of dt_s: reckoned here from the sub-steps' verdicts."""
    from tracked_env.envs import vector_step as V

    env = make_terrain_env(terrain=flat_terrain(), dt_s=4.0, cost_threshold=0.3)
    forced(env)
    seen = set()
    for speed, kappa in [(2.0, 0.2), (3.0, -1 / 3.0), (1.0, 0.0), (4.5, 1 / 3.0)]:
        _, _, term, _, info = env.step(env.manoeuvre_to_action(speed, kappa))
        subs = env.last_segment.substeps
        costs = [
            1.0
            if not s.verdict.traversable
            else V.step_cost(True, s.verdict.utilisation_outer, s.verdict.utilisation_inner, 0.3)
            for s in subs
        ]
        nan = math.nan
        energy = sum(
            V.track_energy(
                *(
                    nan if v is None else v
                    for v in (
                        s.verdict.thrust_outer_n,
                        s.verdict.thrust_inner_n,
                        s.verdict.sprocket_speed_outer_rad_s,
                        s.verdict.sprocket_speed_inner_rad_s,
                    )
                ),
                env.vehicle.sprocket_radius_m,
                env.dt_s,
            )
            * (s.duration_s / env.dt_s)
            for s in subs
        )
        assert len(subs) > 1 and info["cost"] == max(costs)
        assert info["energy_j"] == pytest.approx(energy, rel=1e-14) and energy > 0.0
        seen.add(info["cost"])
        if term:
            break
    assert seen == {0.0, 1.0}  # a step under the threshold and one over it


def test_hard_acceleration_on_soft_soil_immobilises():
    """From V_min to V_max in one second on soft sand: the ramp's thrust immobilises the
    vehicle, which the same speed held (no ramp) does not."""
    env = make_terrain_env(terrain=flat_terrain(palette=(SOFT,)))
    forced(env)
    held = drive_segment(
        env.vehicle, env.terrain, START, 4.5, 4.5, 0.0, 1.0, straight_curvature=env.straight_curvature_1_m
    )
    assert not held.failed
    _, reward, term, _, info = env.step(env.manoeuvre_to_action(env.speed_max_m_s, 0.0))
    assert term and info["outcome"] == info["failure"] == "immobilised"
    assert info["acceleration_m_s2"] == pytest.approx(4.0)
    assert info["reward_terms"]["failure"] == -env.failure_penalty and info["cost"] == 1.0


def test_patch_entered_mid_segment_ends_the_episode_there():
    grid = np.zeros((201, 201), dtype=int)
    grid[:, 106:] = 1  # soft sand from x = 5.5 m
    env = make_terrain_env(terrain=flat_terrain(grid, palette=(SAND, SOFT)), dt_s=4.0)
    forced(env)
    env.step(env.manoeuvre_to_action(2.0, 0.0))  # reach 2 m/s on the firm sand
    x_before = env.pose[0]
    assert x_before < 5.5
    _, _, term, trunc, info = env.step(env.manoeuvre_to_action(2.0, 0.3))
    assert term and not trunc
    seg = env.last_segment
    assert seg.failed and info["failure"] == seg.reason == info["outcome"]
    assert seg.substeps[-1].soil_index == 1 and all(s.soil_index == 0 for s in seg.substeps[:-1])
    assert len(seg.substeps) > 1 and env.pose == seg.substeps[-1].pose
    assert info["soil"] == "soft-sand"  # the soil under the vehicle where it stopped


@pytest.mark.parametrize("arena_exit", ["truncate", "fail"])
def test_leaving_the_map_truncates_left_arena_or_ends_it_as_a_failure(arena_exit):
    """v0 ("truncate"): truncated, no penalty; v1 ("fail"): terminated with the failure
    penalty and a cost of 1, the rest of the step's reward as v0's, the same drive."""
    runs = {}
    for mode in ("truncate", arena_exit):
        env = make_terrain_env(
            terrain=flat_terrain(size=41, origin=(0.0, 0.0)),
            goal_distance_m=[10.0, 20.0],
            edge_margin_m=2.0,
            arena_exit=mode,
        )
        forced(env, start=(35.0, 20.0, 0.0), goal=(5.0, 20.0))
        for _ in range(10):
            _, reward, term, trunc, info = env.step(env.manoeuvre_to_action(4.5, 0.0))
            if term or trunc:
                break
        assert info["outcome"] == "left_arena" and info["left_map"] and env.terrain.inside(*env.pose[:2])
        runs[mode] = reward, term, trunc, info, env.pose
    reward, term, trunc, info, pose = runs[arena_exit]
    v0_reward, _, _, v0_info, v0_pose = runs["truncate"]
    assert pose == v0_pose
    if arena_exit == "truncate":
        assert trunc and not term and info["reward_terms"]["failure"] == 0.0
    else:
        assert term and not trunc and info["reward_terms"]["failure"] == -env.failure_penalty == -10.0
        assert info["cost"] == 1.0 and v0_info["cost"] == 0.0  # a straight run at 4.5 m/s on sand
        assert reward == pytest.approx(v0_reward - 10.0, abs=1e-12)


def test_v1_ends_an_episode_that_leaves_the_map_as_a_failure():
    assert gymnasium.make("TrackedTerrainEasy-v1").unwrapped.config.arena_exit == "fail"
    assert gymnasium.make("TrackedTerrain-v0").unwrapped.config.arena_exit == "truncate"


def test_waypoints_are_visited_in_order():
    env = make_terrain_env(terrain=flat_terrain(), goal_radius_m=2.0)
    forced(env, goal=(20.0, 0.0), waypoints=[(6.0, 0.0), (12.0, 0.0)])
    assert env.goal == (6.0, 0.0) and env.waypoints == ((12.0, 0.0), (20.0, 0.0))
    seen, success = [], False
    for _ in range(30):
        _, _, term, trunc, info = env.step(env.manoeuvre_to_action(1.0, 0.0))
        seen.append(env.goal)
        if term or trunc:
            success = info["is_success"]
            break
    assert success and info["outcome"] == "success" and info["waypoints_left"] == 0
    assert list(dict.fromkeys(seen)) == [(6.0, 0.0), (12.0, 0.0), (20.0, 0.0)]


def test_generated_episode_start_and_goal():
    env = make_terrain_env()
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        (sx, sy, _), (gx, gy) = env.start, env.goal
        d = math.hypot(gx - sx, gy - sy)
        assert env.goal_distance_m[0] <= d <= env.goal_distance_m[1]
        x_min, x_max, y_min, y_max = env.terrain.extent_m
        for px, py in ((sx, sy), (gx, gy)):
            assert x_min + 10 <= px <= x_max - 10 and y_min + 10 <= py <= y_max - 10
        assert env.last_verdict["traversable"]  # the roll-in at the start is carried
        assert info["soil"] == env.soil_name
    # the default draws one feature per episode, whose soil is in the palette
    names = {s.name for s in env.terrain.palette}
    assert "kar-dry-sand-soft" in names


def test_generated_episodes_pass_the_detour_check_deterministically():
    """The check (detour_check="planner", opt-in) redraws episodes without a safe route;
    the same seed gives the same accepted episode, draw count and start speed."""
    from tracked_env.baselines.planner import detour_exists, terrain_digest

    def draw(env, seed):
        env.reset(seed=seed)
        return (env.start, env.goal, env.speed_m_s, env.draws, terrain_digest(env.terrain))

    assert make_terrain_env().detour_check == "none"  # the default
    a, b = make_terrain_env(detour_check="planner"), make_terrain_env(detour_check="planner")
    episodes = [draw(a, seed) for seed in range(4)]
    assert episodes == [draw(b, seed) for seed in range(4)]
    assert max(e[3] for e in episodes) > 1  # some draws were refused
    draw(a, 3)
    assert detour_exists(a)
    v_min, v_max = a.start_speed_m_s
    assert (v_min, v_max) == (a.speed_min_m_s, a.speed_max_m_s)
    assert all(v_min <= e[2] <= v_max for e in episodes) and len({e[2] for e in episodes}) == 4


def test_start_speed_option_and_range():
    env = make_terrain_env(terrain=flat_terrain(), start_speed_m_s=[2.0, 2.0])
    env.reset(seed=0, options={"start": START, "goal": GOAL})
    assert env.speed_m_s == 2.0 and env.last_manoeuvre == (2.0, 0.0)
    forced(env, speed=3.0)
    assert env.speed_m_s == 3.0
    with pytest.raises(ValueError, match=r"reset option speed \[m/s\]"):
        forced(env, speed=9.0)


@pytest.mark.parametrize(
    "options, name",
    [
        ({"goal": (500, 5)}, r"goal \(500, 5\)"),
        ({"start": (500.0, 5.0, 0.0)}, r"start \(500, 5\)"),
        ({"start": (20.0, 20.0, 0.0), "goal": (500, 5)}, r"goal \(500, 5\)"),
        ({"goal": (60.0, 60.0), "waypoints": [(30.0, 30.0), (150.0, 60.0)]}, r"waypoints\[1\] \(150, 60\)"),
    ],
)
def test_a_start_goal_or_waypoint_off_the_map_is_named(options, name):
    """An option point off the map is named with its unit and the map's extent (not blamed
    on goal_distance_m, which the draw of the missing point could not fit), on a generated
    map (120 m: x, y in [0, 120] m) and on a fixed one."""
    with pytest.raises(
        ValueError,
        match=rf"reset option {name} \[m\] lies off the map: it must "
        r"be a point with x in \[0, 120\] m and y in \[0, 120\] m",
    ):
        make_terrain_env().reset(seed=0, options=options)
    fixed = make_terrain_env(terrain=flat_terrain())
    with pytest.raises(
        ValueError,
        match=rf"reset option {name} \[m\] lies off the map: .* x in "
        r"\[-100, 100\] m and y in \[-100, 100\] m",
    ):
        fixed.reset(seed=0, options={"start": START, "goal": GOAL, **options})


def test_episode_filter_redraws():
    env = make_terrain_env()
    env.reset(seed=3)
    first = env.goal
    calls = []
    env.episode_filter = lambda e: calls.append(e.goal) or len(calls) > 2
    env.reset(seed=3)
    assert len(calls) == 3 and calls[0] == first and env.goal == calls[-1] != first


# ------------------------------------------------------------------ observation


def test_observation_layout_and_inclination():
    """A plane rising 0.2 along +x, heading +x: grade atan 0.2, no side slope; the relative
    heights of the grid are 0.2 x forward offset / height_scale_m."""
    xs = np.arange(201) - 100.0
    env = make_terrain_env(
        terrain=flat_terrain(heights=np.tile(0.2 * xs, (201, 1))),
        perception_radius_m=4.0,
        perception_resolution_m=1.0,
        height_scale_m=5.0,
    )
    obs, _ = forced(env)
    assert env.grid_shape == (9, 9)
    assert obs.shape == env.observation_space.shape == (len(OBS_NAMES) + 2 + 2 * 81,)
    assert len(env.obs_names) == obs.shape[0] and env.obs_names[:12] == OBS_NAMES
    i = {name: k for k, name in enumerate(env.obs_names)}
    assert obs[i["grade"]] == pytest.approx(math.atan(0.2) / (math.pi / 2), rel=1e-6)
    assert obs[i["side_slope"]] == pytest.approx(0.0, abs=1e-7)
    heights = obs[i["height_0_0"] : i["height_0_0"] + 81].reshape(9, 9)
    forward = np.arange(-4, 5) * 1.0
    assert heights == pytest.approx(np.tile(0.2 * forward[:, None] / 5.0, (1, 9)), abs=1e-6)
    soil = obs[i["soil_0_0"] :].reshape(9, 9)
    assert np.all(soil == 1.0)  # class: (index 0 + 1) / palette size 1


def test_class_and_noisy_soil_perception():
    grid = np.zeros((201, 201), dtype=int)
    grid[:, 103:] = 1  # soft sand from x = 2.5 m
    terrain = flat_terrain(grid, palette=(SAND, SOFT))
    kw = dict(terrain=terrain, perception_radius_m=4.0, perception_resolution_m=1.0)
    env = make_terrain_env(**kw)
    obs, _ = forced(env)
    soil = obs[-81:].reshape(9, 9)
    forward = np.arange(-4, 5)
    expected = np.where(forward[:, None] >= 3, 1.0, 0.5) * np.ones((1, 9))
    assert soil == pytest.approx(expected)
    noisy = make_terrain_env(perception="noisy", perception_noise_std=0.0, **kw)
    obs, _ = forced(noisy)
    soil = obs[-81:].reshape(9, 9)
    strengths = [soil_strength(noisy.vehicle, s, noisy.speed_min_m_s) for s in (SAND, SOFT)]
    assert strengths[0] > strengths[1]
    assert soil == pytest.approx(
        np.where(forward[:, None] >= 3, *strengths[::-1]) * np.ones((1, 9)), rel=1e-6
    )
    # with noise: unbiased around the strength
    noisy = make_terrain_env(perception="noisy", perception_noise_std=0.05, **kw)
    obs, _ = forced(noisy)
    assert np.mean(obs[-81:].reshape(9, 9)[:4]) == pytest.approx(strengths[0], abs=0.02)
    none = make_terrain_env(perception="none", **kw)
    assert none.observation_space.shape[0] == len(OBS_NAMES) + 2 + 81


def test_off_map_cells_and_finite_bounds():
    env = make_terrain_env(
        terrain=flat_terrain(size=41, origin=(0.0, 0.0)),
        goal_distance_m=[10.0, 20.0],
        edge_margin_m=0.0,
        perception_radius_m=4.0,
        perception_resolution_m=1.0,
        perception="noisy",
        perception_noise_std=0.0,
    )
    obs, _ = forced(env, start=(0.0, 20.0, 0.0), goal=(15.0, 20.0))
    soil = obs[-81:].reshape(9, 9)
    assert np.all(soil[:4] == -1.0) and np.all(soil[4:] > 0)  # behind the vehicle: off the map
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))


def test_episode_tools_work_unchanged():
    from tracked_env.baselines.soft_soil import RandomPolicy

    env = make_terrain_env()
    episodes = [run_episode(env, RandomPolicy(env, seed=s), seed=s) for s in range(3)]
    result = tally(episodes)
    assert sum(result["counts"].values()) == 3 and set(result["counts"]) == set(OUTCOMES)
    assert all(ep.outcome in OUTCOMES for ep in episodes)


def test_default_features_lie_across_the_straight_line():
    """Every default episode has a feature across the start-goal line: somewhere along it
    the grade at the line's bearing reaches the feature's flank (20 deg or more) and
    the default feature is there (ridge: 40 deg; hollow and climb: soft sand on the line)."""
    env = make_terrain_env()
    for seed in range(8):
        env.reset(seed=seed)
        (sx, sy, _), (gx, gy) = env.start, env.goal
        bearing = math.atan2(gy - sy, gx - sx)
        t = np.linspace(0.0, 1.0, 400)
        xs, ys = sx + t * (gx - sx), sy + t * (gy - sy)
        grades, _ = env.terrain.inclination(xs, ys, np.full_like(xs, bearing))
        assert np.degrees(np.abs(grades)).max() >= 19.0, seed


def test_fixed_terrain_from_a_map_file(tmp_path):
    from tracked_env.terrain import save_terrain

    grid = np.zeros((201, 201), dtype=int)
    grid[:, 150:] = 1
    path = tmp_path / "map.npz"
    save_terrain(flat_terrain(grid, palette=(SAND, SOFT)), path)
    env = make_terrain_env(terrain=str(path))
    for seed in range(3):
        env.reset(seed=seed)
        assert env.terrain is env.config.terrain  # the same map every episode
        assert [s.name for s in env.terrain.palette] == ["kar-dry-sand", "soft-sand"]
    assert make_terrain_env(terrain=path).terrain.shape == (201, 201)  # a Path works too


def test_the_grid_channels_are_the_egocentric_grid():
    """The observation's grid (written in place each step) is ``Terrain.egocentric_grid``'s
    view scaled and clipped, bit for bit, on generated maps, off-map cells included."""
    env = make_terrain_env(perception_radius_m=6.0, perception_resolution_m=1.5, edge_margin_m=2.0)
    env.action_space.seed(3)
    obs, _ = env.reset(seed=3)
    cells = env.grid_shape[0] * env.grid_shape[1]
    for _ in range(40):
        x, y, psi = env.pose
        view = env.terrain.egocentric_grid(x, y, psi, 6.0, 1.5)
        heights = np.clip(view.relative_height_m / env.height_scale_m, -2.0, 2.0)
        np.testing.assert_array_equal(obs[14 : 14 + cells], heights.ravel().astype(np.float32))
        soil = ((view.soil_index + 1) / len(env.terrain.palette)).ravel().astype(np.float32)
        np.testing.assert_array_equal(obs[14 + cells :], soil)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = env.reset()


@pytest.mark.parametrize("noise_std", [0.0, 0.05])
def test_the_observation_head_is_observe_into(noise_std):
    """The observation's first entries (written by one compiled call with the grid) are v0's
    ``observe_into`` of the env's state and the grade and side slope under the vehicle
    / (pi / 2), bit for bit, measurement noise (``self.np_random``, drawn first) included."""
    env = make_terrain_env(noise_std=noise_std)
    env.action_space.seed(5)
    obs, _ = env.reset(seed=5)
    for _ in range(60):
        rng_state = env.np_random.bit_generator.state
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        after = env.np_random.bit_generator.state
        env.np_random.bit_generator.state = rng_state  # the step's only draw: the noise
        head = np.empty(len(OBS_NAMES), np.float32)
        observe_into(
            *env.pose,
            *env.goal,
            *env.last_manoeuvre,
            np.array(env._track),
            1.0 - env.steps / env.max_steps,
            np.empty(0),
            env.goal_distance_m[1],
            env.speed_max_m_s,
            env.radius_min_m,
            draw_noise(env.np_random, noise_std),
            np.array(OBS_LOW),
            np.array(OBS_HIGH),
            head,
        )
        assert env.np_random.bit_generator.state == after
        np.testing.assert_array_equal(obs[: len(OBS_NAMES)], head)
        incline = np.array([env.contact.grade_rad, env.contact.side_slope_rad]) / (math.pi / 2)
        np.testing.assert_array_equal(obs[12:14], incline.astype(np.float32))
        if terminated or truncated:
            obs, _ = env.reset()


def test_the_contact_after_a_step_is_the_terrain_s_under_the_new_pose():
    """``env.contact`` after each step (height, grade, side slope, soil: what the compiled step
    found at the new pose) equals ``Terrain.under`` there, bit for bit, and the info's grade
    and side slope are its."""
    import gymnasium as gym

    env = gym.make("TrackedTerrainHard-v1")
    u = env.unwrapped
    env.reset(seed=3)
    env.action_space.seed(1)
    for _ in range(60):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        assert tuple(u.contact) == tuple(u.terrain.under(*u.pose))
        assert (info["grade_rad"], info["side_slope_rad"]) == u.contact[1:3]
        assert u.soil_name == u.contact.soil.name == info["soil"]
        if terminated or truncated:
            env.reset()
