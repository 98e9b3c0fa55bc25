"""The PPO YAML config: every key validated, errors before any training starts."""

from pathlib import Path

import numpy as np
import pytest

from tracked_env.agents.config import (
    MAX_STAGES,
    MAX_TRAIN_SEED,
    SCHEMA,
    curriculum_stages,
    deep_merge,
    load_ppo_config,
    load_raw_config,
    validate_ppo_config,
)
from tracked_env.agents.evaluation import EVAL_SEED_BASE, TRAINING_ONLY_KWARGS, evaluation_env_kwargs
from tracked_env.agents.train import EVAL_SEED_OFFSET, train
from tracked_env.config import ConfigError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.mark.parametrize("name", ["ppo.yaml", "ppo_quick.yaml"])
def test_shipped_configs_are_valid_and_complete(name):
    raw_keys = set(load_raw_config(CONFIGS / name))  # with the base merged in
    cfg = load_ppo_config(CONFIGS / name)
    assert set(cfg) == set(SCHEMA)
    # the shipped configs spell out every hyperparameter (nothing left to a default; the
    # budget keys belong to algo: ppo_lagrangian only; pretrain is opt-in, agents/imitation.py;
    # so are action_space: lattice and failure_cost: to_time_limit, agents/wrappers.py)
    assert set(SCHEMA) - raw_keys <= {
        "target_kl",
        "cost_limit",
        "lagrangian",
        "pretrain",
        "action_space",
        "failure_cost",
        "curriculum",
    }
    assert cfg["env_id"] == "TrackedSoftSoil-v0"
    assert cfg["vec_env"] == "native"
    # --pretrained evaluates with the default env: training may only change the soil draw
    # and the reward weights, never the spaces (observe_soil) or the task
    assert set(cfg["env_kwargs"]) <= set(TRAINING_ONLY_KWARGS)
    assert evaluation_env_kwargs(cfg["env_kwargs"]) == {}


def test_defaults_filled_and_normalize_bool():
    cfg = validate_ppo_config({"n_timesteps": 10, "normalize": False}, "x.yaml")
    assert cfg["normalize"] == {
        "norm_obs": False,
        "norm_reward": False,
        "clip_obs": 10.0,
        "clip_reward": 10.0,
    }
    assert cfg["policy_kwargs"]["net_arch"] == [64, 64]
    # resolved defaults are fresh objects, not the schema's
    cfg["env_kwargs"]["x"] = 1
    assert validate_ppo_config({"n_timesteps": 10}, "x.yaml")["env_kwargs"] == {}


@pytest.mark.parametrize(
    "data, message",
    [
        (
            {"n_timesteps": 10, "learning_rat": 1e-3, "gama": 0.9},
            "x.yaml: unknown key(s) learning_rat, gama; allowed keys: env_id",
        ),
        ({}, "x.yaml: missing required key(s) n_timesteps [steps]"),
        ({"n_timesteps": 10, "gamma": 1.5}, "x.yaml: gamma [-] must be in (0, 1], got 1.5"),
        ({"n_timesteps": 10, "learning_rate": "fast"}, "learning_rate [1/step] must be a number"),
        ({"n_timesteps": 2.5}, "n_timesteps [steps] must be an integer"),
        ({"n_timesteps": 10, "seed": MAX_TRAIN_SEED + 1}, "seed [-] must be in [0, 999999]"),
        (
            {"n_timesteps": 10, "vec_env": "threads"},
            "vec_env [-] must be one of 'native', 'subproc', 'dummy'",
        ),
        (
            {"n_timesteps": 10, "failure_cost": "once"},
            "x.yaml: failure_cost [-] must be one of 'step', 'to_time_limit'",
        ),
        ({"n_timesteps": 10, "policy_kwargs": {"net_arch": [64, 0]}}, "net_arch [units] must be"),
        (
            {"n_timesteps": 10, "policy_kwargs": {"activation": "tanh"}},
            "x.yaml: policy_kwargs: unknown key(s) activation",
        ),
        (
            {"n_timesteps": 10, "normalize": {"norm_obs": "yes"}},
            "x.yaml: normalize: norm_obs [-] must be true or false",
        ),
        (
            {"n_timesteps": 10, "n_envs": 2, "n_steps": 100, "batch_size": 64},
            "batch_size [steps] must divide n_steps * n_envs = 200",
        ),
        ({"n_timesteps": 10, "curriculum": {"n_timesteps": 5}}, "x.yaml: curriculum [-] must be a list"),
        (
            {"n_timesteps": 10, "curriculum": [{"n_timesteps": 5, "env": {}}]},
            "x.yaml: curriculum[0]: unknown key(s) env; allowed keys: n_timesteps, env_kwargs",
        ),
        (
            {"n_timesteps": 10, "curriculum": [{"n_timesteps": 5}, {"env_kwargs": {}}]},
            "x.yaml: curriculum[1]: missing required key(s) n_timesteps [steps]",
        ),
        (
            {"n_timesteps": 10, "curriculum": [{"n_timesteps": 4}, {"n_timesteps": 6}]},
            "x.yaml: curriculum: the stages' n_timesteps [steps] must sum to less than n_timesteps = 10 "
            "(the config's own env trains the rest), got 10",
        ),
        (
            {"n_timesteps": 100, "curriculum": [{"n_timesteps": 1}] * 9},
            "x.yaml: curriculum [stages] must have at most 8 stages, got 9",
        ),
    ],
)
def test_errors_name_file_and_key(data, message):
    with pytest.raises(ConfigError) as err:
        validate_ppo_config(data, "x.yaml")
    assert message in str(err.value)


def test_eval_seeds_are_disjoint_from_training_seeds():
    assert MAX_TRAIN_SEED + EVAL_SEED_OFFSET + 64 < EVAL_SEED_BASE
    # a curriculum's last stage's envs are seeded below the run's evaluation env
    assert MAX_STAGES * 64 + 63 < EVAL_SEED_OFFSET


def test_curriculum_stages_merge_over_the_config_env():
    cfg = validate_ppo_config(
        {
            "n_timesteps": 100,
            "env_kwargs": {"failure_penalty": 30.0, "noise_std": 0.01},
            "curriculum": [
                {"n_timesteps": 30, "env_kwargs": {"noise_std": None}},
                {"n_timesteps": 20, "env_kwargs": {"dt_s": 2.0}},
            ],
        },
        "x.yaml",
    )
    assert curriculum_stages(cfg) == [
        (30, {"failure_penalty": 30.0}),  # null: back to the env's default
        (50, {"failure_penalty": 30.0, "noise_std": 0.01, "dt_s": 2.0}),
        (100, {"failure_penalty": 30.0, "noise_std": 0.01}),
    ]
    assert curriculum_stages(validate_ppo_config({"n_timesteps": 100}, "x.yaml")) == [(100, {})]


def test_a_stage_must_keep_the_spaces_and_valid_env_kwargs(tmp_path):
    from tracked_env.agents.envs import check_env

    base = {"n_timesteps": 100, "env_id": "TrackedTerrain-v0", "env_kwargs": {"soils": None}}
    cfg = validate_ppo_config(
        {
            **base,
            "curriculum": [
                {"n_timesteps": 10, "env_kwargs": {"goal_distance_m": [20, 40]}},
                {"n_timesteps": 10, "env_kwargs": {"perception": "none"}},
            ],
        },
        "x.yaml",
    )
    with pytest.raises(
        ConfigError,
        match=r"x.yaml: curriculum\[1\]: env_kwargs change the observation space "
        r"\(shape \(135,\) against the config env's \(256,\)\); a stage must keep the policy's inputs",
    ):
        check_env(cfg, "x.yaml")
    cfg = validate_ppo_config(
        {**base, "curriculum": [{"n_timesteps": 10, "env_kwargs": {"dt_s": -1.0}}]}, "x.yaml"
    )
    with pytest.raises(
        ConfigError, match=r"x.yaml: curriculum\[0\]: env_kwargs rejected by the environment.*dt_s"
    ):
        check_env(cfg, "x.yaml")


def test_bad_yaml_and_bad_env_kwargs_fail_before_training(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("n_timesteps: 100\nn_envs: [2\n")
    with pytest.raises(ConfigError, match="bad.yaml: cannot read YAML"):
        train(bad, runs_dir=tmp_path / "runs")
    env_bad = tmp_path / "env_bad.yaml"
    env_bad.write_text(
        "n_timesteps: 100\nn_envs: 1\nn_steps: 64\nbatch_size: 64\nenv_kwargs: {speed_max_m_s: -1.0}\n"
    )
    with pytest.raises(ConfigError, match=r"env_bad.yaml: env_id/env_kwargs rejected.*speed_max_m_s"):
        train(env_bad, runs_dir=tmp_path / "runs")
    assert not (tmp_path / "runs").exists()  # nothing written, nothing trained


def test_existing_run_folder_is_not_replaced_silently(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("n_timesteps: 100\n")
    (tmp_path / "runs" / "c").mkdir(parents=True)
    (tmp_path / "runs" / "c" / "keep.txt").write_text("precious")
    with pytest.raises(FileExistsError, match="--overwrite"):
        train(cfg, runs_dir=tmp_path / "runs")
    assert (tmp_path / "runs" / "c" / "keep.txt").read_text() == "precious"


def test_cost_penalty_wrapper_terms_sum_to_the_reward():
    import gymnasium
    import numpy as np

    import tracked_env  # noqa: F401
    from tracked_env.agents.wrappers import CostPenalty

    plain, shaped = (
        gymnasium.make("TrackedSoftSoil-v0"),
        CostPenalty(gymnasium.make("TrackedSoftSoil-v0"), 0.5),
    )
    rng = np.random.default_rng(1)
    for env in (plain, shaped):
        env.reset(seed=11, options={"soil": "kar-dry-sand"})
    costs = 0
    for _ in range(30):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        _, r0, t0, u0, i0 = plain.step(action)
        _, r1, t1, u1, i1 = shaped.step(action)
        assert (t0, u0) == (t1, u1)
        assert r1 == pytest.approx(r0 - 0.5 * i0["cost"])
        assert r1 == pytest.approx(sum(i1["reward_terms"].values()))
        assert i1["reward_terms"]["cost_penalty"] == -0.5 * i0["cost"]
        costs += i0["cost"]
        if t0 or u0:
            for env in (plain, shaped):
                env.reset(seed=12)
    assert costs > 0  # the penalty was exercised
    with pytest.raises(ValueError, match="penalty"):
        CostPenalty(plain, -1.0)


def test_cost_to_time_limit_charges_the_steps_a_failure_ends():
    from tracked_env.agents.wrappers import cost_to_time_limit, horizon_steps

    assert (
        horizon_steps(200, None) == 200 and horizon_steps(200, 150) == 150 and horizon_steps(100, 300) == 100
    )
    got = cost_to_time_limit(np.array([True, True, False, True]), np.array([5, 200, 5, 1]), 200)
    assert got.tolist() == [195.0, 0.0, 0.0, 199.0]
    assert float(cost_to_time_limit(False, 3, 100)) == 0.0


def test_failure_cost_wrapper_adds_the_steps_left_to_a_failing_step_only():
    """FailureCost on TrackedSoftSoil-v1 (a 100-step limit): the same steps, rewards and
    env costs as the plain env; a step that ends its episode in a failure costs its env
    cost plus the steps left to the limit, every other step its env cost."""
    import gymnasium

    import tracked_env  # noqa: F401
    from tracked_env.agents.wrappers import FailureCost

    plain, shaped = gymnasium.make("TrackedSoftSoil-v1"), FailureCost(gymnasium.make("TrackedSoftSoil-v1"))
    assert shaped.horizon == 100
    rng = np.random.default_rng(3)
    failures = 0
    for episode in range(12):
        for env in (plain, shaped):
            env.reset(seed=40 + episode, options={"soil": "snow-us"})
        for step in range(1, 101):
            action = rng.uniform(-1, 1, 2).astype(np.float32)
            _, r0, t0, u0, i0 = plain.step(action)
            _, r1, t1, u1, i1 = shaped.step(action)
            assert (r0, t0, u0) == (r1, t1, u1) and i1["env_cost"] == i0["cost"]
            if t0 and not i0["is_success"]:
                assert i1["cost"] == i0["cost"] + 100 - step
                failures += 1
            else:
                assert i1["cost"] == i0["cost"]
            if t0 or u0:
                break
    assert failures >= 3  # the shaping was exercised


# ---- derived configs (base: ...) ------------------------------------------------------------
def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_quick_config_is_the_main_one_with_a_few_keys_changed():
    main, quick = load_ppo_config(CONFIGS / "ppo.yaml"), load_ppo_config(CONFIGS / "ppo_quick.yaml")
    changed = {k for k in SCHEMA if main[k] != quick[k]}
    assert changed == {
        "env_kwargs",
        "n_timesteps",
        "eval_freq",
        "n_eval_episodes",
        "save_freq",
        "n_envs",
        "n_steps",
    }
    assert quick["n_timesteps"] < main["n_timesteps"]
    # the same rollout size: ppo.yaml's native 32 x 64, the quick run's published 8 x 256
    assert quick["n_envs"] * quick["n_steps"] == main["n_envs"] * main["n_steps"] == 2048
    # the quick run trains on the env's default soils with the main run's failure penalty
    assert quick["env_kwargs"] == {"failure_penalty": main["env_kwargs"]["failure_penalty"]}


def test_base_overrides_and_deep_merges(tmp_path):
    _write(
        tmp_path / "base.yaml",
        "n_timesteps: 1000\nseed: 5\ngamma: 0.9\n"
        "env_kwargs: {failure_penalty: 30.0, max_steps: 50}\n"
        "policy_kwargs: {net_arch: [32, 32], log_std_init: -1.0}\n",
    )
    derived = _write(
        tmp_path / "sub" / "derived.yaml",
        "base: ../base.yaml\nseed: 7\n"
        "env_kwargs: {max_steps: 80, noise_std: 0.1}\npolicy_kwargs: {net_arch: [8]}\n",
    )
    cfg = load_ppo_config(derived)
    assert cfg["seed"] == 7 and cfg["n_timesteps"] == 1000 and cfg["gamma"] == 0.9  # override, kept
    assert cfg["env_kwargs"] == {"failure_penalty": 30.0, "max_steps": 80, "noise_std": 0.1}
    assert cfg["policy_kwargs"]["net_arch"] == [8]  # a list replaces, it does not merge
    assert cfg["policy_kwargs"]["log_std_init"] == -1.0
    assert "base" not in load_raw_config(derived)
    # a chain of bases, and null removing a base's key (back to its default)
    chained = _write(
        tmp_path / "chained.yaml",
        "base: sub/derived.yaml\ngamma: null\nenv_kwargs: {failure_penalty: null}\n",
    )
    cfg = load_ppo_config(chained)
    assert cfg["seed"] == 7 and cfg["gamma"] == SCHEMA["gamma"].default
    assert cfg["env_kwargs"] == {"max_steps": 80, "noise_std": 0.1}


def test_deep_merge_leaves_its_inputs_alone():
    base = {"a": {"b": [1, 2], "c": 1}, "d": 2}
    over = {"a": {"c": 3, "e": {"f": 4}}, "d": None}
    assert deep_merge(base, over) == {"a": {"b": [1, 2], "c": 3, "e": {"f": 4}}}
    assert base == {"a": {"b": [1, 2], "c": 1}, "d": 2}
    assert over == {"a": {"c": 3, "e": {"f": 4}}, "d": None}


def test_a_derived_config_is_validated_like_any_other(tmp_path):
    _write(tmp_path / "base.yaml", "n_timesteps: 1000\n")
    bad = _write(tmp_path / "bad.yaml", "base: base.yaml\nlearning_rat: 0.1\n")
    with pytest.raises(ConfigError, match="bad.yaml: unknown key.s. learning_rat"):
        load_ppo_config(bad)
    with pytest.raises(
        ConfigError,
        match=r"bad.yaml: base \[path relative to the config file\] "
        r"must be a string, got 3",
    ):
        load_ppo_config(_write(tmp_path / "bad.yaml", "base: 3\n"))


def test_missing_base_names_the_file_and_the_key(tmp_path):
    cfg = _write(tmp_path / "c.yaml", "base: nowhere.yaml\nn_timesteps: 10\n")
    with pytest.raises(ConfigError) as err:
        load_ppo_config(cfg)
    assert str(err.value).startswith(f"{cfg}: base [path relative to the config file]: ")
    assert str(tmp_path / "nowhere.yaml") in str(err.value) and "not found" in str(err.value)


def test_a_cycle_of_bases_is_an_error(tmp_path):
    _write(tmp_path / "a.yaml", "base: b.yaml\nn_timesteps: 10\n")
    _write(tmp_path / "b.yaml", "base: a.yaml\nseed: 1\n")
    with pytest.raises(ConfigError, match=r"a.yaml -> .*b.yaml -> .*a.yaml") as err:
        load_ppo_config(tmp_path / "a.yaml")
    assert "b.yaml: base [path relative to the config file]: cycle of bases" in str(err.value)
    with pytest.raises(ConfigError, match="cycle of bases"):
        load_ppo_config(_write(tmp_path / "self.yaml", "base: self.yaml\n"))


# ---- weighted training soils ------------------------------------------------------------------
WEIGHTED = """\
n_timesteps: 100
env_kwargs:
  soils:
    - dry-sand
    - {{soil: kar-dry-sand, name: kar-wet, ranges: {{cone_index_pa: [70.0e3, 95.0e3]}}{weight}}}
"""


def test_a_soil_weight_in_a_training_config_draws_like_repeated_entries(tmp_path):
    from tracked_env.agents.envs import check_env, make_env

    weighted = load_ppo_config(_write(tmp_path / "w.yaml", WEIGHTED.format(weight=", weight: 3")))
    check_env(weighted, "w.yaml")  # the env accepts it
    repeated = weighted["env_kwargs"]["soils"][:1] + 3 * [
        {k: v for k, v in weighted["env_kwargs"]["soils"][1].items() if k != "weight"}
    ]
    envs = [
        make_env(weighted["env_id"], **weighted["env_kwargs"]),
        make_env("TrackedSoftSoil-v0", soils=repeated),
    ]
    draws = [[(env.reset(seed=s)[1]["soil"], env.unwrapped.soil) for s in range(60)] for env in envs]
    assert draws[0] == draws[1]  # same entry, same perturbed soil, seed by seed
    names = [name for name, _ in draws[0]]
    assert 0.55 < names.count("kar-wet") / len(names) < 0.95  # 3 of 4 in expectation
    for env in envs:
        env.close()


def test_a_bad_soil_weight_fails_before_training(tmp_path):
    cfg = _write(tmp_path / "w0.yaml", WEIGHTED.format(weight=", weight: 0"))
    with pytest.raises(ConfigError, match=r"w0.yaml: env_id/env_kwargs rejected.*weight of 'kar-wet'"):
        train(cfg, runs_dir=tmp_path / "runs")
    assert not (tmp_path / "runs").exists()


# ---- layers ------------------------------------------------------------------------------------
def test_the_core_and_the_agents_command_flags_do_not_import_training(tmp_path):
    import subprocess
    import sys

    code = (
        "import sys\nimport tracked_env\nfrom tracked_env import cli\n"
        "for c in ('predict', 'train', 'evaluate', 'tune', 'study'):\n    cli.build_parser(c)\n"
        "print('\\n'.join(sys.modules))"
    )
    loaded = set(
        subprocess.run(
            [sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=tmp_path
        ).stdout.split()
    )
    assert "tracked_env.cli" in loaded and "tracked_env.agents.commands.train" in loaded
    heavy = {
        "tracked_env.agents.train",
        "tracked_env.agents.envs",
        "tracked_env.agents.callbacks",
        "torch",
        "stable_baselines3",
        "matplotlib",
    }
    assert not heavy & loaded, heavy & loaded


def test_every_shipped_config_loads():
    """Each YAML of configs/ (but the Zoo's file) is a valid training or tune config, with its
    base chain, env id and every key checked (agents/config.py)."""
    from pathlib import Path

    from tracked_env.agents.config import load_ppo_config
    from tracked_env.agents.tune import load_tune_config
    from tracked_env.config import load_yaml

    root = Path(__file__).resolve().parents[2] / "configs"
    paths = sorted(p for p in root.rglob("*.yaml"))
    assert len(paths) >= 20 and root / "ppo_v1.yaml" in paths
    for path in paths:
        if "search" in load_yaml(path):
            load_tune_config(path)
        else:
            assert load_ppo_config(path)["env_id"].startswith("Tracked"), path
