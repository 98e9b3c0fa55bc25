"""Evaluate a policy and the baselines on a fixed held-out set of episodes.

    tracked-env evaluate (--run runs/<name> | --pretrained) [--episodes N] [--soils ...] [--out DIR]

Every policy (the PPO policy, then the ``random``, ``naive`` and ``oracle`` baselines
of :mod:`tracked_env.baselines`) drives the same episodes: same reset seed, same soil,
hence the same goal (:mod:`.episodes`: the evaluation set and the runs). :mod:`.metrics`
computes the statistics and the agreement with the analytic go/no-go model,
:mod:`.report` and :mod:`.plots` write them into ``out``:

- ``report.md``: outcome table per policy (success with a 95 % Wilson interval,
  failures by reason, time limit, left arena, time to goal [s], energy [kJ], cost rate
  [1/step]), the same per soil, and the agreement with the analytic go/no-go model;
- ``episodes.csv`` (one row per policy and episode), ``steps.csv`` (one row per
  step), ``summary.csv`` and ``agreement.csv`` (one row per policy);
- pictures: ``gonogo_maps.png`` (each soil's speed x radius go/no-go map with the
  chosen manoeuvres overlaid), ``trajectories.png`` (policy vs oracle on the same
  episodes), ``margins.png`` (margin distributions), ``training_curve.png``.
"""

from __future__ import annotations

import time
from pathlib import Path

from tracked_env.agents.evaluation.episodes import (DEFAULT_EPISODES, EVAL_SEED_BASE, HELD_OUT_SOILS,
                                                    TRAINING_ONLY_KWARGS, EvalEpisode, PolicyEpisode,
                                                    evaluation_env_kwargs, evaluation_episodes,
                                                    run_policies, training_soil_names)

__all__ = ["BASELINES", "DEFAULT_EPISODES", "EVAL_SEED_BASE", "HELD_OUT_SOILS", "TRAINING_ONLY_KWARGS",
           "EvalEpisode", "PolicyEpisode", "evaluate", "evaluation_env_kwargs", "evaluation_episodes",
           "run_policies", "training_soil_names"]

BASELINES = ("random", "naive", "oracle")


def evaluate(policy, env_kwargs: dict, out, *, episodes: list[EvalEpisode] | None = None,
             env_id: str = "TrackedSoftSoil-v0", title: str = "ppo", source: str = "",
             training_log=None, baselines=BASELINES, progress: bool = True) -> Path:
    """Run ``policy`` and ``baselines`` on ``episodes``; write the report into ``out``.

    ``policy``: anything with SB3's ``predict`` (None: baselines only); ``env_kwargs``:
    those it was trained with (the evaluation env drops ``TRAINING_ONLY_KWARGS``).
    ``training_log``: an EvalCallback ``evaluations.npz`` for the training curve (None:
    no curve). ``progress``: a progress bar on a terminal. Returns the path of ``report.md``.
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
    episodes = episodes or evaluation_episodes()
    eval_kwargs = evaluation_env_kwargs(env_kwargs)
    probe = gymnasium.make(env_id, **eval_kwargs)
    _check_observation_shape(policy, probe, env_id, eval_kwargs)
    trained_on = training_soil_names(env_kwargs)

    policies = {} if policy is None else {title: lambda env: policy}
    for b in baselines:
        policies[b] = lambda env, b=b: make_policy(b, env, seed=EVAL_SEED_BASE)
    runs = run_policies(policies, eval_kwargs, episodes, env_id=env_id, progress=progress)

    summary = metrics.summarise(runs)
    vstar = metrics.fastest_speeds(runs, probe)
    agree = metrics.agreement(runs, vstar)
    report.write_csvs(out, runs, summary, agree, vstar, trained_on)

    pictures = plots.draw_all(out, runs, probe, title if policy is not None else None, training_log)
    probe.close()
    seconds = time.perf_counter() - start
    code = f"tracked-env {versions()['tracked-env']}, git {git_commit()}; wall time {seconds:.0f} s"
    header = report.header(title, source, env_id, env_kwargs, eval_kwargs, trained_on, episodes,
                           runs, code)
    return report.write_report(out, header, summary, agree, runs, episodes, trained_on, pictures)


def _check_observation_shape(policy, env, env_id: str, eval_kwargs: dict) -> None:
    """ValueError when an SB3 policy expects other observations than the evaluation env gives."""
    model = getattr(policy, "model", None)
    if model is not None and model.observation_space.shape != env.observation_space.shape:
        raise ValueError(f"the policy expects observations of shape {model.observation_space.shape}, "
                         f"the env {env_id} with env_kwargs {eval_kwargs} gives "
                         f"{env.observation_space.shape}")
