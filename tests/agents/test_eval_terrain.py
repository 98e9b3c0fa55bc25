"""The evaluation's TrackedTerrain-v0 parts: failures by terrain feature (failures.csv and the
report's table), the go/no-go along the path by ground, and the terrain maps; none of them
on TrackedSoftSoil-v0."""

import csv
import math

import gymnasium
import numpy as np
import pytest

from tracked_env import slope_limits
from tracked_env.agents.evaluation import (
    TERRAIN_ENV,
    EvalEpisode,
    PolicyEpisode,
    evaluate,
    evaluation_episodes,
    metrics,
    plots,
    report,
    run_policies,
)
from tracked_env.baselines import make_policy
from tracked_env.envs.episodes import run_episode
from tracked_env.envs.terrain_env import TrackedTerrainEnv
from tracked_env.physics.catalogue import load_soil
from tracked_env.terrain import Terrain, soft_kar_sand

RAMP_DEG = 20.0
START = (10.0, 20.0, 0.0)


def soft_ramp_terrain() -> Terrain:
    """60 m x 60 m: level Kar's dry sand up to x = 30 m, then a 20 deg ramp up along +x
    (Kar's vehicle climbs 25 deg on the sand), its soil turning to the soft Kar sand (climbs
    16 deg) from x = 34 m for y < 40 m."""
    xs = np.arange(61.0)
    x, y = np.meshgrid(xs, xs)
    heights = math.tan(math.radians(RAMP_DEG)) * np.maximum(0.0, x - 30.0)
    soil = ((x >= 34.0) & (y < 40.0)).astype(int)
    return Terrain(heights, soil, (load_soil("kar-dry-sand"), soft_kar_sand()), 1.0)


@pytest.fixture(scope="module")
def ramp():
    """The naive policy driving east up the ramp (and the random one on the same episode):
    (env, PolicyEpisodes)."""
    env = TrackedTerrainEnv(terrain=soft_ramp_terrain(), edge_margin_m=2.0)
    options = {"start": START, "goal": (45.0, 20.0), "speed": 2.0}
    ep = EvalEpisode(0, 0, None, "given")
    runs = [
        PolicyEpisode(
            name,
            ep,
            run_episode(env, make_policy(name, env, seed=0), seed=0, options=options, record=True),
            env.terrain.palette,
        )
        for name in ("naive", "random")
    ]
    yield env, runs
    env.close()


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_weak_soils_are_those_climbing_less_than_the_palette_median():
    env = TrackedTerrainEnv()
    env.reset(seed=0)
    palette = env.terrain.palette
    weak = metrics.WeakSoils(env.vehicle)
    climbs = {s.name: slope_limits(env.vehicle, s, metrics.LIMIT_SPEED_M_S).max_grade_up_deg for s in palette}
    for s in palette:
        assert weak.climb_rad(s) == math.radians(climbs[s.name])
    assert weak.median_climb_rad(palette) == pytest.approx(math.radians(np.median(list(climbs.values()))))
    # the default palette: 25.3, 21.2, 16.3, 13.3, 53.6 and 11.8 deg, median 18.75 deg
    assert weak.names(palette) == {"kar-dry-sand-soft", "ehlert-sandy-loam-soft", "clayey-soil-55"}
    assert weak.names(palette[:1]) == set()  # one soil: none weaker than the median
    env.close()


def test_a_failure_on_the_soft_ramp_right_after_the_soil_changed(ramp):
    env, runs = ramp
    naive = runs[0]
    assert naive.run.outcome == "immobilised"
    last = naive.run.steps[-1]
    (row,) = [r for r in metrics.failure_rows(runs, metrics.WeakSoils(env.vehicle)) if r["policy"] == "naive"]
    assert tuple(row) == metrics.FAILURE_COLUMNS
    assert (row["reason"], row["step"], row["soil"]) == (
        "immobilised",
        naive.run.length - 1,
        "kar-dry-sand-soft",
    )
    assert row["grade_rad"] == last.info["grade_rad"] and row["side_slope_rad"] == last.info["side_slope_rad"]
    assert row["grade_rad"] == pytest.approx(math.radians(RAMP_DEG), abs=1e-9)  # heading +x up the ramp
    assert row["side_slope_rad"] == pytest.approx(0.0, abs=1e-9)
    assert (row["x_m"], row["y_m"]) == naive.run.final_pose[:2] and 33.5 <= row[
        "x_m"
    ] < 35.0  # nearest node soft
    assert row["soil_before"] == "kar-dry-sand"
    climbs = [math.radians(slope_limits(env.vehicle, s, 1.0).max_grade_up_deg) for s in env.terrain.palette]
    assert row["soil_climb_rad"] == climbs[1] and row["palette_median_climb_rad"] == pytest.approx(
        sum(climbs) / 2
    )
    assert (row["soil_change"], row["soft_patch"], row["steep"]) == (True, True, True)
    lines = report.failure_table([row], ["naive", "planner"])
    assert "| naive | immobilised | 1 | 1 | 1 | 1 | 0 | 20.0 | 0.0 |" in lines
    assert "| planner | none | 0 | - | - | - | - | - | - |" in lines


def test_path_agreement_splits_every_step_by_its_ground(ramp):
    env, runs = ramp
    weak = metrics.WeakSoils(env.vehicle)
    along = {a["policy"]: a for a in metrics.path_agreement(runs, weak)}
    agree = {a["policy"]: a for a in metrics.agreement(runs, {})}
    for r in runs:
        a = along[r.policy]
        assert sum(a[f"{g}_steps"] for g in metrics.GROUNDS) == r.run.length == agree[r.policy]["actions"]
        assert a["substeps"] == sum(s.info["substeps"] for s in r.run.steps) >= r.run.length
        nogo = sum(a[f"{g}_steps"] * a[f"{g}_nogo_share"] for g in metrics.GROUNDS if a[f"{g}_steps"])
        assert nogo == pytest.approx(agree[r.policy]["nogo_actions"])
    a, steps = along["naive"], runs[0].run.steps
    steep = [s for s in steps if abs(s.info["grade_rad"]) >= math.radians(metrics.STEEP_DEG)]
    assert a["steep_steps"] == len(steep) >= 1 and a["steep_nogo_share"] == pytest.approx(1 / len(steep))
    flat = {id(s) for s in steep}
    go = [s.info["verdict"]["margin"] for s in steps if id(s) not in flat]
    assert a["other_steps"] == len(go) and a["other_margin_p50"] == pytest.approx(np.median(go))


def test_terrain_maps_draw_both_paths_on_the_episode_s_terrain(ramp, tmp_path):
    env, runs = ramp
    assert plots.map_episodes(runs, "naive") == [0]
    names = plots.terrain_maps(tmp_path, runs, {0: (env.terrain, START)}, "naive", "random", 2.0)
    assert names == ["terrain_map_0.png"]
    import matplotlib.image

    image = matplotlib.image.imread(tmp_path / names[0])
    assert image.shape[0] > 400 and image.shape[1] > 400 and (tmp_path / names[0]).stat().st_size > 20_000
    assert image[..., :3].std() > 0.05  # not blank
    with pytest.raises(RuntimeError, match="did not reproduce"):
        plots.terrain_maps(tmp_path, runs, {0: (env.terrain, (11.0, 20.0, 0.0))}, "naive", "random", 2.0)


def test_map_episodes_prefer_the_policy_s_failures():
    eps = evaluation_episodes(6, env_id=TERRAIN_ENV)
    runs = run_policies(
        {"naive": lambda env: make_policy("naive", env)},
        {"max_steps": 4},
        eps,
        env_id=TERRAIN_ENV,
        progress=False,
    )
    failed = [r.episode.index for r in runs if r.run.outcome in metrics.FAILURE_REASONS]
    others = [r.episode.index for r in runs if r.episode.index not in failed]
    assert plots.map_episodes(runs, "naive", 3) == sorted(failed[:3] + others[: max(0, 3 - len(failed))])
    assert all(r.terrain_palette for r in runs)


def test_a_terrain_evaluation_writes_the_failures_the_path_table_and_the_maps(tmp_path):
    env = gymnasium.make(TERRAIN_ENV, max_steps=6)
    out = tmp_path / "out"
    path = evaluate(
        make_policy("naive", env),
        {"max_steps": 6},
        out,
        episodes=evaluation_episodes(3, env_id=TERRAIN_ENV),
        env_id=TERRAIN_ENV,
        title="stand-in",
        baselines=("random",),
        progress=False,
    )
    env.close()
    text = path.read_text()
    assert "## Failures by terrain feature" in text and "## Go/no-go along the path" in text
    assert "`failures.csv`" in text
    episodes, steps, failures = (_rows(out / f) for f in ("episodes.csv", "steps.csv", "failures.csv"))
    failed = [(r["policy"], r["episode"]) for r in episodes if r["outcome"] in metrics.FAILURE_REASONS]
    assert [(r["policy"], r["episode"]) for r in failures] == failed and failed
    last = {}
    for s in steps:
        last[(s["policy"], s["episode"])] = s
    for f in failures:  # the failure's terrain is the failing step's
        s = last[(f["policy"], f["episode"])]
        assert (f["grade_rad"], f["side_slope_rad"], f["soil"]) == (
            s["grade_rad"],
            s["side_slope_rad"],
            s["soil"],
        )
        assert s["traversable"] == "False" and s["reason"] == f["reason"]
        assert f["steep"] == str(
            max(abs(float(f["grade_rad"])), abs(float(f["side_slope_rad"])))
            >= math.radians(metrics.STEEP_DEG)
        )
    for a in _rows(out / "agreement.csv"):
        assert sum(int(a[f"{g}_steps"]) for g in metrics.GROUNDS) == int(a["actions"])
    maps = sorted(p.name for p in out.glob("terrain_map_*.png"))
    assert maps == [f"terrain_map_{k}.png" for k in range(3)]  # 3 episodes: all drawn
    assert all(f"![{m}]({m})" in text for m in maps)


def test_soft_soil_evaluations_have_no_terrain_parts(tmp_path):
    out = tmp_path / "v0"
    env = gymnasium.make("TrackedSoftSoil-v0")
    path = evaluate(
        make_policy("naive", env),
        {},
        out,
        episodes=evaluation_episodes(2),
        baselines=("oracle",),
        progress=False,
    )
    env.close()
    text = path.read_text()
    assert "terrain feature" not in text and "along the path" not in text and "failures.csv" not in text
    assert not (out / "failures.csv").exists() and not list(out.glob("terrain_map_*"))
    with open(out / "steps.csv", newline="") as fh:
        assert "grade_rad" not in next(csv.reader(fh))
    assert "steep_steps" not in _rows(out / "agreement.csv")[0]


def test_terrain_evaluations_keep_only_episodes_with_a_safe_route():
    from tracked_env.agents.evaluation import SOFT_SOIL_ENV, TERRAIN_EVAL_KWARGS, evaluation_env_kwargs

    assert TERRAIN_EVAL_KWARGS == {"detour_check": "planner"}
    run = {"detour_check": "none", "soils": ["kar-dry-sand"], "failure_penalty": 30.0, "max_steps": 50}
    assert evaluation_env_kwargs(run, TERRAIN_ENV) == {"detour_check": "planner", "max_steps": 50}
    assert evaluation_env_kwargs({"failure_penalty": 30.0}, SOFT_SOIL_ENV) == {}


def test_a_v1_evaluation_runs_the_matched_planner_and_states_the_ratio_to_it(tmp_path):
    """On a level of TrackedTerrain-v1 (a map view) the baselines add planner_matched before
    the planner, and each policy's success is stated over planner_matched's; on v0 (without
    a map view) and on the soft-soil env they do not."""
    from tracked_env.agents.evaluation import BASELINES, MAP_BASELINES, TERRAIN_BASELINES, baselines_for

    easy = "TrackedTerrainEasy-v1"
    assert baselines_for(easy) == MAP_BASELINES == ("random", "naive", "oracle", "planner_matched", "planner")
    assert baselines_for(TERRAIN_ENV, {"map_radius_m": 60.0}) == MAP_BASELINES  # v0 with a map view
    assert (
        baselines_for(TERRAIN_ENV) == TERRAIN_BASELINES and baselines_for("TrackedSoftSoil-v1") == BASELINES
    )
    env = gymnasium.make(easy)
    out = tmp_path / "out"
    path = evaluate(
        make_policy("naive", env),
        {},
        out,
        episodes=evaluation_episodes(3, env_id=easy),
        env_id=easy,
        title="stand-in",
        baselines=("oracle", "planner_matched"),
        progress=False,
    )
    env.close()
    rows = {r["policy"]: r for r in _rows(out / "summary.csv")}
    assert list(rows) == ["stand-in", "oracle", "planner_matched"]
    matched = float(rows["planner_matched"]["success_rate"])
    assert matched > 0  # the first test tasks of Easy: the matched planner reaches the goal
    for name in ("stand-in", "oracle"):
        assert float(rows[name]["success_vs_planner_matched"]) == pytest.approx(
            float(rows[name]["success_rate"]) / matched, abs=1e-5
        )
    text = path.read_text()
    assert "## Against the information-matched planner" in text
    assert f"stand-in {float(rows['stand-in']['success_vs_planner_matched']):.2f}" in text
    v0 = evaluate(
        None,
        {"max_steps": 3},
        tmp_path / "v0",
        episodes=evaluation_episodes(1, env_id=TERRAIN_ENV),
        env_id=TERRAIN_ENV,
        baselines=("naive",),
        progress=False,
    )
    assert "information-matched" not in v0.read_text()
    assert _rows(tmp_path / "v0" / "summary.csv")[0]["success_vs_planner_matched"] == ""


def test_a_seed_base_on_a_v1_level_draws_episodes_outside_the_bank_and_verifies_them():
    """The default on a level: test task k; with seed_base: episode k drawn from its seed
    (no bank, the level's full-search check), the same for every policy."""
    from tracked_env.agents.evaluation import evaluation_env_kwargs

    easy = "TrackedTerrainEasy-v1"
    assert [(e.split, e.task) for e in evaluation_episodes(2, env_id=easy)] == [("test", 0), ("test", 1)]
    eps = evaluation_episodes(1, seed_base=3_000_000, env_id=easy)
    assert [(e.split, e.seed, e.task, e.palette) for e in eps] == [("seeded", 3_000_000, None, None)]
    kwargs = evaluation_env_kwargs({"observation_format": "flat"}, easy)
    assert eps[0].env_kwargs(kwargs) == {**kwargs, "task_bank": None}
    runs = run_policies(
        {name: lambda env, n=name: make_policy(n, env, seed=0) for name in ("naive", "random")},
        kwargs,
        eps,
        env_id=easy,
        progress=False,
    )
    env = gymnasium.make(easy, **eps[0].env_kwargs(kwargs))
    env.reset(seed=3_000_000)
    u = env.unwrapped
    assert u.config.detour_check == "full" and u.config.task_bank is None
    assert [tuple(r.run.steps[0].pose) for r in runs] == [tuple(u.start)] * 2
    assert runs[0].run.goal == runs[1].run.goal == tuple(u.goal)


def test_the_matched_planner_keeps_the_level_s_map_views_for_a_policy_without_them():
    from tracked_env.agents.evaluation import MAP_BASELINES, baseline_env_kwargs, baselines_for

    easy, off = (
        "TrackedTerrainEasy-v1",
        {"map_radius_m": 0.0, "near_map_radius_m": 0.0, "observation_format": "flat"},
    )
    assert baselines_for(easy, off) == MAP_BASELINES
    assert baseline_env_kwargs("planner_matched", off, easy) == {"observation_format": "flat"}
    assert baseline_env_kwargs("oracle", off, easy) == off  # the others drive the policy's env
    assert baseline_env_kwargs("planner_matched", {"split": "test"}, easy) == {"split": "test"}
    assert baseline_env_kwargs("planner_matched", {}, TERRAIN_ENV) == {}
