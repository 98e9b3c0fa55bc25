"""The native vector env (tracked_env.envs.vector): API, spaces, SAME_STEP autoreset and its
infos, the trajectory identity with single envs, kwargs validation, pickling, fuzzing."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv

import tracked_env  # noqa: F401  (registers the env)
from tracked_env.config import ConfigError
from tracked_env.envs.observation import OBS_NAMES, SOIL_OBS_NAMES
from tracked_env.envs.soft_soil import TrackedSoftSoilEnv
from tracked_env.envs.vector import TrackedSoftSoilVectorEnv

ENV_ID = "TrackedSoftSoil-v0"


def make_vec(n, **kwargs):
    return gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def actions(n, steps, seed=0, spread=1.2):
    return np.random.default_rng(seed).uniform(-spread, spread, (steps, n, 2)).astype(np.float32)


def test_make_vec_gives_a_vector_env_with_batched_float32_spaces():
    envs = make_vec(3)
    assert isinstance(envs, VectorEnv) and isinstance(envs.unwrapped, TrackedSoftSoilVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.num_envs == 3
    assert envs.single_observation_space == gym.make(ENV_ID).observation_space
    assert envs.observation_space.shape == (3, len(OBS_NAMES))
    assert envs.action_space.shape == (3, 2)
    assert envs.observation_space.dtype == envs.action_space.dtype == np.float32
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (3, len(OBS_NAMES)) and obs.dtype == np.float32
    assert obs in envs.observation_space and infos["_soil"].all()
    soil = make_vec(2, observe_soil=True)
    assert soil.observation_space.shape == (2, len(OBS_NAMES) + len(SOIL_OBS_NAMES))


def _without_verdict(infos):
    infos = {k: v for k, v in infos.items() if k not in ("verdict", "_verdict")}
    if "final_info" in infos:
        infos["final_info"] = _without_verdict(infos["final_info"])
    return infos


def _assert_same_infos(a, b):
    assert set(a) == set(b)
    for key, value in a.items():
        if isinstance(value, dict):
            _assert_same_infos(value, b[key])
        elif key == "final_obs":
            for x, y in zip(value, b[key]):
                assert (x is None and y is None) or np.array_equal(x, y)
        else:
            assert value.tolist() == b[key].tolist(), key


def reset_alike(native, sync, seed, options=None):
    """Reset both vector envs alike: the same observations and infos; the native's obs."""
    obs, infos = native.reset(seed=seed, options=options)
    obs_s, infos_s = sync.reset(seed=seed, options=options)
    assert np.array_equal(obs, obs_s)
    _assert_same_infos(infos, infos_s)
    return obs


def step_alike(native, sync, actions):
    """Step both vector envs with ``actions``: the same observations, rewards, flags (and
    dtypes) and infos (the native env's have no verdict); the native env's step."""
    got, want = native.step(actions), sync.step(actions)
    for x, y in zip(got[:4], want[:4]):
        assert x.dtype == y.dtype and np.array_equal(x, y)
    _assert_same_infos(got[4], _without_verdict(want[4]))
    return got


def assert_time_limit_truncates(envs, steps):
    """Driving slowly straight on for ``steps`` steps, every env is truncated by the
    TimeLimit (``max_episode_steps``), whose final info has no env outcome."""
    slow_straight = np.tile(np.array([-1.0, 0.0], np.float32), (envs.num_envs, 1))
    for _ in range(steps):
        _, _, terminated, truncated, infos = envs.step(slow_straight)
    assert truncated.all() and not terminated.any()
    assert infos["final_info"]["outcome"].tolist() == [None] * envs.num_envs  # the wrapper's


@pytest.mark.parametrize(
    "kwargs",
    [
        {"noise_std": 0.02},
        {"observe_soil": True, "speed_ramp": True},
        {"max_steps": 30, "terminal_failures": ["rollover"]},
        gym.spec("TrackedSoftSoil-v1").kwargs,
    ],
)
def test_env_k_is_the_single_env_reset_with_seed_plus_k_bit_for_bit(kwargs):
    """Against gymnasium's own SyncVectorEnv (SAME_STEP) over single envs: observations,
    rewards, terminations, truncations, every info key and mask, final_obs and final_info
    identical over 300 steps with many autoresets (the same compiled arithmetic)."""
    n = 4
    native = make_vec(n, **kwargs)
    sync = SyncVectorEnv(
        [lambda: gym.make(ENV_ID, **kwargs) for _ in range(n)], autoreset_mode=AutoresetMode.SAME_STEP
    )
    reset_alike(native, sync, 7)
    ends = 0
    for a in actions(n, 300):
        got = step_alike(native, sync, a)
        ends += int((got[2] | got[3]).sum())
    assert ends >= 20  # the comparison went through many autoresets


def test_a_done_env_is_reset_in_the_same_step_and_its_step_info_is_final_info():
    envs = make_vec(6, goal_distance_m=[20.0, 20.0])
    envs.reset(seed=1)
    for a in actions(6, 200, seed=3):
        obs, rewards, terminated, truncated, infos = envs.step(a)
        done = terminated | truncated
        if done.any():
            break
    assert done.any() and not done.all()
    assert infos["_final_obs"].tolist() == done.tolist() == infos["_final_info"].tolist()
    final = infos["final_info"]
    assert final["_cost"].tolist() == done.tolist()
    assert set(final["outcome"][done]) <= {
        "success",
        "lateral_skid",
        "rollover",
        "immobilised",
        "longitudinal_skid",
        "inner_track_skid",
        "time_limit",
        "left_arena",
    }
    assert all(o is None for o in final["outcome"][~done])
    assert infos["_cost"].tolist() == (~done).tolist()  # the top level: the new episode's
    assert infos["_soil"].all()
    for k in np.flatnonzero(done):
        assert obs[k][-1] == 1.0  # time left: a fresh episode
        assert infos["final_obs"][k] in envs.single_observation_space
        assert final["is_success"][k] == (final["outcome"][k] == "success")
    env_k = int(np.flatnonzero(~done)[0])
    assert infos["reward_terms"]["_progress"][env_k]
    total = sum(infos["reward_terms"][t][env_k] for t in ("progress", "time", "success", "failure"))
    assert rewards[env_k] == total


def test_max_episode_steps_truncates_as_gymnasium_s_time_limit():
    envs = make_vec(
        2, max_steps=500, arena_half_size_m=1e6, goal_distance_m=[900.0, 1000.0], soils=["dry-sand"]
    )
    assert envs.unwrapped.max_episode_steps == 100  # from the registration, as gym.make
    envs.reset(seed=0)
    assert_time_limit_truncates(envs, 100)


def test_reset_seeds_masks_and_options():
    envs = make_vec(3)
    a, _ = envs.reset(seed=[4, 5, 6])
    b, _ = envs.reset(seed=4)
    assert np.array_equal(a, b)
    single = TrackedSoftSoilEnv()
    assert np.array_equal(b[2], single.reset(seed=6)[0])
    c, infos = envs.reset(
        options={"reset_mask": np.array([False, True, False]), "soil": "dry-sand", "goal": (30.0, 0.0)}
    )
    assert infos["_soil"].tolist() == [False, True, False] and infos["soil"][1] == "dry-sand"
    assert np.array_equal(c[0], b[0]) and envs.unwrapped.goals[1].tolist() == [30.0, 0.0]
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": [True]})
    with pytest.raises(ValueError, match="unknown key"):
        envs.reset(options={"wind": 3})
    with pytest.raises(ValueError, match="3 seeds"):
        envs.reset(seed=[1, 2])


def assert_validated_alike(single_cls, vector_cls, make, bads):
    """Each bad keyword set gives the vector env (``make(n, **bad)``) the single env's
    ConfigError; bad num_envs, render_mode and max_episode_steps are refused."""
    for bad in bads:
        with pytest.raises(ConfigError) as single:
            single_cls(**bad)
        with pytest.raises(ConfigError) as vector:
            make(2, **bad)
        assert str(vector.value) == str(single.value)
    for n in (0, 1.5, True):
        with pytest.raises(ConfigError, match="num_envs"):
            vector_cls(num_envs=n)
    with pytest.raises(ConfigError, match="render_mode"):
        vector_cls(2, render_mode="rgb_array")
    with pytest.raises(ConfigError, match="max_episode_steps"):
        vector_cls(2, max_episode_steps=0)


def test_every_single_env_keyword_is_validated_the_same_way():
    assert_validated_alike(
        TrackedSoftSoilEnv,
        TrackedSoftSoilVectorEnv,
        make_vec,
        ({"dt_s": -1.0}, {"soils": ["no-such-soil"]}, {"speed_max_m_s": 0.1}, {"color": "red"}),
    )


@pytest.mark.parametrize("noise_std", [0.0, 0.01])
def test_a_nan_action_raises_and_steps_no_env(noise_std):
    envs = make_vec(3, noise_std=noise_std)
    envs.reset(seed=0)
    before = envs.unwrapped._batch.state.copy()
    bad = np.zeros((3, 2), np.float32)
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        envs.step(bad)
    assert np.array_equal(envs.unwrapped._batch.state, before)


def assert_pickle_continues(envs, acts, split):
    """A pickled copy of ``envs`` after ``acts[:split]`` steps on exactly as ``envs`` does."""
    for a in acts[:split]:
        envs.step(a)
    clone = pickle.loads(pickle.dumps(envs))
    for a in acts[split:]:
        got, want = clone.step(a), envs.step(a)
        for x, y in zip(got[:4], want[:4]):
            assert np.array_equal(x, y)


def assert_fuzz_is_finite(envs, steps, seed):
    """Heavy-tailed, huge and infinite actions give finite observations in the space, and
    finite rewards, costs and energies."""
    n = envs.num_envs
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        a = (rng.standard_cauchy((n, 2)) * rng.choice([0.1, 1.0, 1e6], (n, 1))).astype(np.float32)
        a[rng.random((n, 2)) < 0.05] = np.inf
        obs, rewards, terminated, truncated, infos = envs.step(a)
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
        assert obs in envs.observation_space
        assert np.isfinite(infos["cost"]).all() and np.isfinite(infos["energy_j"]).all()


def test_a_pickled_vector_env_continues_identically():
    envs = make_vec(3, noise_std=0.02)
    envs.reset(seed=2)
    assert_pickle_continues(envs, actions(3, 60, seed=9), 20)


def test_fuzzed_actions_give_no_nan_and_stay_in_the_spaces():
    envs = make_vec(16, noise_std=0.05, observe_soil=True, speed_ramp=True)
    envs.reset(seed=11)
    assert_fuzz_is_finite(envs, 150, 12)


def test_verdict_dict_is_the_solver_s_to_dict():
    import math

    from tracked_env import load_soil, load_vehicle, solve_turn
    from tracked_env.physics import kernel as K
    from tracked_env.physics.solver import DEFAULT_QUADRATURE, verdict_dict

    vehicle, out = load_vehicle("kar"), np.empty(K.N_OUT)
    reasons = set()
    for soil_name in ("dry-sand", "snow-us", "kar-dry-sand"):
        soil = load_soil(soil_name)
        for speed, radius, turn in (
            (0.5, math.inf, "left"),
            (4.5, 3.0, "left"),
            (2.0, 10.0, "right"),
            (4.5, 50.0, "right"),
        ):
            K.solve_into(
                K.pack(vehicle, soil, turn),
                speed,
                radius,
                0.0,
                0.0,
                0.0,
                K.GENERAL,
                0.0,
                *DEFAULT_QUADRATURE.nodes(),
                DEFAULT_QUADRATURE.tol,
                math.nan,
                out,
            )
            want = solve_turn(vehicle, soil, speed, radius, turn=turn).to_dict()
            got = verdict_dict(out)
            assert list(got.items()) == list(want.items())
            reasons.add(got["reason"])
    assert None in reasons and len(reasons) >= 2  # traversable and failing verdicts
