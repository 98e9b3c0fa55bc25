"""tracked-env tune: the search block's validation, the validation seeds, two workers sharing
a study on SQLite and on a PostgreSQL server started here, pruning, and the exported best
config training."""

import glob
import os
import pwd
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import optuna
import pytest
import yaml

from tracked_env.agents.config import MAX_TRAIN_SEED, load_ppo_config
from tracked_env.agents.evaluation import EVAL_SEED_BASE, evaluation_episodes
from tracked_env.agents.train import EVAL_SEED_OFFSET, train
from tracked_env.agents.tune import (
    VALIDATION_SEED_BASE,
    baseline_params,
    load_tune_config,
    progress_line,
    record_validation,
    trial_config,
    tune,
    validation_episodes,
)
from tracked_env.config import ConfigError

TINY = """\
env_id: TrackedSoftSoil-v0
env_kwargs: {max_steps: 30}
n_envs: 1
n_timesteps: 128
n_steps: 64
batch_size: 64
n_epochs: 1
eval_freq: 64
n_eval_episodes: 3
save_freq: 100000
vec_env: dummy
policy_kwargs: {net_arch: [16]}
"""

SEARCH = """\
search:
  learning_rate: {float: [1.0e-4, 1.0e-3], log: true}
  n_epochs: {int: [1, 2]}
  policy_kwargs.log_std_init: {float: [-3.0, 0.0]}
  env_kwargs.failure_penalty: {categorical: [10.0, 30.0]}
"""


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_search_block_is_parsed_and_applied(tmp_path):
    cfg, dims = load_tune_config(_write(tmp_path / "t.yaml", TINY + SEARCH))
    assert "search" not in cfg and cfg["n_timesteps"] == 128
    assert [(d.key, d.kind, d.low, d.high, d.log) for d in dims[:3]] == [
        ("learning_rate", "float", 1e-4, 1e-3, True),
        ("n_epochs", "int", 1, 2, False),
        ("policy_kwargs.log_std_init", "float", -3.0, 0.0, False),
    ]
    assert dims[3].choices == (10.0, 30.0)
    params = {
        "learning_rate": 5e-4,
        "n_epochs": 2,
        "policy_kwargs.log_std_init": -1.5,
        "env_kwargs.failure_penalty": 30.0,
    }
    out = trial_config(cfg, dims, params, 256, "t")
    assert (out["learning_rate"], out["n_epochs"], out["policy_kwargs"]["log_std_init"]) == (5e-4, 2, -1.5)
    assert out["env_kwargs"] == {"max_steps": 30, "failure_penalty": 30.0}
    assert out["n_timesteps"] == 256 and out["policy_kwargs"]["net_arch"] == [16]
    assert cfg["learning_rate"] == 3e-4 and cfg["env_kwargs"] == {"max_steps": 30}  # not changed


def test_lagrangian_options_are_searchable_in_a_constrained_config(tmp_path):
    text = TINY + (
        "algo: ppo_lagrangian\ncost_limit: 2.0\nlagrangian: {update: pid}\n"
        "search:\n  lagrangian.kp: {float: [0.01, 1.0], log: true}\n"
        "  lagrangian.ki: {float: [0.001, 0.1], log: true}\n"
    )
    cfg, dims = load_tune_config(_write(tmp_path / "c.yaml", text))
    out = trial_config(cfg, dims, {"lagrangian.kp": 0.5, "lagrangian.ki": 0.002}, None, "c")
    assert (out["lagrangian"]["kp"], out["lagrangian"]["ki"], out["lagrangian"]["update"]) == (
        0.5,
        0.002,
        "pid",
    )
    assert out["cost_limit"] == 2.0 and cfg["lagrangian"]["kp"] == 0.1  # the default, unchanged
    bad = _write(tmp_path / "bad.yaml", text.replace("lagrangian.ki:", "lagrangian.kq:"))
    with pytest.raises(ConfigError, match="searchable in lagrangian: lagrangian.update, lagrangian.lr"):
        load_tune_config(bad)
    bad = _write(tmp_path / "bad2.yaml", text.replace("[0.01, 1.0]", "[0.01, 2000.0]"))
    with pytest.raises(ConfigError, match=r"lagrangian.kp = 2000.0: .*kp \[1/cost\]"):
        load_tune_config(bad)


@pytest.mark.parametrize(
    "search, words",
    [
        ("search: {}", "search: expected a non-empty mapping"),
        ("search: {lerning_rate: {float: [0.1, 0.2]}}", "unknown config key 'lerning_rate'"),
        ("search: {seed: {int: [0, 9]}}", "search: seed: seed cannot be searched"),
        ("search: {cost_limit: {float: [1.0, 2.0]}}", "cost_limit cannot be searched (it is the constraint"),
        (
            "search: {lagrangian.kp: {float: [0.01, 1.0]}}",
            "cost_limit and lagrangian apply to algo: ppo_lagrangian only",
        ),
        (
            "search: {policy_kwargs.width: {int: [1, 2]}}",
            "searchable in policy_kwargs: policy_kwargs.net_arch",
        ),
        ("search: {policy_kwargs: {categorical: [{}]}}", "search: policy_kwargs: not a searchable key"),
        ("search: {gamma.x: {float: [0.9, 0.99]}}", "gamma is not a mapping"),
        ("search: {gamma: [0.9, 0.99]}", "search: gamma: expected a distribution"),
        ("search: {gamma: {uniform: [0.9, 0.99]}}", "expected exactly one of float, int, categorical"),
        ("search: {gamma: {float: [0.99, 0.9]}}", "float: expected [low, high]"),
        ("search: {gamma: {float: [0.9, .nan]}}", "float: expected [low, high]"),
        ("search: {n_epochs: {int: [1.5, 3]}}", "int: expected [low, high] with finite integers"),
        ("search: {n_epochs: {float: [1, 3]}}", "n_epochs is an integer key"),
        ("search: {ent_coef: {float: [0.0, 0.1], log: true}}", "log: true needs low > 0"),
        (
            "search: {gamma: {categorical: [0.9], log: true}}",
            "log must be true or false, for float and int only",
        ),
        ("search: {gamma: {categorical: []}}", "non-empty list of choices"),
        (
            "search: {learning_rate: {float: [1.0e-4, 2.0]}}",
            "search: learning_rate = 2.0: learning_rate [1/step]",
        ),
        ("search: {batch_size: {categorical: [64, 100]}}", "batch_size [steps] must divide"),
        (
            "search: {env_kwargs.failure_penalty: {float: [-1.0, 10.0]}}",
            "search: env_kwargs.failure_penalty = -1.0: env_id/env_kwargs rejected by the environment",
        ),
    ],
)
def test_bad_search_block_names_the_key(tmp_path, search, words):
    path = _write(tmp_path / "bad.yaml", TINY + search + "\n")
    with pytest.raises(ConfigError) as err:
        load_tune_config(path)
    assert str(path) in str(err.value) and words in str(err.value)


def test_training_rejects_a_search_block(tmp_path):
    """A tune config is not a training config: the search block is an unknown key there."""
    with pytest.raises(ConfigError, match="unknown key.*search"):
        load_ppo_config(_write(tmp_path / "t.yaml", TINY + SEARCH))


def test_validation_seeds_lie_between_training_and_held_out_seeds():
    episodes = validation_episodes(100)
    assert [e.seed for e in episodes] == list(range(VALIDATION_SEED_BASE, VALIDATION_SEED_BASE + 100))
    assert all(e.soil is None for e in episodes)  # the env's default soils, no held-out soil
    assert MAX_TRAIN_SEED + EVAL_SEED_OFFSET < VALIDATION_SEED_BASE
    largest = validation_episodes(EVAL_SEED_BASE - VALIDATION_SEED_BASE)[-1].seed
    assert largest < min(e.seed for e in evaluation_episodes())
    with pytest.raises(ValueError, match=r"validation episodes \[-\] must be an integer in \[1, 500000\]"):
        validation_episodes(EVAL_SEED_BASE - VALIDATION_SEED_BASE + 1)


def _run_workers(config: Path, storage: str, out: Path, n: int = 2) -> list[str]:
    """Start ``n`` ``tracked-env tune --trials 1`` processes at once on one study; their stdout."""
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "tracked_env.cli",
                "tune",
                "--config",
                str(config),
                "--trials",
                "1",
                "--storage",
                storage,
                "--study-name",
                "shared",
                "--out",
                str(out),
                "--seed",
                str(k),
                "--episodes",
                "5",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for k in range(n)
    ]
    outputs = [p.communicate(timeout=600) for p in procs]
    for p, (_, err) in zip(procs, outputs):
        assert p.returncode == 0, err
    return [o for o, _ in outputs]


def _check_shared_study(storage: str, out: Path, stdouts: list[str]) -> optuna.Study:
    study = optuna.load_study(study_name="shared", storage=storage)
    complete = [t for t in study.get_trials() if t.state == optuna.trial.TrialState.COMPLETE]
    assert sorted(t.number for t in complete) == [0, 1] and len(study.trials) == 2
    lines = [[line for line in s.splitlines() if line.startswith("trial ")] for s in stdouts]
    assert all(len(ls) == 1 for ls in lines)  # one progress line per worker, one trial each
    assert sorted(ls[0].split(":")[0] for ls in lines) == ["trial 0", "trial 1"]
    for t in complete:
        assert (out / f"trial_{t.number:04d}" / "model.zip").is_file()
        assert 0.0 <= t.value <= 1.0 and t.user_attrs["validation_episodes"] == 5
    return study


@pytest.fixture(scope="module")
def sqlite_study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tune_sqlite")
    config = _write(tmp / "tiny.yaml", TINY + SEARCH)
    storage = f"sqlite:///{tmp / 'tune.db'}"
    stdouts = _run_workers(config, storage, tmp / "out")
    return config, storage, tmp / "out", stdouts


def test_two_workers_share_a_sqlite_study(sqlite_study):
    _, storage, out, stdouts = sqlite_study
    _check_shared_study(storage, out, stdouts)


def test_exported_best_config_trains(sqlite_study, tmp_path):
    config, storage, out, _ = sqlite_study
    best = optuna.load_study(study_name="shared", storage=storage).best_trial
    text = (out / "best.yaml").read_text()
    assert f"# best trial {best.number} of study 'shared'" in text and "search" not in yaml.safe_load(text)
    cfg = load_ppo_config(out / "best.yaml")  # the normal config validation
    assert cfg["learning_rate"] == best.params["learning_rate"]
    assert cfg["policy_kwargs"]["log_std_init"] == best.params["policy_kwargs.log_std_init"]
    assert cfg["env_kwargs"]["failure_penalty"] == best.params["env_kwargs.failure_penalty"]
    assert cfg["n_epochs"] == best.params["n_epochs"] and cfg["n_timesteps"] == 128
    run_dir, status = train(out / "best.yaml", runs_dir=tmp_path, progress_bar=False, verbose=0)
    assert status == "completed" and (run_dir / "model.zip").is_file()
    assert load_ppo_config(run_dir / "config.yaml") == cfg


def test_pruning_stops_a_trial_below_the_median(tmp_path):
    """Trial 0 may take 40 segments to reach a goal circle 5-6 m away; trial 1 only one
    segment, at most 4.5 m (speed_max_m_s x dt_s): its success is exactly 0 at the first
    evaluation, below trial 0's there, so the median pruner (one startup trial) stops it."""
    config = _write(
        tmp_path / "prune.yaml",
        TINY.replace("{max_steps: 30}", "{goal_distance_m: [50.0, 51.0], goal_radius_m: 45.0}")
        + "search:\n  env_kwargs.max_steps: {categorical: [40, 1]}\n",
    )
    storage = f"sqlite:///{tmp_path / 'p.db'}"
    study = optuna.create_study(storage=storage, study_name="p", direction="maximize")
    study.enqueue_trial({"env_kwargs.max_steps": 40})
    study.enqueue_trial({"env_kwargs.max_steps": 1})
    lines = []
    study = tune(
        config,
        2,
        storage=storage,
        study_name="p",
        out=tmp_path / "out",
        episodes=5,
        startup_trials=1,
        echo=lines.append,
    )
    first, second = study.trials
    assert first.state == optuna.trial.TrialState.COMPLETE and first.intermediate_values[64] > 0.0
    assert second.state == optuna.trial.TrialState.PRUNED
    assert second.intermediate_values == {64: 0.0}  # stopped at its first evaluation
    assert lines[1].startswith("trial 1: pruned at step 64 (success 0.000)")
    assert "episode_cost" not in second.user_attrs  # no validation for a pruned trial
    assert "episode_cost" in first.user_attrs


# ---- PostgreSQL: a real server in a temporary folder -------------------------------------


def _pg_binary(name: str) -> str | None:
    """``name`` on PATH, else Debian's /usr/lib/postgresql/<version>/bin/<name>."""
    return shutil.which(name) or next(
        iter(sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"), reverse=True)), None
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def postgres_url():
    """A PostgreSQL server on a free localhost port with a trust-authenticated superuser
    ``tune``, stopped and removed afterwards. initdb refuses to run as root: as root the
    server runs as the ``postgres`` system user (runuser)."""
    initdb, pg_ctl = _pg_binary("initdb"), _pg_binary("pg_ctl")
    if not (initdb and pg_ctl):
        pytest.skip(
            "PostgreSQL server binaries (initdb, pg_ctl) not found on PATH or in "
            "/usr/lib/postgresql/*/bin (.ci/run installs them with apt-get)"
        )
    prefix, owner = [], None
    if os.geteuid() == 0:
        try:
            owner = pwd.getpwnam("postgres")
        except KeyError:
            pytest.skip("initdb refuses to run as root and there is no 'postgres' user to run it as")
        if not shutil.which("runuser"):
            pytest.skip("initdb refuses to run as root and runuser (util-linux) is missing")
        prefix = [shutil.which("runuser"), "-u", "postgres", "--"]
    tmp = Path(tempfile.mkdtemp(prefix="tracked-env-pg-"))  # not under pytest's root-only folder
    if owner is not None:
        os.chown(tmp, owner.pw_uid, owner.pw_gid)
    data, port = tmp / "data", _free_port()
    try:
        subprocess.run(
            [
                *prefix,
                initdb,
                "-D",
                str(data),
                "-U",
                "tune",
                "-A",
                "trust",
                "--no-sync",
                "--no-locale",
                "-E",
                "UTF8",
            ],
            check=True,
            capture_output=True,
        )
        subprocess.run(
            [
                *prefix,
                pg_ctl,
                "-D",
                str(data),
                "-l",
                str(tmp / "server.log"),
                "-w",
                "-o",
                f"-p {port} -k {tmp} -c listen_addresses=127.0.0.1",
                "start",
            ],
            check=True,
            capture_output=True,
        )
        yield f"postgresql+psycopg://tune@127.0.0.1:{port}/postgres"
    finally:
        if (data / "postmaster.pid").exists():
            subprocess.run(
                [*prefix, pg_ctl, "-D", str(data), "-m", "fast", "-w", "stop"], capture_output=True
            )
        shutil.rmtree(tmp, ignore_errors=True)


def test_two_workers_share_a_postgresql_study(postgres_url, tmp_path):
    config = _write(tmp_path / "tiny.yaml", TINY + SEARCH)
    stdouts = _run_workers(config, postgres_url, tmp_path / "out")
    _check_shared_study(postgres_url, tmp_path / "out", stdouts)
    assert "(postgresql+psycopg://tune@127.0.0.1:" in (tmp_path / "out" / "best.yaml").read_text()


@pytest.mark.parametrize("name", ["tune_terrain.yaml", "tune_quick.yaml", "tune_lagrangian.yaml"])
def test_shipped_tune_configs_load_with_their_baseline_inside_the_search(name):
    path = Path(__file__).resolve().parents[2] / "configs" / name
    cfg, dims = load_tune_config(path)
    params = baseline_params(cfg, dims, str(path))
    assert trial_config(cfg, dims, params, None, name) == cfg  # the baseline trial is the config itself


def test_baseline_trial_runs_the_configs_own_values_first(tmp_path):
    config = _write(
        tmp_path / "t.yaml",
        TINY.replace("{max_steps: 30}", "{max_steps: 30, failure_penalty: 10.0}")
        + SEARCH.replace("[10.0, 30.0]", "[30.0, 10.0]"),
    )
    storage = f"sqlite:///{tmp_path / 'b.db'}"
    study = tune(
        config,
        1,
        storage=storage,
        out=tmp_path / "out",
        episodes=2,
        baseline_trial=True,
        echo=lambda line: None,
    )
    assert study.trials[0].params == {
        "learning_rate": 3e-4,
        "n_epochs": 1,
        "policy_kwargs.log_std_init": 0.0,
        "env_kwargs.failure_penalty": 10.0,
    }
    bad = _write(tmp_path / "bad.yaml", TINY + SEARCH)  # failure_penalty unset: the env's default
    cfg, dims = load_tune_config(bad)
    with pytest.raises(
        ConfigError, match=r"outside the search distribution for \{'env_kwargs.failure_penalty': None\}"
    ):
        baseline_params(cfg, dims, str(bad))


def test_a_cost_limit_makes_the_best_trial_the_best_feasible_one():
    """With a cost limit of 2 per episode, the most successful trial (cost 5) is infeasible:
    the best trial is the feasible one with the higher success, and the lines say which."""
    results = [(0.9, 5.0), (0.6, 1.0), (0.7, 2.0), (0.5, 0.0)]  # (success, mean episode cost)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=0))
    lines = []
    study.optimize(
        lambda trial: record_validation(trial, *results[trial.number], 10, 2.0),
        n_trials=4,
        callbacks=[lambda s, t: lines.append(progress_line(s, t, 2.0))],
    )
    assert study.best_trial.number == 2 and study.best_value == 0.7  # cost 2.0 <= 2.0 is feasible
    assert [t.user_attrs["feasible"] for t in study.trials] == [False, True, True, True]
    assert lines[0].startswith("trial 0: success 0.900, episode cost 5 (above cost_limit 2) | no best yet")
    assert lines[2].startswith("trial 2: success 0.700, episode cost 2 (feasible) | best 0.700 (trial 2)")
