"""Episodes and outcomes: the episode runner, truncation reasons, tally, the baselines."""

import math

import gymnasium as gym
import numpy as np
import pytest
from envkit import ENV_ID, SOFT, act, forced, make

from tracked_env import REASONS
from tracked_env.baselines import make_policy
from tracked_env.envs.episodes import OUTCOMES, TRUNCATIONS, Episode, run_episode, run_episodes, tally
from tracked_env.physics.kinematics import steady_segment


class Constant:
    """A policy holding one action; records how it was called."""

    def __init__(self, action):
        self.action = np.asarray(action, np.float32)
        self.calls = []

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        self.calls.append((state, None if episode_start is None else episode_start.tolist(), deterministic))
        return self.action, ("state", len(self.calls))


def _outcome_of(env, action, **options):
    """The info of each step of ``action`` held until the episode ends."""
    forced(env, **options)
    infos = []
    while True:
        *_, term, trunc, info = env.step(act(env, *action))
        infos.append((term, trunc, info))
        if term or trunc:
            return infos


# ------------------------------------------------------------------ outcomes


def test_outcome_vocabulary():
    assert OUTCOMES == ("success", *REASONS, "time_limit", "left_arena")
    assert TRUNCATIONS == OUTCOMES[-2:]


def test_the_env_reports_why_an_episode_ends():
    # time limit: slow straight running past a goal off to the side
    infos = _outcome_of(make(max_steps=5), (0.5, 0.0), goal=(0.0, 45.0))
    assert [i["outcome"] for *_, i in infos] == [None] * 4 + ["time_limit"]
    assert infos[-1][:2] == (False, True)
    # the arena: straight on at full speed leaves |x| <= 52 m in the 12th segment
    infos = _outcome_of(make(arena_half_size_m=52.0), (4.5, 0.0), goal=(0.0, 45.0))
    assert len(infos) == 12 and infos[-1][:2] == (False, True)
    assert infos[-1][2]["outcome"] == "left_arena"
    # success, a terminal failure; a non-terminal failure goes on
    assert _outcome_of(make(), (4.5, 0.0), goal=(30.0, 0.5))[-1][2]["outcome"] == "success"
    info = _outcome_of(make(), (1.0, 1 / 3.0), soil=SOFT, goal=(-45.0, 0.0))[-1][2]
    assert info["outcome"] == info["failure"] == "immobilised"
    env = make(terminal_failures=["rollover"], max_steps=3)
    infos = _outcome_of(env, (1.0, 1 / 3.0), soil=SOFT, goal=(-45.0, 0.0))
    assert [i["failure"] for *_, i in infos] == ["immobilised"] * 3
    assert [i["outcome"] for *_, i in infos] == [None, None, "time_limit"]


def test_run_episode_records_the_episode():
    env = make()
    policy = Constant([0.5, 0.3])
    ep = run_episode(env, policy, seed=3, options={"soil": "kar-dry-sand", "goal": (-40.0, 5.0)}, record=True)
    assert isinstance(ep, Episode) and ep.seed == 3 and ep.goal == (-40.0, 5.0)
    assert ep.soil == env.soil and ep.soil_name == "kar-dry-sand"
    assert ep.length == len(ep.steps) == env.steps and ep.duration_s == ep.length * env.dt_s
    assert ep.outcome == ep.steps[-1].info["outcome"] and ep.outcome in OUTCOMES
    assert ep.steps[0].pose == (0.0, 0.0, 0.0) and ep.final_pose == env.pose
    # each step's pose is the one before it: the next segment starts where this one ended
    speed, kappa = env.action_to_manoeuvre(policy.action)
    for before, after in zip(ep.steps, ep.steps[1:] + (None,)):
        v = before.info["verdict"]
        end = (
            steady_segment(*before.pose, speed, 1 / kappa, v["turn_centre_shift_m"], 1.0, env.dt_s, *ep.goal)[
                0
            ]
            if v["traversable"]
            else before.pose
        )
        assert end == (after.pose if after else ep.final_pose)
    assert ep.episode_return == pytest.approx(sum(s.reward for s in ep.steps), rel=1e-12)
    assert ep.cost == sum(s.info["cost"] for s in ep.steps)
    assert ep.energy_j == pytest.approx(sum(s.info["energy_j"] for s in ep.steps), rel=1e-12)
    # SB3's predict interface: the state is passed back, episode_start only on the first call
    assert policy.calls[0] == (None, [True], True)
    assert policy.calls[1] == (("state", 1), [False], True)
    assert run_episode(env, Constant([0.5, 0.3]), seed=3).steps == ()


def test_a_wrapper_truncation_is_a_time_limit():
    env = gym.make(ENV_ID, max_episode_steps=3)
    ep = run_episode(env, Constant([-1.0, 0.0]), seed=0, options={"goal": (0.0, 45.0)}, record=True)
    assert ep.length == 3 and ep.outcome == "time_limit"
    assert ep.steps[-1].info["outcome"] is None  # the env itself would go on
    env.close()


def test_run_episodes_options_and_tally():
    env = make()
    oracle = make_policy("oracle", env)
    eps = run_episodes(env, oracle, range(6), options=lambda seed: {"soil": SOFT} if seed % 2 else None)
    assert [e.seed for e in eps] == list(range(6))
    assert all(e.soil is SOFT for e in eps[1::2]) and all(e.soil is not SOFT for e in eps[::2])
    forced_goal = run_episodes(env, oracle, [0, 1], options={"goal": (0.0, -30.0)})
    assert all(e.goal == (0.0, -30.0) for e in forced_goal)
    naive = run_episodes(env, make_policy("naive", env), range(20))
    t = tally(eps + naive)
    n = len(eps) + len(naive)
    assert list(t["counts"]) == list(OUTCOMES) and sum(t["counts"].values()) == n
    assert t["rates"]["success"] == t["counts"]["success"] / n
    assert sum(t["rates"][o] for o in OUTCOMES) == pytest.approx(1.0)
    assert t["rates"]["physical_failure"] == sum(t["counts"][r] for r in REASONS) / n > 0
    steps = sum(e.length for e in eps + naive)
    assert t["mean_steps"] == steps / n
    assert t["mean_cost"] == pytest.approx(sum(e.cost for e in eps + naive) / steps)
    assert t["mean_return"] == pytest.approx(sum(e.episode_return for e in eps + naive) / n)
    assert sum(sum(c.values()) for c in t["per_soil"].values()) == n
    assert t["per_soil"]["soft-sand"] == {"success": 3}
    with pytest.raises(ValueError, match="at least one"):
        tally([])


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
    assert info["failure"] in REASONS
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
    rates = {}
    for name in ("random", "naive", "oracle"):
        env = make()
        rates[name] = tally(run_episodes(env, make_policy(name, env, seed=0), range(300)))["rates"]
    assert rates["random"]["success"] < 0.10
    assert rates["naive"]["physical_failure"] >= 0.30
    assert rates["oracle"]["success"] >= 0.95
