"""``tracked-env train --resume``: a run killed (SIGKILL), stopped by Ctrl-C or cut at a
periodic checkpoint and resumed ends with the same final model, VecNormalize statistics,
evaluations and best model, bit for bit, as the run trained without a break; for PPO and
PPO-Lagrangian (multiplier and PID state included) on the native vector env, DummyVecEnv
and SubprocVecEnv."""

import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest

from tracked_env.agents.train import ALREADY_COMPLETED, EXIT_INTERRUPTED, resume, train

TINY = """\
n_envs: 2
n_timesteps: {steps}
seed: 5
cost_penalty: 0.3
n_steps: 64
batch_size: 64
n_epochs: 2
eval_freq: 256
n_eval_episodes: 2
save_freq: 500
vec_env: {vec_env}
policy_kwargs: {{net_arch: [16, 16]}}
"""
LAGRANGIAN = "algo: ppo_lagrangian\ncost_limit: 0.5\nlagrangian: {update: pid, kp: 0.5, ki: 0.2}\n"
ROLLOUT = 2 * 64  # [steps] n_envs * n_steps: checkpoints fall on these boundaries


def _config(tmp_path, name, steps=2048, vec_env="native", extra=""):
    path = tmp_path / f"{name}.yaml"
    path.write_text(TINY.format(steps=steps, vec_env=vec_env) + extra)
    return path


def _zip_member(path, member):
    with zipfile.ZipFile(path) as z:
        return z.read(member)


def assert_same_run(a, b):
    """Final model (policy, optimizer, counters), VecNormalize statistics, evaluation log
    and best model of run folders ``a`` and ``b`` agree bit for bit."""
    from tracked_env.agents.config import load_ppo_config
    from tracked_env.agents.train import _algo

    for member in ("policy.pth", "policy.optimizer.pth"):
        assert _zip_member(a / "model.zip", member) == _zip_member(b / "model.zip", member), member
    algo = _algo(load_ppo_config(a / "config.yaml"))[0]
    ma, mb = (algo.load(d / "model.zip") for d in (a, b))
    assert (ma.num_timesteps, ma._n_updates) == (mb.num_timesteps, mb._n_updates)
    for key in ("_last_obs", "_last_original_obs", "_last_episode_starts"):
        assert np.array_equal(getattr(ma, key), getattr(mb, key)), key
    # Monitor's episode records, but for their wall time "t"
    assert [(e["r"], e["l"]) for e in ma.ep_info_buffer] == [(e["r"], e["l"]) for e in mb.ep_info_buffer]
    na, nb = (pickle.loads((d / "vecnormalize.pkl").read_bytes()) for d in (a, b))
    for rms in ("obs_rms", "ret_rms"):
        ra, rb = getattr(na, rms), getattr(nb, rms)
        assert np.array_equal(ra.mean, rb.mean) and np.array_equal(ra.var, rb.var) and ra.count == rb.count
    la, lb = (np.load(d / "eval" / "evaluations.npz") for d in (a, b))
    assert la.files == lb.files and all(np.array_equal(la[k], lb[k]) for k in la.files)
    assert _zip_member(a / "best" / "best_model.zip", "policy.pth") == _zip_member(
        b / "best" / "best_model.zip", "policy.pth"
    )


def _cut_at(run_dir, copy, steps):
    """``copy``: ``run_dir`` as a kill just after the checkpoint at ``steps`` leaves it
    (later checkpoints and the final model gone, status running; the eval log and best
    model of later steps stay, as they were written before the kill)."""
    shutil.copytree(run_dir, copy)
    for path in (copy / "checkpoints").iterdir():
        if int(path.name.split("_")[-2]) > steps:
            path.unlink()
    (copy / "model.zip").unlink()
    (copy / "vecnormalize.pkl").unlink()
    meta = json.loads((copy / "meta.json").read_text())
    meta.update(status="running", timesteps=None)
    (copy / "meta.json").write_text(json.dumps(meta))
    return copy


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted PPO run (native vector env)."""
    tmp = tmp_path_factory.mktemp("resume")
    run_dir, status = train(_config(tmp, "tiny"), runs_dir=tmp / "runs", progress_bar=False, verbose=0)
    assert status == "completed"
    return tmp, run_dir


def test_checkpoints_are_at_rollout_boundaries(reference):
    _, run_dir = reference
    steps = sorted(int(p.name.split("_")[-2]) for p in (run_dir / "checkpoints").glob("ppo_state_*"))
    # the first boundary at or after each multiple of save_freq (500), and the end
    assert steps == [512, 1024, 1536, 2048] and all(s % ROLLOUT == 0 for s in steps)


def _train_until_first_checkpoint(tmp, name, stdout):
    """Start the reference's config as run ``name`` in its own process group and wait (at
    most 120 s) until its first checkpoint (step 512) is written: (process, run folder,
    that checkpoint's state file)."""
    cfg = _config(tmp, "tiny")  # the same config, under another run name
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tracked_env.cli",
            "train",
            "--config",
            str(cfg),
            "--name",
            name,
            "--runs-dir",
            str(tmp / "runs"),
            "--no-progress",
        ],
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    run_dir = tmp / "runs" / name
    first = run_dir / "checkpoints" / "ppo_state_512_steps.pkl"
    deadline = time.monotonic() + 120
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    return proc, run_dir, first


def test_resume_after_sigkill_gives_the_uninterrupted_run(reference):
    tmp, ref = reference
    proc, killed, first = _train_until_first_checkpoint(tmp, "killed", subprocess.DEVNULL)
    os.killpg(proc.pid, signal.SIGKILL)  # a killed job (a machine's time limit): no handler runs
    proc.wait(timeout=30)
    assert first.exists(), proc.stderr.read()
    meta = json.loads((killed / "meta.json").read_text())
    assert meta["status"] == "running", "the run finished before the kill: nothing to resume"
    assert not (killed / "model.zip").exists()

    out = subprocess.run(
        [sys.executable, "-m", "tracked_env.cli", "train", "--resume", str(killed), "--no-progress"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    meta = json.loads((killed / "meta.json").read_text())
    step = meta["resumed_from"][0]
    assert meta["status"] == "completed" and meta["timesteps"] == 2048 and step % ROLLOUT == 0
    assert f"completed: 2048 steps (resumed from step {step})" in out.stdout
    assert_same_run(ref, killed)


def test_resume_after_ctrl_c_gives_the_uninterrupted_run(reference):
    tmp, ref = reference
    proc, stopped, _ = _train_until_first_checkpoint(tmp, "stopped", subprocess.PIPE)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_INTERRUPTED, err
    meta = json.loads((stopped / "meta.json").read_text())
    step = meta["timesteps"]
    assert meta["status"] == "interrupted" and 512 <= step < 2048 and step % ROLLOUT == 0
    assert (stopped / "checkpoints" / f"ppo_state_interrupted_{step}_steps.pkl").is_file()
    # model.zip of the interrupted run is the interrupted checkpoint's
    assert (stopped / "model.zip").read_bytes() == (
        stopped / "checkpoints" / f"ppo_interrupted_{step}_steps.zip"
    ).read_bytes()

    run_dir, status = resume(stopped, progress_bar=False, verbose=0)
    assert status == "completed"
    assert json.loads((stopped / "meta.json").read_text())["resumed_from"] == [step]
    assert_same_run(ref, stopped)


@pytest.mark.parametrize("algo, vec_env, cut", [("ppo_lagrangian", "native", 1024), ("ppo", "dummy", 512)])
def test_resume_from_a_periodic_checkpoint(tmp_path, algo, vec_env, cut):
    from tracked_env.agents.algos.ppo_lagrangian import PPOLagrangian

    extra = LAGRANGIAN if algo == "ppo_lagrangian" else ""
    ref, _ = train(
        _config(tmp_path, algo, vec_env=vec_env, extra=extra),
        runs_dir=tmp_path / "runs",
        progress_bar=False,
        verbose=0,
    )
    cut_dir = _cut_at(ref, tmp_path / "cut", cut)
    _, status = resume(cut_dir, progress_bar=False, verbose=0)
    assert status == "completed"
    assert json.loads((cut_dir / "meta.json").read_text())["resumed_from"] == [cut]
    assert_same_run(ref, cut_dir)
    # the later checkpoints are rewritten with the same policy
    for steps in (1536, 2048):
        name = f"checkpoints/ppo_{steps}_steps.zip"
        assert _zip_member(ref / name, "policy.pth") == _zip_member(cut_dir / name, "policy.pth")
    if algo == "ppo_lagrangian":  # the multiplier, its PID state and the episode cost sums
        a, b = (PPOLagrangian.load(d / "model.zip") for d in (ref, cut_dir))
        assert a.multiplier.n_updates > 0 and a.multiplier.value > 0.0
        assert vars(a.multiplier) == vars(b.multiplier)
        assert np.array_equal(a._episode_cost_sums, b._episode_cost_sums)


def test_resume_a_multi_seed_folder_resumes_its_unfinished_seeds(reference, capsys):
    from tracked_env.cli import main

    tmp, ref = reference
    parent = tmp / "multi"
    _cut_at(ref, parent / "seed_5", 1024)
    shutil.copytree(ref, parent / "seed_6")  # a finished seed
    assert main(["train", "--resume", str(parent), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "completed: 2048 steps (resumed from step 1024)" in printed
    assert f"{parent / 'seed_6'}: already completed, nothing to do" in printed
    assert_same_run(ref, parent / "seed_5")


def test_completed_run_no_checkpoint_and_bad_flags(reference, tmp_path, capsys):
    from tracked_env.cli import main

    _, ref = reference
    before = {p: p.stat().st_mtime_ns for p in ref.rglob("*")}
    assert resume(ref, progress_bar=False, verbose=0) == (ref, ALREADY_COMPLETED)
    assert {p: p.stat().st_mtime_ns for p in ref.rglob("*")} == before  # nothing touched

    bare = tmp_path / "bare"
    shutil.copytree(ref, bare)
    shutil.rmtree(bare / "checkpoints")
    (bare / "meta.json").write_text(json.dumps({"status": "running"}))
    with pytest.raises(FileNotFoundError, match="no checkpoint in .*save_freq = 500 steps"):
        resume(bare, progress_bar=False, verbose=0)
    assert main(["train", "--resume", str(bare)]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    assert main(["train", "--resume", str(ref), "--config", "x.yaml", "--seeds", "1"]) == 2
    assert "drop --config, --seeds" in capsys.readouterr().err
    assert main(["train", "--resume", str(tmp_path / "nowhere")]) == 2
    assert "no config.yaml there: not a run folder" in capsys.readouterr().err


def test_resume_a_subproc_run(tmp_path):
    # the worker envs (wrappers, Monitor and the env's Generator) come back in new workers
    ref, _ = train(
        _config(tmp_path, "sub", steps=1024, vec_env="subproc"),
        runs_dir=tmp_path / "runs",
        progress_bar=False,
        verbose=0,
    )
    cut_dir = _cut_at(ref, tmp_path / "cut", 512)
    assert resume(cut_dir, progress_bar=False, verbose=0) == (cut_dir, "completed")
    assert_same_run(ref, cut_dir)


def test_resume_warns_when_the_library_versions_changed(reference, tmp_path):
    _, ref = reference
    cut_dir = _cut_at(ref, tmp_path / "cut", 1536)
    meta = json.loads((cut_dir / "meta.json").read_text())
    meta["versions"]["torch"] = "0.0"
    (cut_dir / "meta.json").write_text(json.dumps(meta))
    with pytest.warns(UserWarning, match="library versions .* differ from the run's"):
        resume(cut_dir, progress_bar=False, verbose=0)
    assert_same_run(ref, cut_dir)  # the same libraries after all


CURRICULUM = "curriculum:\n  - {n_timesteps: 1000, env_kwargs: {failure_penalty: 5.0, soils: [lete-sand]}}\n"
"""One stage before the config's env: it ends at the first rollout boundary at or after
step 1000, 1024."""


def _stage_state(run_dir, steps):
    """(stage, the snapshot's first env) of the checkpoint at ``steps`` of a dummy-VecEnv run."""
    state = pickle.loads((run_dir / "checkpoints" / f"ppo_state_{steps}_steps.pkl").read_bytes())
    _, venv = state["vec_env"]
    return state["stage"], venv.envs[0].unwrapped


@pytest.fixture(scope="module")
def curriculum_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("curriculum")
    run_dir, status = train(
        _config(tmp, "stages", vec_env="dummy", extra=CURRICULUM),
        runs_dir=tmp / "runs",
        progress_bar=False,
        verbose=0,
    )
    assert status == "completed"
    return tmp, run_dir


def test_a_curriculum_trains_each_stage_on_its_envs(curriculum_run, tmp_path):
    _, run_dir = curriculum_run
    # the checkpoint at the stage's end (1024) holds the stage's envs, the later ones the config's
    for steps, stage, penalty in ((512, 0, 5.0), (1024, 0, 5.0), (1536, 1, 10.0), (2048, 1, 10.0)):
        got_stage, env = _stage_state(run_dir, steps)
        assert (got_stage, env.failure_penalty) == (stage, penalty), steps
        names = {e.soil.name for e in env.soils.entries}
        assert (names == {"lete-sand"}) == (stage == 0), steps
    assert json.loads((run_dir / "meta.json").read_text())["timesteps"] == 2048
    # the normalisation statistics carry on across the stages: all 2048 steps' observations
    # (2 per vector step) and the resets' are in them
    assert pickle.loads((run_dir / "vecnormalize.pkl").read_bytes()).obs_rms.count > 2048
    plain, _ = train(
        _config(tmp_path, "plain", vec_env="dummy"), runs_dir=tmp_path / "runs", progress_bar=False, verbose=0
    )
    assert _zip_member(plain / "model.zip", "policy.pth") != _zip_member(run_dir / "model.zip", "policy.pth")


@pytest.mark.parametrize("cut", [512, 1024, 1536])
def test_resume_a_curriculum_run(curriculum_run, tmp_path, cut):
    # mid-stage, at the stage's end (the next stage's envs are built and reset on resume) and after
    _, ref = curriculum_run
    cut_dir = _cut_at(ref, tmp_path / "cut", cut)
    assert resume(cut_dir, progress_bar=False, verbose=0) == (cut_dir, "completed")
    assert_same_run(ref, cut_dir)


def test_a_curriculum_without_observation_normalisation(tmp_path):
    extra = CURRICULUM + "normalize: {norm_obs: false, norm_reward: true}\n"
    run_dir, status = train(
        _config(tmp_path, "raw", steps=1280, extra=extra),
        runs_dir=tmp_path / "runs",
        progress_bar=False,
        verbose=0,
    )
    assert status == "completed"
    saved = pickle.loads((run_dir / "vecnormalize.pkl").read_bytes())
    assert not saved.norm_obs and saved.ret_rms.count > 1000  # the returns' statistics carried on
