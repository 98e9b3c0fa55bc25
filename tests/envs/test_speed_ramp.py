"""The speed ramp (speed_ramp=True, v1's default, opt-in on v0): a speed change costs thrust,
a_x = dV / dt_s, judged and moved at the ramp's mean speed, with |a_x| limited by
accel_max_m_s2 (the rate-limited set-point ``vector_step.speed_ramp``)."""

import math

import pytest
from envkit import SOFT, act, forced, make

from tracked_env import solve_turn


def test_off_by_default():
    assert make().speed_ramp is False and make().config.speed_ramp is False


def test_ramp_judges_and_moves_at_the_mean_speed_with_a_x():
    env = make(speed_ramp=True)
    forced(env, soil="kar-dry-sand", goal=(45.0, 0.0))
    v0 = env.speed_m_s
    assert v0 == env.speed_min_m_s
    env.step(act(env, 2.5, 0.0))
    expected = solve_turn(
        env.vehicle, env.soil, 0.5 * (v0 + 2.5), math.inf, acceleration=(2.5 - v0) / env.dt_s
    )
    assert env.last_verdict == expected.to_dict()
    assert env.pose == pytest.approx((0.5 * (v0 + 2.5) * env.dt_s, 0.0, 0.0), abs=1e-12)
    assert env.speed_m_s == pytest.approx(2.5)
    # braking in a turn: negative a_x, from the speed reached
    env.step(act(env, 1.0, 0.1))
    expected = solve_turn(
        env.vehicle, env.soil, 0.5 * (2.5 + 1.0), 10.0, turn="left", acceleration=(1.0 - 2.5) / env.dt_s
    )
    assert env.last_verdict == pytest.approx(expected.to_dict())


def test_held_speed_is_v0():
    ramp, plain = make(speed_ramp=True), make()
    forced(ramp)
    forced(plain)
    for speed, kappa in ((0.5, 0.0), (0.5, 0.2), (0.5, -0.1)):  # V_min held: a_x = 0
        r1, r2 = ramp.step(act(ramp, speed, kappa)), plain.step(act(plain, speed, kappa))
        assert r1[0].tolist() == r2[0].tolist() and r1[1:4] == r2[1:4] and ramp.pose == plain.pose


def test_hard_acceleration_on_soft_soil_immobilises_only_with_the_ramp():
    ramp, plain = make(speed_ramp=True), make()
    forced(ramp, soil=SOFT)
    forced(plain, soil=SOFT)
    a = act(ramp, ramp.speed_max_m_s, 0.0)
    assert plain.step(a)[4]["failure"] is None
    info = ramp.step(a)[4]
    assert info["failure"] == info["outcome"] == "immobilised"
    assert ramp.speed_m_s == ramp.speed_min_m_s  # a failed segment leaves the speed


# ------------------------------------------------------------------ the rate-limited set-point


def test_speed_ramp_limits_a_x_and_is_the_plain_ramp_within_the_limit():
    from tracked_env.envs.vector_step import speed_ramp

    assert speed_ramp(0.5, 4.5, 1.0, 2.0) == (2.5, 2.0)  # speeding up: capped
    assert speed_ramp(4.5, 0.5, 1.0, 2.0) == (2.5, -2.0)  # braking: capped
    assert speed_ramp(4.5, 0.5, 0.5, 2.0) == (3.5, -2.0)  # the cap is a_x: dV = a dt
    assert speed_ramp(1.0, 2.5, 1.0, 2.0) == (2.5, 1.5)  # within it: the command itself
    v, a = speed_ramp(0.7, 3.1, 2.0, math.inf)  # no limit: v0's ramp, exactly
    assert v == 3.1 and a == (3.1 - 0.7) / 2.0


def test_a_rate_limited_segment_is_judged_and_moved_at_its_capped_ramp():
    env = make(speed_ramp=True, accel_max_m_s2=1.5)
    forced(env, soil="kar-dry-sand", goal=(45.0, 0.0))
    info = env.step(act(env, 4.5, 0.0))[4]
    v1 = env.speed_min_m_s + 1.5 * env.dt_s  # 2.0 m/s reached, not 4.5
    expected = solve_turn(env.vehicle, env.soil, 0.5 * (env.speed_min_m_s + v1), math.inf, acceleration=1.5)
    assert env.last_verdict == expected.to_dict()
    assert info["acceleration_m_s2"] == 1.5 and info["speed_m_s"] == pytest.approx(4.5)
    assert env.speed_m_s == pytest.approx(v1)
    assert env.pose == pytest.approx((0.5 * (env.speed_min_m_s + v1) * env.dt_s, 0.0, 0.0), abs=1e-12)
    # the observation's speed entry is where the vehicle got, not the command
    obs = env.step(act(env, 4.5, 0.0))[0]
    assert env.speed_m_s == pytest.approx(3.5)
    assert obs[3] == pytest.approx(3.5 / env.speed_max_m_s)


def test_the_rate_limit_keeps_a_full_speed_command_on_soft_soil_apart_from_digging_in():
    # Kar's sand, softened: the unlimited ramp's 4 m/s^2 immobilises at once; a 0.1 m/s^2
    # limit ramps up gently, and a held speed is v0's
    unlimited, gentle = make(speed_ramp=True), make(speed_ramp=True, accel_max_m_s2=0.1)
    forced(unlimited, soil=SOFT)
    forced(gentle, soil=SOFT)
    a = act(gentle, gentle.speed_max_m_s, 0.0)
    assert unlimited.step(a)[4]["failure"] == "immobilised"
    for k in range(3):
        assert gentle.step(a)[4]["failure"] is None
    assert gentle.speed_m_s == pytest.approx(gentle.speed_min_m_s + 0.3)


def test_accel_max_needs_the_ramp_and_a_positive_value():
    from tracked_env.config import ConfigError

    with pytest.raises(ConfigError, match=r"accel_max_m_s2 \[m/s\^2\] limits the speed ramp"):
        make(accel_max_m_s2=2.0)
    with pytest.raises(ConfigError, match=r"accel_max_m_s2 \[m/s\^2\] must be in \(0, inf\]"):
        make(speed_ramp=True, accel_max_m_s2=0.0)


# ------------------------------------------------------------------ the headroom entry


def test_headroom_is_the_a_x_that_brings_the_tighter_track_to_f_max():
    """accel_headroom: a_x + 2 min(F_max - F) / m of the last segment (docs/model.md §9: the
    inertial force m a_x is shared by the tracks); driving at that a_x the solver's tighter
    track sits at F_max, a little less keeps the vehicle going, a little more digs it in."""
    from tracked_env.envs.observation import headroom
    from tracked_env.physics.params import G

    env = make(speed_ramp=True, observe_headroom=True)
    obs, _ = forced(env, soil="kar-dry-sand", goal=(45.0, 0.0))
    roll_in = solve_turn(env.vehicle, env.soil, env.speed_min_m_s, math.inf)
    a_h = headroom(roll_in, env.vehicle.mass_kg)
    reserve = min(
        roll_in.fmax_outer_n - roll_in.thrust_outer_n, roll_in.fmax_inner_n - roll_in.thrust_inner_n
    )
    assert a_h == pytest.approx(2.0 * reserve / env.vehicle.mass_kg, rel=1e-12)
    assert obs[-1] == pytest.approx(a_h / G, rel=1e-6) and env.obs_names[-1] == "accel_headroom"
    v = env.speed_min_m_s
    below = solve_turn(env.vehicle, env.soil, v, math.inf, acceleration=0.9 * a_h)
    above = solve_turn(env.vehicle, env.soil, v, math.inf, acceleration=1.1 * a_h)
    assert below.traversable and not above.traversable and above.reason == "immobilised"
    # a turn after a step: the env's entry is the last segment's own
    obs = env.step(act(env, 1.0, 0.1))[0]
    seg = solve_turn(env.vehicle, env.soil, 0.75, 10.0, acceleration=0.5)
    assert obs[-1] == pytest.approx(headroom(seg, env.vehicle.mass_kg) / G, rel=1e-6)


def test_headroom_is_off_on_v0_and_minus_one_after_a_failure():
    assert make().observation_space.shape == make(observe_headroom=False).observation_space.shape
    env = make(speed_ramp=True, observe_headroom=True)
    forced(env, soil=SOFT)
    obs, _, terminated, _, info = env.step(act(env, env.speed_max_m_s, 0.0))
    assert terminated and info["failure"] == "immobilised" and obs[-1] == -1.0
