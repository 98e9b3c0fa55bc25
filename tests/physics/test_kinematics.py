"""Steady-segment motion (tracked_env.physics.kinematics): closed forms, mirror symmetry,
frame invariance, and closest approach against brute-force sampling of the swept path."""

import math

import numpy as np
import pytest

from tracked_env.physics.kinematics import (
    ARRAY,
    closest_on_arc,
    closest_on_straight,
    rotate_about,
    steady_segment,
    straight_end,
    turn_angle,
    turn_centre,
)

TIGHT = dict(rel=1e-12, abs=1e-12)


def test_straight_segment_runs_v_dt_along_the_heading():
    psi = 0.7
    pose, centre, angle, closest = steady_segment(1.0, -2.0, psi, 3.0, math.inf, 0.0, 1.0, 2.0, 50.0, 50.0)
    assert pose == pytest.approx((1.0 + 6.0 * math.cos(psi), -2.0 + 6.0 * math.sin(psi), psi), **TIGHT)
    assert pose[2] == psi and centre == (1.0, -2.0) and angle == 0.0
    assert straight_end(1.0, -2.0, psi, 6.0) == pytest.approx(pose[:2], **TIGHT)


@pytest.mark.parametrize("sigma", [1.0, -1.0])
def test_a_full_circle_returns_to_the_start(sigma):
    radius, s0, speed = 10.0, 3.0, 2.0
    dt = 2 * math.pi * radius / speed  # V / R dt = 2 pi
    pose, (ox, oy), angle, _ = steady_segment(4.0, 5.0, 0.3, speed, radius, s0, sigma, dt, 0.0, 0.0)
    assert angle == pytest.approx(sigma * 2 * math.pi, **TIGHT)
    assert pose == pytest.approx((4.0, 5.0, 0.3), abs=1e-12)
    assert math.hypot(4.0 - ox, 5.0 - oy) == pytest.approx(radius, **TIGHT)


def test_quarter_left_turn_about_the_shifted_turn_centre():
    radius, s0 = 10.0, 3.0
    r2 = math.sqrt(radius**2 - s0**2)
    # O lies s0 ahead of the CG and R'' to the left of it
    assert turn_centre(0.0, 0.0, 0.0, radius, s0, 1.0) == pytest.approx((s0, r2), **TIGHT)
    speed = 2.0
    dt = (math.pi / 2) * radius / speed
    pose, (ox, oy), angle, _ = steady_segment(0.0, 0.0, 0.0, speed, radius, s0, 1.0, dt, 99.0, 0.0)
    assert angle == pytest.approx(math.pi / 2, **TIGHT)
    # the CG (-s0, -R'') relative to O, rotated by 90 degrees: (R'', -s0)
    assert pose == pytest.approx((s0 + r2, r2 - s0, math.pi / 2), **TIGHT)
    assert (ox, oy) == pytest.approx((s0, r2), **TIGHT)


def test_without_turn_centre_shift_the_cg_runs_on_the_classic_circle():
    radius, speed, dt = 8.0, 2.0, 1.5
    theta = speed / radius * dt
    assert turn_centre(0.0, 0.0, 0.0, radius, 0.0, 1.0) == pytest.approx((0.0, radius), **TIGHT)
    pose, *_ = steady_segment(0.0, 0.0, 0.0, speed, radius, 0.0, 1.0, dt, 99.0, 0.0)
    assert pose == pytest.approx((radius * math.sin(theta), radius * (1 - math.cos(theta)), theta), **TIGHT)


def test_left_and_right_turns_are_mirror_images():
    args = (2.5, 7.0, 1.8, 1.3)  # speed, radius, s0, dt
    left, cl, al, _ = steady_segment(0.0, 0.0, 0.0, *args[:3], 1.0, args[3], 5.0, 5.0)
    right, cr, ar, _ = steady_segment(0.0, 0.0, 0.0, *args[:3], -1.0, args[3], 5.0, -5.0)
    assert right == pytest.approx((left[0], -left[1], -left[2]), **TIGHT)
    assert cr == pytest.approx((cl[0], -cl[1]), **TIGHT) and ar == -al
    assert turn_angle(2.5, 7.0, -1.0, 1.3) == -turn_angle(2.5, 7.0, 1.0, 1.3) < 0


def test_motion_is_frame_invariant():
    """A segment from any pose is the segment from the origin, rotated and translated."""
    x, y, psi = 12.0, -7.0, 2.4
    speed, radius, s0, sigma, dt = 3.0, 6.0, 1.1, -1.0, 1.7
    local, (lox, loy), angle, _ = steady_segment(0.0, 0.0, 0.0, speed, radius, s0, sigma, dt, 0, 0)
    world, (ox, oy), angle_w, _ = steady_segment(x, y, psi, speed, radius, s0, sigma, dt, 0, 0)
    c, s = math.cos(psi), math.sin(psi)
    assert world[:2] == pytest.approx(
        (x + c * local[0] - s * local[1], y + s * local[0] + c * local[1]), rel=1e-12, abs=1e-11
    )
    assert (ox, oy) == pytest.approx((x + c * lox - s * loy, y + s * lox + c * loy), abs=1e-11)
    assert world[2] == pytest.approx(math.remainder(psi + angle, math.tau), **TIGHT)
    assert -math.pi <= world[2] <= math.pi and angle_w == angle


def test_the_turn_centre_lies_abeam_at_s0_when_the_shift_reaches_the_radius():
    # R'' = 0 for s0 >= R: O is s0 straight ahead of the CG
    assert turn_centre(0.0, 0.0, 0.0, 2.0, 2.0, 1.0) == (2.0, 0.0)
    assert turn_centre(0.0, 0.0, 0.0, 2.0, 3.0, -1.0) == (3.0, 0.0)
    ox, oy = turn_centre(0.0, 0.0, 0.0, np.array([5.0, 1.0]), np.array([3.0, 2.0]), 1.0, ARRAY)
    assert np.array_equal(ox, [3.0, 2.0]) and np.array_equal(oy, [4.0, 0.0])


def _arc_samples(x, y, ox, oy, angle, n=20001):
    return rotate_about(x, y, ox, oy, np.linspace(0.0, angle, n), ARRAY)


def test_closest_approach_on_an_arc_matches_brute_force_sampling():
    rng = np.random.default_rng(3)
    inside = ends = 0
    for _ in range(300):
        x, y, psi = rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-math.pi, math.pi)
        radius = rng.uniform(2.0, 30.0)
        s0 = rng.uniform(0.0, 0.9) * radius
        sigma = rng.choice([1.0, -1.0])
        angle = sigma * rng.uniform(0.05, 7.0)  # up to more than a full circle
        gx, gy = rng.uniform(-50, 50, 2)
        ox, oy = turn_centre(x, y, psi, radius, s0, sigma)
        px, py = _arc_samples(x, y, ox, oy, angle)
        ex, ey = rotate_about(x, y, ox, oy, angle)
        assert (ex, ey) == pytest.approx((px[-1], py[-1]), rel=1e-12, abs=1e-12)
        got = closest_on_arc(x, y, ex, ey, ox, oy, radius, sigma, angle, gx, gy)
        brute = np.hypot(px - gx, py - gy).min()
        step = radius * abs(angle) / 20000  # sampling resolution along the arc [m]
        assert brute - step <= got <= brute + 1e-9
        assert got == pytest.approx(
            closest_on_arc(x, y, ex, ey, ox, oy, radius, sigma, angle, gx, gy, ARRAY), rel=1e-12, abs=1e-12
        )
        if got < min(math.hypot(gx - x, gy - y), math.hypot(gx - px[-1], gy - py[-1])) - 1e-9:
            inside += 1
        else:
            ends += 1
    assert inside > 30 and ends > 30  # both cases were exercised


def test_closest_approach_includes_the_start_of_the_arc():
    # the goal lies just behind the start: the arc moves away from it
    ox, oy = turn_centre(0.0, 0.0, 0.0, 10.0, 2.0, 1.0)
    ex, ey = rotate_about(0.0, 0.0, ox, oy, 0.5)
    d = closest_on_arc(0.0, 0.0, ex, ey, ox, oy, 10.0, 1.0, 0.5, -1.0, 0.0)
    assert d == pytest.approx(1.0, **TIGHT)


def test_closest_approach_on_a_straight_matches_brute_force_sampling():
    rng = np.random.default_rng(4)
    for _ in range(200):
        x, y, psi, length = rng.uniform(-9, 9), rng.uniform(-9, 9), rng.uniform(-4, 4), rng.uniform(0, 9)
        gx, gy = rng.uniform(-20, 20, 2)
        t = np.linspace(0.0, length, 20001)
        brute = np.hypot(x + t * math.cos(psi) - gx, y + t * math.sin(psi) - gy).min()
        got = closest_on_straight(x, y, psi, length, gx, gy)
        assert brute - length / 20000 <= got <= brute + 1e-9
    # closed forms: the goal beside the line, behind the start, beyond the end
    assert closest_on_straight(0.0, 0.0, 0.0, 4.0, 2.0, 3.0) == pytest.approx(3.0, **TIGHT)
    assert closest_on_straight(0.0, 0.0, 0.0, 4.0, -3.0, 4.0) == pytest.approx(5.0, **TIGHT)
    assert closest_on_straight(0.0, 0.0, 0.0, 4.0, 7.0, 4.0) == pytest.approx(5.0, **TIGHT)


# ------------------------------------------------------------------ the compiled twins


def test_compiled_hypot_and_remainder_give_math_s_bits():
    from tracked_env.physics.kinematics import hypot, remainder

    rng = np.random.default_rng(3)
    xs = rng.normal(0.0, 50.0, 4000) * 10.0 ** rng.uniform(-8, 8, 4000)
    ys = rng.normal(0.0, 50.0, 4000)
    assert [hypot(a, b) for a, b in zip(xs, ys)] == [math.hypot(a, b) for a, b in zip(xs, ys)]
    assert [remainder(a, math.tau) for a in xs] == [math.remainder(a, math.tau) for a in xs]
    for a, b in [(0.0, 0.0), (3.0, -4.0), (1e-310, 2e-310), (1e308, 1e308), (-0.0, 5.0)]:
        assert hypot(a, b) == math.hypot(a, b)
    assert math.isnan(hypot(math.nan, 1.0)) and hypot(math.inf, math.nan) == math.inf


def test_compiled_segment_is_steady_segment_bit_for_bit():
    from tracked_env.physics.kinematics import COMPILED

    rng = np.random.default_rng(4)
    for i in range(2000):
        x, y, h = rng.normal(0.0, 30.0, 3)
        radius = math.inf if i % 5 == 0 else float(rng.uniform(3.0, 300.0))
        args = (
            x,
            y,
            h,
            float(rng.uniform(0.5, 4.5)),
            radius,
            float(rng.normal(0.0, 1.0)),
            1.0 if i % 2 else -1.0,
            1.0,
            *rng.normal(0.0, 50.0, 2),
        )
        (nx, ny, nh), (ox, oy), angle, closest = steady_segment(*args)
        assert COMPILED.segment(*args) == (nx, ny, nh, ox, oy, angle, closest)
