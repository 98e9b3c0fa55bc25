"""TrackedSoftSoil-v0's opt-in speed ramp (speed_ramp=True): a speed change costs thrust,
a_x = dV / dt_s, judged and moved at the ramp's mean speed; off by default."""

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
    expected = solve_turn(env.vehicle, env.soil, 0.5 * (v0 + 2.5), math.inf,
                          acceleration=(2.5 - v0) / env.dt_s)
    assert env.last_verdict == expected.to_dict()
    assert env.pose == pytest.approx((0.5 * (v0 + 2.5) * env.dt_s, 0.0, 0.0), abs=1e-12)
    assert env.speed_m_s == pytest.approx(2.5)
    # braking in a turn: negative a_x, from the speed reached
    env.step(act(env, 1.0, 0.1))
    expected = solve_turn(env.vehicle, env.soil, 0.5 * (2.5 + 1.0), 10.0, turn="left",
                          acceleration=(1.0 - 2.5) / env.dt_s)
    assert env.last_verdict == pytest.approx(expected.to_dict())


def test_held_speed_is_v0():
    ramp, plain = make(speed_ramp=True), make()
    forced(ramp)
    forced(plain)
    for speed, kappa in ((0.5, 0.0), (0.5, 0.2), (0.5, -0.1)):   # V_min held: a_x = 0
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
    assert ramp.speed_m_s == ramp.speed_min_m_s            # a failed segment leaves the speed
