"""Evaluation pieces: the held-out set, statistics, V*(kappa), and the baselines' numbers."""

import math

import gymnasium
import numpy as np
import pytest

import tracked_env  # registers the env; REASONS
from tracked_env import load_soil, solve_turns
from tracked_env.agents.evaluation import (
    EVAL_SEED_BASE,
    HELD_OUT_SOILS,
    EvalEpisode,
    evaluation_episodes,
    run_policies,
    training_soil_names,
)
from tracked_env.agents.evaluation.metrics import (
    agreement,
    fastest_speeds,
    fastest_traversable_speed,
    summarise,
    wilson_interval,
)
from tracked_env.baselines import make_policy
from tracked_env.envs.episodes import run_episode


@pytest.mark.parametrize(
    "k, n, low, high",
    [
        (8, 10, 0.4901625, 0.9433178),  # textbook values (Newcombe 1998, z = 1.96)
        (0, 10, 0.0, 0.2775328),
        (10, 10, 0.7224672, 1.0),
    ],
)
def test_wilson_interval(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=1e-6)
    assert hi == pytest.approx(high, abs=1e-6)


@pytest.mark.parametrize("k, n", [(45, 50), (3, 200), (117, 120)])
def test_wilson_bounds_solve_the_score_equation(k, n):
    # the bounds are the two roots p0 of (k/n - p0)^2 = z^2 p0 (1 - p0) / n
    z = 1.959963984540054
    for p0 in wilson_interval(k, n):
        assert (k / n - p0) ** 2 == pytest.approx(z * z * p0 * (1 - p0) / n, rel=1e-9)


def test_evaluation_set_is_fixed_and_held_out():
    eps = evaluation_episodes(8)
    assert [e.seed for e in eps] == [EVAL_SEED_BASE + k for k in range(8)]
    assert [e.split for e in eps] == ["drawn"] * 6 + ["held-out"] * 2
    assert [e.soil for e in eps[6:]] == list(HELD_OUT_SOILS[:2])
    assert eps == evaluation_episodes(8)  # fixed
    # the held-out soils are outside the default training distribution
    assert not set(HELD_OUT_SOILS) & training_soil_names({})
    assert "kar-dry-sand-soft" in training_soil_names({})  # named entries count too
    given = evaluation_episodes(3, soils=["dry-sand", "snow-us"])
    assert [(e.soil, e.split) for e in given] == [
        ("dry-sand", "given"),
        ("snow-us", "given"),
        ("dry-sand", "given"),
    ]
    with pytest.raises(ValueError, match="episodes"):
        evaluation_episodes(0)


@pytest.mark.parametrize("soil_name", ["kar-dry-sand", "sandy-loam-22"])
def test_fastest_traversable_speed_matches_a_fine_scan(soil_name):
    # sandy-loam-22 is not monotone in speed: slow tight turns immobilise, fast ones do not
    env = gymnasium.make("TrackedSoftSoil-v0")
    u = env.unwrapped
    soil = load_soil(soil_name)
    kappas = np.array([0.0, 0.02, -0.05, 0.1, 0.2, -1.0 / 3.0, 1.0 / 3.0])
    vstar = fastest_traversable_speed(
        u.vehicle, soil, kappas, u.speed_min_m_s, u.speed_max_m_s, straight=u.straight_curvature_1_m
    )
    fine = np.linspace(u.speed_min_m_s, u.speed_max_m_s, 801)  # 5 mm/s steps
    step = fine[1] - fine[0]
    for kappa, vs in zip(kappas, vstar):
        radius = math.inf if kappa == 0 else 1.0 / abs(kappa)
        turn = "left" if kappa >= 0 else "right"
        ok = solve_turns(u.vehicle, soil, fine, radius, turn=turn).traversable
        if not ok.any():
            assert np.isnan(vs)
            continue
        assert vs == pytest.approx(fine[ok].max(), abs=step + 4.0 / 40 / 64)
        assert solve_turns(u.vehicle, soil, vs, radius, turn=turn).traversable
    assert vstar[0] == u.speed_max_m_s  # straight running is fine at any speed on these soils
    env.close()


def _episode(policy_name, soil, goal, seed=7):
    """The step infos of one recorded episode."""
    env = gymnasium.make("TrackedSoftSoil-v0")
    run = run_episode(
        env,
        make_policy(policy_name, env, seed=0),
        seed=seed,
        options={"soil": soil, "goal": goal},
        record=True,
    )
    env.close()
    return [s.info for s in run.steps]


def test_naive_is_immobilised_on_a_weak_soil_with_the_goal_behind_and_the_oracle_is_not():
    # sandy-loam-22 (not in training): the tightest turn at full speed demands more thrust
    # than the outer track can give at 100 % slip
    infos = _episode("naive", "sandy-loam-22", (-30.0, 5.0))
    assert len(infos) == 1 and infos[0]["failure"] == "immobilised"
    assert infos[0]["verdict"]["reason"] == "immobilised" and infos[0]["cost"] == 1.0
    infos = _episode("oracle", "sandy-loam-22", (-30.0, 5.0))
    assert infos[-1]["is_success"]
    assert all(i["verdict"]["traversable"] for i in infos)
    assert min(i["verdict"]["margin"] for i in infos) > 0.0


def test_baselines_on_a_small_fixed_set():
    episodes = evaluation_episodes(12)
    factories = {
        name: (lambda env, n=name: make_policy(n, env, seed=EVAL_SEED_BASE))
        for name in ("random", "naive", "oracle")
    }
    runs = run_policies(factories, {}, episodes, progress=False)
    rows = {r["policy"]: r for r in summarise(runs)}
    assert rows["oracle"]["success_rate"] == 1.0
    assert rows["oracle"]["physical_failure_rate"] == 0.0
    assert rows["random"]["success_rate"] <= 1 / 12
    assert rows["naive"]["physical_failure_rate"] >= 0.5
    for row in rows.values():  # outcome shares add up
        total = (
            row["success_rate"]
            + row["time_limit_rate"]
            + row["left_arena_rate"]
            + row["physical_failure_rate"]
        )
        assert total == pytest.approx(1.0)
        assert row["success_ci_low"] <= row["success_rate"] <= row["success_ci_high"]
    # same episodes: same soils and goals for every policy
    by = {}
    for r in runs:
        by.setdefault(r.episode.index, set()).add((r.run.soil_name, r.run.goal))
    assert all(len(v) == 1 for v in by.values())
    env = gymnasium.make("TrackedSoftSoil-v0")
    vstar = fastest_speeds(runs, env)
    env.close()
    # the sample: every step (fewer than CONSERVATIVENESS_SAMPLE per policy), keyed by step
    assert set(vstar) == {(r.policy, r.episode.index, k) for r in runs for k in range(r.run.length)}
    agree = {a["policy"]: a for a in agreement(runs, vstar)}
    assert agree["oracle"]["nogo_actions"] == 0
    # every no-go action ends the episode with the default terminal_failures
    for a in agree.values():
        assert a["nogo_ended_in_failure"] == a["nogo_actions"]
        assert a["nogo_actions"] == sum(a[f"nogo_{r}"] for r in tracked_env.REASONS)
    assert agree["naive"]["nogo_share"] > 0.3
    assert agree["naive"]["speed_ratio_p50"] >= 1.0  # always full speed
    assert 0.0 < agree["oracle"]["speed_ratio_p50"] <= 1.0
    assert agree["oracle"]["margin_p5"] > 0.0


def test_episode_record_is_consistent():
    ep = EvalEpisode(0, EVAL_SEED_BASE, "dry-sand", "given")
    (pe,) = run_policies({"oracle": lambda env: make_policy("oracle", env)}, {}, [ep], progress=False)
    run = pe.run
    assert pe.policy == "oracle" and pe.episode == ep and run.seed == EVAL_SEED_BASE
    assert run.outcome == "success" and run.soil_name == "dry-sand"
    assert len(run.steps) == run.length and run.steps[0].pose == (0.0, 0.0, 0.0)
    assert run.energy_j == pytest.approx(sum(s.info["energy_j"] for s in run.steps))
    assert run.duration_s == pytest.approx(run.length * 1.0)  # default dt_s
    assert all(s.info["outcome"] is None for s in run.steps[:-1])
    assert run.steps[-1].info["outcome"] == "success"
    gx, gy = run.goal
    assert math.hypot(run.final_pose[0] - gx, run.final_pose[1] - gy) < 3.0 + 4.5  # within reach
