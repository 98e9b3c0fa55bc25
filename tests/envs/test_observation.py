"""The observation: per-track verdict entries, the reset roll-in, soil entries, noise."""

import math

import numpy as np
import pytest
from envkit import I, act, forced, make

from tracked_env import solve_turn
from tracked_env.envs.observation import OBS_NAMES, SOIL_OBS_NAMES

# ------------------------------------------------------------------ observation


def test_observation_reports_the_segment_verdict_per_track():
    env = make()
    forced(env, goal=(-45.0, 0.0))
    obs, *_, info = env.step(act(env, 2.0, 1 / 10.0))  # left turn: outer = right track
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
        assert (
            obs[I["thrust_fraction_left"]]
            == obs[I["thrust_fraction_right"]]
            == pytest.approx(min(frac, 2.0), rel=1e-5)
        )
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
    c, phi, k, mu_r = obs[len(OBS_NAMES) :]
    assert c == pytest.approx(math.log10(1 + soil.cohesion_pa / 1000) / 3.1, rel=1e-6)
    assert phi == pytest.approx(soil.friction_angle_deg / 90, rel=1e-6)
    assert k == pytest.approx(soil.shear_deformation_modulus_m / 0.05, rel=1e-6)
    assert mu_r == pytest.approx(0.0765, abs=5e-4)  # docs/model.md §2: Kar on Kar's sand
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
