"""Tests of TrackedSoftSoil-v0: kinematics, verdict plumbing, reward/cost, Gymnasium and SB3
conventions, determinism, pickling, vectorisation, rendering and the baselines."""

import math
import pickle
import subprocess
import sys
import warnings

import matplotlib


import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import tracked_env  # noqa: E402,F401
from tracked_env import load_soil, load_vehicle, solve_turn  # noqa: E402
from tracked_env.baselines import make_policy  # noqa: E402
from tracked_env.config import ConfigError  # noqa: E402
from tracked_env.envs.soft_soil import (  # noqa: E402
    DEFAULT_MAX_STEPS,
    FAILURE_REASONS,
    OBS_NAMES,
    SOIL_OBS_NAMES,
    TrackedSoftSoilEnv,
)

ENV_ID = "TrackedSoftSoil-v0"
I = {name: k for k, name in enumerate(OBS_NAMES)}
# a soft state of Kar's sand: tight turns immobilise the vehicle (mu_r about 0.37)
SOFT = load_soil("kar-dry-sand").replace(name="soft-sand", cone_index_pa=80e3)


def make(**kw):
    return TrackedSoftSoilEnv(**kw)


def forced(env, soil="kar-dry-sand", goal=(45.0, 0.0), seed=0):
    return env.reset(seed=seed, options={"soil": soil, "goal": goal})


def act(env, speed, kappa):
    return env.manoeuvre_to_action(speed, kappa)


# ------------------------------------------------------------------ kinematics

def test_straight_segment_advances_v_dt_along_the_heading():
    env = make()
    forced(env, goal=(0.0, 45.0))  # goal to the left, so the step does not reach it
    obs, reward, term, trunc, info = env.step(act(env, 4.5, 0.0))
    assert env.pose == pytest.approx((4.5, 0.0, 0.0), abs=1e-12)
    assert info["verdict"]["traversable"] and info["verdict"]["mu_t"] == 0.0
    assert not term and not trunc


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_turn_is_a_rigid_rotation_about_the_shifted_turn_centre(sign):
    env = make()
    forced(env, goal=(-45.0, 0.0))
    env.step(act(env, 2.0, sign / 10.0))
    speed, kappa = env.last_manoeuvre  # as executed (the action is float32)
    radius = 1 / abs(kappa)
    assert (speed, radius) == pytest.approx((2.0, 10.0), rel=1e-6)
    v = solve_turn(env.vehicle, env.soil, speed, radius, turn="left" if sign > 0 else "right")
    s0 = v.turn_centre_shift_m
    assert 0.0 < s0 < radius
    # O lies s0 ahead of the start CG and R'' to the inside; the CG stays at R from it
    r2 = math.sqrt(radius ** 2 - s0 ** 2)
    ox, oy = s0, sign * r2
    x, y, psi = env.pose
    assert math.hypot(x - ox, y - oy) == pytest.approx(radius, rel=1e-12)
    omega_dt = speed / radius * env.dt_s
    assert psi == pytest.approx(sign * omega_dt, rel=1e-12)
    # the CG's velocity is rotated from the heading towards the outside by beta = asin(s0/R):
    # the chord of the arc points at heading psi/2 - sign*beta
    chord = math.atan2(y, x)
    beta = math.asin(s0 / radius)
    assert chord == pytest.approx(sign * (omega_dt / 2 - beta), abs=1e-9)


def test_left_and_right_turns_are_mirror_images():
    a, b = make(), make()
    forced(a, goal=(-45.0, 0.0))
    forced(b, goal=(-45.0, 0.0))
    for k in range(4):
        oa = a.step(act(a, 3.0, 1 / 8))[0]
        ob = b.step(act(b, 3.0, -1 / 8))[0]
    xa, ya, pa = a.pose
    xb, yb, pb = b.pose
    assert (xa, ya, pa) == pytest.approx((xb, -yb, -pb), abs=1e-9)
    # left/right track entries swap, bearing sine flips
    assert oa[I["thrust_fraction_left"]] == pytest.approx(ob[I["thrust_fraction_right"]], abs=1e-6)
    assert oa[I["slip_left"]] == pytest.approx(ob[I["slip_right"]], abs=1e-6)
    assert oa[I["goal_bearing_sin"]] == pytest.approx(-ob[I["goal_bearing_sin"]], abs=1e-6)


# ------------------------------------------------------------------ observation

def test_observation_reports_the_segment_verdict_per_track():
    env = make()
    forced(env, goal=(-45.0, 0.0))
    obs, *_ , info = env.step(act(env, 2.0, 1 / 10.0))  # left turn: outer = right track
    speed, kappa = env.last_manoeuvre
    radius = 1 / kappa
    v = info["verdict"]
    assert v == solve_turn(env.vehicle, env.soil, speed, radius, turn="left").to_dict()
    f32 = dict(rel=1e-5, abs=1e-6)
    assert obs[I["thrust_fraction_right"]] == pytest.approx(v["thrust_outer_n"] / v["fmax_outer_n"], **f32)
    assert obs[I["thrust_fraction_left"]] == pytest.approx(v["thrust_inner_n"] / v["fmax_inner_n"], **f32)
    assert obs[I["thrust_fraction_left"]] < 0 < obs[I["thrust_fraction_right"]]  # inner brakes
    assert obs[I["slip_right"]] == pytest.approx(v["slip_outer"], **f32)
    assert obs[I["slip_left"]] == pytest.approx(v["slip_inner"], **f32)
    assert obs[I["mu_t"]] == pytest.approx(v["mu_t"], **f32)
    assert obs[I["margin"]] == pytest.approx(v["margin"], **f32)
    assert obs[I["speed"]] == pytest.approx(speed / env.speed_max_m_s, **f32)
    assert obs[I["curvature"]] == pytest.approx(env.radius_min_m / radius, **f32)
    assert obs[I["time_left"]] == pytest.approx(1 - 1 / env.max_steps, **f32)
    x, y, psi = env.pose
    d = math.hypot(-45.0 - x, -y)
    assert obs[I["goal_distance"]] == pytest.approx(d / env.goal_distance_m[1], **f32)
    bearing = math.atan2(-y, -45.0 - x) - psi
    assert obs[I["goal_bearing_sin"]] == pytest.approx(math.sin(bearing), abs=1e-6)
    assert obs[I["goal_bearing_cos"]] == pytest.approx(math.cos(bearing), abs=1e-6)


def test_reset_observation_and_goal_distribution():
    env = make()
    dists, bearings = [], []
    for seed in range(200):
        obs, info = env.reset(seed=seed)
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
        assert obs[I["time_left"]] == 1.0
        # the vehicle starts rolling straight at V_min: the observation carries that run
        roll_in = solve_turn(env.vehicle, env.soil, env.speed_min_m_s, math.inf)
        assert obs[I["speed"]] == pytest.approx(env.speed_min_m_s / env.speed_max_m_s, rel=1e-6)
        assert obs[I["curvature"]] == 0.0 and obs[I["mu_t"]] == 0.0
        frac = roll_in.thrust_outer_n / roll_in.fmax_outer_n
        assert obs[I["thrust_fraction_left"]] == obs[I["thrust_fraction_right"]] == pytest.approx(
            min(frac, 2.0), rel=1e-5)
        if roll_in.traversable:
            assert obs[I["slip_left"]] == pytest.approx(roll_in.slip_outer, rel=1e-5)
            assert obs[I["margin"]] == pytest.approx(roll_in.margin, rel=1e-5)
        else:
            assert obs[I["margin"]] == -1.0
        dists.append(math.hypot(*env.goal))
        bearings.append(math.atan2(env.goal[1], env.goal[0]))
    lo, hi = env.goal_distance_m
    assert lo <= min(dists) and max(dists) <= hi
    assert min(bearings) < -2.5 and max(bearings) > 2.5  # goals behind the vehicle too


def test_observe_soil_appends_normalised_soil_parameters():
    env = make(observe_soil=True)
    assert env.observation_space.shape == (len(OBS_NAMES) + len(SOIL_OBS_NAMES),)
    obs, _ = forced(env)
    soil = env.soil
    c, phi, k, mu_r = obs[len(OBS_NAMES):]
    assert c == pytest.approx(math.log10(1 + soil.cohesion_pa / 1000) / 3.1, rel=1e-6)
    assert phi == pytest.approx(soil.friction_angle_deg / 90, rel=1e-6)
    assert k == pytest.approx(soil.shear_deformation_modulus_m / 0.05, rel=1e-6)
    assert mu_r == pytest.approx(0.0765, abs=5e-4)  # MODEL.md: Kar on Kar's sand
    assert make().observation_space.shape == (len(OBS_NAMES),)


def test_measurement_noise_is_seeded():
    clean, noisy, again = make(), make(noise_std=0.05), make(noise_std=0.05)
    outs = []
    for env in (clean, noisy, again):
        o0 = forced(env, seed=3)[0]
        outs.append(np.concatenate([o0, env.step(act(env, 2.0, 0.1))[0]]))
    assert np.array_equal(outs[1], outs[2])
    diff = np.abs(outs[1] - outs[0])
    assert 0 < diff.max() < 0.5
    # commanded speed, curvature and time left carry no noise
    for name in ("speed", "curvature", "time_left"):
        assert diff[len(OBS_NAMES) + I[name]] == 0.0


# ------------------------------------------------------------------ episode ends, reward, cost

def test_immobilisation_terminates_with_its_penalty_and_cost():
    env = make()
    forced(env, soil=SOFT, goal=(-45.0, 0.0))
    obs, reward, term, trunc, info = env.step(act(env, 1.0, 1 / 3.0))
    assert info["failure"] == "immobilised" and term and not trunc
    assert not info["is_success"] and info["cost"] == 1.0
    assert info["reward_terms"]["failure"] == -env.failure_penalty
    assert info["reward_terms"]["progress"] == 0.0
    assert env.pose == (0.0, 0.0, 0.0)
    assert obs[I["margin"]] == -1.0
    # the driving (outer, right) track is beyond F(1): full slip is reported
    assert obs[I["slip_right"]] == 1.0 and obs[I["thrust_fraction_right"]] > 0.99


def test_non_terminal_failure_is_penalised_and_leaves_the_pose():
    env = make(terminal_failures=["rollover", "lateral_skid", "inner_track_skid"])
    forced(env, soil=SOFT, goal=(-45.0, 0.0))
    _, reward, term, trunc, info = env.step(act(env, 1.0, 1 / 3.0))
    assert info["failure"] == "immobilised" and not term and not trunc
    assert reward == pytest.approx(-env.failure_penalty - env.time_penalty_per_s * env.dt_s)
    assert env.pose == (0.0, 0.0, 0.0)
    # a traversable step then moves on
    env.step(act(env, 2.0, 0.0))
    assert env.pose[0] == pytest.approx(2.0)


def test_lateral_skid_from_a_fast_tight_turn():
    env = make()
    forced(env, goal=(-45.0, 0.0))
    *_, term, trunc, info = env.step(act(env, 4.5, 1 / 3.0))
    assert info["failure"] == "lateral_skid" and term
    assert info["energy_j"] == 0.0  # no thrust or sprocket speed for a skid


def test_success_when_the_segment_passes_within_the_goal_radius():
    env = make(goal_radius_m=1.0)
    forced(env, goal=(30.0, 0.5))
    total, steps = 0.0, 0
    while True:
        _, reward, term, trunc, info = env.step(act(env, 4.5, 0.0))
        total += info["reward_terms"]["progress"]
        steps += 1
        if term or trunc:
            break
    # at 4.5 m per segment the CG passes (30, 0) during the 7th segment (27 -> 31.5 m)
    assert steps == 7 and info["is_success"] and term and not trunc
    assert info["reward_terms"]["success"] == env.success_bonus
    d_end = math.hypot(31.5 - 30.0, 0.5)
    assert total == pytest.approx(env.progress_weight_per_m * (math.hypot(30, 0.5) - d_end))


def test_success_on_an_arc():
    env = make(goal_radius_m=1.0)
    forced(env, goal=(0.0, 20.0))
    # a left circle of R = 10 about O = (s0, R'') passes (0, 20) after about half a turn
    for _ in range(20):
        *_, term, trunc, info = env.step(act(env, 2.0, 0.1))
        if term or trunc:
            break
    assert info["is_success"]


def test_truncation_by_time_limit_and_by_the_arena():
    env = make(max_steps=5)
    forced(env, goal=(0.0, 45.0))
    for k in range(5):
        obs, _, term, trunc, _ = env.step(act(env, 0.5, 0.0))
    assert trunc and not term and obs[I["time_left"]] == 0.0
    env = make(arena_half_size_m=52.0, goal_distance_m=[20.0, 50.0])
    forced(env, goal=(0.0, 45.0))
    for k in range(20):
        _, _, term, trunc, _ = env.step(act(env, 4.5, 0.0))
        if trunc:
            break
    assert trunc and not term and env.pose[0] > 52.0 and k == 11


def test_reward_terms_sum_and_cost_over_random_episodes():
    env = make()
    rng = np.random.default_rng(0)
    seen_cost = set()
    for seed in range(30):
        env.reset(seed=seed)
        done = False
        while not done:
            _, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
            terms = info["reward_terms"]
            assert set(terms) == {"progress", "time", "success", "failure"}
            assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
            v = info["verdict"]
            expected = 1.0 if not v["traversable"] else float(
                max(v["utilisation_outer"], v["utilisation_inner"]) > env.cost_threshold)
            assert info["cost"] == expected
            seen_cost.add(info["cost"])
            assert info["soil"] == env.soil_name
            assert info["failure"] == v["reason"]
            done = term or trunc
    assert seen_cost == {0.0, 1.0}


def test_energy_is_track_power_times_dt():
    env = make(dt_s=0.5)
    forced(env, goal=(-45.0, 0.0))
    *_, info = env.step(act(env, 2.0, 0.1))
    v = info["verdict"]
    r = env.vehicle.sprocket_radius_m
    expected = 0.5 * (abs(v["thrust_outer_n"] * r * v["sprocket_speed_outer_rad_s"])
                      + abs(v["thrust_inner_n"] * r * v["sprocket_speed_inner_rad_s"]))
    assert info["energy_j"] == pytest.approx(expected, rel=1e-12) and expected > 0


# ------------------------------------------------------------------ soils

def test_default_soil_distribution_mixes_catalogue_and_perturbed_soils():
    env = make()
    names, cohesions = set(), {}
    for seed in range(300):
        env.reset(seed=seed)
        names.add(env.soil_name)
        cohesions.setdefault(env.soil_name, set()).add(env.soil.cohesion_pa)
    assert {"dry-sand", "kar-dry-sand-soft", "ehlert-sandy-loam-soft", "snow-us"} <= names
    base = load_soil("dry-sand").cohesion_pa
    drawn = cohesions["dry-sand"]
    assert len(drawn) > 5 and all(0.8 * base <= c <= 1.2 * base for c in drawn)


def test_user_soils_ranges_and_forced_soil(tmp_path):
    path = tmp_path / "my-soil.yaml"
    path.write_text("cohesion_pa: 2000\nfriction_angle_deg: 30\n"
                    "shear_deformation_modulus_m: 0.02\ncone_index_pa: 500000\n")
    env = make(soils=["dry-sand", str(path)], soil_perturbation=0.0)
    names = {env.reset(seed=s)[1]["soil"] for s in range(40)}
    assert names == {"dry-sand", "my-soil"}
    env = make(soils=[{"soil": "kar-dry-sand", "name": "wet", "ranges": {"cone_index_pa": [1e5, 2e5]}}],
               soil_perturbation=0.0)
    ci = [env.reset(seed=s)[0] is not None and env.soil.cone_index_pa for s in range(40)]
    assert all(1e5 <= c <= 2e5 for c in ci) and max(ci) - min(ci) > 5e4
    assert env.soil_name == "wet" and env.soil.cohesion_pa == load_soil("kar-dry-sand").cohesion_pa
    env.reset(seed=0, options={"soil": "snow-us"})
    assert env.soil == load_soil("snow-us")


def test_make_with_user_soils_and_vehicle():
    env = gym.make(ENV_ID, soils=["dry-sand", "sandy-loam-15"], vehicle="kar")
    obs, info = env.reset(seed=0)
    assert info["soil"] in ("dry-sand", "sandy-loam-15")
    assert env.unwrapped.vehicle == load_vehicle("kar")
    env.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"speed_max": 3.0}, "unknown key.*speed_max"),
    ({"dt_s": 0.0}, r"dt_s \[s\] must be in \(0, 3600\]"),
    ({"speed_min_m_s": 3.0, "speed_max_m_s": 2.0}, "speed_max_m_s"),
    ({"radius_min_m": -1.0}, r"radius_min_m \[m\]"),
    ({"goal_distance_m": [30.0, 10.0]}, "goal_distance_m"),
    ({"goal_radius_m": 25.0}, "goal_radius_m"),
    ({"arena_half_size_m": 40.0}, "arena_half_size_m"),
    ({"max_steps": 0}, "max_steps"),
    ({"noise_std": float("nan")}, "noise_std"),
    ({"cost_threshold": 1.5}, "cost_threshold"),
    ({"terminal_failures": ["immobilized"]}, "immobilized"),
    ({"soils": []}, "soils"),
    ({"soils": ["no-such-soil"]}, "no-such-soil"),
    ({"soils": [{"soil": "dry-sand", "ranges": {"cohesion": [0, 1]}}]}, "cohesion"),
    ({"soils": [{"soil": "dry-sand", "ranges": {"cone_index_pa": [1e5, 2e5]}}]}, "cone_index_pa"),
    ({"soils": [{"soil": "dry-sand", "ranges": {"cohesion_pa": [-5.0, 1.0]}}]}, "cohesion_pa"),
    ({"soil_perturbation": 1.0}, "soil_perturbation"),
    ({"observe_soil": "yes"}, "observe_soil"),
    ({"render_mode": "ascii"}, "render_mode"),
])
def test_configuration_errors_name_the_key(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        make(**kwargs)


def test_reset_option_errors():
    env = make()
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"soils": "dry-sand"})
    with pytest.raises(ValueError, match="arena"):
        env.reset(options={"goal": (1e4, 0.0)})


# ------------------------------------------------------------------ actions, NaN safety

def test_action_mapping_round_trip_and_clipping():
    env = make()
    assert env.action_to_manoeuvre([-1, 0]) == (env.speed_min_m_s, 0.0)
    assert env.action_to_manoeuvre([1, 1]) == pytest.approx((env.speed_max_m_s, 1 / env.radius_min_m))
    assert env.action_to_manoeuvre([7, -np.inf]) == pytest.approx((env.speed_max_m_s, -1 / env.radius_min_m))
    for speed, kappa in [(0.5, 0.0), (2.3, -0.1), (4.5, 1 / 3.0), (1.7, 0.05)]:
        a = env.manoeuvre_to_action(speed, kappa)
        assert a.dtype == np.float32 and a.shape == (2,)
        assert env.action_to_manoeuvre(a) == pytest.approx((speed, kappa), rel=1e-6, abs=1e-7)
    with pytest.raises(ValueError, match="finite"):
        env.action_to_manoeuvre([np.nan, 0.0])


def test_no_nan_under_random_extreme_and_boundary_actions():
    env = make(observe_soil=True, noise_std=0.05)
    rng = np.random.default_rng(1)
    specials = [(-1, -1), (-1, 1), (1, -1), (1, 1), (0, 0), (-1, 0), (1, 0), (0, 1e-9),
                (0, -1e-9), (1e9, -1e9), (np.inf, -np.inf), (-np.inf, np.inf), (1, 1e-30)]
    count = 0
    for seed in range(200):
        obs, _ = env.reset(seed=seed)
        assert np.all(np.isfinite(obs))
        for k in range(40):
            if k % 3 == 0:
                a = np.array(specials[(seed + k) % len(specials)], np.float32)
            elif k % 3 == 1:
                a = rng.uniform(-1, 1, 2).astype(np.float32)
            else:
                a = rng.choice([-1.0, -0.999, 0.0, 0.999, 1.0], 2).astype(np.float32)
            obs, reward, term, trunc, info = env.step(a)
            count += 1
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            assert math.isfinite(reward) and math.isfinite(info["energy_j"])
            assert all(math.isfinite(v) for v in info["reward_terms"].values())
            assert all(v is None or isinstance(v, (bool, str)) or math.isfinite(v)
                       for v in info["verdict"].values())
            if term or trunc:
                break
    assert count > 700


# ------------------------------------------------------------------ Gymnasium / SB3 conventions

def test_registration_is_idempotent_and_matches_the_default_time_limit():
    import importlib
    importlib.reload(tracked_env)
    importlib.reload(tracked_env)
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "tracked_env.envs.soft_soil:TrackedSoftSoilEnv"
    assert spec.max_episode_steps == DEFAULT_MAX_STEPS
    assert sum(1 for k in gym.registry if k == ENV_ID) == 1


def test_make_with_module_prefix_in_a_fresh_interpreter():
    code = ("import sys, gymnasium as gym\n"
            "assert 'tracked_env' not in sys.modules\n"
            "env = gym.make('tracked_env:TrackedSoftSoil-v0')\n"
            "obs, info = env.reset(seed=0)\n"
            "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
            "print(type(env.unwrapped).__name__, obs.shape, env.spec.max_episode_steps)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["TrackedSoftSoilEnv", f"({len(OBS_NAMES)},)", str(DEFAULT_MAX_STEPS)]


@pytest.mark.parametrize("kwargs", [{}, {"observe_soil": True, "noise_std": 0.1},
                                    {"render_mode": "rgb_array"}])
def test_gymnasium_env_checker_passes_without_warnings(kwargs):
    from gymnasium.utils.env_checker import check_env
    env = gym.make(ENV_ID, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)
    env.close()


def test_sb3_env_checker_passes_without_warnings():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(TrackedSoftSoilEnv(), warn=True)


def _rollout(env, seed, actions):
    out = [env.reset(seed=seed)[0]]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info["cost"], info["failure"], info["energy_j"], env.pose))
        if term or trunc:
            out.append(env.reset()[0])
    return out


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y)
        else:
            assert np.array_equal(x[0], y[0]) and x[1:] == y[1:]


def test_same_seed_same_actions_same_trajectory():
    actions = np.random.default_rng(5).uniform(-0.6, 0.6, (150, 2)).astype(np.float32)
    a = _rollout(make(noise_std=0.02), 11, actions)
    b = _rollout(make(noise_std=0.02), 11, actions)
    c = _rollout(make(noise_std=0.02), 12, actions)
    _same(a, b)
    assert not np.array_equal(a[0], c[0])


def test_env_pickles_and_continues_identically():
    env = make(render_mode="rgb_array")
    env.reset(seed=4)
    env.step(act(env, 2.0, 0.05))
    env.render()  # a live figure must not stop pickling
    clone = pickle.loads(pickle.dumps(env))
    actions = np.random.default_rng(2).uniform(-0.5, 0.5, (10, 2)).astype(np.float32)
    for a in actions:
        r1, r2 = env.step(a), clone.step(a)
        assert np.array_equal(r1[0], r2[0]) and r1[1:4] == r2[1:4]
    assert clone.render().shape == env.render().shape
    env.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode):
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode=mode)
    obs, info = envs.reset(seed=[1, 2])
    assert obs.shape == (2, len(OBS_NAMES)) and obs.dtype == np.float32
    for _ in range(30):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
    assert "cost" in info and "is_success" in info
    envs.close()


def test_sb3_make_vec_env_with_subprocesses():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv
    # the module prefix makes each (forkserver) worker import tracked_env, which registers it
    venv = make_vec_env("tracked_env:" + ENV_ID, n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    obs = venv.reset()
    assert obs.shape == (2, len(OBS_NAMES))
    for _ in range(30):
        obs, rew, done, infos = venv.step(np.stack([venv.action_space.sample() for _ in range(2)]))
        assert np.all(np.isfinite(obs)) and all("cost" in i for i in infos)
    venv.close()


# ------------------------------------------------------------------ rendering

def test_rgb_array_frames_show_the_scene():
    env = make(render_mode="rgb_array")
    forced(env, goal=(-30.0, 10.0))
    blank = env.render()
    for _ in range(3):
        env.step(act(env, 2.0, 0.15))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.shape == blank.shape and not np.array_equal(frame, blank)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20  # drawn, not a flat image
    env.close()


def test_human_mode_renders_on_step():
    env = make(render_mode="human")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # Agg: "cannot show the figure"
        forced(env)
        assert env.step(act(env, 2.0, 0.0))[0] is not None
        assert env.render() is None
    env.close()


def test_record_video(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo
    env = RecordVideo(gym.make(ENV_ID, render_mode="rgb_array"), str(tmp_path / "videos"),
                      episode_trigger=lambda ep: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(5):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            break
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_rollout_command_writes_png_and_gif(tmp_path):
    from tracked_env.cli import main
    assert main(["rollout", "--policy", "oracle", "--seed", "3", "--out", str(tmp_path / "r.gif")]) == 0
    assert main(["rollout", "--policy", "naive", "--out", str(tmp_path / "r.png")]) == 0
    from PIL import Image
    gif = Image.open(tmp_path / "r.gif")
    assert gif.n_frames > 2
    assert Image.open(tmp_path / "r.png").size[0] > 100
    assert main(["rollout", "--out", str(tmp_path / "r.jpg")]) == 2


# ------------------------------------------------------------------ baselines

def _episode(env, policy, seed, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    while True:
        action, _ = policy.predict(obs)
        assert action.dtype == np.float32 and action.shape == (2,)
        obs, reward, term, trunc, info = env.step(action)
        if term or trunc:
            return info, env.unwrapped.steps


def test_oracle_reaches_the_goal_on_default_soils_and_notices_new_soils():
    env = gym.make(ENV_ID)
    oracle = make_policy("oracle", env)
    results = [_episode(env, oracle, seed) for seed in range(25)]
    assert all(info["is_success"] for info, _ in results)
    assert len({info["soil"] for info, _ in results}) > 5
    # the soft soil only allows wide turns; the oracle still makes it, without failing
    info, steps = _episode(env, oracle, 0, options={"soil": SOFT, "goal": (-30.0, 5.0)})
    assert info["is_success"]


def test_naive_policy_turns_at_full_speed_and_fails_where_the_oracle_succeeds():
    env = make()
    naive, oracle = make_policy("naive", env), make_policy("oracle", env)
    options = {"soil": SOFT, "goal": (-30.0, 5.0)}
    obs, _ = env.reset(seed=0, options=options)
    assert np.array_equal(naive.predict(obs)[0], np.array([1.0, 1.0], np.float32))  # goal left
    info, _ = _episode(env, naive, 0, options)
    assert info["failure"] in FAILURE_REASONS
    info, _ = _episode(env, oracle, 0, options)
    assert info["is_success"]
    obs, _ = env.reset(seed=0, options={"goal": (40.0, 1.0)})
    assert np.array_equal(naive.predict(obs)[0], np.array([1.0, 0.0], np.float32))  # ahead


def test_random_policy_is_seeded_and_uniform():
    env = make()
    a = np.array([make_policy("random", env, seed=7).predict(None)[0] for _ in range(1)])
    p1, p2 = make_policy("random", env, seed=7), make_policy("random", env, seed=7)
    s1 = np.array([p1.predict(None)[0] for _ in range(2000)])
    s2 = np.array([p2.predict(None)[0] for _ in range(2000)])
    assert np.array_equal(s1, s2) and np.array_equal(a[0], s1[0])
    assert s1.dtype == np.float32 and s1.min() >= -1 and s1.max() <= 1
    assert abs(s1.mean()) < 0.05 and s1.std() == pytest.approx(1 / math.sqrt(3), rel=0.05)
    with pytest.raises(ValueError, match="policy"):
        make_policy("clever", env)


@pytest.mark.slow
def test_calibrated_difficulty_over_300_episodes():
    from tracked_env.baselines import run_episodes
    rates = {name: run_episodes(name, 300, seed=0)["rates"] for name in ("random", "naive", "oracle")}
    assert rates["random"]["success"] < 0.10
    assert rates["naive"]["physical_failure"] >= 0.30
    assert rates["oracle"]["success"] >= 0.95
