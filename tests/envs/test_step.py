"""One env step: motion along the steady segment, verdict plumbing, reward terms, cost,
energy, termination, the action mapping, the info keys and NaN safety."""

import math

import numpy as np
import pytest
from envkit import SOFT, I, act, forced, make

from tracked_env import solve_turn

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
    r2 = math.sqrt(radius**2 - s0**2)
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
            expected = (
                1.0
                if not v["traversable"]
                else float(max(v["utilisation_outer"], v["utilisation_inner"]) > env.cost_threshold)
            )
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
    expected = 0.5 * (
        abs(v["thrust_outer_n"] * r * v["sprocket_speed_outer_rad_s"])
        + abs(v["thrust_inner_n"] * r * v["sprocket_speed_inner_rad_s"])
    )
    assert info["energy_j"] == pytest.approx(expected, rel=1e-12) and expected > 0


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
    specials = [
        (-1, -1),
        (-1, 1),
        (1, -1),
        (1, 1),
        (0, 0),
        (-1, 0),
        (1, 0),
        (0, 1e-9),
        (0, -1e-9),
        (1e9, -1e9),
        (np.inf, -np.inf),
        (-np.inf, np.inf),
        (1, 1e-30),
    ]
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
            assert all(
                v is None or isinstance(v, (bool, str)) or math.isfinite(v) for v in info["verdict"].values()
            )
            if term or trunc:
                break
    assert count > 700


# ------------------------------------------------------------------ info keys, public attributes


def test_info_reports_the_commanded_manoeuvre_after_clipping_and_the_outcome():
    env = make()
    forced(env, goal=(-45.0, 0.0))
    for action in ([7.0, -3.0], [-1.0, 0.25], [0.3, 1e-9]):
        *_, term, trunc, info = env.step(np.array(action, np.float32))
        speed, kappa = env.action_to_manoeuvre(np.array(action, np.float32))
        assert (info["speed_m_s"], info["curvature_1_m"]) == (speed, kappa) == env.last_manoeuvre
        if not (term or trunc):
            assert info["outcome"] is None
    assert info["speed_m_s"] >= env.speed_min_m_s
    env = make()
    forced(env, goal=(-45.0, 0.0))
    info = env.step(np.array([1.0, -1.0], np.float32))[-1]
    assert (info["speed_m_s"], info["curvature_1_m"]) == (env.speed_max_m_s, -env.curvature_max_1_m)
    assert info["outcome"] == info["failure"] == "lateral_skid"


def test_curvatures_up_to_the_straight_threshold_are_driven_straight():
    env = make()
    assert env.straight_curvature_1_m == pytest.approx(1e-4 / env.radius_min_m, rel=1e-15)
    assert env.curvature_max_1_m == 1 / env.radius_min_m
    at = 1e-4  # the action exactly at the threshold (kappa = 1e-4 x 1 / R_min)
    assert env.action_to_manoeuvre([0.0, at])[1] == env.straight_curvature_1_m
    for a1, straight in ((at, True), (-at, True), (3 * at, False)):
        forced(env, goal=(0.0, 45.0))
        a = np.array([0.0, a1], np.float64)  # float64: the action lands exactly on the threshold
        *_, info = env.step(a)
        assert (env.pose[1] == 0.0 and env.pose[2] == 0.0) is straight
        assert (info["verdict"]["mu_t"] == 0.0) is straight


def test_track_measurements_are_the_observed_track_entries():
    env = make()
    forced(env, goal=(-45.0, 0.0))
    obs = env.step(act(env, 2.0, 0.1))[0]
    track = env.track_measurements
    assert track._fields == (
        "thrust_fraction_left",
        "thrust_fraction_right",
        "slip_left",
        "slip_right",
        "mu_t",
        "margin",
    )
    assert np.allclose([obs[I[n]] for n in track._fields], list(track), rtol=1e-6, atol=1e-7)
    v = env.last_verdict
    assert track.thrust_fraction_right == v["thrust_outer_n"] / v["fmax_outer_n"]  # left turn


def test_a_segment_starting_within_the_goal_radius_succeeds_straight_or_turning():
    # the closest approach covers the whole swept path, its start included
    for kappa in (0.0, -0.2):
        env = make(goal_radius_m=3.0)
        forced(env, goal=(-1.0, 0.0))  # 1 m behind the CG, moving away from it
        *_, term, trunc, info = env.step(act(env, 2.0, kappa))
        assert info["verdict"]["traversable"]
        assert info["is_success"] and term and info["outcome"] == "success"
