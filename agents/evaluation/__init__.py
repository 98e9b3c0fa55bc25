"""Evaluate a policy and the baselines on a fixed held-out set of episodes.

    tracked-env evaluate (--run runs/<name> | --pretrained [NAME]) [--env ENV_ID] [--episodes N]
                         [--seed-base N] [--soils ...] [--out DIR]

Every policy (the PPO policy, then the ``random``, ``naive`` and ``oracle`` baselines
of :mod:`tracked_env.baselines`, on the terrain envs the ``planner``, and on an env with a
map view (the TrackedTerrain*-v1 levels) the information-matched ``planner_matched`` before
it) drives the same episodes: same reset seed, same soil (or patch palette), hence the same goal
(:mod:`.episodes`: the evaluation set and the runs). :mod:`.metrics`
computes the statistics and the agreement with the analytic go/no-go model,
:mod:`.report` and :mod:`.plots` write them into ``out``:

- ``report.md``: outcome table per policy (success with a 95 % Wilson interval,
  failures by reason, time limit, left arena, time to goal [s], energy [kJ], cost rate
  [1/step]), with ``planner_matched`` among the baselines the policy's success as a
  share of its (the reference of learned policies), the same per soil, the agreement with
  the analytic go/no-go model, and for
  a policy trained with a cost budget (``cost_limit``, algo ppo_lagrangian) its mean
  episode cost with a 95 % Student t interval against that limit (met / violated); on
  TrackedTerrain-v0 also the failures by terrain feature (soil, grade, side slope and the
  soil-change, soft-patch and steep events at each physical failure) and the go/no-go
  along the path by the ground under the vehicle (steep, weak soil, other);
- ``episodes.csv`` (one row per policy and episode), ``steps.csv`` (one row per
  step), ``summary.csv`` and ``agreement.csv`` (one row per policy; summary's last
  column ``cost_limit`` [cost per episode] is the policy's budget, empty without one);
  on TrackedTerrain-v0 ``failures.csv`` (one row per physically failed episode), and
  steps.csv and agreement.csv gain the terrain columns;
- pictures: ``gonogo_maps.png`` (each soil's speed x radius go/no-go map with the
  chosen manoeuvres overlaid), ``trajectories.png`` (policy vs oracle on the same
  episodes), ``margins.png`` (margin distributions), ``training_curve.png``; on
  TrackedTerrain-v0 ``terrain_map_<k>.png``: the map of episode k with the policy's and
  the planner's paths (the first ``plots.MAP_EPISODES`` episodes where the policy fails
  physically, topped up with its first other episodes).
"""

from __future__ import annotations

import time
from pathlib import Path

from tracked_env.agents.evaluation.episodes import (
    DEFAULT_EPISODES,
    ENV_IDS,
    EVAL_SEED_BASE,
    HELD_OUT_SOILS,
    SOFT_SOIL_ENV,
    TERRAIN_ENV,
    TERRAIN_EVAL_KWARGS,
    TRAINING_ONLY_KWARGS,
    EvalEpisode,
    PolicyEpisode,
    episode_terrains,
    evaluation_env_kwargs,
    evaluation_episodes,
    is_terrain,
    run_policies,
    training_soil_names,
)
from tracked_env.registration import env_entry

__all__ = [
    "BASELINES",
    "MAP_BASELINES",
    "MAP_VIEW_KEYS",
    "MATCHED",
    "baseline_env_kwargs",
    "DEFAULT_EPISODES",
    "ENV_IDS",
    "EVAL_SEED_BASE",
    "HELD_OUT_SOILS",
    "SOFT_SOIL_ENV",
    "TERRAIN_ENV",
    "TERRAIN_BASELINES",
    "TERRAIN_EVAL_KWARGS",
    "TRAINING_ONLY_KWARGS",
    "EvalEpisode",
    "PolicyEpisode",
    "baselines_for",
    "episode_terrains",
    "evaluate",
    "evaluation_env_kwargs",
    "evaluation_episodes",
    "run_policies",
    "training_soil_names",
]

BASELINES = ("random", "naive", "oracle")
TERRAIN_BASELINES = BASELINES + ("planner",)
"""TrackedTerrain-v0's baselines (tracked_env.baselines.terrain): the three, and the planner."""
MAP_BASELINES = BASELINES + ("planner_matched", "planner")
"""The baselines on a terrain env with a map view (the TrackedTerrain*-v1 levels): the
information-matched planner (the prior maps and the local view only: the reference a learned
policy is measured against) and the privileged planner (the whole true map: an upper bound)."""
MATCHED = "planner_matched"


MAP_VIEW_KEYS = (
    "map_radius_m",
    "map_resolution_m",
    "map_frame",
    "near_map_radius_m",
    "near_map_resolution_m",
)
"""The env keywords of the map views (what the information-matched planner knows beyond the
local view); they do not change an episode's task."""


def _has_map_view(kwargs: dict) -> bool:
    return kwargs.get("map_radius_m", 0.0) > 0.0


def baselines_for(env_id: str, env_kwargs: dict | None = None) -> tuple:
    """The baselines evaluated beside a policy on ``env_id`` with ``env_kwargs`` over its
    registered ones: ``MAP_BASELINES`` where the registered env or ``env_kwargs`` has a map
    view (``map_radius_m`` > 0)."""
    if not is_terrain(env_id):
        return BASELINES
    registered = env_entry(env_id).kwargs
    return (
        MAP_BASELINES
        if _has_map_view(registered) or _has_map_view({**registered, **(env_kwargs or {})})
        else TERRAIN_BASELINES
    )


def baseline_env_kwargs(name: str, env_kwargs: dict, env_id: str) -> dict:
    """The evaluation env kwargs a baseline drives with: ``env_kwargs``, except that the
    information-matched planner keeps the registered env's map views where ``env_kwargs``
    (a policy that leaves them out of its observation) would turn them off, so that it stays
    the level's reference; the episodes are the same."""
    if (
        name != MATCHED
        or not _has_map_view(env_entry(env_id).kwargs)
        or _has_map_view({**env_entry(env_id).kwargs, **env_kwargs})
    ):
        return env_kwargs
    return {k: v for k, v in env_kwargs.items() if k not in MAP_VIEW_KEYS}


def evaluate(
    policy,
    env_kwargs: dict,
    out,
    *,
    episodes: list[EvalEpisode] | None = None,
    env_id: str = SOFT_SOIL_ENV,
    title: str = "ppo",
    source: str = "",
    training_log=None,
    baselines=None,
    baseline_runs: dict | None = None,
    progress: bool = True,
) -> Path:
    """Run ``policy`` and ``baselines`` on ``episodes``; write the report into ``out``.

    ``policy``: anything with SB3's ``predict`` (None: baselines only), with its cost
    budget as ``policy.cost_limit`` [cost per episode] if it has one (PPOPolicy: the run's
    ``cost_limit``); ``env_kwargs``: those it was trained with (the evaluation env drops
    ``TRAINING_ONLY_KWARGS``). ``episodes``: default ``evaluation_episodes(env_id=env_id)``;
    ``baselines``: default :func:`baselines_for` ``env_id`` and the evaluation env kwargs,
    seeded with the first episode's seed. ``training_log``: an EvalCallback
    ``evaluations.npz`` for the training
    curve (None: no curve). ``baseline_runs``: None, or a dict shared across calls (the
    seeds of one run folder, :func:`tracked_env.agents.seeds.evaluate_seeds`) in which the
    baselines' runs are kept by env id, evaluation env kwargs, episodes and baselines: a
    later call on the same ones reuses them instead of running the baselines again (they
    do not depend on ``policy``; the same runs, hence the same report). ``progress``: a
    progress bar on a terminal. Returns the path of ``report.md``.
    """
    import gymnasium
    import matplotlib

    matplotlib.use("Agg")
    from tracked_env.agents.evaluation import metrics, plots, report
    from tracked_env.agents.provenance import git_commit, versions
    from tracked_env.baselines import make_policy

    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    episodes = episodes or evaluation_episodes(env_id=env_id)
    eval_kwargs = evaluation_env_kwargs(env_kwargs, env_id)
    baselines = baselines_for(env_id, eval_kwargs) if baselines is None else tuple(baselines)
    probe = gymnasium.make(env_id, **eval_kwargs)
    _check_observation_shape(policy, probe, env_id, eval_kwargs)
    trained_on = training_soil_names(env_kwargs, env_id)

    runs = (
        []
        if policy is None
        else run_policies(
            {title: lambda env: policy}, eval_kwargs, episodes, env_id=env_id, progress=progress
        )
    )
    cache = {} if baseline_runs is None else baseline_runs
    key = (env_id, repr(sorted(eval_kwargs.items())), tuple(episodes), tuple(baselines))
    if key not in cache:
        cache[key] = [
            r
            for b in baselines
            for r in run_policies(
                {b: lambda env, b=b: make_policy(b, env, seed=episodes[0].seed)},
                baseline_env_kwargs(b, eval_kwargs, env_id),
                episodes,
                env_id=env_id,
                progress=progress,
            )
        ]
    runs += cache[key]

    limit = getattr(policy, "cost_limit", None)
    summary = metrics.summarise(runs)
    matched = next((row["success_rate"] for row in summary if row["policy"] == MATCHED), float("nan"))
    for row in summary:  # the policy's budget, none for the baselines; success against the reference
        row["cost_limit"] = float(limit) if limit is not None and row["policy"] == title else float("nan")
        row["success_vs_planner_matched"] = row["success_rate"] / matched if matched > 0 else float("nan")
    budget = (
        None
        if limit is None
        else {
            "policy": title,
            **metrics.cost_against_limit([r for r in runs if r.policy == title], float(limit)),
        }
    )
    vstar = metrics.fastest_speeds(runs, probe)
    agree = metrics.agreement(runs, vstar)
    failures = terrains = None
    if is_terrain(env_id):
        weak = metrics.WeakSoils(probe.unwrapped.vehicle)
        failures = metrics.failure_rows(runs, weak)
        for row, along in zip(agree, metrics.path_agreement(runs, weak)):
            row.update({k: v for k, v in along.items() if k != "policy"})
        if policy is not None:
            drawn = set(plots.map_episodes(runs, title))
            terrains = episode_terrains(eval_kwargs, [ep for ep in episodes if ep.index in drawn], env_id)
    report.write_csvs(out, runs, summary, agree, vstar, trained_on, failures)

    pictures = plots.draw_all(out, runs, probe, title if policy is not None else None, training_log, terrains)
    probe.close()
    seconds = time.perf_counter() - start
    code = f"tracked-env {versions()['tracked-env']}, git {git_commit()}; wall time {seconds:.0f} s"
    header = report.header(title, source, env_id, env_kwargs, eval_kwargs, trained_on, episodes, runs, code)
    return report.write_report(
        out, header, summary, agree, runs, episodes, trained_on, pictures, budget=budget, failures=failures
    )


def _check_observation_shape(policy, env, env_id: str, eval_kwargs: dict) -> None:
    """ValueError when an SB3 policy expects other observations than the evaluation env gives."""
    model = getattr(policy, "model", None)
    if model is not None and model.observation_space.shape != env.observation_space.shape:
        raise ValueError(
            f"the policy expects observations of shape {model.observation_space.shape}, "
            f"the env {env_id} with env_kwargs {eval_kwargs} gives "
            f"{env.observation_space.shape} (another version of the env? set the "
            f"observation keys the policy was trained with: --env-kwargs)"
        )
