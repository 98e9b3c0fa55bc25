"""Training end to end: smoke run, run folder, TensorBoard scalars, reproducibility, Ctrl-C,
loading, evaluation report, and the shipped policy."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from tracked_env.agents.config import load_ppo_config
from tracked_env.agents.evaluation import evaluate, evaluation_episodes
from tracked_env.agents.policy import PPOPolicy
from tracked_env.agents.train import EXIT_INTERRUPTED, train

SMOKE = """\
n_envs: 2
n_timesteps: {steps}
seed: {seed}
n_steps: 128
batch_size: 64
n_epochs: 2
eval_freq: 512
n_eval_episodes: 2
save_freq: 512
policy_kwargs: {{net_arch: [16, 16]}}
"""


def _config(tmp_path, name="smoke", steps=1024, seed=3):
    path = tmp_path / f"{name}.yaml"
    path.write_text(SMOKE.format(steps=steps, seed=seed))
    return path


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("train")
    run_dir, status = train(_config(tmp), runs_dir=tmp / "runs", progress_bar=False, verbose=0)
    return run_dir, status


def test_smoke_run_writes_the_run_folder(smoke_run, tmp_path):
    run_dir, status = smoke_run
    assert status == "completed"
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "config.yaml",
        "meta.json",
        "eval/evaluations.npz",
        "checkpoints/ppo_1024_steps.zip",
        "checkpoints/ppo_vecnormalize_1024_steps.pkl",
        "best/best_model.zip",
    ):
        assert (run_dir / name).is_file(), name
    meta = json.loads((run_dir / "meta.json").read_text())
    assert meta["seed"] == 3 and meta["status"] == "completed" and meta["timesteps"] == 1024
    assert meta["versions"]["tracked-env"] and meta["versions"]["stable-baselines3"]
    assert meta["git_commit"] is None or len(meta["git_commit"].split("-")[0]) == 40
    # the stored config is the fully resolved one and loads as a config again
    stored = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert stored == load_ppo_config(run_dir / "config.yaml")
    assert stored["n_steps"] == 128 and stored["gamma"] == 0.99  # given and default
    log = np.load(run_dir / "eval" / "evaluations.npz")
    assert list(log["timesteps"]) == [512, 1024] and log["successes"].shape == (2, 2)


def test_tensorboard_has_safety_and_failure_scalars(smoke_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run_dir, _ = smoke_run
    (events,) = (run_dir / "tb").glob("ppo_*")
    acc = EventAccumulator(str(events))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    assert {
        "safety/episode_cost",
        "safety/cost_rate",
        "safety/success_rate",
        "failures/immobilised",
        "failures/rollover",
        "failures/lateral_skid",
        "failures/inner_track_skid",
        "eval/success_rate",
    } <= tags
    shares = [
        acc.Scalars(f"failures/{r}")[-1].value
        for r in ("immobilised", "rollover", "lateral_skid", "inner_track_skid")
    ]
    assert all(0.0 <= s <= 1.0 for s in shares) and sum(shares) <= 1.0 + 1e-6


def test_load_and_evaluate_produces_a_report(smoke_run, tmp_path):
    run_dir, _ = smoke_run
    policy = PPOPolicy.from_dir(run_dir)
    import gymnasium

    env = gymnasium.make("TrackedSoftSoil-v0")
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0) and state is None
    # the stored statistics are applied: the normalised observation differs from the raw one
    assert not np.allclose(policy.normalize(obs), obs)
    env.close()

    out = tmp_path / "report"
    report = evaluate(
        policy,
        {},
        out,
        episodes=evaluation_episodes(4),
        training_log=run_dir / "eval" / "evaluations.npz",
        progress=False,
    )
    text = report.read_text()
    for name in (
        "| ppo |",
        "| random |",
        "| naive |",
        "| oracle |",
        "## Agreement",
        "Success by split",
        "gonogo_maps.png",
        "trajectories.png",
        "training_curve.png",
    ):
        assert name in text, name
    for name in ("gonogo_maps.png", "trajectories.png", "margins.png", "training_curve.png"):
        assert (out / name).stat().st_size > 10_000, name
    with open(out / "episodes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 * 4
    assert {r["policy"] for r in rows} == {"ppo", "random", "naive", "oracle"}
    with open(out / "steps.csv", newline="") as fh:
        steps = list(csv.DictReader(fh))
    assert len(steps) == sum(int(r["steps"]) for r in rows)


def test_same_config_and_seed_give_the_same_parameters(smoke_run, tmp_path):
    import torch
    from stable_baselines3 import PPO

    run_dir, _ = smoke_run
    again, _ = train(_config(tmp_path), runs_dir=tmp_path / "runs", progress_bar=False, verbose=0)
    other, _ = train(
        _config(tmp_path, "other", seed=4), runs_dir=tmp_path / "runs", progress_bar=False, verbose=0
    )
    a, b, c = (PPO.load(d / "model.zip").policy.state_dict() for d in (run_dir, again, other))
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)
    la, lb = (np.load(d / "eval" / "evaluations.npz") for d in (run_dir, again))
    assert np.array_equal(la["results"], lb["results"])


def test_ctrl_c_saves_a_checkpoint_and_exits_cleanly(tmp_path):
    cfg = _config(tmp_path, "long", steps=10_000_000)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tracked_env.cli",
            "train",
            "--config",
            str(cfg),
            "--runs-dir",
            str(tmp_path / "runs"),
            "--no-progress",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        cwd=tmp_path,
    )
    first = tmp_path / "runs" / "long" / "checkpoints" / "ppo_512_steps.zip"
    deadline = time.monotonic() + 120
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert first.exists(), proc.communicate()[1] if proc.poll() is not None else "no checkpoint"
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole group
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED, err
    assert "Traceback" not in err
    meta = json.loads((tmp_path / "runs" / "long" / "meta.json").read_text())
    assert meta["status"] == "interrupted" and 512 <= meta["timesteps"] < 10_000_000
    saved = list((tmp_path / "runs" / "long" / "checkpoints").glob("ppo_interrupted_*_steps.zip"))
    assert len(saved) == 1 and f"_{meta['timesteps']}_" in saved[0].name
    assert PPOPolicy.from_dir(tmp_path / "runs" / "long").predict(np.zeros(12, np.float32))[0].shape == (2,)


def test_a_log_file_gets_no_progress_frames(tmp_path):
    # the README's commands with their output sent to a file: no progress bar frames
    cfg = _config(tmp_path, "logged", steps=256)
    with open(tmp_path / "log", "w") as log:
        subprocess.run(
            [
                sys.executable,
                "-m",
                "tracked_env.cli",
                "train",
                "--config",
                str(cfg),
                "--runs-dir",
                str(tmp_path / "runs"),
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            cwd=tmp_path,
            check=True,
            timeout=300,
        )
        subprocess.run(
            [
                sys.executable,
                "-m",
                "tracked_env.cli",
                "evaluate",
                "--run",
                str(tmp_path / "runs" / "logged"),
                "--episodes",
                "2",
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            cwd=tmp_path,
            check=True,
            timeout=300,
        )
    text = (tmp_path / "log").read_text()
    assert "completed: 256 steps" in text and "ppo: success" in text
    assert "\r" not in text and "\x1b[" not in text  # no carriage-return frames, no cursor codes


def test_cli_reports_config_errors_before_training(tmp_path, capsys):
    from tracked_env.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("n_timesteps: 100\nlearning_rte: 0.1\n")
    assert main(["train", "--config", str(bad), "--runs-dir", str(tmp_path / "runs")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml: unknown key(s) learning_rte" in err and "Traceback" not in err
    assert not (tmp_path / "runs").exists()


def test_rollouts_run_on_one_torch_thread_and_updates_on_the_configs():
    """torch_threads 2: the RolloutThreadsCallback (create_callbacks' last) keeps torch to 1
    thread while a rollout is collected and gives the updates 2; with 1 there is none."""
    import torch as th
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    from tracked_env.agents.callbacks import RolloutThreadsCallback
    from tracked_env.agents.config import validate_ppo_config
    from tracked_env.agents.train import thread_callbacks

    seen = {"rollout": set(), "train": set()}

    class Spy(BaseCallback):
        def _on_step(self) -> bool:
            seen["rollout"].add(th.get_num_threads())
            return True

    class Recording(PPO):
        def train(self) -> None:
            seen["train"].add(th.get_num_threads())
            super().train()

    cfg = validate_ppo_config({"n_timesteps": 64, "torch_threads": 2}, "x.yaml")
    (callback,) = thread_callbacks(cfg)
    assert isinstance(callback, RolloutThreadsCallback) and callback.threads == 2
    assert thread_callbacks({**cfg, "torch_threads": 1}) == []
    before = th.get_num_threads()
    try:
        th.set_num_threads(2)
        model = Recording(
            "MlpPolicy",
            make_vec_env("Pendulum-v1", n_envs=2, seed=0),
            n_steps=16,
            batch_size=32,
            n_epochs=1,
            seed=0,
            device="cpu",
        )
        model.learn(64, callback=[callback, Spy()])
        assert seen == {"rollout": {1}, "train": {2}}
        assert th.get_num_threads() == 2
    finally:
        th.set_num_threads(before)


def test_env_kwargs_replace_the_config_s_and_the_run_stores_them(tmp_path):
    """``--env-kwargs``: each key replaces the config's (None kept as a value, where a
    derived config's null would remove the key), the run's config.yaml stores the result,
    and ``--resume`` (which reads that file) refuses the flag."""
    from tracked_env.agents.train import read_hyperparameters
    from tracked_env.cli import main

    (tmp_path / "base.yaml").write_text(
        "n_timesteps: 64\nenv_id: TrackedTerrainEasy-v1\nenv_kwargs: {accel_max_m_s2: 1.5, max_steps: 30}\n"
    )
    derived = tmp_path / "derived.yaml"
    derived.write_text("base: base.yaml\nenv_kwargs: {max_steps: null, task_bank: null}\n")
    assert read_hyperparameters(derived)["env_kwargs"] == {"accel_max_m_s2": 1.5}
    cfg = read_hyperparameters(derived, {"task_bank": None, "max_steps": 40})
    assert cfg["env_kwargs"] == {"accel_max_m_s2": 1.5, "task_bank": None, "max_steps": 40}
    runs = tmp_path / "runs"
    smoke = str(_config(tmp_path, steps=256))
    with pytest.raises(SystemExit) as exc:  # argparse's usage error
        main(["train", "--config", smoke, "--runs-dir", str(runs), "--env-kwargs", "[1]"])
    assert exc.value.code == 2
    assert (
        main(["train", "--config", smoke, "--runs-dir", str(runs), "--env-kwargs", '{"max_steps": -3}']) == 2
    )
    assert not runs.exists()  # refused before anything is written
    code = main(
        [
            "train",
            "--config",
            smoke,
            "--runs-dir",
            str(runs),
            "--no-progress",
            "--env-kwargs",
            '{"max_steps": 7, "failure_penalty": 5.0}',
        ]
    )
    assert code == 0
    stored = yaml.safe_load((runs / "smoke" / "config.yaml").read_text())
    assert stored["env_kwargs"]["max_steps"] == 7 and stored["env_kwargs"]["failure_penalty"] == 5.0
    assert main(["train", "--resume", str(runs / "smoke"), "--env-kwargs", '{"max_steps": 8}']) == 2


def test_the_training_curve_of_a_bank_env_is_on_its_validation_maps():
    from tracked_env.agents.train import validation_env_kwargs

    easy = {"env_id": "TrackedTerrainEasy-v1", "env_kwargs": {"num_maps": 10, "observation_format": "flat"}}
    assert validation_env_kwargs(easy) == {"observation_format": "flat", "split": "val"}
    fly = {"env_id": "TrackedTerrainEasy-v1", "env_kwargs": {"task_bank": None}}
    assert validation_env_kwargs(fly) == {"task_bank": None}
    assert validation_env_kwargs({"env_id": "TrackedSoftSoil-v1", "env_kwargs": {"max_steps": 5}}) == {
        "max_steps": 5
    }
