"""``tracked-env evaluate``'s flags: --env, --seed-base, --pretrained [NAME], --soils on the
terrain env (the patch palette) with the planner among the baselines, and the cost budget
(summary.csv's cost_limit column, report.md's cost against the limit)."""

import csv
import math
import shutil

import numpy as np
import pytest
import yaml
from scipy import stats

from tracked_env.agents import policy as policy_module
from tracked_env.agents.evaluation import (
    EVAL_SEED_BASE,
    HELD_OUT_SOILS,
    TERRAIN_ENV,
    evaluation_episodes,
    run_policies,
)
from tracked_env.agents.evaluation.metrics import cost_against_limit, mean_interval
from tracked_env.agents.policy import DEFAULT_PRETRAINED, PRETRAINED_DIR, PPOPolicy, policy_config
from tracked_env.baselines import make_policy
from tracked_env.cli import main
from tracked_env.config import ConfigError

TINY = """\
env_id: {env_id}
env_kwargs: {{max_steps: {max_steps}}}
algo: ppo_lagrangian
cost_limit: 2.0
n_envs: 2
vec_env: dummy
n_timesteps: 128
n_steps: 64
batch_size: 64
n_epochs: 1
eval_freq: 100000
n_eval_episodes: 1
save_freq: 100000
policy_kwargs: {{net_arch: [8]}}
"""


def _tiny_run(tmp, env_id, max_steps=20):
    from tracked_env.agents.train import train

    path = tmp / f"{env_id}.yaml"
    path.write_text(TINY.format(env_id=env_id, max_steps=max_steps))
    run_dir, status = train(path, runs_dir=tmp / "runs", progress_bar=False, verbose=0)
    assert status == "completed"
    return run_dir


@pytest.fixture(scope="module")
def lagrangian_run(tmp_path_factory):
    """A tiny PPO-Lagrangian run (cost_limit 2.0) on TrackedSoftSoil-v0."""
    return _tiny_run(tmp_path_factory.mktemp("lag"), "TrackedSoftSoil-v0")


@pytest.fixture(scope="module")
def terrain_run(tmp_path_factory):
    """A tiny PPO-Lagrangian run (cost_limit 2.0) on TrackedTerrain-v0."""
    return _tiny_run(tmp_path_factory.mktemp("terrain"), TERRAIN_ENV)


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _evaluate(capsys, *argv):
    code = main(["evaluate", *argv, "--no-progress"])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


# --------------------------------------------------------------------------- flags
@pytest.mark.parametrize(
    "argv, words",
    [
        (
            ["--seed-base", "-1"],
            "argument --seed-base: the first reset seed [-] must be an integer >= 0, got '-1'",
        ),
        (["--seed-base", "1.5"], "argument --seed-base"),
        (["--env", "CartPole-v1"], "argument --env: invalid choice: 'CartPole-v1'"),
        (["--env-kwargs", "[1]"], "argument --env-kwargs: must be a JSON object of env keywords, got '[1]'"),
        (["--env-kwargs", "{bad"], "argument --env-kwargs: must be a JSON object of env keywords"),
    ],
)
def test_bad_flags_are_named(argv, words, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--pretrained", *argv])
    assert exit_.value.code == 2 and words in capsys.readouterr().err


def test_flag_defaults_and_values():
    from tracked_env.cli import build_parser

    args = build_parser("evaluate").parse_args(["evaluate", "--pretrained"])
    assert (args.pretrained, args.seed_base, args.env) == (DEFAULT_PRETRAINED, None, None)  # EVAL_SEED_BASE
    args = build_parser("evaluate").parse_args(
        ["evaluate", "--pretrained", "terrain", "--seed-base", "0", "--env", TERRAIN_ENV]
    )
    assert (args.pretrained, args.seed_base, args.env) == ("terrain", 0, TERRAIN_ENV)


def test_evaluation_episodes_start_at_seed_base_and_check_it():
    assert [e.seed for e in evaluation_episodes(3, seed_base=7)] == [7, 8, 9]
    assert evaluation_episodes(8, seed_base=EVAL_SEED_BASE) == evaluation_episodes(8)  # the default
    for bad in (-1, 1.0, True, "7"):  # None: the default
        with pytest.raises(
            ValueError, match=r"seed_base \[-\] \(the first reset seed\) must be an integer >= 0"
        ):
            evaluation_episodes(3, seed_base=bad)
    with pytest.raises(
        ValueError, match="env_id must be one of TrackedSoftSoil-v0, TrackedSoftSoil-v1, TrackedTerrain-v0"
    ):
        evaluation_episodes(3, env_id="Pendulum-v1")


def test_unknown_pretrained_name_lists_the_shipped_ones(capsys):
    code, _, err = _evaluate(capsys, "--pretrained", "nope", "--episodes", "1")
    assert code == 2 and "--pretrained: no shipped policy 'nope'" in err and "available: soft_soil" in err


def test_env_other_than_the_policy_s_is_an_error_naming_both(capsys, lagrangian_run):
    code, _, err = _evaluate(capsys, "--pretrained", "--env", TERRAIN_ENV, "--episodes", "1")
    assert (
        code == 2 and f"--env {TERRAIN_ENV}: --pretrained soft_soil was trained on TrackedSoftSoil-v0" in err
    )
    code, _, err = _evaluate(capsys, "--run", str(lagrangian_run), "--env", TERRAIN_ENV, "--episodes", "1")
    assert code == 2 and f"--run {lagrangian_run} was trained on TrackedSoftSoil-v0, not {TERRAIN_ENV}" in err


def test_another_version_of_the_policy_s_env_is_a_cross_evaluation(capsys, tmp_path):
    """A v0 policy on v1: its own observation needs --env-kwargs (v1 adds the headroom entry);
    with it, the report names v1 and the keywords, and the physics is v1's (the ramp)."""
    code, _, err = _evaluate(
        capsys, "--pretrained", "--env", "TrackedSoftSoil-v1", "--episodes", "1", "--out", str(tmp_path / "a")
    )
    assert code == 2 and "--env-kwargs" in err and "(12,)" in err and "(13,)" in err
    code, printed, _ = _evaluate(
        capsys,
        "--pretrained",
        "--env",
        "TrackedSoftSoil-v1",
        "--episodes",
        "2",
        "--env-kwargs",
        '{"observe_headroom": false}',
        "--out",
        str(tmp_path / "b"),
    )
    assert code == 0, printed
    text = (tmp_path / "b" / "report.md").read_text()
    assert "environment: `TrackedSoftSoil-v1`" in text and '"observe_headroom": false' in text


# --------------------------------------------------------------------------- shipped policies
def test_the_shipped_soft_soil_policy_folder():
    folder = PRETRAINED_DIR / DEFAULT_PRETRAINED
    files = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    assert files == ["config.yaml", "model.zip", "vecnormalize.pkl"]
    assert sum((folder / f).stat().st_size for f in files) < 500_000
    assert policy_config(folder) == {
        "env_id": "TrackedSoftSoil-v0",
        "env_kwargs": {},
        "algo": "ppo",
        "cost_limit": None,
        "action_space": "continuous",
    }
    assert PPOPolicy.pretrained().cost_limit is None


def test_the_shipped_soft_soil_v1_policy_folder():
    folder = PRETRAINED_DIR / "soft_soil_v1"
    files = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    assert files == ["config.yaml", "model.zip", "vecnormalize.pkl"]
    assert sum((folder / f).stat().st_size for f in files) < 500_000
    assert policy_config(folder) == {
        "env_id": "TrackedSoftSoil-v1",
        "env_kwargs": {},
        "algo": "ppo",
        "cost_limit": None,
        "action_space": "continuous",
    }
    assert PPOPolicy.from_dir(folder).model.observation_space.shape == (13,)  # v1's, headroom last


@pytest.mark.slow
def test_the_shipped_v1_policy_reproduces_its_published_row(tmp_path, capsys):
    """docs/results.md, "PPO on TrackedSoftSoil-v1": 99.0 % on the 200 held-out episodes, the
    2 failures immobilised on sandy-loam-22; the ramp-aware oracle 100 % (its targets: the
    policy >= 0.97 x the oracle's success, <= 1 % physical failures)."""
    code, printed, _ = _evaluate(capsys, "--pretrained", "soft_soil_v1", "--out", str(tmp_path))
    assert code == 0, printed
    rows = {r["policy"]: r for r in _rows(tmp_path / "summary.csv")}
    ppo, oracle = rows["ppo-pretrained"], rows["oracle"]
    assert float(ppo["success_rate"]) == 0.99 and float(oracle["success_rate"]) == 1.0
    assert float(ppo["physical_failure_rate"]) == 0.01 and float(oracle["physical_failure_rate"]) == 0.0
    failed = [
        r
        for r in _rows(tmp_path / "episodes.csv")
        if r["policy"] == "ppo-pretrained" and r["outcome"] != "success"
    ]
    assert [(r["soil"], r["outcome"]) for r in failed] == [("sandy-loam-22", "immobilised")] * 2


SHIPPED_TERRAIN = {
    # name: (env id, test tasks, their success, physical failures) of docs/results.md,
    # "The shipped terrain policies" (the policy alone, the test split's first tasks)
    "terrain_easy": ("TrackedTerrainEasy-v1", 200, 0.70, 0.295),
    "terrain_medium": ("TrackedTerrainMedium-v1", 200, 0.08, 0.875),
    "terrain_hard": ("TrackedTerrainHard-v1", 100, 0.07, 0.90),
}


@pytest.mark.parametrize("name", SHIPPED_TERRAIN)
def test_the_shipped_terrain_policy_folders(name):
    folder = PRETRAINED_DIR / name
    files = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    assert files == ["config.yaml", "meta.json", "model.zip", "vecnormalize.pkl"]
    assert policy_config(folder)["env_id"] == SHIPPED_TERRAIN[name][0]
    meta = yaml.safe_load((folder / "meta.json").read_text())
    assert meta["status"] == "completed" and meta["timesteps"] > 0
    assert 0 < meta["wall_time_s"] <= 3 * 3600  # the recipe's budget: 3 h on 2 cores


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED_TERRAIN)
def test_a_shipped_terrain_policy_reproduces_its_published_row(name, tmp_path, capsys):
    _, episodes, success, failures = SHIPPED_TERRAIN[name]
    code, printed, _ = _evaluate(
        capsys, "--pretrained", name, "--baselines", "--episodes", str(episodes), "--out", str(tmp_path)
    )
    assert code == 0, printed
    (row,) = _rows(tmp_path / "summary.csv")
    assert int(row["episodes"]) == episodes and row["policy"] == "ppo-pretrained"
    assert float(row["success_rate"]) == success
    assert float(row["physical_failure_rate"]) == failures


def test_pretrained_default_is_soft_soil_and_seed_base_moves_the_episodes(tmp_path, capsys):
    outs = {}
    for name, argv in (
        ("default", ["--pretrained"]),
        ("named", ["--pretrained", "soft_soil"]),
        ("moved", ["--pretrained", "--seed-base", "123", "--episodes", "2"]),
    ):
        outs[name] = tmp_path / name
        code, printed, _ = _evaluate(capsys, "--episodes", "4", *argv, "--out", str(outs[name]))
        assert code == 0 and "ppo-pretrained: success" in printed and "oracle: success" in printed
    default, named = (_rows(outs[k] / "summary.csv") for k in ("default", "named"))
    assert default == named and [r["cost_limit"] for r in default] == ["", "", "", ""]
    assert list(default[0])[-2:] == ["cost_limit", "success_vs_planner_matched"]  # new columns last
    assert [r["success_vs_planner_matched"] for r in default] == ["", "", "", ""]  # no matched planner
    assert float(default[0]["success_rate"]) >= 0.75  # 3 of 4 at least
    seeds = {
        k: [int(r["seed"]) for r in _rows(outs[k] / "episodes.csv") if r["policy"] == "oracle"] for k in outs
    }
    assert seeds["default"] == [EVAL_SEED_BASE + k for k in range(4)]
    assert seeds["moved"] == [123, 124]
    report = (outs["moved"] / "report.md").read_text()
    assert "reset seeds 123..124 (below EVAL_SEED_BASE 2000000: may overlap training" in report
    # other seeds, other goals
    goals = {
        k: [
            (r["goal_x_m"], r["goal_y_m"]) for r in _rows(outs[k] / "episodes.csv") if r["policy"] == "oracle"
        ][:2]
        for k in ("default", "moved")
    }
    assert goals["default"][0] != goals["moved"][0] and goals["default"][1] != goals["moved"][1]


def test_a_shipped_terrain_policy_is_found_and_evaluated_on_its_env(
    tmp_path, monkeypatch, terrain_run, capsys
):
    """agents/pretrained/terrain/ (here a tiny run copied into a stand-in folder) is picked up
    by name, with its own env and cost_limit."""
    root = tmp_path / "pretrained"
    shutil.copytree(PRETRAINED_DIR / DEFAULT_PRETRAINED, root / DEFAULT_PRETRAINED)
    (root / "terrain").mkdir()
    for f in ("model.zip", "vecnormalize.pkl"):
        shutil.copy(terrain_run / f, root / "terrain" / f)
    (root / "terrain" / "config.yaml").write_text(
        yaml.safe_dump(
            {
                "env_id": TERRAIN_ENV,
                "env_kwargs": {"max_steps": 10},
                "algo": "ppo_lagrangian",
                "cost_limit": 2.0,
            }
        )
    )
    monkeypatch.setattr(policy_module, "PRETRAINED_DIR", root)
    assert policy_module.pretrained_names() == ["soft_soil", "terrain"]
    out = tmp_path / "out"
    code, printed, _ = _evaluate(
        capsys, "--pretrained", "terrain", "--episodes", "2", "--out", str(out), "--soils", "kar-dry-sand"
    )
    assert code == 0 and "planner: success" in printed and "(limit 2)" in printed
    rows = {r["policy"]: r for r in _rows(out / "summary.csv")}
    assert list(rows) == ["ppo-pretrained", "random", "naive", "oracle", "planner"]
    assert rows["ppo-pretrained"]["cost_limit"] == "2" and rows["planner"]["cost_limit"] == ""
    assert f"environment: `{TERRAIN_ENV}`" in (out / "report.md").read_text()


def test_a_bad_policy_config_is_named(tmp_path):
    (tmp_path / "config.yaml").write_text("env_id: TrackedSoftSoil-v0\nalgo: ppo_lagrangian\n")
    with pytest.raises(
        ConfigError,
        match=r"cost_limit \[cost per episode\] is set exactly when algo is "
        r"ppo_lagrangian",
    ):
        policy_config(tmp_path)
    (tmp_path / "config.yaml").write_text("env_id: TrackedSoftSoil-v0\ncost_limt: 1.0\n")
    with pytest.raises(ConfigError, match="unknown key"):
        policy_config(tmp_path)


# --------------------------------------------------------------------------- cost budget
def test_mean_interval_is_scipy_s_t_interval():
    x = np.random.default_rng(0).exponential(2.0, 30)
    lo, hi = stats.t.interval(0.95, x.size - 1, loc=x.mean(), scale=stats.sem(x))
    np.testing.assert_allclose(mean_interval(x), (lo, hi), rtol=1e-12)
    assert mean_interval([3.0, 3.0, 3.0]) == (3.0, 3.0)
    assert all(math.isnan(v) for v in mean_interval([1.0]))


class _Run:  # a PolicyEpisode's cost only
    def __init__(self, cost):
        self.run = type("Episode", (), {"cost": cost})()


def test_cost_against_limit_verdicts():
    # costs 1, 2, 3: mean 2, sd 1, half width t(0.975, 2) / sqrt(3) = 4.302653 / 1.732051 = 2.484138
    b = cost_against_limit([_Run(c) for c in (1.0, 2.0, 3.0)], 2.5)
    assert b["episode_cost"] == 2.0 and b["ci_low"] == 0.0  # 2 - 2.484 clipped at 0
    assert b["ci_high"] == pytest.approx(4.484138, abs=1e-6)
    assert (b["verdict"], b["certain"]) == ("met", False)
    b = cost_against_limit([_Run(c) for c in (4.0, 5.0, 5.0, 4.0)], 2.0)
    assert (b["verdict"], b["certain"]) == ("violated", True)
    b = cost_against_limit([_Run(1.0)] * 5, 1.0)  # exactly at the limit: met
    assert (b["verdict"], b["certain"]) == ("met", True)


def test_a_constrained_run_reports_its_cost_limit(lagrangian_run, tmp_path, capsys):
    out = tmp_path / "out"
    code, printed, _ = _evaluate(capsys, "--run", str(lagrangian_run), "--episodes", "3", "--out", str(out))
    assert code == 0 and "ppo: success" in printed and "(limit 2)" in printed
    rows = {r["policy"]: r for r in _rows(out / "summary.csv")}
    assert rows["ppo"]["cost_limit"] == "2" and all(
        rows[b]["cost_limit"] == "" for b in ("random", "naive", "oracle")
    )
    cost = float(rows["ppo"]["episode_cost"])
    episodes = [float(r["cost"]) for r in _rows(out / "episodes.csv") if r["policy"] == "ppo"]
    assert cost == pytest.approx(sum(episodes) / 3, abs=1e-5)
    report = (out / "report.md").read_text()
    verdict = "met" if cost <= 2.0 else "violated"
    assert (
        "## Cost against the limit" in report
        and f"cost_limit 2 [cost per episode]: budget **{verdict}**" in report
    )


def test_a_multi_seed_folder_carries_the_cost_limit_into_seeds_csv(lagrangian_run, tmp_path, capsys):
    for k in (0, 1):
        shutil.copytree(lagrangian_run, tmp_path / "multi" / f"seed_{k}")
    out = tmp_path / "out"
    code, _, _ = _evaluate(
        capsys, "--run", str(tmp_path / "multi"), "--episodes", "2", "--out", str(out), "--seed-base", "5"
    )
    assert code == 0
    rows = _rows(out / "seeds.csv")
    assert [(r["seed"], r["policy"], r["cost_limit"]) for r in rows if r["policy"] in ("ppo", "oracle")] == [
        ("0", "ppo", "2"),
        ("0", "oracle", ""),
        ("1", "ppo", "2"),
        ("1", "oracle", ""),
    ]
    assert {int(r["seed"]) for r in _rows(out / "seed_0" / "episodes.csv")} == {5, 6}
    assert [r["policy"] for r in _rows(out / "aggregate.csv")] == ["ppo", "random", "naive", "oracle"]


# --------------------------------------------------------------------------- terrain
def test_terrain_splits_force_patch_palettes():
    eps = evaluation_episodes(4, env_id=TERRAIN_ENV)
    assert [(e.split, e.soil, e.palette) for e in eps] == [("drawn", None, None)] * 3 + [
        ("held-out", None, HELD_OUT_SOILS)
    ]
    given = evaluation_episodes(2, soils=["kar-dry-sand", "lean-clay-22"], env_id=TERRAIN_ENV)
    assert {(e.split, e.soil, e.palette) for e in given} == {
        ("given", None, ("kar-dry-sand", "lean-clay-22"))
    }
    runs = run_policies(
        {"random": lambda env: make_policy("random", env, seed=0)},
        {"max_steps": 5},
        eps,
        env_id=TERRAIN_ENV,
        progress=False,
    )
    from tracked_env.envs.soils import soil_entry_names
    from tracked_env.envs.terrain_config import default_soils

    default = soil_entry_names(default_soils())
    for r in runs:  # the start soil comes from the episode's palette
        assert r.run.soil_name in (HELD_OUT_SOILS if r.episode.palette else default)


def test_baselines_chooses_the_baselines_and_none_leaves_the_policy_alone(terrain_run, tmp_path, capsys):
    rows = {}
    for name, flags in (("one", ["--baselines", "oracle"]), ("none", ["--baselines"])):
        out = tmp_path / name
        code, printed, _ = _evaluate(
            capsys,
            "--run",
            str(terrain_run),
            "--episodes",
            "1",
            "--out",
            str(out),
            "--soils",
            "kar-dry-sand",
            *flags,
        )
        assert code == 0 and "ppo: success" in printed
        rows[name] = [r["policy"] for r in _rows(out / "summary.csv")]
    assert rows == {"one": ["ppo", "oracle"], "none": ["ppo"]}
    with pytest.raises(SystemExit):
        _evaluate(capsys, "--run", str(terrain_run), "--baselines", "sage")
    assert "argument --baselines: invalid choice: 'sage'" in capsys.readouterr().err


def test_terrain_evaluation_with_a_palette_runs_the_planner(terrain_run, tmp_path, capsys):
    out = tmp_path / "out"
    code, printed, _ = _evaluate(
        capsys,
        "--run",
        str(terrain_run),
        "--env",
        TERRAIN_ENV,
        "--episodes",
        "2",
        "--soils",
        "kar-dry-sand",
        "ehlert-sandy-loam",
        "--out",
        str(out),
    )
    assert code == 0 and "planner: success" in printed
    episodes = _rows(out / "episodes.csv")
    assert {r["policy"] for r in episodes} == {"ppo", "random", "naive", "oracle", "planner"}
    assert {r["soil"] for r in episodes} <= {"kar-dry-sand", "ehlert-sandy-loam"}
    assert {r["split"] for r in episodes} == {"given"}
    report = (out / "report.md").read_text()
    assert "terrain drawn with the patch palette given by --soils: ehlert-sandy-loam, kar-dry-sand" in report
