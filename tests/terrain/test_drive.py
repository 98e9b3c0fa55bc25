"""The segment model (tracked_env.terrain.drive): on flat single-soil ground it is v0's step;
the sub-step caps; the speed ramp's a_x; a patch entered mid-segment; a custom judge; the
map edge."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from tracked_env import load_soil, solve_turn
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.terrain import Terrain
from tracked_env.terrain.drive import drive_segment, substep_count

SAND = load_soil("kar-dry-sand")
# a soft state of Kar's sand (mu_r about 0.37): a sharp turn at speed immobilises on it
SOFT = SAND.replace(name="soft-sand", cone_index_pa=80e3)


def flat(soil_grid=None, palette=(SAND,), size=201, origin=(-100.0, -100.0), heights=None):
    shape = (size, size)
    soil_grid = np.zeros(shape, dtype=int) if soil_grid is None else soil_grid
    heights = np.zeros(shape) if heights is None else heights
    return Terrain(heights, soil_grid, palette, 1.0, origin)


ENV = TrackedSoftSoilEnv()
VEHICLE = ENV.vehicle
STRAIGHT = ENV.straight_curvature_1_m


@pytest.mark.parametrize(
    "speed, kappa",
    [
        (2.0, 0.0),
        (4.5, 0.0),
        (3.0, 0.2),
        (2.5, -0.3),
        (4.5, 0.15),
        (0.5, -1 / 3.0),
        (1.7, 1e-6),
        (4.5, 1 / 3.0),
    ],
)
def test_flat_constant_speed_is_v0_step(speed, kappa):
    """Held speed on flat uniform ground: the v0 step's pose and verdict, to round-off
    (v0 starts at the origin heading +x; its pose is the compiled step's state, read-only)."""
    terrain = flat()
    ENV.reset(seed=0, options={"soil": SAND, "goal": (45.0, 0.0)})
    start = ENV.pose
    assert start == (0.0, 0.0, 0.0)
    ENV.step(ENV.manoeuvre_to_action(speed, kappa))
    v_speed, v_kappa = ENV.last_manoeuvre
    seg = drive_segment(
        VEHICLE,
        terrain,
        start,
        v_speed,
        v_speed,
        v_kappa,
        ENV.dt_s,
        straight_curvature=STRAIGHT,
        goal=ENV.goal,
    )
    assert seg.failed is not ENV.last_verdict["traversable"] and not seg.left_map
    assert seg.final_pose == pytest.approx(ENV.pose, abs=1e-9)
    assert seg.verdict.to_dict() == ENV.last_verdict
    assert seg.final_speed_m_s == v_speed
    assert all(s.acceleration_m_s2 == 0.0 for s in seg.substeps)


def test_flat_failure_is_v0_failure():
    terrain = flat(palette=(SOFT,))
    ENV.reset(seed=0, options={"soil": SOFT, "goal": (45.0, 0.0)})
    ENV.step(ENV.manoeuvre_to_action(4.5, 1 / 3.0))
    assert ENV.last_verdict["traversable"] is False
    seg = drive_segment(
        VEHICLE, terrain, (0.0, 0.0, 0.0), 4.5, 4.5, 1 / 3.0, 1.0, straight_curvature=STRAIGHT
    )
    assert seg.failed and seg.reason == ENV.last_verdict["reason"]
    assert len(seg.substeps) == 1 and seg.final_pose == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "v0, v1, kappa, dt",
    [
        (1.0, 1.0, 0.0, 1.0),
        (0.5, 4.5, 0.0, 1.0),
        (4.5, 4.5, 1 / 3.0, 1.0),
        (2.0, 3.0, -0.05, 2.0),
        (0.5, 0.5, 0.01, 0.5),
        (3.0, 3.0, 0.0, 10.0),
    ],
)
def test_substep_caps(v0, v1, kappa, dt):
    n = substep_count(v0, v1, kappa, dt)
    reach = max(v0, v1) * dt
    # the fewest at which the faster speed obeys both caps
    assert reach / n <= 1.0 + 1e-12 and abs(kappa) * reach / n <= math.radians(10) + 1e-12
    assert n == 1 or reach / (n - 1) > 1.0 or abs(kappa) * reach / (n - 1) > math.radians(10)

    def judge(*args):
        return SimpleNamespace(traversable=True, reason=None, turn_centre_shift_m=0.0, margin=1.0)

    seg = drive_segment(
        VEHICLE, flat(), (0.0, 0.0, 0.0), v0, v1, kappa, dt, straight_curvature=STRAIGHT, judge=judge
    )
    assert len(seg.substeps) == n
    for s in seg.substeps:  # every sub-step of the ramp obeys both caps
        assert s.speed_m_s * s.duration_s <= 1.0 + 1e-12
        assert abs(s.angle_rad) <= math.radians(10) + 1e-12
    assert sum(s.speed_m_s * s.duration_s for s in seg.substeps) == pytest.approx(0.5 * (v0 + v1) * dt)


def test_substep_caps_configurable():
    assert substep_count(4.0, 4.0, 0.0, 1.0, max_step_m=0.5) == 8
    assert substep_count(3.0, 3.0, 1 / 3.0, 1.0, max_turn_rad=0.25) == 4
    with pytest.raises(ValueError, match="max_step_m"):
        substep_count(1.0, 1.0, 0.0, 1.0, max_step_m=0.0)


def test_ramp_acceleration_and_path():
    """A ramp: a_x = dV / dt on every sub-step, mean speeds along the linear ramp, the path
    length of the ramp (v0 + v1) / 2 dt when straight."""
    v0, v1, dt = 0.5, 4.5, 2.0
    seg = drive_segment(VEHICLE, flat(), (0.0, 0.0, 0.0), v0, v1, 0.0, dt, straight_curvature=STRAIGHT)
    n = len(seg.substeps)
    assert n == substep_count(v0, v1, 0.0, dt) == 9
    for k, s in enumerate(seg.substeps):
        assert s.acceleration_m_s2 == pytest.approx((v1 - v0) / dt, rel=1e-15)
        assert s.verdict.acceleration_m_s2 == s.acceleration_m_s2
        assert s.speed_m_s == pytest.approx(v0 + (v1 - v0) * (k + 0.5) / n, rel=1e-14)
    assert seg.final_pose[0] == pytest.approx(0.5 * (v0 + v1) * dt, rel=1e-13)
    assert seg.final_pose[1] == 0.0 and seg.final_speed_m_s == v1
    # braking: negative a_x
    seg = drive_segment(VEHICLE, flat(), (0.0, 0.0, 0.0), 4.0, 1.0, 0.1, 1.0, straight_curvature=STRAIGHT)
    assert all(s.acceleration_m_s2 == pytest.approx(-3.0) for s in seg.substeps)


def test_patch_mid_segment_ends_there():
    """Soft sand from x = 6 m: a tight fast turn passes on the sand before, fails on the
    first sub-step that starts on the patch; the vehicle stops there."""
    grid = np.zeros((201, 201), dtype=int)
    grid[:, 106:] = 1  # x >= 6 m (nearest node from x = 5.5 m)
    terrain = flat(grid, palette=(SAND, SOFT))
    speed, kappa = 4.5, 0.12
    assert solve_turn(VEHICLE, SAND, speed, 1 / kappa).traversable
    assert not solve_turn(VEHICLE, SOFT, speed, 1 / kappa).traversable
    seg = drive_segment(
        VEHICLE,
        terrain,
        (0.0, 0.0, 0.0),
        speed,
        speed,
        kappa,
        3.0,
        straight_curvature=STRAIGHT,
        goal=(50.0, 0.0),
    )
    assert seg.failed
    *passed, last = seg.substeps
    assert passed and all(s.soil_index == 0 and s.verdict.traversable for s in passed)
    assert last.soil_index == 1 and not last.verdict.traversable
    assert seg.reason == last.verdict.reason
    assert seg.final_pose == last.pose and 5.5 <= last.pose[0] < 7.0
    assert seg.final_speed_m_s == speed
    # the closest approach counts the traversed sub-steps only
    assert seg.closest_m == pytest.approx(math.hypot(50.0 - last.pose[0], last.pose[1]), abs=1e-9)


def test_slope_under_vehicle_is_judged():
    """A plane rising along +x: every sub-step of a straight run up it is judged with the
    plane's grade, no side slope."""
    xs = np.arange(201) - 100.0
    heights = np.tile(0.2 * xs, (201, 1))
    seg = drive_segment(
        VEHICLE, flat(heights=heights), (0.0, 0.0, 0.0), 1.0, 1.0, 0.0, 3.0, straight_curvature=STRAIGHT
    )
    for s in seg.substeps:
        assert s.grade_rad == pytest.approx(math.atan(0.2), abs=1e-12)
        assert s.side_slope_rad == pytest.approx(0.0, abs=1e-12)
        assert s.verdict.grade_rad == s.grade_rad


def test_custom_judge():
    calls = []

    def judge(soil, soil_index, speed, curvature, grade, side_slope, acceleration):
        calls.append((soil.name, soil_index, speed, curvature, grade, side_slope, acceleration))
        ok = len(calls) < 3
        return SimpleNamespace(
            traversable=ok,
            reason=None if ok else "vetoed",
            turn_centre_shift_m=0.0 if ok else None,
            margin=0.5 if ok else -1.0,
        )

    seg = drive_segment(
        VEHICLE, flat(), (0.0, 0.0, 0.0), 2.0, 4.0, 0.0, 2.0, straight_curvature=STRAIGHT, judge=judge
    )
    assert len(calls) == 3 and seg.failed and seg.reason == "vetoed"
    assert calls[0][:2] == ("kar-dry-sand", 0) and calls[0][3] == 0.0 and calls[0][6] == 1.0
    assert seg.final_pose[0] == pytest.approx(seg.substeps[2].pose[0]) and seg.final_pose[0] > 0


def test_leaving_the_map_is_flagged():
    terrain = flat(size=11, origin=(0.0, 0.0))  # [0, 10] m square
    seg = drive_segment(VEHICLE, terrain, (8.0, 5.0, 0.0), 4.0, 4.0, 0.0, 1.0, straight_curvature=STRAIGHT)
    assert seg.left_map and not seg.failed and seg.reason is None
    assert terrain.inside(*seg.final_pose[:2]) and seg.final_pose[0] == pytest.approx(10.0)


def test_bad_arguments_named():
    with pytest.raises(ValueError, match="dt_s"):
        drive_segment(VEHICLE, flat(), (0, 0, 0), 1.0, 1.0, 0.0, 0.0, straight_curvature=STRAIGHT)
    with pytest.raises(ValueError, match="speed_to"):
        drive_segment(VEHICLE, flat(), (0, 0, 0), 1.0, float("nan"), 0.0, 1.0, straight_curvature=STRAIGHT)
    with pytest.raises(ValueError, match="curvature"):
        drive_segment(VEHICLE, flat(), (0, 0, 0), 1.0, 1.0, math.inf, 1.0, straight_curvature=STRAIGHT)
