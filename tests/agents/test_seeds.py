"""Multi-seed runs: tracked-env train --seeds (parallel processes, one run folder per seed,
the same result as a single run with that seed) and the evaluation across seeds."""

import csv
import json
import math

import numpy as np
import pytest
import yaml

from tracked_env.agents.evaluation.metrics import wilson_interval
from tracked_env.agents.policy import PPOPolicy
from tracked_env.agents.seeds import aggregate, seed_run_dirs, train_seeds
from tracked_env.agents.train import train
from tracked_env.cli import main

TINY = """\
env_kwargs: {max_steps: 30}
n_envs: 1
n_timesteps: 128
n_steps: 64
batch_size: 64
n_epochs: 1
eval_freq: 64
n_eval_episodes: 2
save_freq: 100000
vec_env: dummy
policy_kwargs: {net_arch: [16]}
seed: 0
"""


@pytest.fixture(scope="module")
def two_seeds(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("seeds")
    config = tmp / "tiny.yaml"
    config.write_text(TINY)
    lines = []
    results = train_seeds(config, [3, 5], runs_dir=tmp / "runs", echo=lines.append)
    return tmp, config, results, lines


def test_train_seeds_writes_one_run_folder_per_seed(two_seeds):
    tmp, _, results, lines = two_seeds
    assert {k: status for k, (_, status) in results.items()} == {3: "completed", 5: "completed"}
    assert seed_run_dirs(tmp / "runs" / "tiny") == {3: tmp / "runs/tiny/seed_3", 5: tmp / "runs/tiny/seed_5"}
    for k in (3, 5):
        run_dir = tmp / "runs" / "tiny" / f"seed_{k}"
        assert json.loads((run_dir / "meta.json").read_text())["seed"] == k
        assert yaml.safe_load((run_dir / "config.yaml").read_text())["seed"] == k
    assert lines == [
        f"seed 3: completed -> {tmp / 'runs/tiny/seed_3'}",
        f"seed 5: completed -> {tmp / 'runs/tiny/seed_5'}",
    ]


def test_a_seed_of_a_multi_seed_run_equals_a_single_run_with_that_seed(two_seeds, tmp_path):
    tmp, _, results, _ = two_seeds
    single = tmp_path / "single.yaml"
    single.write_text(TINY.replace("seed: 0", "seed: 5"))
    run_dir, _ = train(single, runs_dir=tmp_path, progress_bar=False, verbose=0)
    a = PPOPolicy.from_dir(run_dir).model.policy.state_dict()
    b = PPOPolicy.from_dir(results[5][0]).model.policy.state_dict()
    c = PPOPolicy.from_dir(results[3][0]).model.policy.state_dict()
    assert all(np.array_equal(a[key].numpy(), b[key].numpy()) for key in a)
    assert not all(np.array_equal(a[key].numpy(), c[key].numpy()) for key in a)  # seeds differ


def test_train_seeds_checks_before_starting(two_seeds):
    tmp, config, _, _ = two_seeds
    with pytest.raises(ValueError, match="distinct seeds"):
        train_seeds(config, [1, 1], runs_dir=tmp / "other")
    with pytest.raises(Exception, match=r"seed \[-\] must be"):
        train_seeds(config, [-1], runs_dir=tmp / "other")
    with pytest.raises(FileExistsError, match="seed_3 exists"):
        train_seeds(config, [3], runs_dir=tmp / "runs")
    assert not (tmp / "other").exists()


def test_aggregate_gives_the_mean_and_t_interval_across_seeds():
    rows = {
        k: [
            {
                "policy": "ppo",
                "episodes": "10",
                "success_rate": str(p),
                "physical_failure_rate": str(f),
                "cost_rate_per_step": "0.1",
                "episode_cost": str(c),
            }
        ]
        for k, p, f, c in ((0, 0.5, 0.3, 1.0), (1, 0.7, 0.2, 2.0), (2, 0.9, 0.1, 6.0))
    }
    (row,) = aggregate(rows)
    half = 4.302652729749464 * 0.2 / math.sqrt(3)  # t(0.975, 2 dof) x sample sd / sqrt(n)
    assert row["seeds"] == 3
    assert row["success_mean"] == pytest.approx(0.7, abs=1e-15)
    assert row["success_sd"] == pytest.approx(0.2, rel=1e-12)
    assert row["success_ci_low"] == pytest.approx(0.7 - half, rel=1e-12)
    assert row["success_ci_high"] == pytest.approx(0.7 + half, rel=1e-12)
    assert row["pooled_success"] == 21 / 30
    assert (row["pooled_ci_low"], row["pooled_ci_high"]) == wilson_interval(21, 30)
    assert row["physical_failure_rate_mean"] == pytest.approx(0.2)
    assert row["episode_cost_mean"] == pytest.approx(3.0)
    (one,) = aggregate({0: rows[0]})
    assert one["success_mean"] == 0.5 and math.isnan(one["success_ci_low"])
    assert "success_mean_vs_planner_matched" not in row  # no matched planner ran
    matched = {
        "policy": "planner_matched",
        "episodes": "10",
        "success_rate": "0.8",
        "physical_failure_rate": "0.1",
        "cost_rate_per_step": "0.1",
        "episode_cost": "2.0",
    }
    ppo, ref = aggregate({k: v + [matched] for k, v in rows.items()})
    assert ppo["success_mean_vs_planner_matched"] == pytest.approx(0.7 / 0.8, rel=1e-12)
    assert ref["success_mean_vs_planner_matched"] == 1.0


def test_evaluate_aggregates_a_multi_seed_run(two_seeds, capsys):
    tmp, _, _, _ = two_seeds
    out = tmp / "report"
    assert (
        main(
            [
                "evaluate",
                "--run",
                str(tmp / "runs" / "tiny"),
                "--episodes",
                "4",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    with open(out / "seeds.csv", newline="") as fh:
        per_seed = list(csv.DictReader(fh))
    with open(out / "aggregate.csv", newline="") as fh:
        agg = {r["policy"]: r for r in csv.DictReader(fh)}
    assert [(r["seed"], r["policy"]) for r in per_seed] == [
        (k, p) for k in ("3", "5") for p in ("ppo", "random", "naive", "oracle")
    ]
    for k in (3, 5):
        assert (out / f"seed_{k}" / "report.md").is_file()
    ppo = [float(r["success_rate"]) for r in per_seed if r["policy"] == "ppo"]
    assert float(agg["ppo"]["success_mean"]) == pytest.approx(np.mean(ppo))
    assert agg["ppo"]["seeds"] == "2" and float(agg["ppo"]["pooled_success"]) == pytest.approx(np.mean(ppo))
    # the baselines drive the same episodes with the same seeds: no spread across "seeds"
    assert float(agg["oracle"]["success_sd"]) == 0.0
    printed = capsys.readouterr().out
    assert "mean of 2 seeds" in printed and str(out / "aggregate.csv") in printed


def test_evaluate_rejects_a_folder_without_runs(tmp_path, capsys):
    assert main(["evaluate", "--run", str(tmp_path), "--no-progress"]) == 2
    assert "nor a multi-seed one" in capsys.readouterr().err


def test_the_baselines_run_once_for_the_seeds_of_a_folder(two_seeds, tmp_path, monkeypatch):
    import tracked_env.agents.evaluation as evaluation
    from tracked_env.agents.evaluation import evaluate, evaluation_episodes

    _, _, results, _ = two_seeds
    episodes = evaluation_episodes(4)
    calls = []
    real = evaluation.run_policies
    monkeypatch.setattr(
        evaluation,
        "run_policies",
        lambda policies, *a, **k: calls.append(tuple(policies)) or real(policies, *a, **k),
    )
    shared = {}
    for k in (3, 5):
        evaluate(
            PPOPolicy.from_dir(results[k][0]),
            {"max_steps": 30},
            tmp_path / f"cached_{k}",
            episodes=episodes,
            baseline_runs=shared,
            progress=False,
        )
    evaluate(
        PPOPolicy.from_dir(results[5][0]),
        {"max_steps": 30},
        tmp_path / "fresh",
        episodes=episodes,
        progress=False,
    )
    # each baseline runs on its own (each with its env kwargs: baseline_env_kwargs), once per
    # folder: the second seed reuses them, the fresh evaluation runs them again
    baselines = [("random",), ("naive",), ("oracle",)]
    assert calls == [("ppo",), *baselines, ("ppo",), ("ppo",), *baselines]
    # the reused baseline runs make the same report as running them again
    for name in ("episodes.csv", "summary.csv", "steps.csv"):
        assert (tmp_path / "cached_5" / name).read_text() == (tmp_path / "fresh" / name).read_text(), name
